project('usvpose', ['c', 'cpp'],
  version : '0.1.0',
  license : 'MIT',
  meson_version : '>= 1.0.0',
  default_options : ['cpp_std=c++17', 'c_std=gnu11', 'warning_level=2',
                     'buildtype=debugoptimized'])

gst_req = '>= 1.22'
api_version = '1.0'

gst_dep = dependency('gstreamer-1.0', version : gst_req)
gst_base_dep = dependency('gstreamer-base-1.0', version : gst_req)
gst_video_dep = dependency('gstreamer-video-1.0', version : gst_req)

# Debian splits OpenCV into per-module -dev packages; only libopencv-dev (which
# pulls every module) ships opencv4.pc. Use it when present, else find the
# three modules we need directly so a lean install works too.
opencv_dep = dependency('opencv4', required : false)
if not opencv_dep.found()
  cxx = meson.get_compiler('cpp')
  opencv_inc = []
  foreach d : ['/usr/include/opencv4',
               '/usr/include/' + host_machine.cpu_family() + '-linux-gnu/opencv4',
               '/usr/include/x86_64-linux-gnu/opencv4',
               '/usr/include/aarch64-linux-gnu/opencv4']
    if import('fs').is_dir(d)
      opencv_inc += '-I' + d
    endif
  endforeach
  opencv_libs = []
  foreach m : ['core', 'imgproc', 'video', 'calib3d']
    opencv_libs += cxx.find_library('opencv_' + m)
  endforeach
  opencv_dep = declare_dependency(compile_args : opencv_inc,
                                  dependencies : opencv_libs)
  if not cxx.has_header('opencv2/video/tracking.hpp', args : opencv_inc)
    error('OpenCV headers not found: install libopencv-core-dev, libopencv-imgproc-dev, libopencv-video-dev and libopencv-calib3d-dev')
  endif
endif

plugins_install_dir = get_option('libdir') / 'gstreamer-1.0'
cc = meson.get_compiler('c')
# <gst/usvpose/usvposemeta.h> resolves from the source root, as once installed.
usvpose_inc = include_directories('.')

subdir('src')
subdir('gst')
if get_option('tests').allowed()
  subdir('tests')
endif

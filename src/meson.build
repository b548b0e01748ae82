core_sources = files('camera.cpp', 'color.cpp', 'confidence.cpp', 'detection.cpp', 'estimator.cpp', 'flow.cpp', 'frame.cpp',
  'heading.cpp', 'motion.cpp', 'orientation.cpp', 'pose.cpp', 'silhouette.cpp', 'surround.cpp', 'tracker.cpp')

# The vision core: OpenCV only, no GLib or GStreamer.
usvpose_core = static_library('usvpose-core', core_sources,
  dependencies : opencv_dep,
  pic : true)

usvpose_core_dep = declare_dependency(link_with : usvpose_core,
  include_directories : include_directories('.'),
  dependencies : opencv_dep)

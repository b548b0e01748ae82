# Element tests: the usvpose plugin from the build tree, driven through
# GstHarness and real pipelines (gstreamer-check). Split by topic so the
# executables run in parallel.
gst_check_dep = dependency('gstreamer-check-1.0', version : gst_req,
  required : get_option('tests'))
gst_app_check_dep = dependency('gstreamer-app-1.0', version : gst_req,
  required : get_option('tests'))

# What the element tests need, also used by tests/reliability (its tests
# include check_common.h from here).
element_tests_found = gst_check_dep.found() and gst_app_check_dep.found()
element_test_deps = [usvposemeta_dep, usvpose_synth_dep, gst_dep, gst_base_dep, gst_video_dep,
                     gst_check_dep, gst_app_check_dep, opencv_dep]
element_test_inc = include_directories('.')

# The plugin from the build tree; each folder adds a registry of its own.
element_test_env = {'GST_PLUGIN_PATH_1_0' : meson.project_build_root() / 'gst'}

if element_tests_found
  check_env = environment(element_test_env + {
    'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry.bin',
    'CK_DEFAULT_TIMEOUT' : '120',
  })

  # element-camera is the end-to-end test of the pose on the water: it needs
  # the vision core's camera model (src/camera.cpp) to fill ground_x and
  # ground_y, and fails until that is there.
  foreach t : ['accuracy', 'formats', 'outputs', 'control', 'overlay', 'hybrid', 'usability',
               'camera', 'sharing']
    exe = executable('check-' + t, 'check_' + t + '.cpp',
      dependencies : element_test_deps,
      build_by_default : true)
    test('element-' + t, exe,
      env : check_env,
      depends : gstusvpose,
      suite : 'element',
      timeout : 300,
      is_parallel : true)
  endforeach

  # The YUV matrices against videoconvert: the element's colour code
  # (src/frame.cpp through the core library, gst/videoframe.cpp compiled in)
  # without the plugin.
  colour = executable('check-colour', 'check_colour.cpp',
    files('../../gst/videoframe.cpp'),
    include_directories : include_directories('../../gst'),
    dependencies : element_test_deps + [usvpose_core_dep],
    build_by_default : true)
  test('element-colour', colour,
    env : check_env,
    suite : 'element',
    timeout : 120,
    is_parallel : true)

  # The camera and target properties, the usvpose-camera event, the rules of
  # gst/geometry.h, and the pose's new fields in the meta and the log
  # (gst/poselog.cpp compiled in, to log a meta made by hand).
  geometry = executable('check-geometry', 'check_geometry.cpp',
    files('../../gst/poselog.cpp'),
    include_directories : include_directories('../../gst'),
    dependencies : element_test_deps + [usvpose_core_dep],
    build_by_default : true)
  test('element-geometry', geometry,
    env : check_env,
    depends : gstusvpose,
    suite : 'element',
    timeout : 120,
    is_parallel : true)
endif

# usvpose-scene: the benchmark's scene generator (docs/scenes.md). The
# renderer and the suite are a static library, unit-tested below; the
# program encodes through tests/synth's Mp4Writer.
usvpose_scene_lib = static_library('usvpose-scene', 'render.cpp', 'suite.cpp',
  dependencies : opencv_dep)
usvpose_scene_dep = declare_dependency(link_with : usvpose_scene_lib,
  include_directories : include_directories('.'), dependencies : opencv_dep)

usvpose_scene = executable('usvpose-scene', 'usvpose-scene.cpp',
  dependencies : [usvpose_scene_dep, usvpose_mp4writer_dep],
  install : true)

scene_gtest_dep = dependency('gtest', main : true, required : get_option('tests'))
if scene_gtest_dep.found()
  # The renderer: projection round trips, ground truth against the coverage
  # and an analytic nadir view, determinism, the suite.
  scene_units = executable('usvpose-scene-units', 'test_render.cpp',
    dependencies : [usvpose_scene_dep, scene_gtest_dep])
  test('scene-units', scene_units, suite : 'bench', protocol : 'gtest', timeout : 120)

  # The hybrid search's coarse look on the suite's own renders at 1080p
  # against the whole frame worked out pixel by pixel.
  scene_search = executable('usvpose-scene-search', 'test_search.cpp',
    dependencies : [usvpose_scene_dep, usvpose_core_dep, scene_gtest_dep])
  test('scene-search', scene_search, suite : 'bench', protocol : 'gtest', timeout : 180)

  # The program: --list, and one tiny scene written and read back (the MP4
  # decoded through GStreamer and compared with the renderer's frames).
  scene_cli = executable('usvpose-scene-cli', 'test_cli.cpp',
    dependencies : [usvpose_scene_dep, dependency('gtest', main : false), gst_dep,
                    gst_app_dep])
  scene_env = environment()
  scene_env.set('USVPOSE_SCENE', usvpose_scene.full_path())
  test('scene-cli', scene_cli, env : scene_env, depends : usvpose_scene,
    suite : 'bench', protocol : 'gtest', timeout : 120)
endif

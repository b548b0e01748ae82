# Pipeline tests (suite 'pipelines'): the scripts in pipelines/ and the
# example applications in pipelines/apps/, run end to end on sample clips
# rendered by usvpose-sample: RTSP (a real server on 127.0.0.1), transcoding,
# the live view's mouse selection (injected events, and a real X window on
# Xvfb driven by xdotool), several streams in one process, the pose
# over UDP, the Python and C examples, introspection, the screenshots and
# docs/element.md against gst-inspect. Each test is a Python program run by
# Debian's python3 (where python3-gi is installed), with its own timeouts on
# every child process besides meson's.
#
#   meson test -C BUILD_DIR --suite pipelines --print-errorlogs
pipelines_python = find_program('/usr/bin/python3', 'python3')
if run_command(pipelines_python, '-c', 'import gi', check : false).returncode() != 0
  warning('python3-gi is missing (pipelines/setup.sh installs it); the pipelines tests will fail')
endif

# The C example, built as part of the tree (its test builds it again the way
# an application does, with pkg-config against an installed copy).
executable('usvpose-poses', files('../../pipelines/apps/usvpose-poses.c'),
  dependencies : [usvposemeta_dep, gst_dep],
  build_by_default : true)

# The GstHarness example docs/pipelines.md shows in full, built and run as
# a test (test_first_use.py checks that the page shows this very file).
if is_variable('gst_check_dep') and gst_check_dep.found()
  usvpose_harness_example = executable('usvpose-harness', files('../../pipelines/apps/usvpose-harness.c'),
    dependencies : [usvposemeta_dep, gst_dep, gst_check_dep],
    build_by_default : true)
  test('harness-example', usvpose_harness_example,
    env : {'GST_PLUGIN_PATH_1_0' : meson.project_build_root() / 'gst',
           'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-harness.bin'},
    depends : gstusvpose,
    suite : 'pipelines',
    timeout : 60)
endif

pipelines_env = environment()
pipelines_env.set('USVPOSE_SOURCE_ROOT', meson.project_source_root())
pipelines_env.set('USVPOSE_BUILD_ROOT', meson.project_build_root())
pipelines_env.set('BUILD_DIR', meson.project_build_root())
pipelines_env.set('USVPOSE_WORK', meson.current_build_dir() / 'work')
pipelines_env.set('PYTHON', pipelines_python.full_path())
pipelines_env.set('PYTHONDONTWRITEBYTECODE', '1')
pipelines_env.set('GST_REGISTRY_1_0', meson.current_build_dir() / 'registry.bin')

pipelines_depends = [gstusvpose, usvposemeta_lib, usvpose_sample]
pipelines_tests = [
  # name, timeout (s); the run time on 2 cores is about a third of it
  ['rtsp', 90],
  ['transcode', 90],
  ['live-view', 60],
  ['live-view-x11', 60],
  ['multi-stream', 90],
  ['pose-udp', 60],
  ['apps', 90],
  ['screenshots', 60],
  ['element-doc', 30],
  ['scripts', 30],
  ['first-use', 120],
]
if is_variable('usvposemeta_gir')
  pipelines_depends += usvposemeta_gir
  pipelines_tests += [['gir', 30]]
endif

foreach t : pipelines_tests
  test(t[0], pipelines_python,
    args : [files('test_' + t[0].underscorify() + '.py')],
    env : pipelines_env,
    depends : pipelines_depends,
    suite : 'pipelines',
    timeout : t[1],
    is_parallel : true)
endforeach

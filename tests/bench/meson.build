subdir('scene')
subdir('score')
subdir('speed')

# run-suite.sh itself, when the decode-only run fails (test_run_suite.py):
# no element-alone rate from a failed run's time, and a non-zero exit.
test('run-suite-decode-fails', find_program('/usr/bin/python3', 'python3'),
  args : [files('test_run_suite.py')],
  env : {'USVPOSE_SOURCE_ROOT' : meson.project_source_root(),
         'BUILD_DIR' : meson.project_build_root(),
         'USVPOSE_WORK' : meson.current_build_dir() / 'run-suite-decode-fails',
         'PYTHONDONTWRITEBYTECODE' : '1'},
  depends : suite_depends,
  suite : 'bench',
  timeout : 300)

# camera-feed.py (the true camera of each frame sent to usvpose as an
# in-stream usvpose-camera event): one event before each frame, in order,
# with the truth's values; bad truths refused (test_camera_feed.py).
if is_variable('usvpose_scene')
  test('camera-feed', find_program('/usr/bin/python3', 'python3'),
    args : [files('test_camera_feed.py')],
    env : {'USVPOSE_SOURCE_ROOT' : meson.project_source_root(),
           'USVPOSE_SCENE' : usvpose_scene.full_path(),
           'USVPOSE_WORK' : meson.current_build_dir() / 'camera-feed',
           'GST_PLUGIN_PATH_1_0' : meson.project_build_root() / 'gst',
           'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry-camera-feed.bin',
           'PYTHONDONTWRITEBYTECODE' : '1'},
    depends : [gstusvpose, usvpose_scene],
    suite : 'bench',
    timeout : 240)
endif

# speed.sh itself, when a measurement fails (test_speed.py): the failure
# named, the others still run, the table written, a non-zero exit.
if is_variable('usvpose_scene')
  test('speed-fails', find_program('/usr/bin/python3', 'python3'),
    args : [files('test_speed.py')],
    env : {'USVPOSE_SOURCE_ROOT' : meson.project_source_root(),
           'BUILD_DIR' : meson.project_build_root(),
           'USVPOSE_WORK' : meson.current_build_dir() / 'speed-fails',
           'PYTHONDONTWRITEBYTECODE' : '1'},
    depends : [gstusvpose, usvpose_scene, usvpose_speed],
    suite : 'bench',
    timeout : 300)
endif

# The speed benchmark (issue 11): the element's throughput on one core
# against identity, the core's searching and tracking rates, allocations per
# frame, the paper's pipeline and cvtracker on the same frames, and the
# extra cost behind decodebin; prints a table and writes it to the output
# folder. It reports figures and judges none: meson test -C BUILD --benchmark
# --suite speed. Clips are cached in the output folder.
if is_variable('usvpose_scene')
  benchmark('speed', find_program(meson.current_source_dir() / 'speed.sh'),
    args : ['--out', meson.current_build_dir() / 'speed-out'],
    env : {'BUILD_DIR' : meson.project_build_root()},
    depends : [gstusvpose, usvpose_scene, usvpose_speed],
    timeout : 1200,
    suite : 'speed')
endif

subdir('scene')
subdir('score')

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

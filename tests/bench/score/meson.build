# usvpose-score: the benchmark's scorer (see docs/results.md). It reads the
# pose log with json-glib, takes the F and Student t distributions from
# Boost.Math (header only) and draws its plots with gnuplot. Each is a Debian
# package; configuring fails here, saying which, when one is missing.
json_glib_dep = dependency('json-glib-1.0', required : false)
if not json_glib_dep.found()
  error('usvpose-score needs json-glib: apt-get install libjson-glib-dev ' +
        '(or configure with -Dtests=disabled to build without the tests and the benchmark)')
endif
gio_dep = dependency('gio-2.0')

boost_dep = dependency('boost', version : '>= 1.65', required : false)
if not boost_dep.found() or not meson.get_compiler('cpp').has_header(
    'boost/math/distributions/fisher_f.hpp', dependencies : boost_dep)
  error('usvpose-score needs Boost.Math (header only): apt-get install libboost-math-dev ' +
        '(or configure with -Dtests=disabled)')
endif

# Found again on PATH when plotting (or $USVPOSE_GNUPLOT); checked here so a
# machine without it fails early and clearly.
gnuplot = find_program('gnuplot', required : false)
if not gnuplot.found()
  error('usvpose-score --plot needs gnuplot: apt-get install gnuplot-nox ' +
        '(or configure with -Dtests=disabled)')
endif

usvpose_score_lib = static_library('usvpose-score', 'score.cpp',
  dependencies : [json_glib_dep, gio_dep, boost_dep])
usvpose_score_dep = declare_dependency(link_with : usvpose_score_lib,
  include_directories : include_directories('.'),
  dependencies : [json_glib_dep, gio_dep, boost_dep])

# Installed with usvpose-scene and usvpose-sample (README: Installing).
usvpose_score = executable('usvpose-score', 'usvpose-score.cpp',
  dependencies : usvpose_score_dep,
  install : true)

score_gtest_dep = dependency('gtest', main : true, required : get_option('tests'))
if score_gtest_dep.found()
  score_test = executable('usvpose-score-test', 'test_score.cpp',
    dependencies : [usvpose_score_dep, score_gtest_dep])
  score_env = environment()
  score_env.set('USVPOSE_SCORE', usvpose_score.full_path())
  test('score', score_test,
    env : score_env,
    depends : usvpose_score,
    suite : 'bench',
    protocol : 'gtest',
    timeout : 60)
endif

# The suite's quick mode (320x192, 24 frames; results in the build folder,
# docs/ untouched) as a benchmark: meson test -C BUILD --benchmark. The full
# run that writes docs/results.md is tests/bench/run-suite.sh itself.
suite_depends = [gstusvpose, usvpose_score, usvpose_sample]
if is_variable('usvpose_scene')
  suite_depends += get_variable('usvpose_scene')
endif
suite_env = environment()
suite_env.set('BUILD_DIR', meson.project_build_root())
benchmark('suite-quick', find_program(meson.current_source_dir() / '..' / 'run-suite.sh'),
  args : ['--quick', '--no-setup', '--out', meson.current_build_dir() / 'suite-quick'],
  env : suite_env,
  depends : suite_depends,
  timeout : 1200,
  suite : 'bench')

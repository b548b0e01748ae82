# Unit tests of the vision core (src/): OpenCV only, no GLib or GStreamer.
gtest_dep = dependency('gtest', main : true, required : get_option('tests'))

if gtest_dep.found()
  core_test_deps = [usvpose_core_dep, usvpose_synth_dep, gtest_dep]

  core_units = executable('usvpose-core-units', 'test_units.cpp',
    dependencies : core_test_deps)
  test('core-units', core_units, suite : 'core', protocol : 'gtest', timeout : 120)

  # The hybrid algorithm's mechanisms, one test each, on short synthetic
  # sequences.
  core_hybrid = executable('usvpose-core-hybrid', 'test_hybrid.cpp',
    dependencies : core_test_deps)
  test('core-hybrid', core_hybrid, suite : 'core', protocol : 'gtest', timeout : 120)

  # The detection stage's shortcuts (crops, windows, the coarse search)
  # against the whole frame's computation.
  core_detection = executable('usvpose-core-detection', 'test_detection.cpp',
    dependencies : core_test_deps)
  test('core-detection', core_detection, suite : 'core', protocol : 'gtest', timeout : 180)

  # The fast paths of the paper's colour front end (YUV -> BGR, the gates on
  # V) against the plain OpenCV calls they stand for, bit for bit.
  core_exact = executable('usvpose-core-exact', 'test_exact.cpp',
    dependencies : core_test_deps)
  test('core-exact', core_exact, suite : 'core', protocol : 'gtest', timeout : 120)

  # The camera (image <-> water), the pose on the water and the heading.
  core_geometry = executable('usvpose-core-geometry', 'test_geometry.cpp',
    dependencies : core_test_deps)
  test('core-geometry', core_geometry, suite : 'core', protocol : 'gtest', timeout : 120)

  # The size/angle sweeps, one meson test per algorithm so the two run side
  # by side (each ~20 s on 2 cores).
  core_sweep = executable('usvpose-core-sweep', 'test_sweep.cpp',
    dependencies : core_test_deps)
  foreach alg : ['thresholding', 'histogramming']
    test('core-sweep-' + alg, core_sweep, suite : 'core', protocol : 'gtest', timeout : 180,
      args : ['--gtest_filter=*' + alg + '*'])
  endforeach
endif

# Measures the size limits that LIMITS.md tabulates; not a test:
#   build/tests/core/usvpose-limits [--csv]
executable('usvpose-limits', 'limits.cpp',
  dependencies : [usvpose_core_dep, usvpose_synth_dep])

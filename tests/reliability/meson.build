# The reliability matrix (docs/reliability.md): bad input, faults and long
# runs, through GstHarness and real pipelines. Suite 'reliability'; each
# executable is one topic so they run side by side.
#
# Also here: the soak benchmark (`meson test -C BUILD --benchmark soak`),
# and run-sanitizers.sh / the 'valgrind' test setup for the memory checks.
if element_tests_found
  rel_env = environment(element_test_env + {
    'GST_REGISTRY_1_0' : meson.current_build_dir() / 'registry.bin',
    'CK_DEFAULT_TIMEOUT' : '300',
  })

  foreach t : ['frames', 'control', 'log', 'stream']
    exe = executable('rel-' + t, 'rel_' + t + '.cpp',
      include_directories : element_test_inc,
      dependencies : element_test_deps)
    test('reliability-' + t, exe,
      env : rel_env,
      depends : gstusvpose,
      suite : 'reliability',
      timeout : 300,
      is_parallel : true)
  endforeach

  # The soak: small frames, every output on, RSS sampled (soak.cpp). A
  # short run gates (~20 s: 40k frames, RSS growth under 256 KiB per 10k
  # frames after 10k frames of warm-up in each half; measured 0 to 24);
  # the 100k-frame run is the benchmark. Suite 'soak', not 'reliability': under ASan or valgrind
  # RSS says nothing about leaks (those have their own checks there).
  soak = executable('usvpose-soak', 'soak.cpp',
    dependencies : element_test_deps)
  test('soak-short', soak,
    args : ['40000', '10000'],
    env : rel_env,
    depends : gstusvpose,
    suite : 'soak',
    timeout : 300)
  benchmark('soak', soak,
    env : rel_env,
    depends : gstusvpose,
    suite : 'soak',
    timeout : 1200)
endif

# `meson test -C BUILD --setup valgrind --suite element --suite reliability`
# runs those tests under memcheck (run-sanitizers.sh --valgrind does it in a
# build of its own). With GLib's suppressions (glib.supp, installed by
# libglib2.0-dev); GStreamer's own gst.supp is not packaged by Debian, so
# valgrind.supp has the few reports left that are not ours, with reasons.
valgrind_prog = find_program('valgrind', required : false)
valgrind_supps = ['--suppressions=' + meson.current_source_dir() / 'valgrind.supp']
glib_supp = dependency('glib-2.0').get_variable(pkgconfig : 'prefix', default_value : '/usr') / 'share' / 'glib-2.0' / 'valgrind' / 'glib.supp'
if import('fs').is_file(glib_supp)
  valgrind_supps += '--suppressions=' + glib_supp
endif
if valgrind_prog.found()
  valgrind_env = environment()
  valgrind_env.set('G_SLICE', 'always-malloc')
  valgrind_env.set('G_DEBUG', 'gc-friendly')
  valgrind_env.set('CK_TIMEOUT_MULTIPLIER', '20')
  # 8K frames take minutes under memcheck (ASan covers them); x264 and libav
  # use instructions valgrind 3.19 cannot run (SIGILL).
  valgrind_env.set('GST_CHECKS_IGNORE', 'test_8k_frames,test_h264_files_truncated_corrupted_garbage')
  add_test_setup('valgrind',
    exe_wrapper : [valgrind_prog, '--tool=memcheck', '--leak-check=full',
                   '--show-leak-kinds=definite', '--errors-for-leak-kinds=definite',
                   '--error-exitcode=99', '--num-callers=30', '--track-origins=no'] +
                  valgrind_supps,
    env : valgrind_env,
    timeout_multiplier : 30)
endif

# Fuzz targets (suite 'fuzz'):
#   fuzz-frame  the core's frame processing (fuzz_frame.cpp: input layout)
#   fuzz-props  the element's property parsing and control (fuzz_props.cpp)
#
# Normal build (any compiler): each target's entry point is linked with
# replay.cpp into a plain program, and the fuzz suite replays the seed
# corpus (corpus/frame, corpus/props) through it.
#
# Fuzzing build (clang from Debian: clang, libclang-rt-14-dev; llvm-14 for
# llvm-symbolizer, which names the functions in sanitizer reports):
#   CC=clang CXX=clang++ meson setup build-fuzz -Dfuzzing=true \
#       -Db_sanitize=address,undefined -Db_lundef=false
#   meson test -C build-fuzz --suite fuzz      # 25 s of libFuzzer per target
#   tests/fuzz/run-fuzz.sh build-fuzz/tests/fuzz/fuzz-frame tests/fuzz/corpus/frame \
#       build-fuzz/tests/fuzz/work-frame 600  # longer
# There the targets compile the core and element sources themselves with
# coverage instrumentation (-fsanitize=fuzzer-no-link).
# tests/reliability/run-sanitizers.sh --fuzz configures and runs that build;
# tests/run.sh (CI) calls it after the main suite.
#
# corpus/frame is written by make-seeds.py; corpus/props is hand-written.
if gst_check_dep.found()
  gst_dir = meson.project_source_root() / 'gst'
  fuzz_inc = include_directories('../../src', '../../gst')
  frame_gst_sources = files('../../gst/overlay.cpp', '../../gst/videoframe.cpp')
  props_gst_sources = files('../../gst/gstusvpose.cpp', '../../gst/overlay.cpp',
                            '../../gst/poselog.cpp', '../../gst/videoframe.cpp')
  fuzz_deps = [usvposemeta_dep, gst_dep, gst_base_dep, gst_video_dep, gst_check_dep,
               opencv_dep]
  fuzz_env = environment()
  fuzz_env.set('GST_REGISTRY_1_0', meson.current_build_dir() / 'registry.bin')
  # The element is registered statically; no plugin from the system is needed.
  fuzz_env.set('GST_PLUGIN_SYSTEM_PATH_1_0', '')
  fuzz_env.set('GST_PLUGIN_PATH_1_0', '')

  targets = [
    ['frame', frame_gst_sources],
    ['props', props_gst_sources],
  ]
  foreach t : targets
    name = t[0]
    corpus = meson.current_source_dir() / 'corpus' / name
    if get_option('fuzzing')
      cxx = meson.get_compiler('cpp')
      if not cxx.has_argument('-fsanitize=fuzzer-no-link')
        error('-Dfuzzing=true needs clang with libFuzzer (CC=clang CXX=clang++; Debian: clang, libclang-rt-14-dev)')
      endif
      exe = executable('fuzz-' + name, 'fuzz_' + name + '.cpp', core_sources, t[1],
        include_directories : fuzz_inc,
        cpp_args : ['-fsanitize=fuzzer-no-link'],
        link_args : ['-fsanitize=fuzzer'],
        dependencies : fuzz_deps)
      test('fuzz-' + name, find_program('run-fuzz.sh'),
        args : [exe, corpus, meson.current_build_dir() / 'work-' + name, '25'],
        env : fuzz_env,
        suite : 'fuzz',
        timeout : 180,
        is_parallel : true)
    else
      exe = executable('fuzz-' + name + '-replay', 'fuzz_' + name + '.cpp', 'replay.cpp', t[1],
        include_directories : fuzz_inc,
        dependencies : [usvpose_core_dep] + fuzz_deps)
      test('fuzz-' + name + '-corpus', exe,
        args : [corpus],
        env : fuzz_env,
        suite : 'fuzz',
        timeout : 120,
        is_parallel : true)
    endif
  endforeach
endif

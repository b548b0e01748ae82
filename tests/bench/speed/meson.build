# usvpose-speed: the vision core and the paper's pipeline timed on raw
# frames, with a counting allocator (speed.cpp). Not installed: a tool of
# tests/bench/speed.sh, the speed benchmark.
usvpose_speed = executable('usvpose-speed', 'speed.cpp',
  dependencies : [usvpose_core_dep])

# Ray traversal benchmark (not installed, not a test): bench_trace SIZE REPEATS.
executable('bench_trace', 'bench_trace.c',
  dependencies: [libsnow_internal_dep],
  include_directories: include_directories('../../libsnow'))

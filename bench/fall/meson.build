# Vortex advection benchmark (not installed, not a test): bench_vortex.py runs it.
executable('bench_vortex', 'bench_vortex.c',
  dependencies: [libsnow_internal_dep],
  include_directories: include_directories('../../libsnow'))

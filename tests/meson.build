check_dep = dependency('check')

# One executable per concept. CK_FORK=no: libgomp is not fork-safe
# (STYLE.md), and a crash then fails the whole executable, which is as loud.
c_tests = ['rng', 'param', 'grid', 'scene', 'io', 'fall', 'render', 'accumulate', 'melt', 'melt_shade', 'flake', 'mesh', 'misuse', 'export', 'determinism']

foreach name : c_tests
  exe = executable('test_' + name, 'c/test_' + name + '.c', 'c/check_main.c',
    dependencies: [libsnow_internal_dep, check_dep],
    include_directories: include_directories('c'))
  test(name, exe,
    env: ['CK_FORK=no', 'CK_VERBOSITY=normal', 'OMP_NUM_THREADS=2',
      'SNOW_SOURCE_ROOT=' + meson.project_source_root()],
    workdir: meson.current_build_dir(),
    timeout: 300)
endforeach

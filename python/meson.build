py = import('python').find_installation(pure: false)

# Headers in dependency order: each may use the types of those before it.
ffi_headers = files(
  '../include/snow/export.h', '../include/snow/status.h', '../include/snow/param.h', '../include/snow/rng.h', '../include/snow/grid.h',
  '../include/snow/history.h', '../include/snow/progress.h', '../include/snow/scene.h',
  '../include/snow/surface.h', '../include/snow/mesh.h',
  '../include/snow/io.h',
  '../include/snow/render.h',
  '../include/snow/melt.h',
  '../include/snow/accumulate.h',
  '../include/snow/fall.h',
  '../include/snow/flake.h',
  '../include/snow/snowout.h')

ffi_c = custom_target('libsnow_ffi_c',
  input: ['build_ffi.py'] + ffi_headers,
  output: '_ffi.c',
  command: [py, '@INPUT0@', '@OUTPUT@', '--cc'] + meson.get_compiler('c').cmd_array() + ['--', ffi_headers])

py.extension_module('_ffi', ffi_c,
  dependencies: [libsnow_dep, py.dependency()],
  c_args: ['-Wno-unused-parameter', '-Wno-pedantic', '-Wno-missing-field-initializers'],
  install: true,
  subdir: 'libsnow',
  install_rpath: get_option('prefix') / get_option('libdir'))

py.install_sources(
  'libsnow/__init__.py',
  'libsnow/_errors.py',
  'libsnow/_params.py',
  'libsnow/_docs.py',
  'libsnow/_progress.py',
  'libsnow/_snowtool.py',
  'libsnow/py.typed',
  'libsnow/scene.py',
  'libsnow/preview.py',
  'libsnow/melt.py',
  'libsnow/accumulate.py',
  'libsnow/fall.py',
  'libsnow/fall_gif.py',
  'libsnow/render.py',
  'libsnow/flake.py',
  'libsnow/export.py',
  subdir: 'libsnow')

libsnow_sources = files(
  'status.c',
  'param.c',
  'rng.c',
  'grid.c',
  'history.c',
  'scene_shapes.c',
  'scene_builtin.c',
  'surface.c', 'mesh_tess.c', 'mesh_core.c', 'mesh_load.c', 'mesh_voxel.c', 'mesh_scene.c',
  'io_common.c',
  'io_heap.c',
  'io_contain.c', 'io_contain_wire.c',
  'io_atomic.c',
  'io_read.c',
  'io_write.c', 'io_chunks.c',
  'io_xdmf.c',
  'melt_def.c', 'melt_sun.c', 'melt_normal.c', 'melt_rays.c', 'melt_heat.c', 'melt_collapse.c', 'melt.c',
  'accumulate.c', 'accumulate_world.c', 'accumulate_particle.c',
  'fall_def.c', 'fall_field.c', 'fall_flakes.c', 'fall_sim.c',
  'render.c', 'render_def.c', 'render_camera.c', 'render_field.c', 'render_light.c', 'render_march.c', 'render_mesh.c', 'render_png.c', 'png_write.c',
  'flake_def.c', 'flake_dir.c', 'flake_model.c', 'flake_register.c', 'flake_sample.c', 'flake_impostor.c', 'flake_texel.c', 'flake_render.c', 'flake_depth.c', 'flake_grid.c',
  'export_def.c', 'export_file.c', 'export_mesh.c', 'export_write.c', 'export_height.c', 'export_vdb.c', 'export.c',
)

zlib_dep = dependency('zlib')
libsnow_deps = [openmp_dep, hdf5_dep, zlib_dep, m_dep, dependency('libpng'), dependency('assimp'), embree_dep, dependency('dl')]
libsnow_args = ['-DSNOW_BUILDING_LIBRARY']

# Optional exporters (docs/export.md): meshoptimizer for --faces, and for
# .vdb the one C++ unit, a module (libsnow_vdb.so, C++17) that libsnow loads
# with dlopen on the first .vdb export: linked, OpenVDB would add 55 ms of
# loading to every snowtool command and Python import (export_vdb_module.h).
meshopt_dep = cc.find_library('meshoptimizer', required: get_option('meshoptimizer'),
  has_headers: ['meshoptimizer.h'])
if meshopt_dep.found()
  libsnow_deps += meshopt_dep
  libsnow_args += '-DSNOW_HAVE_MESHOPTIMIZER'
endif
have_openvdb = false
if not get_option('openvdb').disabled() and add_languages('cpp', required: get_option('openvdb'), native: false)
  cxx = meson.get_compiler('cpp')
  openvdb_lib = cxx.find_library('openvdb', required: get_option('openvdb'),
    has_headers: ['openvdb/openvdb.h'], header_args: ['-std=c++17'])
  tbb_dep = dependency('tbb', required: get_option('openvdb'))
  imath_dep = dependency('Imath', required: get_option('openvdb'))
  if openvdb_lib.found() and tbb_dep.found() and imath_dep.found()
    have_openvdb = true
    libsnow_args += ['-DSNOW_HAVE_OPENVDB',
      '-DSNOW_VDB_MODULE_DIR="@0@"'.format(get_option('prefix') / get_option('libdir'))]
    # A shared_library, not a shared_module, so that meson-python puts it
    # beside libsnow.so in a wheel (.libsnow.mesonpy.libs/); nothing links it.
    shared_library('snow_vdb', 'export_vdb.cpp',
      dependencies: [openvdb_lib, tbb_dep, imath_dep],
      cpp_args: ['-Wno-pedantic'],
      override_options: ['cpp_std=c++17'],
      gnu_symbol_visibility: 'hidden',
      install: true,
      install_dir: get_option('libdir'))
  endif
endif

libsnow_lib = shared_library('snow', libsnow_sources,
  include_directories: [public_inc, config_inc, include_directories('../data')],
  dependencies: libsnow_deps,
  c_args: libsnow_args,
  gnu_symbol_visibility: 'hidden',
  kwargs: get_option('wheel') ? {} : {'version': meson.project_version()},
  install: true)

# For users: only include/.
libsnow_dep = declare_dependency(link_with: libsnow_lib, include_directories: public_inc)

# For the tests: internal headers too (a static copy exposes hidden symbols).
# Not built without them (a wheel), which halves the build.
if get_option('tests')
  libsnow_internal_lib = static_library('snow_internal', libsnow_sources,
    include_directories: [public_inc, config_inc, include_directories('../data')],
    dependencies: libsnow_deps,
    c_args: libsnow_args,
    install: false)
  libsnow_internal_dep = declare_dependency(link_with: libsnow_internal_lib,
    include_directories: [public_inc, config_inc, include_directories('.')],
    dependencies: libsnow_deps)
endif

# The .pc file: Libs carries an rpath to ${libdir}, so the README's
# `cc embed.c $(pkg-config --cflags --libs libsnow)` runs from a prefix the
# loader does not search (a venv); `--static` lists what libsnow.a needs.
openmp_lib = {'gcc': '-lgomp', 'clang': '-lomp', 'intel-llvm': '-liomp5'}.get(cc.get_id(), '')
pkg = import('pkgconfig')
pkg.generate(libsnow_lib,
  name: 'libsnow',
  description: 'Visual simulation of snow landscapes',
  subdirs: [],
  libraries: ['-Wl,-rpath,${libdir}'],
  requires_private: [hdf5_dep, zlib_dep, dependency('libpng'), dependency('assimp')],
  libraries_private: ['-lm', openmp_lib])

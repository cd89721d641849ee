libsnow_sources = files(
  'status.c',
  'rng.c',
  'grid.c',
  'history.c',
  'scene_shapes.c',
  'scene_builtin.c',
  'surface.c', 'mesh_tess.c', 'mesh_core.c', 'mesh_load.c', 'mesh_voxel.c', 'mesh_scene.c',
  'io_common.c',
  'io_read.c',
  'io_write.c',
  'io_xdmf.c',
  'melt_def.c', 'melt_sun.c', 'melt_normal.c', 'melt_rays.c', 'melt_heat.c', 'melt_collapse.c', 'melt.c',
  'accumulate.c', 'accumulate_world.c', 'accumulate_particle.c',
  'fall_def.c', 'fall_field.c', 'fall_flakes.c', 'fall_sim.c',
  'render.c', 'render_camera.c', 'render_field.c', 'render_light.c', 'render_march.c', 'render_png.c',
  'flake_def.c', 'flake_dir.c', 'flake_model.c', 'flake_register.c', 'flake_sample.c', 'flake_impostor.c', 'flake_texel.c', 'flake_render.c', 'flake_depth.c', 'flake_grid.c',
)

libsnow_deps = [openmp_dep, hdf5_dep, m_dep, dependency('libpng'), dependency('assimp')]

libsnow_lib = shared_library('snow', libsnow_sources,
  include_directories: [public_inc, config_inc, include_directories('../data')],
  dependencies: libsnow_deps,
  c_args: ['-DSNOW_BUILDING_LIBRARY'],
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
    c_args: ['-DSNOW_BUILDING_LIBRARY'],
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
  requires_private: [hdf5_dep, dependency('libpng'), dependency('assimp')],
  libraries_private: ['-lm', openmp_lib])

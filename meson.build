project('libsnow', 'c',
  version: '0.1.0',
  license: 'MIT',
  meson_version: '>= 1.1',
  default_options: ['c_std=c99', 'warning_level=3', 'buildtype=release', 'b_ndebug=if-release'])

cc = meson.get_compiler('c')

# Reproducibility: no contraction into FMA that differs between targets.
add_project_arguments('-ffp-contract=off', '-D_POSIX_C_SOURCE=200809L', language: 'c')

openmp_dep = dependency('openmp')
hdf5_dep = dependency('hdf5', language: 'c')
# Intel Embree 3 (Debian libembree-dev ships no pkg-config file): the renderer's ray-triangle kernel.
embree_dep = cc.find_library('embree3', has_headers: ['embree3/rtcore.h'])
m_dep = cc.find_library('m', required: false)

conf = configuration_data()
if cc.compiles('__thread int x; int main(void) { return x; }', name: '__thread')
  conf.set('SNOW_THREAD_LOCAL', '__thread')
elif cc.compiles('_Thread_local int x; int main(void) { return x; }', name: '_Thread_local')
  conf.set('SNOW_THREAD_LOCAL', '_Thread_local')
else
  error('the compiler has no thread-local storage (__thread or _Thread_local)')
endif
configure_file(output: 'snow_config.h', configuration: conf)

public_inc = include_directories('include')
config_inc = include_directories('.')

subdir('include')
subdir('libsnow')
subdir('tools')
if get_option('python')
  subdir('python')
endif
if get_option('tests')
  subdir('tests')
  subdir('bench/fall')
  subdir('bench/melt')
endif
subdir('examples')
subdir('bench/render')

summary({
  'python bindings': get_option('python'),
  'tests': get_option('tests'),
  'sanitizers': get_option('b_sanitize'),
  'OpenVDB export': have_openvdb,
  'meshoptimizer decimation': meshopt_dep.found(),
}, section: 'libsnow')

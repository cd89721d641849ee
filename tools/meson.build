snowtool_sources = files('snowtool.c', 'cli.c', 'cli_states.c', 'cmd_scene.c', 'cmd_info.c', 'cmd_accumulate.c', 'cmd_fall.c', 'cmd_fall_frames.c', 'cmd_render.c', 'cmd_melt.c', 'cmd_export.c')

if get_option('wheel')
  # Inside the package, where meson-python points its rpath at the
  # relocated libsnow.so; the console script libsnow._snowtool runs it.
  snowtool = executable('snowtool', snowtool_sources,
    dependencies: [libsnow_dep, openmp_dep],
    install: true,
    install_dir: import('python').find_installation(pure: false).get_install_dir() / 'libsnow',
    install_tag: 'python-runtime')
else
  snowtool = executable('snowtool', snowtool_sources,
    dependencies: [libsnow_dep, openmp_dep],
    install: true,
    install_rpath: get_option('prefix') / get_option('libdir'))
endif

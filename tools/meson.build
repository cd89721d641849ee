snowtool_sources = files('snowtool.c', 'cli.c', 'cmd_scene.c', 'cmd_info.c', 'cmd_accumulate.c', 'cmd_fall.c', 'cmd_fall_frames.c', 'cmd_render.c', 'cmd_melt.c', 'cmd_export.c')

snowtool = executable('snowtool', snowtool_sources,
  dependencies: [libsnow_dep, openmp_dep],
  install: true,
  install_rpath: get_option('prefix') / get_option('libdir'))

subdir('snow')
install_headers(
  'snow/snow.h', 'snow/export.h', 'snow/status.h', 'snow/param.h', 'snow/rng.h', 'snow/grid.h',
  'snow/history.h', 'snow/scene.h', 'snow/surface.h', 'snow/mesh.h', 'snow/io.h', 'snow/progress.h',
  'snow/accumulate.h',
  'snow/fall.h',
  'snow/melt.h',
  'snow/render.h',
  'snow/flake.h',
  'snow/snowout.h',
  subdir: 'snow')

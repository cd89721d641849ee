# Render timings with the objects' triangles on and off (bench_triangles.c).
executable('bench_render_triangles', 'bench_triangles.c',
  include_directories: include_directories('../../data'),
  dependencies: [libsnow_dep, m_dep],
  install: false)

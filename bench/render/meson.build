# Render timings with the objects' triangles on and off (bench_triangles.c).
executable('bench_render_triangles', 'bench_triangles.c',
  dependencies: [libsnow_dep],
  install: false)

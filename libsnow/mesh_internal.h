/* Private to the library: a growing triangle list (the surface being built),
 * the primitives' tessellation and the voxelizer, shared by the built-in
 * scenes and mesh import. */
#ifndef SNOW_MESH_INTERNAL_H
#define SNOW_MESH_INTERNAL_H

#include <stdint.h>
#include "internal.h"

/* Triangles with vertex normals, grouped in parts (one material each). An
 * allocation failure is sticky: later calls do nothing and snow_tris_status()
 * reports it, so builders need no check after every vertex. */
typedef struct snow_tris {
    float *v, *n;          /* [nv][3] */
    int64_t nv, cap_v;
    int32_t *t, *part;     /* [nt][3], [nt] */
    int64_t nt, cap_t;
    uint8_t *pm;           /* [np] */
    int64_t np, cap_p;
    int oom;
} snow_tris;

void snow_tris_free(snow_tris *s);
/* Starts a new part; the triangles that follow belong to it. */
void snow_tris_part(snow_tris *s, uint8_t material);
/* Adds a vertex with normal `n` (normalised here; a zero normal becomes +z). */
int32_t snow_tris_vertex(snow_tris *s, const double p[3], const double n[3]);
void snow_tris_triangle(snow_tris *s, int32_t a, int32_t b, int32_t c);
snow_status snow_tris_status(const snow_tris *s);
snow_surface_view snow_tris_view(const snow_tris *s);

/* Segments around a circle of `radius_voxels` so that the polygon strays at
 * most 0.05 voxel from the circle (12..512). */
int snow_tess_segments(double radius_voxels);
/* Closed, outward-facing tessellations of the primitives of scene.h (same
 * parameters), flat faces with creases at their rims. */
void snow_tess_box(snow_tris *s, const double lo[3], const double hi[3]);
void snow_tess_frustum(snow_tris *s, const double base[3], double r_bottom, double r_top, double height,
                       int segments);
void snow_tess_sphere(snow_tris *s, const double centre[3], double radius, int segments);

#endif

/* ---- meshes (mesh_core.c) ---- */
struct snow_mesh {
    char name[256];          /* the file, or the caller's name, for messages */
    snow_mesh_def def;
    double *v;               /* [nv][3] scene metres, welded */
    int64_t nv;
    int32_t *t;              /* [nt][3] */
    int32_t *part;           /* [nt] */
    int64_t nt;
    int np;
    uint8_t *consistent;     /* [np]: 1 if every edge of the part is walked as often each way */
    double lo[3], hi[3];
};

/* Takes raw vertices (scene metres) and triangles with parts (all malloc'd,
 * owned by the mesh from here on), refuses non-finite vertices, welds,
 * drops zero-area triangles, finds the bounds and each part's orientation
 * consistency. On failure frees the mesh. */
snow_status snow_mesh_finish(snow_mesh *m, snow_mesh **out);
/* Model units and axes to scene metres (snow_mesh_def.up and .scale). */
void snow_mesh_to_scene(const snow_mesh_def *def, const double in[3], double out[3]);
/* A new empty mesh named `name` with `def` (checked). */
snow_status snow_mesh_begin(const char *name, const snow_mesh_def *def, snow_mesh **out);

/* snow_mesh_voxelize, also writing *temperature (if not NULL) into the
 * grid's temperatures (if present) where it paints. */
snow_status snow_mesh_paint(const snow_mesh *m, snow_grid *g, uint8_t material, const float *temperature);

/* Appends the mesh's triangles to `s` as one surface part per mesh part, of
 * `material`, with normals smooth up to a crease angle. `flip` [nt] (may be
 * NULL): triangles to turn over (found by snow_mesh_orient). */
void snow_mesh_surface(const snow_mesh *m, const uint8_t *flip, uint8_t material, snow_tris *s);
/* flip[i] = 1 for each triangle whose normal points into the grid's solid
 * voxels and whose back faces air: wound the wrong way in the file. */
void snow_mesh_orient(const snow_mesh *m, const snow_grid *g, uint8_t *flip);

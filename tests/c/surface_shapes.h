/* Tessellated primitives written as a grid's surface arrays (the HELPERS
 * interface: surface/vertices, normals, triangles, part, part_material),
 * for the render tests (hand-built surfaces of known shape, beside the
 * voxels of the same shape). Header-only (static inline functions):
 * test and bench code, not library API. Counter-clockwise triangles seen
 * from outside; flat faces get their own vertices (creases), curved sides
 * smooth vertex normals. */
#ifndef SNOW_TEST_SURFACE_SHAPES_H
#define SNOW_TEST_SURFACE_SHAPES_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "snow/grid.h"

typedef struct surface_mesh {
    int nv, nt, np, max_v, max_t;
    float (*v)[3], (*n)[3];
    int32_t (*t)[3], *part;
    uint8_t part_material[64];
} surface_mesh;

/* 0 on success, -1 out of memory. */
static inline int surface_mesh_init(surface_mesh *m, int max_v, int max_t)
{
    *m = (surface_mesh){0};
    m->max_v = max_v;
    m->max_t = max_t;
    m->v = malloc(sizeof *m->v * (size_t)max_v);
    m->n = malloc(sizeof *m->n * (size_t)max_v);
    m->t = malloc(sizeof *m->t * (size_t)max_t);
    m->part = malloc(sizeof *m->part * (size_t)max_t);
    return m->v && m->n && m->t && m->part ? 0 : -1;
}

static inline void surface_mesh_free(surface_mesh *m)
{
    free(m->v);
    free(m->n);
    free(m->t);
    free(m->part);
}

/* Vertex index, or -1 when full. */
static inline int surface_vertex(surface_mesh *m, double x, double y, double z, double nx, double ny, double nz)
{
    if (m->nv >= m->max_v) return -1;
    double len = sqrt(nx * nx + ny * ny + nz * nz);
    if (len == 0.0) len = 1.0, nz = 1.0;
    m->v[m->nv][0] = (float)x, m->v[m->nv][1] = (float)y, m->v[m->nv][2] = (float)z;
    m->n[m->nv][0] = (float)(nx / len), m->n[m->nv][1] = (float)(ny / len), m->n[m->nv][2] = (float)(nz / len);
    return m->nv++;
}

static inline void surface_triangle(surface_mesh *m, int a, int b, int c)
{
    if (m->nt >= m->max_t || a < 0 || b < 0 || c < 0) return;
    m->t[m->nt][0] = a, m->t[m->nt][1] = b, m->t[m->nt][2] = c;
    m->part[m->nt++] = m->np - 1;
}

static inline void surface_box(surface_mesh *m, const double lo[3], const double hi[3], uint8_t material)
{
    m->part_material[m->np++] = material;
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
            const int u = (axis + 1) % 3, w = (axis + 2) % 3;
            double nrm[3] = {0, 0, 0};
            nrm[axis] = side ? 1 : -1;
            int q[4];
            for (int k = 0; k < 4; ++k) {
                double p[3];
                p[axis] = side ? hi[axis] : lo[axis];
                p[u] = (k == 1 || k == 2) ? hi[u] : lo[u];
                p[w] = k >= 2 ? hi[w] : lo[w];
                q[k] = surface_vertex(m, p[0], p[1], p[2], nrm[0], nrm[1], nrm[2]);
            }
            /* (u, w) is right-handed with the axis: counter-clockwise seen
             * from +axis; flipped for the -axis face. */
            if (side) {
                surface_triangle(m, q[0], q[1], q[2]);
                surface_triangle(m, q[0], q[2], q[3]);
            } else {
                surface_triangle(m, q[0], q[2], q[1]);
                surface_triangle(m, q[0], q[3], q[2]);
            }
        }
}

/* Upright frustum on base b, radii r0 (bottom) and r1 (top), height h:
 * smooth side (the cone's normals), flat caps; r0 == r1 is a cylinder. */
static inline void surface_frustum(surface_mesh *m, const double b[3], double r0, double r1, double h, int seg,
                            uint8_t material)
{
    m->part_material[m->np++] = material;
    const double PI2 = 6.28318530717958647692, slope = (r0 - r1) / h;
    const int top = surface_vertex(m, b[0], b[1], b[2] + h, 0, 0, 1);
    const int bot = surface_vertex(m, b[0], b[1], b[2], 0, 0, -1);
    for (int i = 0; i < seg; ++i) {
        double a0 = PI2 * i / seg, a1 = PI2 * (i + 1) / seg, c0 = cos(a0), s0 = sin(a0), c1 = cos(a1), s1 = sin(a1);
        int p0 = surface_vertex(m, b[0] + r0 * c0, b[1] + r0 * s0, b[2], c0, s0, slope);
        int p1 = surface_vertex(m, b[0] + r0 * c1, b[1] + r0 * s1, b[2], c1, s1, slope);
        int q0 = surface_vertex(m, b[0] + r1 * c0, b[1] + r1 * s0, b[2] + h, c0, s0, slope);
        int q1 = surface_vertex(m, b[0] + r1 * c1, b[1] + r1 * s1, b[2] + h, c1, s1, slope);
        surface_triangle(m, p0, p1, q1);
        if (r1 > 0) {
            surface_triangle(m, p0, q1, q0);
            int u0 = surface_vertex(m, b[0] + r1 * c0, b[1] + r1 * s0, b[2] + h, 0, 0, 1);
            int u1 = surface_vertex(m, b[0] + r1 * c1, b[1] + r1 * s1, b[2] + h, 0, 0, 1);
            surface_triangle(m, top, u0, u1);
        }
        int d0 = surface_vertex(m, b[0] + r0 * c0, b[1] + r0 * s0, b[2], 0, 0, -1);
        int d1 = surface_vertex(m, b[0] + r0 * c1, b[1] + r0 * s1, b[2], 0, 0, -1);
        surface_triangle(m, bot, d1, d0);
    }
}

/* Sphere of centre c and radius r: seg around, seg / 2 rings. */
static inline void surface_sphere(surface_mesh *m, const double c[3], double r, int seg, uint8_t material)
{
    m->part_material[m->np++] = material;
    const double PI = 3.14159265358979323846;
    const int rings = seg / 2, first = m->nv;
    for (int j = 0; j <= rings; ++j)
        for (int i = 0; i <= seg; ++i) {
            double th = PI * j / rings, ph = 2 * PI * i / seg;
            double d[3] = {sin(th) * cos(ph), sin(th) * sin(ph), -cos(th)};
            surface_vertex(m, c[0] + r * d[0], c[1] + r * d[1], c[2] + r * d[2], d[0], d[1], d[2]);
        }
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < seg; ++i) {
            int a = first + j * (seg + 1) + i, b = a + 1, cc = a + seg + 1, d = cc + 1;
            if (j > 0) surface_triangle(m, a, b, d);
            if (j < rings - 1) surface_triangle(m, a, d, cc);
        }
}

/* Stores the surface arrays in the grid (replacing any). */
static inline snow_status surface_store(snow_grid *g, const surface_mesh *m)
{
    int64_t sv[2] = {m->nv, 3}, st[2] = {m->nt, 3}, sp[1] = {m->nt}, sm[1] = {m->np};
    snow_status rc = snow_grid_set_array(g, "surface/vertices", SNOW_DTYPE_F32, 2, sv, m->v);
    if (rc == SNOW_OK) rc = snow_grid_set_array(g, "surface/normals", SNOW_DTYPE_F32, 2, sv, m->n);
    if (rc == SNOW_OK) rc = snow_grid_set_array(g, "surface/triangles", SNOW_DTYPE_I32, 2, st, m->t);
    if (rc == SNOW_OK) rc = snow_grid_set_array(g, "surface/part", SNOW_DTYPE_I32, 1, sp, m->part);
    if (rc == SNOW_OK) rc = snow_grid_set_array(g, "surface/part_material", SNOW_DTYPE_U8, 1, sm, m->part_material);
    return rc;
}

#endif

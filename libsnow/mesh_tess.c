/* A growing triangle list and the built-in primitives as closed triangle
 * meshes (the surfaces written beside the voxelised primitives). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_internal.h"

static const double PI = 3.14159265358979323846;

/* Largest distance between a tessellated circle and the true one, voxels. */
static const double CHORD_ERROR = 0.05;

void snow_tris_free(snow_tris *s)
{
    free(s->v);
    free(s->n);
    free(s->t);
    free(s->part);
    free(s->pm);
    memset(s, 0, sizeof *s);
}

/* Makes room for `more` items of `size` bytes in *p (capacity *cap). */
static int grow(void **p, int64_t *cap, int64_t used, int64_t more, size_t size)
{
    if (used + more <= *cap) return 1;
    int64_t c = *cap ? *cap : 64;
    while (c < used + more) c *= 2;
    void *q = realloc(*p, (size_t)c * size);
    if (q == NULL) return 0;
    *p = q;
    *cap = c;
    return 1;
}

void snow_tris_part(snow_tris *s, uint8_t material)
{
    if (s->oom) return;
    int64_t cap = s->cap_p;
    if (!grow((void **)&s->pm, &cap, s->np, 1, 1)) { s->oom = 1; return; }
    s->cap_p = cap;
    s->pm[s->np++] = material;
}

int32_t snow_tris_vertex(snow_tris *s, const double p[3], const double n[3])
{
    if (s->oom || s->nv >= INT32_MAX) { s->oom = 1; return 0; }
    int64_t cap = s->cap_v;
    if (!grow((void **)&s->v, &cap, s->nv, 1, 3 * sizeof(float))) { s->oom = 1; return 0; }
    cap = s->cap_v;
    if (!grow((void **)&s->n, &cap, s->nv, 1, 3 * sizeof(float))) { s->oom = 1; return 0; }
    s->cap_v = cap;
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; ++k) {
        s->v[3 * s->nv + k] = (float)p[k];
        s->n[3 * s->nv + k] = len > 0 ? (float)(n[k] / len) : (float)(k == 2);
    }
    return (int32_t)s->nv++;
}

void snow_tris_triangle(snow_tris *s, int32_t a, int32_t b, int32_t c)
{
    if (s->oom) return;
    int64_t cap = s->cap_t;
    if (!grow((void **)&s->t, &cap, s->nt, 1, 3 * sizeof(int32_t))) { s->oom = 1; return; }
    cap = s->cap_t;
    if (!grow((void **)&s->part, &cap, s->nt, 1, sizeof(int32_t))) { s->oom = 1; return; }
    s->cap_t = cap;
    s->t[3 * s->nt] = a;
    s->t[3 * s->nt + 1] = b;
    s->t[3 * s->nt + 2] = c;
    s->part[s->nt++] = (int32_t)(s->np - 1);
}

snow_status snow_tris_status(const snow_tris *s)
{
    SNOW_RETURN_IF(s->oom, SNOW_ERR_NOMEM, "out of memory for the object surfaces (%lld triangles so far)",
                   (long long)s->nt);
    return SNOW_OK;
}

snow_surface_view snow_tris_view(const snow_tris *s)
{
    snow_surface_view v;
    v.vertex_count = s->nv;
    v.triangle_count = s->nt;
    v.part_count = s->np;
    v.vertices = s->v;
    v.normals = s->n;
    v.triangles = s->t;
    v.part = s->part;
    v.part_material = s->pm;
    return v;
}

int snow_tess_segments(double radius_voxels)
{
    double c = 1.0 - CHORD_ERROR / (radius_voxels > CHORD_ERROR ? radius_voxels : CHORD_ERROR);
    double n = c < 0.5 ? 12 : ceil(PI / acos(c));
    return n < 12 ? 12 : n > 512 ? 512 : (int)n;
}

void snow_tess_box(snow_tris *s, const double lo[3], const double hi[3])
{
    /* Face of axis a on side lo/hi: corners (u, v) in the order (0,0) (1,0)
     * (1,1) (0,1) turn counter-clockwise about +a (u x v = a), reversed on
     * the low side so that each face is counter-clockwise from outside. */
    static const int corner[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int a = 0; a < 3; ++a)
        for (int side = 0; side < 2; ++side) {
            int u = (a + 1) % 3, w = (a + 2) % 3;
            double n[3] = {0, 0, 0};
            n[a] = side ? 1 : -1;
            int32_t id[4];
            for (int c = 0; c < 4; ++c) {
                int k = side ? c : 3 - c;
                double p[3];
                p[a] = side ? hi[a] : lo[a];
                p[u] = corner[k][0] ? hi[u] : lo[u];
                p[w] = corner[k][1] ? hi[w] : lo[w];
                id[c] = snow_tris_vertex(s, p, n);
            }
            snow_tris_triangle(s, id[0], id[1], id[2]);
            snow_tris_triangle(s, id[0], id[2], id[3]);
        }
}

/* A flat disc at height z facing up (+1) or down (-1). */
static void disc(snow_tris *s, const double c[3], double r, double z, int up, int segments)
{
    const double n[3] = {0, 0, up};
    const double centre[3] = {c[0], c[1], z};
    int32_t mid = snow_tris_vertex(s, centre, n), first = -1, prev = -1;
    for (int i = 0; i <= segments; ++i) {
        double a = 2 * PI * (i % segments) / segments;
        const double p[3] = {c[0] + r * cos(a), c[1] + r * sin(a), z};
        int32_t id = i < segments ? snow_tris_vertex(s, p, n) : first;
        if (i == 0) first = id;
        if (prev >= 0) {
            if (up > 0) snow_tris_triangle(s, mid, prev, id);
            else snow_tris_triangle(s, mid, id, prev);
        }
        prev = id;
    }
}

/* The band between two circles (radius r0 at z0, r1 at z1 > z0) with smooth
 * normals; n0z, n1z: the normals' vertical part per unit of horizontal part
 * at each ring. A ring of radius 0 is an apex: one vertex per segment, its
 * normal at the segment's middle, and the degenerate half dropped. */
static void band(snow_tris *s, const double c[3], double r0, double z0, double n0z, double r1, double z1,
                 double n1z, int segments)
{
    for (int i = 0; i < segments; ++i) {
        double a0 = 2 * PI * i / segments, a1 = 2 * PI * (i + 1) / segments, am = 0.5 * (a0 + a1);
        double ring0[2] = {a0, a1}, ring1[2] = {a0, a1};
        if (r0 == 0) ring0[0] = ring0[1] = am;
        if (r1 == 0) ring1[0] = ring1[1] = am;
        int32_t b[2], t[2];
        for (int k = 0; k < 2; ++k) {
            const double pb[3] = {c[0] + r0 * cos(ring0[k]), c[1] + r0 * sin(ring0[k]), z0};
            const double nb[3] = {cos(ring0[k]), sin(ring0[k]), n0z};
            b[k] = snow_tris_vertex(s, pb, nb);
            const double pt[3] = {c[0] + r1 * cos(ring1[k]), c[1] + r1 * sin(ring1[k]), z1};
            const double nt[3] = {cos(ring1[k]), sin(ring1[k]), n1z};
            t[k] = snow_tris_vertex(s, pt, nt);
        }
        if (r0 > 0) snow_tris_triangle(s, b[0], b[1], t[1]);
        if (r1 > 0) snow_tris_triangle(s, b[0], t[1], t[0]);
    }
}

void snow_tess_frustum(snow_tris *s, const double base[3], double r_bottom, double r_top, double height,
                       int segments)
{
    if (!(height > 0) || (r_bottom <= 0 && r_top <= 0)) return; /* paints no volume */
    double slope = (r_bottom - r_top) / height; /* normal's vertical part per horizontal part */
    double top = base[2] + height;
    if (r_bottom > 0) disc(s, base, r_bottom, base[2], -1, segments);
    band(s, base, r_bottom, base[2], slope, r_top, top, slope, segments);
    if (r_top > 0) disc(s, base, r_top, top, 1, segments);
}

void snow_tess_sphere(snow_tris *s, const double c[3], double radius, int segments)
{
    if (!(radius > 0)) return;
    int rings = segments / 2 < 6 ? 6 : segments / 2;
    for (int j = 0; j < rings; ++j) {
        double l0 = -0.5 * PI + PI * j / rings, l1 = -0.5 * PI + PI * (j + 1) / rings;
        /* Sphere normals are radial: vertical part per horizontal part = tan(latitude). */
        double r0 = j == 0 ? 0 : radius * cos(l0), r1 = j == rings - 1 ? 0 : radius * cos(l1);
        double z0 = c[2] + radius * sin(l0), z1 = c[2] + radius * sin(l1);
        double n0 = j == 0 ? -1e9 : tan(l0), n1 = j == rings - 1 ? 1e9 : tan(l1);
        band(s, c, r0, z0, n0, r1, z1, n1, segments);
    }
}

/* Meshes into voxels (docs/mesh.md, "Voxelization").
 *
 * In grid units (voxel centres at integer coordinates) each triangle is
 * rasterised onto the columns of voxel centres along x, y and z. Coverage
 * uses edge functions evaluated in one canonical vertex order with a
 * top-left rule for points on an edge, so a column through a shared edge or
 * vertex of a closed mesh is counted exactly once: the crossing counts are
 * exact and a closed mesh voxelises exactly (centre inside <=> solid).
 *
 * Each column sorts its crossings and decides, per part: the winding number
 * (non-zero inside) where the part is consistently wound, parity where it is
 * not; an odd count (a hole on the ray) or, for a wound part, a non-zero
 * total makes that column abstain. The three axes then vote for each voxel.
 * Where the mesh is thinner than a voxel no centre may be inside: a voxel
 * one of its triangles passes through becomes solid if no voxel of its
 * 3x3x3 block is, so thin parts never vanish while
 * thick ones keep the exact centre rule. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_internal.h"

/* Inline minimum and maximum (fmin/fmax are library calls here). */
#define MIN2(a, b) ((a) < (b) ? (a) : (b))
#define MAX2(a, b) ((a) > (b) ? (a) : (b))

typedef struct crossing {
    double t;       /* depth along the ray, grid units */
    int32_t part;
    int32_t sign;   /* +1 where the ray leaves through the triangle's front */
} crossing;

typedef struct voxelizer {
    const snow_mesh *m;
    double *gv;      /* [nv][3] grid units */
    int n[3];
    uint8_t *vote;   /* per voxel: inside votes (bits 0-1), abstentions (bits 2-3); later the result */
} voxelizer;

static inline size_t vindex(const voxelizer *z, const int c[3])
{
    return ((size_t)c[2] * (size_t)z->n[1] + (size_t)c[1]) * (size_t)z->n[0] + (size_t)c[0];
}

/* Edge function of p->q at c, computed in one order for both directions so
 * that the two triangles of a shared edge see exactly opposite values. */
static inline double edge(const double p[2], const double q[2], const double c[2])
{
    int forward = p[0] < q[0] || (p[0] == q[0] && p[1] < q[1]);
    const double *a = forward ? p : q, *b = forward ? q : p;
    double e = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    return forward ? e : -e;
}

/* A point on edge p->q belongs to the triangle if the edge is "top-left":
 * antisymmetric in the direction, so exactly one of two neighbours takes it. */
static inline int top_left(const double p[2], const double q[2])
{
    double du = q[0] - p[0], dw = q[1] - p[1];
    return dw > 0 || (dw == 0 && du < 0);
}

static inline int covers(double e, int tl) { return e > 0 || (e == 0 && tl); }

/* Rasterises triangle i along axis a. mode 0: counts crossings per column;
 * mode 1: writes them at the column's cursor. */
static void raster(const voxelizer *z, int64_t i, int a, int mode, int32_t *count, int64_t *cursor, crossing *out)
{
    const int u = (a + 1) % 3, w = (a + 2) % 3;
    const int32_t *t = z->m->t + 3 * i;
    double P[3][2], D[3];
    for (int k = 0; k < 3; ++k) {
        const double *g = z->gv + 3 * t[k];
        P[k][0] = g[u];
        P[k][1] = g[w];
        D[k] = g[a];
    }
    double area = (P[1][0] - P[0][0]) * (P[2][1] - P[0][1]) - (P[1][1] - P[0][1]) * (P[2][0] - P[0][0]);
    if (area == 0) return; /* edge-on: the neighbours carry the ray */
    int sign = area > 0 ? 1 : -1;
    if (sign < 0) { /* turn counter-clockwise in (u, w) */
        double tp[2] = {P[1][0], P[1][1]}, td = D[1];
        P[1][0] = P[2][0], P[1][1] = P[2][1], D[1] = D[2];
        P[2][0] = tp[0], P[2][1] = tp[1], D[2] = td;
    }
    double lo[2], hi[2];
    for (int k = 0; k < 2; ++k) {
        lo[k] = MIN2(P[0][k], MIN2(P[1][k], P[2][k]));
        hi[k] = MAX2(P[0][k], MAX2(P[1][k], P[2][k]));
    }
    int u0 = (int)MAX2(0, ceil(lo[0])), u1 = (int)MIN2(z->n[u] - 1, floor(hi[0]));
    int w0 = (int)MAX2(0, ceil(lo[1])), w1 = (int)MIN2(z->n[w] - 1, floor(hi[1]));
    const int tl0 = top_left(P[1], P[2]), tl1 = top_left(P[2], P[0]), tl2 = top_left(P[0], P[1]);
    for (int jw = w0; jw <= w1; ++jw)
        for (int ju = u0; ju <= u1; ++ju) {
            const double c[2] = {ju, jw};
            double e0 = edge(P[1], P[2], c), e1 = edge(P[2], P[0], c), e2 = edge(P[0], P[1], c);
            if (!covers(e0, tl0) || !covers(e1, tl1) || !covers(e2, tl2)) continue;
            int64_t col = (int64_t)jw * z->n[u] + ju;
            if (mode == 0) {
#pragma omp atomic update
                count[col]++;
            } else {
                int64_t slot;
#pragma omp atomic capture
                slot = cursor[col]++;
                double sum = e0 + e1 + e2;
                out[slot].t = sum != 0 ? (e0 * D[0] + e1 * D[1] + e2 * D[2]) / sum : D[0];
                out[slot].part = z->m->part[i];
                out[slot].sign = sign;
            }
        }
}

static int cmp_crossing(const void *x, const void *y)
{
    const crossing *a = x, *b = y;
    if (a->part != b->part) return a->part < b->part ? -1 : 1;
    if (a->t != b->t) return a->t < b->t ? -1 : 1;
    return (a->sign > b->sign) - (a->sign < b->sign);
}

static void sort_crossings(crossing *c, int64_t n)
{
    if (n > 24) {
        qsort(c, (size_t)n, sizeof *c, cmp_crossing);
        return;
    }
    for (int64_t i = 1; i < n; ++i) {
        crossing x = c[i];
        int64_t j = i;
        for (; j > 0 && cmp_crossing(&c[j - 1], &x) > 0; --j) c[j] = c[j - 1];
        c[j] = x;
    }
}

/* Marks voxels [ceil(t0), ceil(t1)) of the column with `bit`; widens [*k0, *k1]. */
static void mark(uint8_t *col, int nk, double t0, double t1, uint8_t bit, int *k0, int *k1)
{
    double a = ceil(t0), b = ceil(t1) - 1;
    int lo = a < 0 ? 0 : a > nk ? nk : (int)a;
    int hi = b < -1 ? -1 : b > nk - 1 ? nk - 1 : (int)b;
    for (int k = lo; k <= hi; ++k) col[k] |= bit;
    if (lo <= hi) {
        if (lo < *k0) *k0 = lo;
        if (hi > *k1) *k1 = hi;
    }
}

/* One column's crossings (sorted) into votes; `col` is a zeroed scratch row. */
static void decide_column(const voxelizer *z, int a, int ju, int jw, const crossing *c, int64_t n, uint8_t *col)
{
    const int nk = z->n[a];
    int k0 = nk, k1 = -1;
    for (int64_t g0 = 0; g0 < n;) {
        int64_t g1 = g0;
        int sum = 0;
        for (; g1 < n && c[g1].part == c[g0].part; ++g1) sum += c[g1].sign;
        int64_t cnt = g1 - g0;
        int wound = z->m->consistent[c[g0].part];
        if (cnt % 2 != 0 || (wound && sum != 0)) {
            mark(col, nk, c[g0].t, c[g1 - 1].t, 2, &k0, &k1); /* a hole on this ray: abstain */
        } else if (wound) {
            int winding = 0;
            for (int64_t i = g0; i + 1 < g1; ++i) {
                winding += c[i].sign;
                if (winding != 0) mark(col, nk, c[i].t, c[i + 1].t, 1, &k0, &k1);
            }
        } else {
            for (int64_t i = g0; i + 1 < g1; i += 2) mark(col, nk, c[i].t, c[i + 1].t, 1, &k0, &k1);
        }
        g0 = g1;
    }
    const int u = (a + 1) % 3, w = (a + 2) % 3;
    int v[3];
    v[u] = ju;
    v[w] = jw;
    for (int k = k0; k <= k1; ++k) {
        if (col[k]) {
            v[a] = k;
            z->vote[vindex(z, v)] += (col[k] & 1) ? 1 : 4; /* inside wins over another part's abstention */
        }
        col[k] = 0;
    }
}

static snow_status cast_axis(voxelizer *z, int a)
{
    const int u = (a + 1) % 3, w = (a + 2) % 3;
    const int64_t cols = (int64_t)z->n[u] * z->n[w], nt = z->m->nt;
    int32_t *count = calloc((size_t)cols, sizeof *count);
    int64_t *offset = malloc((size_t)(cols + 1) * sizeof *offset);
    int64_t *cursor = malloc((size_t)cols * sizeof *cursor);
    if (count == NULL || offset == NULL || cursor == NULL) {
        free(count), free(offset), free(cursor);
        return snow_fail(SNOW_ERR_NOMEM, "voxelising %s: out of memory for %lld columns", z->m->name, (long long)cols);
    }
#pragma omp parallel for schedule(dynamic, 1024)
    for (int64_t i = 0; i < nt; ++i) raster(z, i, a, 0, count, NULL, NULL);
    offset[0] = 0;
    for (int64_t c = 0; c < cols; ++c) offset[c + 1] = offset[c] + count[c];
    crossing *x = malloc((size_t)(offset[cols] ? offset[cols] : 1) * sizeof *x);
    if (x == NULL) {
        long long total = (long long)offset[cols];
        free(count), free(offset), free(cursor);
        return snow_fail(SNOW_ERR_NOMEM, "voxelising %s: out of memory for %lld crossings", z->m->name, total);
    }
    memcpy(cursor, offset, (size_t)cols * sizeof *cursor);
#pragma omp parallel for schedule(dynamic, 1024)
    for (int64_t i = 0; i < nt; ++i) raster(z, i, a, 1, NULL, cursor, x);
    int failed = 0;
#pragma omp parallel
    {
        uint8_t *col = calloc((size_t)z->n[a], 1);
        if (col == NULL) {
#pragma omp atomic write
            failed = 1;
        }
        /* Visit columns with x varying fastest so that neighbouring columns
         * write neighbouring bytes (for rays along y, x is w, not u). */
        const int x_is_w = w == 0;
#pragma omp for schedule(dynamic, 256)
        for (int64_t visit = 0; visit < cols; ++visit) {
            int64_t c = x_is_w ? (visit % z->n[w]) * z->n[u] + visit / z->n[w] : visit;
            if (col == NULL || count[c] == 0) continue;
            sort_crossings(x + offset[c], count[c]);
            decide_column(z, a, (int)(c % z->n[u]), (int)(c / z->n[u]), x + offset[c], count[c], col);
        }
        free(col);
    }
    free(count), free(offset), free(cursor), free(x);
    SNOW_RETURN_IF(failed, SNOW_ERR_NOMEM, "voxelising %s: out of memory for a column", z->m->name);
    return SNOW_OK;
}

/* A voxel's votes (bits 0-3: inside votes, abstentions x 4) make it solid
 * if more rays say inside than outside; a tie with an inside vote is inside. */
static inline int voted_solid(uint8_t v)
{
    int in = v & 3, abstain = (v >> 2) & 3, out = 3 - in - abstain;
    return in > out || (in == out && in > 0);
}

/* Bit 4: made solid by the thin-part rule. */
enum { THIN = 16 };

static int solid_block(const voxelizer *z, const int c[3])
{
    int lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
        lo[k] = c[k] > 0 ? c[k] - 1 : 0;
        hi[k] = c[k] < z->n[k] - 1 ? c[k] + 1 : z->n[k] - 1;
    }
    int p[3];
    for (p[2] = lo[2]; p[2] <= hi[2]; ++p[2])
        for (p[1] = lo[1]; p[1] <= hi[1]; ++p[1])
            for (p[0] = lo[0]; p[0] <= hi[0]; ++p[0])
                if (voted_solid(z->vote[vindex(z, p)])) return 1;
    return 0;
}

/* Triangle-box overlap for a unit box at integer centre c (separating axes:
 * the plane, the box's faces through the caller's ranges, and the nine edge
 * axes as 2-D edge tests in the three axis projections). */
static int overlaps(const double *p[3], const double n[3], const int c[3])
{
    double reach = 0.5 * (fabs(n[0]) + fabs(n[1]) + fabs(n[2]));
    double dist = n[0] * (c[0] - p[0][0]) + n[1] * (c[1] - p[0][1]) + n[2] * (c[2] - p[0][2]);
    if (fabs(dist) > reach) return 0;
    for (int q = 0; q < 3; ++q) {
        const int u = (q + 1) % 3, w = (q + 2) % 3;
        double s = n[q] >= 0 ? 1.0 : -1.0;
        for (int i = 0; i < 3; ++i) {
            const double *a = p[i], *b = p[(i + 1) % 3];
            double nu = -s * (b[w] - a[w]), nw = s * (b[u] - a[u]); /* inward edge normal */
            double f = nu * (c[u] - a[u]) + nw * (c[w] - a[w]) + 0.5 * (fabs(nu) + fabs(nw));
            if (f < 0) return 0;
        }
    }
    return 1;
}

/* The thin-part rule (THIN): voxels the triangle passes through with no
 * solid voxel in their 3x3x3 block. */
static void thin_parts(voxelizer *z, int64_t i)
{
    const int32_t *t = z->m->t + 3 * i;
    const double *p[3] = {z->gv + 3 * t[0], z->gv + 3 * t[1], z->gv + 3 * t[2]};
    double e[3], f[3], n[3], lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
        e[k] = p[1][k] - p[0][k];
        f[k] = p[2][k] - p[0][k];
        lo[k] = MIN2(p[0][k], MIN2(p[1][k], p[2][k]));
        hi[k] = MAX2(p[0][k], MAX2(p[1][k], p[2][k]));
    }
    n[0] = e[1] * f[2] - e[2] * f[1];
    n[1] = e[2] * f[0] - e[0] * f[2];
    n[2] = e[0] * f[1] - e[1] * f[0];
    int a = fabs(n[0]) >= fabs(n[1]) && fabs(n[0]) >= fabs(n[2]) ? 0 : fabs(n[1]) >= fabs(n[2]) ? 1 : 2;
    const int u = (a + 1) % 3, w = (a + 2) % 3;
    if (n[a] == 0) return;
    int r0[3], r1[3];
    for (int k = 0; k < 3; ++k) {
        double a0 = floor(lo[k] + 0.5), a1 = floor(hi[k] + 0.5);
        r0[k] = a0 < 0 ? 0 : a0 > z->n[k] - 1 ? z->n[k] : (int)a0;
        r1[k] = a1 > z->n[k] - 1 ? z->n[k] - 1 : a1 < 0 ? -1 : (int)a1;
    }
    int c[3];
    for (c[w] = r0[w]; c[w] <= r1[w]; ++c[w])
        for (c[u] = r0[u]; c[u] <= r1[u]; ++c[u]) {
            /* The plane's depth over this column's square, then the few voxels it spans. */
            double mid = p[0][a] - (n[u] * (c[u] - p[0][u]) + n[w] * (c[w] - p[0][w])) / n[a];
            double spread = 0.5 * (fabs(n[u]) + fabs(n[w])) / fabs(n[a]);
            double k0 = MAX2(r0[a], floor(mid - spread + 0.5)), k1 = MIN2(r1[a], floor(mid + spread + 0.5));
            for (int k = (int)k0; k <= (int)k1; ++k) {
                c[a] = k;
                if (!overlaps(p, n, c)) continue;
                size_t idx = vindex(z, c);
                if (voted_solid(z->vote[idx])) continue;
                /* Thick parts: a neighbour across the plane is solid (cheap, first); else the block. */
                int across = 0;
                for (int side = -1; side <= 1 && !across; side += 2) {
                    int q[3] = {c[0], c[1], c[2]};
                    q[a] += side;
                    across = q[a] >= 0 && q[a] < z->n[a] && voted_solid(z->vote[vindex(z, q)]);
                }
                if (across || solid_block(z, c)) continue;
#pragma omp atomic update
                z->vote[idx] |= THIN;
            }
        }
}

snow_status snow_mesh_voxelize(const snow_mesh *m, snow_grid *g, uint8_t material)
{
    return snow_mesh_paint(m, g, material, NULL);
}

snow_status snow_mesh_paint(const snow_mesh *m, snow_grid *g, uint8_t material, const float *temperature)
{
    SNOW_RETURN_IF(m == NULL || g == NULL, SNOW_ERR_ARGUMENT, "snow_mesh_voxelize: mesh or grid is NULL");
    SNOW_RETURN_IF(material >= SNOW_MATERIAL_COUNT, SNOW_ERR_ARGUMENT,
                   "material %u is not a material code (allowed 0..3)", (unsigned)material);
    voxelizer z;
    z.m = m;
    z.n[0] = g->nx, z.n[1] = g->ny, z.n[2] = g->nz;
    z.gv = malloc((size_t)(m->nv ? m->nv : 1) * 3 * sizeof *z.gv);
    z.vote = calloc((size_t)g->count, 1);
    if (z.gv == NULL || z.vote == NULL) {
        free(z.gv), free(z.vote);
        return snow_fail(SNOW_ERR_NOMEM, "voxelising %s: out of memory for %lld voxels", m->name, (long long)g->count);
    }
    for (int64_t i = 0; i < m->nv; ++i)
        for (int k = 0; k < 3; ++k) z.gv[3 * i + k] = (m->v[3 * i + k] - g->origin[k]) / g->voxel_size - 0.5;
    snow_status rc = SNOW_OK;
    for (int a = 0; a < 3 && rc == SNOW_OK; ++a) rc = cast_axis(&z, a);
    if (rc == SNOW_OK) {
#pragma omp parallel for schedule(dynamic, 1024)
        for (int64_t i = 0; i < m->nt; ++i) thin_parts(&z, i);
#pragma omp parallel for schedule(static)
        for (int64_t i = 0; i < g->count; ++i)
            if ((z.vote[i] & THIN) || voted_solid(z.vote[i])) {
                g->material[i] = material;
                if (temperature && g->temperature) g->temperature[i] = *temperature;
            }
    }
    free(z.gv);
    free(z.vote);
    return rc;
}

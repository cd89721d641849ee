/* Triangle meshes: defs, clean-up after import (weld, zero-area triangles,
 * orientation consistency), and their surfaces with creased normals. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_internal.h"
#include "param_internal.h"

/* Faces meeting at more than this angle keep a crease (Blender's auto-smooth default). */
static const double CREASE_DEGREES = 30.0;

#define SNOW_PARAM_STRUCT snow_mesh_def
static const snow_param_info mesh_params[] = {SNOW_MESH_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(mesh, mesh_params)
#undef SNOW_PARAM_STRUCT

snow_mesh_def snow_mesh_def_default(void)
{
    snow_mesh_def d;
    memset(&d, 0, sizeof d);
    snow_param_table_defaults(mesh_params, snow_mesh_param_count(), &d);
    d.cookie = SNOW_COOKIE;
    return d;
}

/* The messages name the mesh (its file). */
static snow_status check_def(const snow_mesh_def *def, const char *name)
{
    SNOW_CHECK_DEF(def, "snow_mesh_def");
    return snow_param_table_check(mesh_params, snow_mesh_param_count(), def, name);
}

snow_status snow_mesh_def_validate(const snow_mesh_def *def) { return check_def(def, "mesh"); }

snow_status snow_mesh_begin(const char *name, const snow_mesh_def *def, snow_mesh **out)
{
    *out = NULL;
    const char *n = name ? name : "mesh";
    SNOW_FORWARD(check_def(def, n));
    snow_mesh *m = calloc(1, sizeof *m);
    SNOW_RETURN_IF(m == NULL, SNOW_ERR_NOMEM, "%s: out of memory", n);
    snprintf(m->name, sizeof m->name, "%s", n);
    m->def = *def;
    *out = m;
    return SNOW_OK;
}

void snow_mesh_free(snow_mesh *m)
{
    if (m == NULL) return;
    free(m->v);
    free(m->t);
    free(m->part);
    free(m->consistent);
    free(m);
}

int64_t snow_mesh_vertex_count(const snow_mesh *m) { return m->nv; }
int64_t snow_mesh_triangle_count(const snow_mesh *m) { return m->nt; }
int snow_mesh_part_count(const snow_mesh *m) { return m->np; }

void snow_mesh_bounds(const snow_mesh *m, double lo[3], double hi[3])
{
    memcpy(lo, m->lo, sizeof m->lo);
    memcpy(hi, m->hi, sizeof m->hi);
}

/* ---- welding: vertices at exactly the same position become one (a hash
 * table; new indices in order of first appearance, so deterministic) */

static uint64_t hash_position(const double p[3])
{
    uint64_t h = 1469598103934665603ull;
    for (int k = 0; k < 3; ++k) {
        double x = p[k] == 0 ? 0.0 : p[k]; /* -0 and +0 are one position */
        uint64_t b;
        memcpy(&b, &x, sizeof b);
        h = (h ^ b) * 1099511628211ull;
        h ^= h >> 29;
    }
    return h;
}

static snow_status weld(snow_mesh *m)
{
    int64_t cap = 16;
    while (cap < 2 * m->nv) cap *= 2;
    int32_t *table = malloc((size_t)cap * sizeof *table);
    int32_t *remap = malloc((size_t)(m->nv ? m->nv : 1) * sizeof *remap);
    double *v = malloc((size_t)(m->nv ? m->nv : 1) * 3 * sizeof *v);
    if (table == NULL || remap == NULL || v == NULL) {
        free(table), free(remap), free(v);
        return snow_fail(SNOW_ERR_NOMEM, "%s: out of memory welding %lld vertices", m->name, (long long)m->nv);
    }
    memset(table, 0xff, (size_t)cap * sizeof *table);
    int64_t nv = 0;
    for (int64_t i = 0; i < m->nv; ++i) {
        const double *p = m->v + 3 * i;
        uint64_t h = hash_position(p) & (uint64_t)(cap - 1);
        for (;; h = (h + 1) & (uint64_t)(cap - 1)) {
            int32_t o = table[h];
            if (o < 0) {
                memcpy(v + 3 * nv, p, 3 * sizeof *p);
                table[h] = remap[i] = (int32_t)nv++;
                break;
            }
            const double *q = v + 3 * o;
            if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) {
                remap[i] = o;
                break;
            }
        }
    }
    for (int64_t i = 0; i < 3 * m->nt; ++i) m->t[i] = remap[m->t[i]];
    free(table);
    free(remap);
    free(m->v);
    m->v = v;
    m->nv = nv;
    return SNOW_OK;
}

static void face_normal(const double *v, const int32_t *t, double n[3])
{
    const double *a = v + 3 * t[0], *b = v + 3 * t[1], *c = v + 3 * t[2];
    double e[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, f[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = e[1] * f[2] - e[2] * f[1];
    n[1] = e[2] * f[0] - e[0] * f[2];
    n[2] = e[0] * f[1] - e[1] * f[0];
}

/* Drops triangles with a repeated vertex or zero area: they bound nothing. */
static void drop_degenerate(snow_mesh *m)
{
    int64_t kept = 0;
    for (int64_t i = 0; i < m->nt; ++i) {
        const int32_t *t = m->t + 3 * i;
        double n[3];
        face_normal(m->v, t, n);
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || (n[0] == 0 && n[1] == 0 && n[2] == 0)) continue;
        memmove(m->t + 3 * kept, t, 3 * sizeof *t);
        m->part[kept++] = m->part[i];
    }
    m->nt = kept;
}

/* ---- orientation consistency: in a consistently wound part every edge is
 * walked as often from a to b as from b to a (true also at non-manifold edges
 * shared by two closed solids). */

typedef struct half_edge {
    uint64_t key;  /* (low vertex << 32) | high vertex */
    int32_t part;
    int32_t dir;   /* +1: low -> high */
} half_edge;

/* Sorts by key: least significant digit first, 16 bits a pass, passes whose
 * digit is the same for every edge skipped (stable, so deterministic). */
static int radix_sort(half_edge **e, int64_t n)
{
    half_edge *tmp = malloc((size_t)(n ? n : 1) * sizeof *tmp);
    int64_t *count = malloc(65536 * sizeof *count);
    if (tmp == NULL || count == NULL) {
        free(tmp), free(count);
        return 0;
    }
    half_edge *a = *e, *b = tmp;
    for (int shift = 0; shift < 64; shift += 16) {
        memset(count, 0, 65536 * sizeof *count);
        for (int64_t i = 0; i < n; ++i) count[(a[i].key >> shift) & 0xffff]++;
        if (n == 0 || count[(a[0].key >> shift) & 0xffff] == n) continue;
        int64_t sum = 0;
        for (int d = 0; d < 65536; ++d) {
            int64_t c = count[d];
            count[d] = sum;
            sum += c;
        }
        for (int64_t i = 0; i < n; ++i) b[count[(a[i].key >> shift) & 0xffff]++] = a[i];
        half_edge *t = a;
        a = b, b = t;
    }
    *e = a;
    free(b);
    free(count);
    return 1;
}

static snow_status find_consistency(snow_mesh *m)
{
    m->consistent = malloc((size_t)m->np);
    half_edge *e = malloc((size_t)(3 * m->nt) * sizeof *e);
    if (m->consistent == NULL || e == NULL) {
        free(e);
        return snow_fail(SNOW_ERR_NOMEM, "%s: out of memory for the edges of %lld triangles", m->name, (long long)m->nt);
    }
    memset(m->consistent, 1, (size_t)m->np);
    for (int64_t i = 0; i < m->nt; ++i)
        for (int k = 0; k < 3; ++k) {
            uint32_t a = (uint32_t)m->t[3 * i + k], b = (uint32_t)m->t[3 * i + (k + 1) % 3];
            half_edge *h = &e[3 * i + k];
            h->key = a < b ? ((uint64_t)a << 32) | b : ((uint64_t)b << 32) | a;
            h->dir = a < b ? 1 : -1;
            h->part = m->part[i];
        }
    const int64_t n = 3 * m->nt;
    if (!radix_sort(&e, n)) {
        free(e);
        return snow_fail(SNOW_ERR_NOMEM, "%s: out of memory sorting %lld edges", m->name, (long long)n);
    }
    for (int64_t i = 0; i < n;) {
        int64_t j = i;
        while (j < n && e[j].key == e[i].key) ++j;
        /* Per part among the edge's uses: as often each way. A lone edge is a hole, not a flip. */
        for (int64_t a = i; a < j; ++a) {
            int sum = 0, uses = 0, first = 1;
            for (int64_t b = i; b < j; ++b)
                if (e[b].part == e[a].part) {
                    if (b < a) first = 0;
                    sum += e[b].dir;
                    uses++;
                }
            if (first && sum != 0 && uses >= 2) m->consistent[e[a].part] = 0;
        }
        i = j;
    }
    free(e);
    return SNOW_OK;
}

snow_status snow_mesh_finish(snow_mesh *m, snow_mesh **out)
{
    *out = NULL;
    snow_status rc = SNOW_OK;
    for (int64_t i = 0; rc == SNOW_OK && i < 3 * m->nv; ++i)
        if (!snow_is_finite(m->v[i]))
            rc = snow_fail(SNOW_ERR_FORMAT, "%s: vertex %lld has a coordinate that is not finite (%g)", m->name,
                           (long long)(i / 3), m->v[i]);
    for (int64_t i = 0; rc == SNOW_OK && i < 3 * m->nt; ++i)
        if (m->t[i] < 0 || m->t[i] >= m->nv)
            rc = snow_fail(SNOW_ERR_FORMAT, "%s: triangle %lld names vertex %d (allowed 0..%lld)", m->name,
                           (long long)(i / 3), (int)m->t[i], (long long)m->nv - 1);
    if (rc == SNOW_OK) rc = weld(m);
    if (rc == SNOW_OK) {
        drop_degenerate(m);
        if (m->nt == 0) rc = snow_fail(SNOW_ERR_FORMAT, "%s: no triangle with an area (nothing to voxelise)", m->name);
    }
    if (rc == SNOW_OK) rc = find_consistency(m);
    if (rc != SNOW_OK) {
        snow_mesh_free(m);
        return rc;
    }
    for (int k = 0; k < 3; ++k) m->lo[k] = m->hi[k] = m->v[3 * m->t[0] + k];
    for (int64_t i = 0; i < 3 * m->nt; ++i)
        for (int k = 0; k < 3; ++k) {
            double x = m->v[3 * m->t[i] + k];
            if (x < m->lo[k]) m->lo[k] = x;
            if (x > m->hi[k]) m->hi[k] = x;
        }
    *out = m;
    return SNOW_OK;
}

/* Model units and axes to scene metres (snow_mesh_def.up, .scale). */
static void to_scene(const snow_mesh_def *def, const double in[3], double out[3])
{
    double s = def->scale;
    if (def->up == SNOW_MESH_UP_Y) {
        out[0] = s * in[0];
        out[1] = -s * in[2];
        out[2] = s * in[1];
    } else {
        for (int k = 0; k < 3; ++k) out[k] = s * in[k];
    }
}

snow_status snow_mesh_from_arrays(const double *vertices, int64_t nv, const int32_t *triangles, int64_t nt,
                                  const char *name, const snow_mesh_def *def, snow_mesh **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "snow_mesh_from_arrays: out is NULL");
    *out = NULL;
    SNOW_RETURN_IF(nv < 0 || nv > INT32_MAX || nt < 0 || nt > INT32_MAX / 3, SNOW_ERR_ARGUMENT,
                   "%s: %lld vertices and %lld triangles: allowed 0..%d each", name ? name : "mesh", (long long)nv,
                   (long long)nt, INT32_MAX / 3);
    SNOW_RETURN_IF((nv > 0 && vertices == NULL) || (nt > 0 && triangles == NULL), SNOW_ERR_ARGUMENT,
                   "%s: vertices or triangles is NULL", name ? name : "mesh");
    snow_mesh *m;
    SNOW_FORWARD(snow_mesh_begin(name, def, &m));
    m->v = malloc((size_t)(nv ? nv : 1) * 3 * sizeof *m->v);
    m->t = malloc((size_t)(nt ? nt : 1) * 3 * sizeof *m->t);
    m->part = calloc((size_t)(nt ? nt : 1), sizeof *m->part);
    if (m->v == NULL || m->t == NULL || m->part == NULL) {
        snow_mesh_free(m);
        return snow_fail(SNOW_ERR_NOMEM, "%s: out of memory for %lld triangles", name ? name : "mesh", (long long)nt);
    }
    for (int64_t i = 0; i < nv; ++i) to_scene(def, vertices + 3 * i, m->v + 3 * i);
    memcpy(m->t, triangles, (size_t)nt * 3 * sizeof *m->t);
    m->nv = nv;
    m->nt = nt;
    m->np = 1;
    return snow_mesh_finish(m, out);
}

void snow_mesh_to_scene(const snow_mesh_def *def, const double in[3], double out[3]) { to_scene(def, in, out); }

/* ---- surfaces */

void snow_mesh_orient(const snow_mesh *m, const snow_grid *g, uint8_t *flip)
{
    const double d = g->voxel_size;
#pragma omp parallel for schedule(static)
    for (int64_t i = 0; i < m->nt; ++i) {
        const int32_t *t = m->t + 3 * i;
        double n[3], c[3], len;
        face_normal(m->v, t, n);
        len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int k = 0; k < 3; ++k) c[k] = (m->v[3 * t[0] + k] + m->v[3 * t[1] + k] + m->v[3 * t[2] + k]) / 3.0;
        int solid[2];
        for (int side = 0; side < 2; ++side) {
            int idx[3], in = 1;
            for (int k = 0; k < 3; ++k) {
                double p = c[k] + (side ? 0.75 : -0.75) * d * n[k] / len;
                double f = floor((p - g->origin[k]) / d);
                int nk = k == 0 ? g->nx : k == 1 ? g->ny : g->nz;
                in = in && f >= 0 && f < nk;
                idx[k] = in ? (int)f : 0;
            }
            uint8_t mat = in ? g->material[snow_index(g, idx[0], idx[1], idx[2])] : SNOW_AIR;
            solid[side] = mat == SNOW_OBJECT || mat == SNOW_GROUND;
        }
        flip[i] = solid[1] && !solid[0];
    }
}

void snow_mesh_surface(const snow_mesh *m, const uint8_t *flip, uint8_t material, snow_tris *s)
{
    const double cos_crease = cos(CREASE_DEGREES * 3.14159265358979323846 / 180.0);
    /* Triangles around each vertex (compressed rows), unit face normals. */
    int64_t *start = calloc((size_t)m->nv + 1, sizeof *start);
    int64_t *around = malloc((size_t)(3 * m->nt) * sizeof *around);
    double *fn = malloc((size_t)(3 * m->nt) * sizeof *fn);
    int32_t *id = malloc((size_t)(3 * m->nt) * sizeof *id);
    int32_t *base = malloc((size_t)m->np * sizeof *base);
    if (start == NULL || around == NULL || fn == NULL || id == NULL || base == NULL) {
        s->oom = 1;
        free(start), free(around), free(fn), free(id), free(base);
        return;
    }
    for (int64_t i = 0; i < 3 * m->nt; ++i) start[m->t[i] + 1]++;
    for (int64_t v = 0; v < m->nv; ++v) start[v + 1] += start[v];
    int64_t *fill = malloc((size_t)(m->nv ? m->nv : 1) * sizeof *fill);
    if (fill == NULL) {
        s->oom = 1;
        free(start), free(around), free(fn), free(id), free(base);
        return;
    }
    memcpy(fill, start, (size_t)m->nv * sizeof *fill);
    for (int64_t i = 0; i < m->nt; ++i) {
        face_normal(m->v, m->t + 3 * i, fn + 3 * i);
        double len = sqrt(fn[3 * i] * fn[3 * i] + fn[3 * i + 1] * fn[3 * i + 1] + fn[3 * i + 2] * fn[3 * i + 2]);
        double sg = flip && flip[i] ? -1.0 : 1.0;
        for (int k = 0; k < 3; ++k) fn[3 * i + k] *= sg / len;
        for (int k = 0; k < 3; ++k) around[fill[m->t[3 * i + k]]++] = i;
    }
    free(fill);
    /* Each corner's normal: the sum of the unit normals of the faces around
     * its vertex that lie within the crease angle of its own face. Corners of
     * one vertex with the same normal share an output vertex. */
    for (int64_t v = 0; v < m->nv && !s->oom; ++v) {
        int64_t first_out = s->nv;
        for (int64_t a = start[v]; a < start[v + 1]; ++a) {
            int64_t f = around[a];
            double n[3] = {0, 0, 0};
            for (int64_t b = start[v]; b < start[v + 1]; ++b) {
                const double *g = fn + 3 * around[b];
                if (g[0] * fn[3 * f] + g[1] * fn[3 * f + 1] + g[2] * fn[3 * f + 2] >= cos_crease)
                    for (int k = 0; k < 3; ++k) n[k] += g[k];
            }
            double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            float nf[3];
            for (int k = 0; k < 3; ++k) nf[k] = (float)(n[k] / len);
            int32_t out = -1;
            for (int64_t o = first_out; o < s->nv && out < 0; ++o)
                if (memcmp(s->n + 3 * o, nf, sizeof nf) == 0) out = (int32_t)o;
            if (out < 0) out = snow_tris_vertex(s, m->v + 3 * v, n);
            int corner = m->t[3 * f] == v ? 0 : m->t[3 * f + 1] == v ? 1 : 2;
            id[3 * f + corner] = out;
        }
    }
    for (int p = 0; p < m->np; ++p) {
        snow_tris_part(s, material);
        base[p] = (int32_t)(s->np - 1);
    }
    for (int64_t i = 0; i < m->nt && !s->oom; ++i) {
        const int32_t *c = id + 3 * i;
        int f = flip && flip[i];
        snow_tris_triangle(s, c[0], f ? c[2] : c[1], f ? c[1] : c[2]);
        if (!s->oom) s->part[s->nt - 1] = base[m->part[i]];
    }
    free(start), free(around), free(fn), free(id), free(base);
}

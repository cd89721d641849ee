/* Registration, flake model -> full texel (SPEC section 6): per voxel and
 * direction node a bundle of parallel rays gives the hit fraction alpha and
 * D = -ln(1 - min(alpha, 0.999)) / l with l = h / (|wx| + |wy| + |wz|); the
 * rays' entry points are the voxel's surface samples, whose normals give
 * the two-sided Lambert shade sphere H, times the transmittance toward the
 * light through the texel itself. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "flake_internal.h"

/* Surface normals seen in one voxel, with their sample counts. */
typedef struct normal_set {
    int count;
    int key[FLAKE_NORMALS_MAX];
    double n[FLAKE_NORMALS_MAX][3];
    double w[FLAKE_NORMALS_MAX];
} normal_set;

static void normals_add(normal_set *s, int key, const double n[3])
{
    for (int i = 0; i < s->count; ++i)
        if (s->key[i] == key) {
            s->w[i] += 1.0;
            return;
        }
    if (s->count < FLAKE_NORMALS_MAX) {
        int i = s->count++;
        s->key[i] = key;
        memcpy(s->n[i], n, sizeof s->n[i]);
        s->w[i] = 1.0;
        return;
    }
    /* Full: count the sample toward the closest normal kept. */
    int best = 0;
    double bd = -2.0;
    for (int i = 0; i < s->count; ++i) {
        double d = s->n[i][0] * n[0] + s->n[i][1] * n[1] + s->n[i][2] * n[2];
        if (d > bd) bd = d, best = i;
    }
    s->w[best] += 1.0;
}

/* Does the piece overlap the box? Conservative: no plane separates them. */
static int piece_touches(const flake_piece *p, const double lo[3], const double hi[3])
{
    for (int a = 0; a < 3; ++a)
        if (p->hi[a] < lo[a] || p->lo[a] > hi[a]) return 0;
    for (int i = 0; i < p->planes; ++i) {
        double m = 0.0;
        for (int a = 0; a < 3; ++a) m += p->n[i][a] * (p->n[i][a] > 0.0 ? lo[a] : hi[a]);
        if (m > p->c[i] + 1e-12) return 0;
    }
    return 1;
}

/* An orthonormal pair perpendicular to w, the same for w and -w, so that
 * the bundles of w and -w are the same lines and D(w) = D(-w) exactly. */
static void bundle_basis(const double w[3], double e1[3], double e2[3])
{
    double c[3] = {w[0], w[1], w[2]};
    int flip = c[2] < 0.0 || (c[2] == 0.0 && (c[0] < 0.0 || (c[0] == 0.0 && c[1] < 0.0)));
    if (flip) c[0] = -c[0], c[1] = -c[1], c[2] = -c[2];
    double ax[3] = {0.0, 0.0, 0.0};
    int m = 0;
    for (int k = 1; k < 3; ++k)
        if (fabs(c[k]) < fabs(c[m])) m = k;
    ax[m] = 1.0;
    e1[0] = ax[1] * c[2] - ax[2] * c[1];
    e1[1] = ax[2] * c[0] - ax[0] * c[2];
    e1[2] = ax[0] * c[1] - ax[1] * c[0];
    double l = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    for (int k = 0; k < 3; ++k) e1[k] /= l;
    e2[0] = c[1] * e1[2] - c[2] * e1[1];
    e2[1] = c[2] * e1[0] - c[0] * e1[2];
    e2[2] = c[0] * e1[1] - c[1] * e1[0];
}

/* The bundle kernel: hit fraction of b^2 lines along w through the voxel
 * box lo..hi, against the candidate pieces; entry normals go to `ns`. The
 * lines are stratified over the box's projection with a Philox jitter
 * keyed by `key` (a regular lattice would count a sheet thinner than a few
 * line spacings edge-on with a bias of up to one spacing); w and -w share
 * a key, so their lines coincide. */
static double bundle(const flake_geom *g, const int *cand, int nc, const double lo[3], const double hi[3],
                     const double w[3], int b, uint64_t key, normal_set *ns)
{
    double e1[3], e2[3], c[3];
    bundle_basis(w, e1, e2);
    double half = 0.5 * (hi[0] - lo[0]);
    double ext1 = half * (fabs(e1[0]) + fabs(e1[1]) + fabs(e1[2]));
    double ext2 = half * (fabs(e2[0]) + fabs(e2[1]) + fabs(e2[2]));
    for (int k = 0; k < 3; ++k) c[k] = 0.5 * (lo[k] + hi[k]);
    int through = 0, hits = 0;
    for (int s = 0; s < b; ++s)
        for (int r = 0; r < b; ++r) {
            double jit[2];
            snow_rng_uniform2(FLAKE_BUNDLE_SEED, FLAKE_TAG_BUNDLE | key, (uint64_t)(s * b + r), jit);
            double a1 = ext1 * (2.0 * (s + jit[0]) / b - 1.0), a2 = ext2 * (2.0 * (r + jit[1]) / b - 1.0);
            double q[3];
            for (int k = 0; k < 3; ++k) q[k] = c[k] + a1 * e1[k] + a2 * e2[k];
            double t0, t1;
            if (!flake_ray_box(q, w, lo, hi, &t0, &t1)) continue;
            ++through;
            int hit = 0, inside = 0, best_piece = -1, best_plane = -1;
            double best = INFINITY;
            for (int ci = 0; ci < nc; ++ci) {
                const flake_piece *p = &g->pieces[cand[ci]];
                double tin = t0, tout = t1;
                int pin = -1, miss = 0;
                for (int i = 0; i < p->planes && !miss; ++i) {
                    double den = p->n[i][0] * w[0] + p->n[i][1] * w[1] + p->n[i][2] * w[2];
                    double num = p->c[i] - (p->n[i][0] * q[0] + p->n[i][1] * q[1] + p->n[i][2] * q[2]);
                    if (den > 0.0) {
                        double t = num / den;
                        if (t < tout) tout = t;
                    } else if (den < 0.0) {
                        double t = num / den;
                        if (t > tin) tin = t, pin = i;
                    } else if (num < 0.0) {
                        miss = 1;
                    }
                    if (tin >= tout) miss = 1;
                }
                if (miss) continue;
                hit = 1;
                if (pin < 0) {
                    inside = 1;
                } else if (tin < best) {
                    best = tin, best_piece = cand[ci], best_plane = pin;
                }
            }
            if (!hit) continue;
            ++hits;
            if (ns != NULL && !inside && best_piece >= 0)
                normals_add(ns, best_piece * FLAKE_PLANES_MAX + best_plane, g->pieces[best_piece].n[best_plane]);
        }
    return through > 0 ? (double)hits / through : 0.0;
}

/* The node that keys the bundle jitter of node m: the same for w and -w
 * (an upper node; of an antipodal pair on the equator, the one whose
 * direction bundle_basis keeps unflipped), and the same for the two
 * copies of an equator direction. */
static int canonical_node(int m, double dirs[][3])
{
    if (m >= SNOW_FLAKE_HEMI_DIRECTIONS) {
        if (dirs[m][2] != 0.0) return flake_node_opposite(m);
        m -= SNOW_FLAKE_HEMI_DIRECTIONS;
    }
    if (dirs[m][2] > 0.0) return m;
    const double *d = dirs[m];
    int flip = d[0] < 0.0 || (d[0] == 0.0 && d[1] < 0.0);
    return flip ? flake_node_opposite(m) - SNOW_FLAKE_HEMI_DIRECTIONS : m;
}

static void voxel_box(int n, int i, int j, int k, double lo[3], double hi[3])
{
    double h = 2.0 / n;
    const int ijk[3] = {i, j, k};
    for (int a = 0; a < 3; ++a) {
        lo[a] = -1.0 + h * ijk[a];
        hi[a] = lo[a] + h;
    }
}

static int candidates(const flake_geom *g, const double lo[3], const double hi[3], int *cand)
{
    int nc = 0;
    for (int p = 0; p < g->count; ++p)
        if (piece_touches(&g->pieces[p], lo, hi)) cand[nc++] = p;
    return nc;
}

double flake_bundle_alpha(const flake_geom *g, int n, int i, int j, int k, const double w[3], int b)
{
    double lo[3], hi[3];
    voxel_box(n, i, j, k, lo, hi);
    int *cand = malloc((size_t)(g->count > 0 ? g->count : 1) * sizeof *cand);
    if (cand == NULL) return -1.0;
    int nc = candidates(g, lo, hi, cand);
    double a = bundle(g, cand, nc, lo, hi, w, b, (uint64_t)flake_vox(n, i, j, k) << 8 | 0xffu, NULL);
    free(cand);
    return a;
}

/* Dominant axis of the normals (power iteration on sum w n n^T), sign
 * fixed so its largest component is positive; +z if there are none. */
static void side_axis(const normal_set *s, float out[3])
{
    double m[3][3] = {{0}};
    for (int i = 0; i < s->count; ++i)
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) m[a][b] += s->w[i] * s->n[i][a] * s->n[i][b];
    double v[3] = {0.36, 0.48, 0.8};
    double len = 0.0;
    for (int it = 0; it < 60; ++it) {
        double u[3];
        for (int a = 0; a < 3; ++a) u[a] = m[a][0] * v[0] + m[a][1] * v[1] + m[a][2] * v[2];
        len = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        if (!(len > 1e-300)) break;
        for (int a = 0; a < 3; ++a) v[a] = u[a] / len;
    }
    if (!(len > 1e-300)) v[0] = v[1] = 0.0, v[2] = 1.0;
    int big = 0;
    for (int a = 1; a < 3; ++a)
        if (fabs(v[a]) > fabs(v[big])) big = a;
    double sg = v[big] < 0.0 ? -1.0 : 1.0;
    for (int a = 0; a < 3; ++a) out[a] = (float)(sg * v[a]);
}

/* Transmittance from voxel v toward light node m through the texel's own
 * density: the march starts half a voxel off the centre along the side
 * axis toward the light, so a sheet does not shadow its own face. */
static double self_transmittance(const snow_flake_texel *t, int i, int j, int k, int m, const double l[3])
{
    const int n = t->n;
    const double h = t->h;
    const float *ax = &t->axis[3 * flake_vox(n, i, j, k)];
    double side = ax[0] * l[0] + ax[1] * l[1] + ax[2] * l[2] >= 0.0 ? 1.0 : -1.0;
    double p0[3] = {-1.0 + h * (i + 0.5), -1.0 + h * (j + 0.5), -1.0 + h * (k + 0.5)};
    for (int a = 0; a < 3; ++a) p0[a] += side * (0.5 + 1e-6) * h * ax[a];
    double lo[3] = {-1.0, -1.0, -1.0}, hi[3] = {1.0, 1.0, 1.0}, s0, s1;
    if (!flake_ray_box(p0, l, lo, hi, &s0, &s1) || s1 <= 0.0) return 1.0;
    double step = 0.5 * h, tau = 0.0;
    for (double s = (s0 > 0.0 ? s0 : 0.0) + 0.5 * step; s < s1; s += step) {
        int c[3];
        for (int a = 0; a < 3; ++a) {
            c[a] = (int)floor((p0[a] + s * l[a] + 1.0) / h);
            if (c[a] < 0) c[a] = 0;
            if (c[a] >= n) c[a] = n - 1;
        }
        tau += t->density[flake_vox(n, c[0], c[1], c[2]) * SNOW_FLAKE_DIRECTIONS + m] * step;
    }
    return exp(-tau);
}

/* The texel's header and the direction nodes; the arrays are allocated by
 * texel_alloc. */
static void texel_header(const flake_geom *g, const snow_flake_model_def *model, const snow_flake_texel_def *def,
                         snow_flake_texel *t, double dirs[][3])
{
    const int n = def->resolution;
    t->type = model->type;
    t->n = n;
    t->h = 2.0 / n;
    t->symmetric = g->symmetric;
    t->reflectance = def->reflectance;
    t->transmittance = def->transmittance;
    for (int m = 0; m < SNOW_FLAKE_DIRECTIONS; ++m) {
        flake_node_direction(m, dirs[m]);
        t->inv_chord[m] = (fabs(dirs[m][0]) + fabs(dirs[m][1]) + fabs(dirs[m][2])) / t->h;
    }
}

/* The texel's arrays (the caller frees them with the texel, also on
 * failure) and the scratch: candidate lists per thread, normal sets per
 * voxel. */
static snow_status texel_alloc(const flake_geom *g, int threads, snow_flake_texel *t, int **cand, normal_set **sets)
{
    const int n = t->n;
    const size_t nv = (size_t)n * n * n;
    t->density = calloc(nv * SNOW_FLAKE_DIRECTIONS, sizeof *t->density);
    t->shade = calloc(nv * 2 * SNOW_FLAKE_DIRECTIONS, sizeof *t->shade);
    t->axis = calloc(nv * 3, sizeof *t->axis);
    t->occupied = calloc(nv, 1);
    *cand = malloc((size_t)threads * (size_t)(g->count > 0 ? g->count : 1) * sizeof **cand);
    *sets = calloc(nv, sizeof **sets);
    SNOW_RETURN_IF(!t->density || !t->shade || !t->axis || !t->occupied || !*cand || !*sets, SNOW_ERR_NOMEM,
                   "flake: out of memory for a %d^3 texel (%.0f MB)", n,
                   nv * (SNOW_FLAKE_DIRECTIONS * 3 + 3) * 4.0 / 1e6);
    return SNOW_OK;
}

/* Pass 1 for voxel v: D over every node from its bundles, its occupancy,
 * the surface normals its rays entered through and its side axis. `cd`
 * is this thread's candidate list. */
static void register_voxel(const flake_geom *g, snow_flake_texel *t, double dirs[][3], int b, int64_t v, int *cd,
                           normal_set *set)
{
    const int n = t->n;
    int i = (int)(v % n), j = (int)((v / n) % n), k = (int)(v / ((int64_t)n * n));
    double lo[3], hi[3];
    voxel_box(n, i, j, k, lo, hi);
    int nc = candidates(g, lo, hi, cd);
    if (nc == 0) {
        t->axis[3 * v + 2] = 1.0f;
        return;
    }
    float *dv = &t->density[(size_t)v * SNOW_FLAKE_DIRECTIONS];
    int any = 0;
    for (int m = 0; m < SNOW_FLAKE_DIRECTIONS; ++m) {
        if (m >= SNOW_FLAKE_HEMI_DIRECTIONS && dirs[m][2] == 0.0) continue; /* equator twin: copied below */
        double a = bundle(g, cd, nc, lo, hi, dirs[m], b, (uint64_t)v << 8 | (uint64_t)canonical_node(m, dirs), set);
        if (a > 0.0) any = 1;
        if (a > FLAKE_ALPHA_MAX) a = FLAKE_ALPHA_MAX;
        dv[m] = (float)(-log(1.0 - a) * t->inv_chord[m]);
    }
    for (int m = SNOW_FLAKE_HEMI_DIRECTIONS; m < SNOW_FLAKE_DIRECTIONS; ++m)
        if (dirs[m][2] == 0.0) dv[m] = dv[m - SNOW_FLAKE_HEMI_DIRECTIONS];
    t->occupied[v] = (uint8_t)any;
    side_axis(set, &t->axis[3 * v]);
}

/* Pass 2 for occupied voxel v: its shade spheres, the two-sided Lambert
 * of its normals on each side of its axis times the self-transmittance
 * toward each light node. */
static void shade_voxel(snow_flake_texel *t, double dirs[][3], int64_t v, const normal_set *s)
{
    const int n = t->n;
    const double rr = t->reflectance, rt = t->transmittance;
    int i = (int)(v % n), j = (int)((v / n) % n), k = (int)(v / ((int64_t)n * n));
    const float *ax = &t->axis[3 * v];
    double wsum[2] = {0.0, 0.0};
    for (int q = 0; q < s->count; ++q) {
        int side = s->n[q][0] * ax[0] + s->n[q][1] * ax[1] + s->n[q][2] * ax[2] >= 0.0 ? 0 : 1;
        wsum[side] += s->w[q];
    }
    for (int m = 0; m < SNOW_FLAKE_DIRECTIONS; ++m) {
        double T = self_transmittance(t, i, j, k, m, dirs[m]);
        double acc[2] = {0.0, 0.0};
        for (int q = 0; q < s->count; ++q) {
            double c = s->n[q][0] * dirs[m][0] + s->n[q][1] * dirs[m][1] + s->n[q][2] * dirs[m][2];
            double f = c > 0.0 ? rr * c : -rt * c;
            int side = s->n[q][0] * ax[0] + s->n[q][1] * ax[1] + s->n[q][2] * ax[2] >= 0.0 ? 0 : 1;
            acc[side] += s->w[q] * f;
        }
        /* A side without samples of its own shows the other side's. */
        double all = wsum[0] + wsum[1];
        for (int side = 0; side < 2; ++side) {
            double hval = 0.0;
            if (wsum[side] > 0.0) hval = acc[side] / wsum[side];
            else if (all > 0.0) hval = (acc[0] + acc[1]) / all;
            t->shade[((size_t)v * 2 + side) * SNOW_FLAKE_DIRECTIONS + m] = (float)(T * hval);
        }
    }
}

/* Bounding radius of the material: the farthest occupied voxel corner
 * (one voxel if none is occupied). */
static double material_bound(const snow_flake_texel *t)
{
    const int n = t->n;
    const size_t nv = (size_t)n * n * n;
    double bound = 0.0;
    for (size_t v = 0; v < nv; ++v) {
        if (!t->occupied[v]) continue;
        int i = (int)(v % n), j = (int)((v / n) % n), k = (int)(v / ((size_t)n * n));
        double r2 = 0.0;
        const int ijk[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) {
            double lo = -1.0 + t->h * ijk[a], hi = lo + t->h;
            double e = fabs(lo) > fabs(hi) ? fabs(lo) : fabs(hi);
            r2 += e * e;
        }
        if (r2 > bound * bound) bound = sqrt(r2);
    }
    return bound > 0.0 ? bound : t->h;
}

static snow_status report(const snow_flake_texel_def *def, int done)
{
    SNOW_RETURN_IF(def->progress.fn && def->progress.fn(def->progress.user, "flake registration", done, 3),
                   SNOW_ERR_STATE, "flake: registration interrupted");
    return SNOW_OK;
}

snow_status flake_register(const flake_geom *g, const snow_flake_model_def *model, const snow_flake_texel_def *def,
                           snow_flake_texel *t)
{
    double dirs[SNOW_FLAKE_DIRECTIONS][3];
    texel_header(g, model, def, t, dirs);
    const int threads = def->threads > 0 ? def->threads : omp_get_max_threads();
    const int64_t nv = (int64_t)t->n * t->n * t->n;
    const int b = def->bundle;
    int *cand = NULL;
    normal_set *sets = NULL;
    snow_status rc = texel_alloc(g, threads, t, &cand, &sets);
    if (rc == SNOW_OK) {
        /* Pass 1: density and surface normals, voxel by voxel. */
#pragma omp parallel for schedule(dynamic, 8) num_threads(threads)
        for (int64_t v = 0; v < nv; ++v)
            register_voxel(g, t, dirs, b, v, cand + (size_t)omp_get_thread_num() * (size_t)(g->count > 0 ? g->count : 1),
                           &sets[v]);
        rc = report(def, 1);
    }
    if (rc == SNOW_OK) {
        /* Pass 2: shade spheres, two-sided Lambert times self-transmittance. */
#pragma omp parallel for schedule(dynamic, 8) num_threads(threads)
        for (int64_t v = 0; v < nv; ++v)
            if (t->occupied[v]) shade_voxel(t, dirs, v, &sets[v]);
        t->bound = material_bound(t);
        rc = report(def, 2);
    }
    free(cand);
    free(sets);
    return rc;
}

/* What a surface snow voxel sees (SPEC section 5, eq. 8 and 9): the sun
 * ray, and hemisphere rays around its normal toward the sky dome and the
 * objects. Every ray is an exact Amanatides-Woo voxel traversal.
 *
 * The sky and object rays of a voxel are a fixed set of 2 * samples
 * directions over the whole sphere (z at the midpoints of 2 * samples
 * strata, azimuths on a golden-angle spiral), fixed in the world and turned
 * about z by an angle keyed by (seed, voxel index), from the centre of the
 * open face its normal faces most. Those with a
 * positive cosine to the voxel's smoothed normal n (melt_normal.c) count,
 * weighted by that cosine: 2 / (2 samples) * sum over the sphere of
 * max(0, n.d) f(d) is the uniform-hemisphere mean of cos * f with samples
 * rays on average. A ray's outcome depends only on the geometry, not on n,
 * so it is cached per surface voxel: a turn of the normal re-weights the
 * cached hits and traces only the directions it brings into the hemisphere;
 * a ray is traced again only when its blocker changed, when new snow
 * appeared in its path's reach, or when its origin moved to another face. Everything stays a function of the current geometry, so a
 * resumed run (empty cache) gives the same bits. With fresh_rays the
 * thesis's n + m unstratified random rays around n are drawn anew every
 * step. The sun ray starts from the smoothed normal's origin. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "melt_internal.h"

static const double PI = 3.14159265358979323846;
static const uint64_t RAY_TAG = (uint64_t)0x4d454c54u << 32; /* "MELT" in the stream's high bits */
/* The ray starts on the voxel's boundary along the normal, just inside. */
static const double ORIGIN_OFFSET = 0.499;
enum { FRESH_SHIFT = 20 }; /* counter = generation << 20 | ray (samples <= 4096) */
/* The per-voxel key of the world-fixed set, beside the rays' counters. */
static const uint64_t SET_COUNTER = (uint64_t)1 << 40;
/* A cached ray not traced (its direction was never in the hemisphere). */
enum { RAY_NONE = -3 };
/* Surface voxels ahead whose cached hits are asked for (melt_rays_update). */
enum { PREFETCH_AHEAD = 4 };

/* Neighbour k (-x,+x,-y,+y,-z,+z) of voxel (x,y,z) for neighbourhoods:
 * mirror at the sides and the bottom (the voxel itself), air above the top. */
static uint8_t neighbour(const snow_melt *m, const uint8_t *mat, int64_t idx, int x, int y, int z, int k)
{
    switch (k) {
    case 0: return x > 0 ? mat[idx - 1] : mat[idx];
    case 1: return x < m->nx - 1 ? mat[idx + 1] : mat[idx];
    case 2: return y > 0 ? mat[idx - m->nx] : mat[idx];
    case 3: return y < m->ny - 1 ? mat[idx + m->nx] : mat[idx];
    case 4: return z > 0 ? mat[idx - m->plane] : mat[idx];
    default: return z < m->nz - 1 ? mat[idx + m->plane] : (uint8_t)SNOW_AIR;
    }
}

/* The ray origin of surface voxel sv: on its boundary along n, just inside. */
static void ray_origin(const melt_surface *sv, const double n[3], double o[3])
{
    int x = sv->x, y = sv->y, z = sv->z;
    double inf = fabs(n[0]);
    if (fabs(n[1]) > inf) inf = fabs(n[1]);
    if (fabs(n[2]) > inf) inf = fabs(n[2]);
    o[0] = x + 0.5 + ORIGIN_OFFSET * n[0] / inf;
    o[1] = y + 0.5 + ORIGIN_OFFSET * n[1] / inf;
    o[2] = z + 0.5 + ORIGIN_OFFSET * n[2] / inf;
}

/* The face the cached rays start from: of the voxel's open faces (air mask
 * bit k: -x,+x,-y,+y,-z,+z), the one its normal n faces most. It changes
 * only when the normal crosses between faces or a better face opens, not
 * with every small turn of n, nor when a side opens on flat snow. */
static int origin_face(uint8_t mask, const double n[3])
{
    int best = -1;
    double most = -INFINITY;
    for (int k = 0; k < 6; ++k) {
        if (!(mask >> k & 1)) continue;
        double c = k & 1 ? n[k >> 1] : -n[k >> 1];
        if (c > most) { most = c; best = k; }
    }
    return best;
}

/* The origin of the cached rays: just inside the centre of face k. */
static void face_origin(const melt_surface *sv, int k, double o[3])
{
    o[0] = sv->x + 0.5;
    o[1] = sv->y + 0.5;
    o[2] = sv->z + 0.5;
    o[k >> 1] += k & 1 ? ORIGIN_OFFSET : -ORIGIN_OFFSET;
}

/* The directions of one voxel's rays and their cosines to its normal n. */
typedef struct ray_frame {
    const snow_melt *m;
    int64_t idx;
    const double *n;
    double c, s;   /* cached set: cos and sin of the voxel's turn about z */
    double nt[3];  /* n turned back by it: n . (turned d_j) = nt . d_j */
} ray_frame;

/* The cos and sin of voxel idx's turn about z (Philox keyed by seed and idx). */
static void voxel_turn(const snow_melt *m, int64_t idx, double turn[2])
{
    double u[2];
    snow_rng_uniform2(m->def.seed, RAY_TAG ^ (uint64_t)idx, SET_COUNTER, u);
    turn[0] = cos(2.0 * PI * u[0]);
    turn[1] = sin(2.0 * PI * u[0]);
}

static void frame_init(ray_frame *f, const snow_melt *m, const melt_slot *slot, int64_t idx, const double n[3])
{
    f->m = m;
    f->idx = idx;
    f->n = n;
    if (m->def.fresh_rays) return;
    f->c = slot->turn[0];
    f->s = slot->turn[1];
    f->nt[0] = f->c * n[0] + f->s * n[1];
    f->nt[1] = f->c * n[1] - f->s * n[0];
    f->nt[2] = n[2];
}

/* The cosine of cached direction j to the frame's normal. */
static inline double frame_cos(const ray_frame *f, int j)
{
    const double *d = f->m->dirs + 3 * j;
    return f->nt[0] * d[0] + f->nt[1] * d[1] + f->nt[2] * d[2];
}

/* Hemisphere ray j around n for fresh_rays: uniform in solid angle
 * (cos(theta) uniform). Frame: Duff et al., JCGT 6(1) 2017. */
static double fresh_direction(const snow_melt *m, int64_t idx, int j, const double n[3], double dir[3])
{
    double u[2];
    uint64_t gen = (uint64_t)m->melt_step + 1;
    snow_rng_uniform2(m->def.seed, RAY_TAG ^ (uint64_t)idx, gen << FRESH_SHIFT | (uint64_t)j, u);
    double ct = u[0];
    double st = sqrt(1.0 - ct * ct), phi = 2.0 * PI * u[1];
    double sign = n[2] >= 0 ? 1.0 : -1.0;
    double a = -1.0 / (sign + n[2]), b = n[0] * n[1] * a;
    const double t1[3] = {1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]};
    const double t2[3] = {b, sign + n[1] * n[1] * a, -n[1]};
    for (int k = 0; k < 3; ++k) dir[k] = st * cos(phi) * t1[k] + st * sin(phi) * t2[k] + ct * n[k];
    return ct;
}

/* Cached direction j turned about z by the frame's voxel's angle. */
static inline void frame_turn(const ray_frame *f, int j, double dir[3])
{
    const double *d = f->m->dirs + 3 * j;
    dir[0] = d[0] * f->c - d[1] * f->s;
    dir[1] = d[1] * f->c + d[0] * f->s;
    dir[2] = d[2];
}

/* Direction j of the frame's voxel and its cosine to n. */
static double frame_direction(const ray_frame *f, int j, double dir[3])
{
    const snow_melt *m = f->m;
    if (m->def.fresh_rays) return fresh_direction(m, f->idx, j, f->n, dir);
    frame_turn(f, j, dir);
    return frame_cos(f, j);
}

/* The parameter t at which the ray o + t dir leaves the box [lo, hi);
 * -1 if it misses it (inv: 1 / dir, where dir is not 0). */
SNOW_ALWAYS_INLINE double box_exit(const double o[3], const double dir[3], const double inv[3], const double lo[3],
                                   const double hi[3])
{
    double t0 = -INFINITY, t1 = INFINITY;
    for (int a = 0; a < 3; ++a) {
        if (dir[a] == 0) {
            if (o[a] < lo[a] || o[a] >= hi[a]) { t0 = 1; t1 = -1; break; }
            continue;
        }
        /* The near side by the sign (lo <= hi), as an index: a branch on the
         * sign, random from ray to ray, mispredicts one ray in three. */
        const double side[2] = {lo[a], hi[a]};
        const int pos = dir[a] > 0;
        double near = (side[!pos] - o[a]) * inv[a], far = (side[pos] - o[a]) * inv[a];
        if (near > t0) t0 = near;
        if (far < t1) t1 = far;
    }
    return t0 <= t1 ? t1 : -1.0;
}

/* The block (melt_bounds.block_solid) that voxel idx lies in. */
static int64_t block_of(const snow_melt *m, int64_t idx)
{
    enum { S = MELT_BLOCK_SHIFT };
    int x = (int)(idx % m->nx), y = (int)(idx / m->nx % m->ny), z = (int)(idx / m->plane);
    return ((int64_t)(z >> S) * m->bounds.bny + (y >> S)) * m->bounds.bnx + (x >> S);
}

/* One above the highest solid voxel of column c (0: none). */
static int32_t column_top(const snow_melt *m, int64_t c)
{
    const uint8_t *mat = m->grid->material;
    for (int z = m->nz - 1; z >= 0; --z)
        if (mat[z * m->plane + c] != SNOW_AIR) return z + 1;
    return 0;
}

/* The highest column top of tile (tx, ty). */
static void tile_update(snow_melt *m, int tx, int ty)
{
    melt_bounds *b = &m->bounds;
    int x0 = tx << MELT_TILE_SHIFT, y0 = ty << MELT_TILE_SHIFT;
    int x1 = x0 + (1 << MELT_TILE_SHIFT), y1 = y0 + (1 << MELT_TILE_SHIFT);
    if (x1 > m->nx) x1 = m->nx;
    if (y1 > m->ny) y1 = m->ny;
    int32_t t = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
            if (b->col_top[(int64_t)y * m->nx + x] > t) t = b->col_top[(int64_t)y * m->nx + x];
    b->tile_top[ty * b->tnx + tx] = t;
}

/* The rectangle of the columns taller than each layer, from the column tops. */
static void layers_update(snow_melt *m)
{
    melt_bounds *b = &m->bounds;
    if (b->layer == NULL) return;
    for (int z = 0; z < m->nz; ++z) {
        b->layer[z][0] = m->nx;
        b->layer[z][1] = m->ny;
        b->layer[z][2] = 0;
        b->layer[z][3] = 0;
    }
    /* A column joins the layer below its top, then every layer below that. */
    for (int y = 0; y < m->ny; ++y)
        for (int x = 0; x < m->nx; ++x) {
            int32_t top = b->col_top[(int64_t)y * m->nx + x];
            if (top == 0) continue;
            int32_t *r = b->layer[top - 1];
            if (x < r[0]) r[0] = x;
            if (y < r[1]) r[1] = y;
            if (x + 1 > r[2]) r[2] = x + 1;
            if (y + 1 > r[3]) r[3] = y + 1;
        }
    for (int z = m->nz - 2; z >= 0; --z) {
        int32_t *r = b->layer[z];
        const int32_t *up = b->layer[z + 1];
        if (up[0] < r[0]) r[0] = up[0];
        if (up[1] < r[1]) r[1] = up[1];
        if (up[2] > r[2]) r[2] = up[2];
        if (up[3] > r[3]) r[3] = up[3];
    }
}

void melt_bounds_init(snow_melt *m)
{
    /* za: the median column top, so that the box holds only what rises
     * above the general level (a lantern or a post above its snow field). */
    int64_t *hist = calloc((size_t)m->nz + 1, sizeof *hist);
    melt_bounds *b = &m->bounds;
    b->tnx = ((m->nx - 1) >> MELT_TILE_SHIFT) + 1;
    b->tny = ((m->ny - 1) >> MELT_TILE_SHIFT) + 1;
    int32_t *top = malloc((size_t)m->plane * sizeof *top);
    b->tile_top = malloc((size_t)b->tnx * b->tny * sizeof *b->tile_top);
    b->tile_stamp = calloc((size_t)b->tnx * b->tny, sizeof *b->tile_stamp);
    b->tile_list = malloc((size_t)b->tnx * b->tny * sizeof *b->tile_list);
    if (hist == NULL || top == NULL || b->tile_top == NULL || b->tile_stamp == NULL || b->tile_list == NULL) {
        /* No skipping: za above the grid, no tiles. */
        b->za = m->nz;
        for (int a = 0; a < 3; ++a) { b->lo[a] = 0; b->hi[a] = 0; }
        free(hist);
        free(top);
        free(b->tile_top);
        free(b->tile_stamp);
        free(b->tile_list);
        b->tile_top = NULL;
        b->tile_stamp = NULL;
        b->tile_list = NULL;
        return;
    }
    b->col_top = top;
    /* The bit grid and the blocks' counts (none without memory: the
     * traversal reads the bytes and steps through every voxel). */
    b->occ = calloc((size_t)(m->count >> 3) + 1, 1);
    b->bnx = ((m->nx - 1) >> MELT_BLOCK_SHIFT) + 1;
    b->bny = ((m->ny - 1) >> MELT_BLOCK_SHIFT) + 1;
    size_t blocks = (size_t)b->bnx * b->bny * (((m->nz - 1) >> MELT_BLOCK_SHIFT) + 1);
    b->block_solid = b->occ != NULL ? calloc(blocks, sizeof *b->block_solid) : NULL;
    if (b->occ != NULL)
        for (int64_t i = 0; i < m->count; ++i) {
            if (m->grid->material[i] == SNOW_AIR) continue;
            b->occ[i >> 3] |= (uint8_t)(1u << (i & 7));
            if (b->block_solid != NULL) b->block_solid[block_of(m, i)] += 1;
        }
    for (int64_t c = 0; c < m->plane; ++c) {
        top[c] = column_top(m, c);
        hist[top[c]] += 1;
    }
    for (int ty = 0; ty < b->tny; ++ty)
        for (int tx = 0; tx < b->tnx; ++tx) tile_update(m, tx, ty);
    b->layer = malloc((size_t)m->nz * sizeof *b->layer);
    layers_update(m);
    int64_t seen = 0;
    int za = 0;
    while (za < m->nz && (seen += hist[za]) * 2 < m->plane) ++za;
    b->za = za;
    int lo[3] = {m->nx, m->ny, m->nz}, hi[3] = {0, 0, 0};
    for (int64_t c = 0; c < m->plane; ++c) {
        if (top[c] <= za) continue;
        int x = (int)(c % m->nx), y = (int)(c / m->nx);
        if (x < lo[0]) lo[0] = x;
        if (y < lo[1]) lo[1] = y;
        if (x + 1 > hi[0]) hi[0] = x + 1;
        if (y + 1 > hi[1]) hi[1] = y + 1;
        if (top[c] > hi[2]) hi[2] = top[c];
    }
    lo[2] = za;
    for (int a = 0; a < 3; ++a) {
        b->lo[a] = lo[a];
        b->hi[a] = hi[a] > lo[a] ? hi[a] : lo[a];
    }
    free(hist);
}

void melt_bounds_free(melt_bounds *b)
{
    free(b->col_top);
    free(b->tile_top);
    free(b->tile_stamp);
    free(b->tile_list);
    free(b->occ);
    free(b->layer);
    free(b->block_solid);
}

/* Column tops and tile tops after the changes of the previous step (snow
 * only melts or falls, but a fall can raise a column's top). */
static void bounds_update(snow_melt *m)
{
    melt_bounds *b = &m->bounds;
    int64_t count = m->changed_count;
    /* What the rays' stale test looks up; cleared at the end of melt_rays_update. */
    for (int64_t i = 0; i < count; ++i)
        m->changed_bits[m->changed_list[i] >> 3] |= (uint8_t)(1u << (m->changed_list[i] & 7));
    if (b->tile_top == NULL) return;
    /* Bits and column tops first, then the walks down and the tiles. A column's top
     * rises only to a changed voxel that is now solid; after that, if the
     * voxel below the top is air (the top melted or fell), the new top is
     * found by walking down from there, a voxel or two, not down the whole
     * column from the grid's top (a cache miss per layer: 4 % of a 256^3 melt). */
    const uint8_t *mat = m->grid->material;
    for (int64_t i = 0; i < count; ++i) {
        int64_t idx = m->changed_list[i], c = idx % m->plane;
        int32_t z = (int32_t)(idx / m->plane);
        if (mat[idx] != SNOW_AIR && z + 1 > b->col_top[c]) b->col_top[c] = z + 1;
        if (b->occ == NULL) continue;
        uint8_t bit = (uint8_t)(1u << (idx & 7));
        int was = (b->occ[idx >> 3] & bit) != 0, now = mat[idx] != SNOW_AIR;
        if (now) b->occ[idx >> 3] |= bit;
        else b->occ[idx >> 3] &= (uint8_t)~bit;
        /* By the bit's change: a voxel listed twice counts once. */
        if (b->block_solid != NULL && was != now) b->block_solid[block_of(m, idx)] += now ? 1 : -1;
    }
    /* A tile is made again once, after all its changed columns are final. */
    const uint32_t now = (uint32_t)m->melt_step + 1;
    int32_t tiles = 0;
    for (int64_t i = 0; i < count; ++i) {
        int64_t c = m->changed_list[i] % m->plane;
        int32_t top = b->col_top[c];
        while (top > 0 && mat[(int64_t)(top - 1) * m->plane + c] == SNOW_AIR) --top;
        b->col_top[c] = top;
        int32_t tile = (int32_t)((c / m->nx) >> MELT_TILE_SHIFT) * b->tnx + (int32_t)((c % m->nx) >> MELT_TILE_SHIFT);
        if (b->tile_stamp[tile] == now) continue;
        b->tile_stamp[tile] = now;
        b->tile_list[tiles++] = tile;
    }
    for (int32_t k = 0; k < tiles; ++k) tile_update(m, b->tile_list[k] % b->tnx, b->tile_list[k] / b->tnx);
    if (count > 0) layers_update(m);
}

/* A rising ray in voxel (x, y) of a layer whose rectangle is r, stepping
 * step[0], step[1]: outside r on an axis it does not head back along, it
 * has nothing left to hit (melt_bounds.layer). One branch: the four sides
 * as bits. */
static inline int escaped(const int32_t r[4], const int step[3], int x, int y)
{
    return ((x < r[0]) & (step[0] <= 0)) | ((x >= r[2]) & (step[0] >= 0)) | ((y < r[1]) & (step[1] <= 0)) |
           ((y >= r[3]) & (step[1] >= 0));
}

/* Voxel idx is not air: from the bit grid (8 times smaller, so more of it
 * stays in cache) where there is one (known: `has_occ`, a constant). */
static inline int solid(const uint8_t *mat, const uint8_t *occ, int64_t idx, const int has_occ)
{
    return has_occ || occ != NULL ? occ[idx >> 3] >> (idx & 7) & 1 : mat[idx] != SNOW_AIR;
}

/* floor(x) for |x| < 2^31: a truncation and a correction, where the
 * baseline x86-64 floor() (no SSE4.1 round) is an 18-instruction sequence,
 * three to five times per ray. */
static inline int floor_int(double x)
{
    int i = (int)x;
    return i - (x < i);
}

/* Where the ray o + t dir (inv: 1 / dir, step: its signs) leaves the box
 * of voxels lo..hi (inclusive) it is in: returns t, and in v the voxel it
 * enters there: beyond the box on the axis it leaves by (x before y before
 * z on a tie), where it is then on the others, kept in the box (rounding). */
static inline double leave_box(const double o[3], const double dir[3], const double inv[3], const int step[3],
                               const int lo[3], const int hi[3], int v[3])
{
    double e[3];
    for (int a = 0; a < 3; ++a)
        e[a] = step[a] > 0 ? (hi[a] + 1 - o[a]) * inv[a] : step[a] < 0 ? (lo[a] - o[a]) * inv[a] : INFINITY;
    int axis = e[0] <= e[1] ? (e[0] <= e[2] ? 0 : 2) : (e[1] <= e[2] ? 1 : 2);
    double t = e[axis];
    for (int a = 0; a < 3; ++a) {
        if (a == axis) {
            v[a] = step[a] > 0 ? hi[a] + 1 : lo[a] - 1;
            continue;
        }
        int n = floor_int(o[a] + t * dir[a]);
        v[a] = n < lo[a] ? lo[a] : n > hi[a] ? hi[a] : n;
    }
    return t;
}

/* melt_trace's body; `up` (a constant where it is called): the ray rises
 * and the bounds have every shortcut, so the compiler drops the tests that
 * are then settled (fewer instructions and registers in the loop, the same
 * steps and bits). */
SNOW_ALWAYS_INLINE int64_t trace(const uint8_t *mat, int nx, int ny, int nz, const melt_bounds *b, const double o[3],
                                 const double dir[3], double *dist, const int up, const int64_t from)
{
    /* One division per axis; the crossings multiply by its inverse. */
    double inv[3];
    for (int a = 0; a < 3; ++a) inv[a] = dir[a] != 0 ? 1.0 / dir[a] : INFINITY;
    double box_out = box_exit(o, dir, inv, b->lo, b->hi);
    int v[3], step[3];
    double t_max[3], t_delta[3];
    for (int a = 0; a < 3; ++a) {
        /* Arithmetic on the sign, not a branch: it is random from ray to ray. */
        v[a] = floor_int(o[a]);
        const int pos = dir[a] > 0;
        step[a] = pos - (dir[a] < 0);
        t_delta[a] = fabs(inv[a]);
        t_max[a] = dir[a] != 0 ? (v[a] + pos - o[a]) * inv[a] : INFINITY;
    }
    /* The same steps as a loop over axis indices, in scalars: the compiler
     * keeps them in registers (about 1.5x faster, the same bits). */
    const int64_t sx = step[0], sy = (int64_t)step[1] * nx, sz = (int64_t)step[2] * nx * ny;
    int x = v[0], y = v[1], z = v[2];
    double tx = t_max[0], ty = t_max[1], tz = t_max[2];
    const double dx = t_delta[0], dy = t_delta[1], dz = t_delta[2];
    int64_t idx = ((int64_t)z * ny + y) * nx + x;
    /* A rising ray escapes once above za and out of the box: t >= t_escape there. */
    const double t_escape = up || step[2] >= 0 ? box_out : INFINITY;
    const int za = b->za;
    /* A rising ray at or above a tile's top stays above everything in it; a
     * falling one that is still at or above it where it leaves the tile's
     * columns (its lowest point there) meets nothing in it either. */
    const int32_t *tiles = up || step[2] > 0 || (step[2] < 0 && (step[0] != 0 || step[1] != 0)) ? b->tile_top : NULL;
    int no_jump = -1; /* the tile a falling ray dips into */
    const uint16_t *blocks = b->block_solid;
    const int bnx = b->bnx, bny = b->bny;
    const int tnx = b->tnx;
    const uint8_t *occ = b->occ;
    /* Tested where a rising ray enters a layer (a z step or a jump): one
     * that leaves the rectangle sideways is caught at its next. */
    const int32_t(*layer)[4] = up || step[2] >= 0 ? (const int32_t(*)[4])b->layer : NULL;
    enum { TS = MELT_TILE_SHIFT, TILE = 1 << MELT_TILE_SHIFT, BS = MELT_BLOCK_SHIFT, BLOCK = 1 << MELT_BLOCK_SHIFT };
    enum { FAR = 1 << 28 }; /* a box side no ray reaches: a tile's columns have no top or bottom */
    double t = 0.0;
    if (from >= 0) {
        /* Resumed in voxel `from` on the ray (air): where a jump would have
         * left it, its crossings computed, t its entry. */
        x = (int)(from % nx);
        y = (int)(from / nx % ny);
        z = (int)(from / ((int64_t)nx * ny));
        idx = from;
        const int at[3] = {x, y, z};
        double c[3];
        for (int a = 0; a < 3; ++a) {
            c[a] = step[a] ? (at[a] + (step[a] > 0) - o[a]) * inv[a] : INFINITY;
            const double in = step[a] ? (at[a] + (step[a] < 0) - o[a]) * inv[a] : 0.0;
            if (in > t) t = in;
        }
        tx = c[0];
        ty = c[1];
        tz = c[2];
    }
    for (;;) {
        /* Jumps through empty space: over a tile's columns (below the ray),
         * or across an empty block; v: the voxel the ray enters then. */
        int v[3], jump = 0;
        double te = 0.0;
        const int tile = (y >> TS) * tnx + (x >> TS);
        if ((up || tiles != NULL) && z >= tiles[tile] && (up || tile != no_jump)) {
            /* The tile's columns from z up (rising) or down (falling). */
            const int rising = up || step[2] > 0;
            const int lo[3] = {x >> TS << TS, y >> TS << TS, rising ? z : -FAR},
                      hi[3] = {lo[0] + TILE - 1, lo[1] + TILE - 1, rising ? FAR : z};
            te = leave_box(o, dir, inv, step, lo, hi, v);
            jump = rising || v[2] >= tiles[tile];
            if (!jump) no_jump = tile; /* a falling ray that dips below the top in this tile steps through it */
            /* Straight up (no side to leave by), or above the grid when it leaves: the dome. */
            if (jump && v[2] >= nz) {
                double top = (nz - o[2]) * inv[2];
                *dist = te < top ? te : top;
                return MELT_RAY_SKY;
            }
        }
        if (!jump && (up || blocks != NULL) && blocks[((z >> BS) * bny + (y >> BS)) * bnx + (x >> BS)] == 0) {
            const int lo[3] = {x >> BS << BS, y >> BS << BS, z >> BS << BS},
                      hi[3] = {lo[0] + BLOCK - 1, lo[1] + BLOCK - 1, lo[2] + BLOCK - 1};
            te = leave_box(o, dir, inv, step, lo, hi, v);
            jump = 1;
            if ((unsigned)v[2] >= (unsigned)nz) {
                *dist = te;
                return !up && v[2] < 0 ? MELT_RAY_BOTTOM : MELT_RAY_SKY;
            }
        }
        if (jump) {
            t = te;
            x = v[0];
            y = v[1];
            z = v[2];
            if ((unsigned)x >= (unsigned)nx || (unsigned)y >= (unsigned)ny || (z >= za && t >= t_escape) ||
                ((up || layer != NULL) && escaped(layer[z], step, x, y)))
                break;
            /* The crossings from here, computed (not summed). */
            tx = step[0] ? (x + (step[0] > 0) - o[0]) * inv[0] : INFINITY;
            ty = step[1] ? (y + (step[1] > 0) - o[1]) * inv[1] : INFINITY;
            tz = step[2] ? (z + (step[2] > 0) - o[2]) * inv[2] : INFINITY;
            idx = ((int64_t)z * ny + y) * nx + x;
            /* At or above the next tile's top it is air too: jump again without the load. */
            if (((!up && tiles == NULL) || z < tiles[(y >> TS) * tnx + (x >> TS)]) && solid(mat, occ, idx, up)) {
                *dist = t;
                return idx;
            }
            continue;
        }
        if (tx < ty && tx < tz) {
            t = tx;
            x += step[0];
            tx += dx;
            if ((unsigned)x >= (unsigned)nx || (z >= za && t >= t_escape)) break;
            idx += sx;
        } else if (!(tx < ty) && ty < tz) {
            t = ty;
            y += step[1];
            ty += dy;
            if ((unsigned)y >= (unsigned)ny || (z >= za && t >= t_escape)) break;
            idx += sy;
        } else {
            t = tz;
            z += step[2];
            tz += dz;
            if ((unsigned)z >= (unsigned)nz) {
                *dist = t;
                return !up && z < 0 ? MELT_RAY_BOTTOM : MELT_RAY_SKY;
            }
            if ((z >= za && t >= t_escape) || ((up || layer != NULL) && escaped(layer[z], step, x, y))) break;
            idx += sz;
        }
        if (solid(mat, occ, idx, up)) {
            *dist = t;
            return idx;
        }
    }
    /* Left through a side, or escaped: the dome. */
    *dist = t;
    return MELT_RAY_SKY;
}

/* trace's `up`: the ray rises and the bounds have every shortcut. */
static inline int rising_with_bounds(const melt_bounds *b, const double dir[3])
{
    return dir[2] > 0 && b->tile_top != NULL && b->layer != NULL && b->occ != NULL && b->block_solid != NULL;
}

int64_t melt_trace_from(const uint8_t *mat, int nx, int ny, int nz, const melt_bounds *b, const double o[3],
                        const double dir[3], int64_t from, double *dist)
{
    if (rising_with_bounds(b, dir)) return trace(mat, nx, ny, nz, b, o, dir, dist, 1, from);
    return trace(mat, nx, ny, nz, b, o, dir, dist, 0, from);
}

/* Its own instance with `from` a constant: the resume's setup drops out of
 * the cast from the origin (one instance for both: 1.4 % more instructions
 * in a 64^3 melt). */
int64_t melt_trace(const uint8_t *mat, int nx, int ny, int nz, const melt_bounds *b, const double o[3],
                   const double dir[3], double *dist)
{
    if (rising_with_bounds(b, dir)) return trace(mat, nx, ny, nz, b, o, dir, dist, 1, -1);
    return trace(mat, nx, ny, nz, b, o, dir, dist, 0, -1);
}

/* Does the ray o + t dir, t >= 0, meet the box [lo, hi) (voxel units)? */
static int ray_meets_box(const double o[3], const double dir[3], const int box[6])
{
    double t0 = 0.0, t1 = INFINITY;
    for (int a = 0; a < 3; ++a) {
        double lo = box[a], hi = box[a + 3] + 1.0;
        if (dir[a] == 0) {
            if (o[a] < lo || o[a] > hi) return 0;
            continue;
        }
        double ta = (lo - o[a]) / dir[a], tb = (hi - o[a]) / dir[a];
        if (ta > tb) { double s = ta; ta = tb; tb = s; }
        if (ta > t0) t0 = ta;
        if (tb < t1) t1 = tb;
        if (t0 > t1) return 0;
    }
    return 1;
}

/* *p grown from `used` to `bytes`, on storage aligned to the cache line
 * (realloc keeps 16 bytes: a slot and its 128 hits would span a line more
 * than they fill); 0 and *p kept if out of memory. */
static int grow_aligned(void **p, size_t used, size_t bytes)
{
    void *q = NULL;
    if (posix_memalign(&q, 64, bytes) != 0) return 0;
    if (used > 0) memcpy(q, *p, used);
    free(*p);
    *p = q;
    return 1;
}

static snow_status grow_slots(snow_melt *m, int32_t need)
{
    if (need <= m->slot_cap) return SNOW_OK;
    int32_t cap = m->slot_cap ? m->slot_cap : 1024;
    while (cap < need) cap *= 2;
    const size_t had = (size_t)m->slot_cap, rays = (size_t)m->samples;
    int ok = grow_aligned((void **)&m->slots, had * sizeof *m->slots, (size_t)cap * sizeof *m->slots);
    ok = ok && grow_aligned((void **)&m->ray_hit, had * rays * sizeof *m->ray_hit, cap * rays * sizeof *m->ray_hit);
    ok = ok && grow_aligned((void **)&m->ray_dist, had * rays * sizeof *m->ray_dist, cap * rays * sizeof *m->ray_dist);
    int32_t *f = ok ? realloc(m->free_slots, (size_t)cap * sizeof *f) : NULL;
    if (f) m->free_slots = f;
    SNOW_RETURN_IF(!f, SNOW_ERR_NOMEM, "melt: out of memory for %d ray cache slots", cap);
    m->slot_cap = cap;
    return SNOW_OK;
}

void melt_free_slot(snow_melt *m, int64_t idx)
{
    int32_t s = m->slot_of[idx];
    if (s < 0) return;
    m->slots[s].idx = -1;
    m->free_slots[m->free_count++] = s;
    m->slot_of[idx] = -1;
}

static snow_status take_slot(snow_melt *m, int64_t idx, int32_t *out)
{
    int32_t s;
    if (m->free_count > 0) {
        s = m->free_slots[--m->free_count];
    } else {
        SNOW_FORWARD(grow_slots(m, m->slot_count + 1));
        s = m->slot_count++;
    }
    m->slots[s].idx = idx;
    m->slots[s].normal_ok = 0; /* no normal (nor turn) yet: compute them and cast everything */
    m->slots[s].rays_ok = 0;
    m->slots[s].face = 0;
    m->slots[s].n_slabs = MELT_SLABS_UNKNOWN;
    m->slot_of[idx] = s;
    *out = s;
    return SNOW_OK;
}

snow_status melt_rays_init(snow_melt *m)
{
    m->samples = m->def.fresh_rays ? (m->def.sky_rays > m->def.object_rays ? m->def.sky_rays : m->def.object_rays)
                                   : 2 * m->def.samples;
    if (!m->def.fresh_rays) {
        /* z at the midpoints of samples strata of [-1, 1], azimuths on the golden-angle spiral. */
        m->dirs = malloc((size_t)m->samples * 3 * sizeof *m->dirs);
        SNOW_RETURN_IF(m->dirs == NULL, SNOW_ERR_NOMEM, "melt: out of memory for the ray directions");
        const double golden = PI * (3.0 - sqrt(5.0));
        for (int j = 0; j < m->samples; ++j) {
            double z = -1.0 + (2.0 * j + 1.0) / m->samples, r = sqrt(1.0 - z * z);
            m->dirs[3 * j] = r * cos(golden * j);
            m->dirs[3 * j + 1] = r * sin(golden * j);
            m->dirs[3 * j + 2] = z;
        }
    }
    m->slot_of = malloc((size_t)m->count * sizeof *m->slot_of);
    SNOW_RETURN_IF(m->slot_of == NULL, SNOW_ERR_NOMEM, "melt: out of memory for the ray cache index");
    for (int64_t i = 0; i < m->count; ++i) m->slot_of[i] = -1;
    m->bx = ((m->nx - 1) >> MELT_BRICK_SHIFT) + 1;
    m->by = ((m->ny - 1) >> MELT_BRICK_SHIFT) + 1;
    m->bz = ((m->nz - 1) >> MELT_BRICK_SHIFT) + 1;
    m->brick_changed = calloc((size_t)m->bx * m->by * m->bz, sizeof *m->brick_changed);
    m->slab_changed = calloc((size_t)(m->count >> MELT_SLAB_SHIFT) + 1, sizeof *m->slab_changed);
    /* One bit per voxel (8x smaller than the stamps, so the stale test of every cached hit stays in cache). */
    m->changed_bits = calloc((size_t)(m->count >> 3) + 1, 1);
    SNOW_RETURN_IF(m->brick_changed == NULL || m->slab_changed == NULL || m->changed_bits == NULL, SNOW_ERR_NOMEM,
                   "melt: out of memory for the ray and normal caches");
    return SNOW_OK;
}

/* Gives the slot of voxel idx back if it has one and is no longer surface snow. */
static void release_if_buried(snow_melt *m, int64_t idx)
{
    if (m->slot_of[idx] < 0) return;
    const uint8_t *mat = m->grid->material;
    if (mat[idx] == SNOW_SNOW) {
        int x = (int)(idx % m->nx), y = (int)(idx / m->nx % m->ny), z = (int)(idx / m->plane);
        for (int k = 0; k < 6; ++k)
            if (neighbour(m, mat, idx, x, y, z, k) == SNOW_AIR) return;
    }
    melt_free_slot(m, idx);
}

/* The air faces (bit k: neighbour k, as neighbour() sees it) of the snow
 * voxels of one run, into air[0 .. x1 - x0): whole rows at a time (the
 * compiler vectorises them); along x only the run's two ends can meet air. */
static void run_air_faces(const snow_melt *m, const uint8_t *mat, const melt_run *run, uint8_t *air)
{
    int y = run->y, z = run->z, n = run->x1 - run->x0;
    if (n <= 0) return;
    const uint8_t *row = mat + ((int64_t)z * m->ny + y) * m->nx + run->x0;
    /* Mirrored at the sides and the bottom: the row itself, snow. */
    const uint8_t *ym = y > 0 ? row - m->nx : row, *yp = y < m->ny - 1 ? row + m->nx : row;
    const uint8_t *zm = z > 0 ? row - m->plane : row, *zp = z < m->nz - 1 ? row + m->plane : row;
    const uint8_t top = z == m->nz - 1 ? 1u << 5 : 0; /* air above the top */
    for (int i = 0; i < n; ++i)
        air[i] = (uint8_t)((ym[i] == SNOW_AIR) << 2 | (yp[i] == SNOW_AIR) << 3 | (zm[i] == SNOW_AIR) << 4 |
                           (zp[i] == SNOW_AIR) << 5 | top);
    if (run->x0 > 0 && row[-1] == SNOW_AIR) air[0] |= 1u << 0;
    if (run->x1 < m->nx && row[n] == SNOW_AIR) air[n - 1] |= 1u << 1;
}

/* Collects the surface voxels of the current snow and gives each a slot. */
static snow_status find_surface(snow_melt *m, float *min_t)
{
    const uint8_t *mat = m->grid->material;
    const float *temp = m->grid->temperature;
    m->surf_count = 0;
    *min_t = INFINITY;
    /* The air faces of every snow voxel, in packed order, and the surface
     * list, on all threads (the neighbour loads are the cost). */
    if (m->snow_count > m->scan_cap) {
        uint8_t *p = realloc(m->scan_mask, (size_t)m->snow_count);
        SNOW_RETURN_IF(p == NULL, SNOW_ERR_NOMEM, "melt: out of memory for %lld snow voxels",
                       (long long)m->snow_count);
        m->scan_mask = p;
        m->scan_cap = m->snow_count;
    }
    uint8_t *air = m->scan_mask;
    const int parallel = m->snow_count > 4096;
    /* Blocks of runs: their surface voxels counted, then listed from where
     * the counts before them end, on all threads. */
    enum { SCAN_BLOCK = 64 };
    const int64_t blocks = (m->run_count + SCAN_BLOCK - 1) / SCAN_BLOCK;
    if (blocks + 1 > m->scan_first_cap) {
        int64_t *p = realloc(m->scan_first, (size_t)(blocks + 1) * sizeof *p);
        if (p) m->scan_first = p;
        int64_t *q = realloc(m->scan_new, (size_t)(blocks + 1) * sizeof *q);
        if (q) m->scan_new = q;
        SNOW_RETURN_IF(p == NULL || q == NULL, SNOW_ERR_NOMEM, "melt: out of memory for %lld snow runs",
                       (long long)m->run_count);
        m->scan_first_cap = blocks + 1;
    }
    int64_t *first = m->scan_first, *new_count = m->scan_new;
#pragma omp parallel for schedule(dynamic, 1) if (parallel)
    for (int64_t blk = 0; blk < blocks; ++blk) {
        const int64_t r1 = blk + 1 < blocks ? (blk + 1) * SCAN_BLOCK : m->run_count;
        int64_t n = 0;
        for (int64_t r = blk * SCAN_BLOCK; r < r1; ++r) {
            const melt_run *run = &m->runs[r];
            uint8_t *run_air = air + run->start;
            run_air_faces(m, mat, run, run_air);
            for (int i = 0; i < run->x1 - run->x0; ++i) n += run_air[i] != 0;
        }
        first[blk + 1] = n;
    }
    first[0] = 0;
    for (int64_t blk = 0; blk < blocks; ++blk) first[blk + 1] += first[blk];
    const int64_t total = first[blocks];
    if (total > m->surf_cap) {
        int64_t cap = m->surf_cap ? m->surf_cap : 4096;
        while (cap < total) cap *= 2;
        melt_surface *s = realloc(m->surf, (size_t)cap * sizeof *s);
        if (s) m->surf = s;
        melt_span *sp = realloc(m->spans, (size_t)cap * sizeof *sp);
        if (sp) m->spans = sp;
        SNOW_RETURN_IF(s == NULL || sp == NULL, SNOW_ERR_NOMEM, "melt: out of memory for %lld surface voxels",
                       (long long)cap);
        m->surf_cap = cap;
    }
    float coldest = INFINITY;
#pragma omp parallel for schedule(dynamic, 1) reduction(min : coldest) if (parallel)
    for (int64_t blk = 0; blk < blocks; ++blk) {
        const int64_t r1 = blk + 1 < blocks ? (blk + 1) * SCAN_BLOCK : m->run_count;
        melt_surface *sv = m->surf + first[blk];
        int64_t n_new = 0;
        for (int64_t r = blk * SCAN_BLOCK; r < r1; ++r) {
            const melt_run *run = &m->runs[r];
            const uint8_t *run_air = air + run->start;
            m->run_surf[r] = sv - m->surf;
            melt_span *span = NULL; /* the run's span of consecutive surface voxels being listed */
            for (int x = run->x0; x < run->x1; ++x) {
                /* Most snow is buried: eight masks at a time while they are all zero. */
                uint64_t eight;
                if (x + 8 <= run->x1 && (memcpy(&eight, run_air + (x - run->x0), 8), eight == 0)) {
                    x += 7;
                    continue;
                }
                uint8_t mask = run_air[x - run->x0];
                if (mask == 0) continue;
                int64_t idx = ((int64_t)run->z * m->ny + run->y) * m->nx + x;
                int n_air = 0;
                for (int k = 0; k < 6; ++k) n_air += mask >> k & 1;
                sv->idx = idx;
                sv->x = x;
                sv->y = run->y;
                sv->z = run->z;
                sv->pos = run->start + (x - run->x0);
                sv->air_mask = mask;
                sv->n_air = (uint8_t)n_air;
                sv->slot = m->slot_of[idx]; /* -1: a new surface voxel, given a slot below */
                n_new += sv->slot < 0;
                if (temp[idx] < coldest) coldest = temp[idx];
                if (span != NULL && idx == span->idx + span->n) {
                    span->n += 1;
                } else {
                    span = &m->spans[sv - m->surf];
                    span->idx = idx;
                    span->first = sv - m->surf;
                    span->n = 1;
                }
                ++sv;
            }
        }
        new_count[blk] = n_new;
    }
    m->surf_count = total;
    m->run_surf[m->run_count] = total;
    *min_t = coldest;
    /* Room for every new voxel at once (one copy of the cache at most). */
    int64_t fresh = 0;
    for (int64_t blk = 0; blk < blocks; ++blk) fresh += new_count[blk];
    if (fresh > m->free_count) /* at most the grid's voxels, 2^30 (melt.c) */
        SNOW_FORWARD(grow_slots(m, (int32_t)(m->slot_count + fresh - m->free_count)));
    /* In surface order, so that the slots are numbered alike for any
     * thread count; only the blocks with new voxels, up to their last. */
    for (int64_t blk = 0; blk < blocks; ++blk)
        for (int64_t i = first[blk], left = new_count[blk]; left > 0; ++i)
            if (m->surf[i].slot < 0) {
                SNOW_FORWARD(take_slot(m, m->surf[i].idx, &m->surf[i].slot));
                --left;
            }
    /* Slots of voxels that are no longer on the surface go back. Every slot
     * held a surface voxel after the last call; only a voxel that changed,
     * or one beside it, can have left the surface since. */
    if (m->def.full_work) {
        for (int32_t s = 0; s < m->slot_count; ++s)
            if (m->slots[s].idx >= 0) release_if_buried(m, m->slots[s].idx);
        return SNOW_OK;
    }
    const int64_t offset[6] = {-1, 1, -(int64_t)m->nx, m->nx, -m->plane, m->plane};
    for (int64_t i = 0; i < m->changed_count; ++i) {
        int64_t idx = m->changed_list[i];
        int x = (int)(idx % m->nx), y = (int)(idx / m->nx % m->ny), z = (int)(idx / m->plane);
        const int inside[6] = {x > 0, x < m->nx - 1, y > 0, y < m->ny - 1, z > 0, z < m->nz - 1};
        release_if_buried(m, idx);
        for (int k = 0; k < 6; ++k)
            if (inside[k]) release_if_buried(m, idx + offset[k]);
    }
    return SNOW_OK;
}

/* The cached rays' divisors: the thesis's n and m fresh rays, or samples
 * (half the sphere's directions: the hemisphere's share). */
static double sky_divisor(const snow_melt *m) { return m->def.fresh_rays ? m->def.sky_rays : m->def.samples; }
static double object_divisor(const snow_melt *m) { return m->def.fresh_rays ? m->def.object_rays : m->def.samples; }

/* The sums of eq. 8 and 9 over a voxel's rays, one ray at a time (a
 * refresh adds each ray as it passes it, ray_sums where nothing else does):
 * sky, cos(theta) of those that reach the dome; obj (when wanted), weight * U
 * of those that hit an object or the ground warmer than `above`, weight =
 * c / (c + l^2) cos(theta), and the coldest such U; voxels, how many hit a
 * voxel (rays that can go stale). */
typedef struct ray_acc {
    double sky, obj, above;
    float coldest;
    int32_t voxels;
    int want_sky, want_obj, n_sky, n_obj;
} ray_acc;

static ray_acc acc_init(const snow_melt *m, int want_sky, int want_obj, double above)
{
    const int fresh = m->def.fresh_rays;
    ray_acc a = {0.0, 0.0, above, INFINITY, 0, want_sky, want_obj, fresh ? m->def.sky_rays : m->samples,
                 fresh ? m->def.object_rays : m->samples};
    return a;
}

/* Adds ray j (hit h, its length slot *dist: read only for an object hit, cosine ct to the normal). */
static inline void acc_ray(const snow_melt *m, ray_acc *a, int j, int32_t h, const float *dist, double ct)
{
    if (h == MELT_RAY_SKY) {
        if (a->want_sky && j < a->n_sky && ct > 0) a->sky += ct;
        return;
    }
    if (h < 0) return;
    ++a->voxels;
    const float *temp = m->grid->temperature;
    if (!a->want_obj || j >= a->n_obj || h & MELT_HIT_SNOW || !(temp[h] > a->above) || ct <= 0) return;
    const double l = *dist;
    a->obj += m->def.c / (m->def.c + l * l) * ct * temp[h];
    if (temp[h] < a->coldest) a->coldest = temp[h];
}

static ray_acc ray_sums(const snow_melt *m, const ray_frame *f, const melt_slot *slot, const int32_t *hit,
                        const float *dist, double above, int want_sky, int want_obj)
{
    ray_acc a = acc_init(m, want_sky, want_obj, above);
    double dir[3];
    for (int j = slot->lo; j <= slot->hi; ++j) {
        int32_t h = hit[j];
        /* The cosine only where it counts. */
        if (h == MELT_RAY_SKY ? !want_sky || j >= a.n_sky : h < 0 || !want_obj || j >= a.n_obj || h & MELT_HIT_SNOW) {
            a.voxels += h >= 0;
            continue;
        }
        double ct = m->def.fresh_rays ? frame_direction(f, j, dir) : frame_cos(f, j);
        acc_ray(m, &a, j, h, dist + j, ct);
    }
    return a;
}

/* A traversal's result h (length l) into a cached ray's hit and distance
 * slots. A hit on snow is kept with MELT_HIT_SNOW set (it never has an
 * object weight, and stays snow while cached: a change recasts it), so
 * that the sums need neither the hit voxel's material (a cache miss per
 * hit on every refresh) nor its length: the length slot is written and
 * read for object and ground hits only, and the refreshes touch half the
 * cache lines. */
static void store_hit(const snow_melt *m, int64_t h, double l, int32_t *hit, float *dist)
{
    *hit = (int32_t)h;
    if (h < 0) return;
    if (m->grid->material[h] == SNOW_SNOW) *hit |= MELT_HIT_SNOW;
    else *dist = (float)l;
}

/* Traces one cached ray from its origin. */
static void cast(const snow_melt *m, const double o[3], const double dir[3], int32_t *hit, float *dist)
{
    double l;
    int64_t h = melt_trace(m->grid->material, m->nx, m->ny, m->nz, &m->bounds, o, dir, &l);
    store_hit(m, h, l, hit, dist);
}

/* The voxel of cached hit h >= 0 (without its snow mark). */
static inline int32_t hit_voxel(int32_t h) { return h & ~MELT_HIT_SNOW; }

/* Casts again a ray whose cached hit changed in a step where nothing
 * became solid (no clump landed: filled_any is 0), so the hit voxel melted
 * or its clump fell away and is air now, as is all the ray passed: it goes
 * on from that voxel instead of from the origin. */
static void cast_on(const snow_melt *m, const double o[3], const double dir[3], int32_t *hit, float *dist)
{
    double l;
    int64_t h = melt_trace_from(m->grid->material, m->nx, m->ny, m->nz, &m->bounds, o, dir, hit_voxel(*hit), &l);
    store_hit(m, h, l, hit, dist);
}

/* Did the previous step change the voxel of cached hit h >= 0? */
static inline int voxel_changed(const uint8_t *changed, int32_t h)
{
    const int32_t v = hit_voxel(h);
    return changed[v >> 3] >> (v & 7) & 1;
}

/* None of the slabs the slot's voxel hits lie in changed in the previous
 * step (so none of its rays is stale), by its list of them. */
static int slabs_unchanged(const snow_melt *m, const melt_slot *slot)
{
    if (slot->n_slabs > MELT_SLABS) return 0; /* unknown, or too many */
    const uint32_t now = (uint32_t)m->melt_step;
    for (int k = 0; k < slot->n_slabs; ++k)
        if (m->slab_changed[slot->slabs[k]] == now) return 0;
    return 1;
}

/* Adds voxel hit h's slab to the slot's list (a slab listed once). */
static void list_slab(melt_slot *slot, int32_t h)
{
    const int32_t s = hit_voxel(h) >> MELT_SLAB_SHIFT;
    if (slot->n_slabs == MELT_SLABS_MANY) return;
    for (int k = 0; k < slot->n_slabs; ++k)
        if (slot->slabs[k] == s) return;
    if (slot->n_slabs == MELT_SLABS) slot->n_slabs = MELT_SLABS_MANY;
    else slot->slabs[slot->n_slabs++] = s;
}

/* The cached rays [lo, hi] that can lie in the hemisphere of n: their
 * heights z_j = -1 + (2j + 1) / samples rise with j, and a circle of
 * latitude z meets the open hemisphere of n only where z > -r (n up) or
 * z < r (n down), r = |n_xy|; two strata of margin keep the rounding of the
 * cosines out of it. The others have cos theta <= 0 and never count, so
 * they need not be stored, read or written: on a gentle slope that is a
 * third of a voxel's cache lines. Fresh rays are not ordered so: all. */
void melt_ray_range(int s, int fresh, const double n[3], int *lo, int *hi)
{
    int a = 0, b = s - 1;
    if (!fresh) {
        const double r = sqrt(n[0] * n[0] + n[1] * n[1]);
        if (n[2] >= 0) a = (int)floor((s * (1.0 - r) - 1.0) / 2.0) - 2;
        else b = (int)ceil((s * (1.0 + r) - 1.0) / 2.0) + 2;
    }
    *lo = a < 0 ? 0 : a;
    *hi = b > s - 1 ? s - 1 : b;
}

/* Brings the cached rays of one surface voxel up to date with the current
 * geometry and its normal n (`turned`: n changed since the last step), and
 * its sky and object sums with them; returns the number of rays traced. */
static int64_t refresh_slot(snow_melt *m, const melt_surface *sv, melt_slot *slot, const double n[3], int turned,
                            int need_objects)
{
    int count = m->samples;
    int32_t *hit = m->ray_hit + (size_t)sv->slot * count;
    float *dist = m->ray_dist + (size_t)sv->slot * count;
    /* A new origin (another face) or nothing cached: everything in the hemisphere. */
    int face = origin_face(sv->air_mask, n);
    int all = m->def.fresh_rays || m->def.full_work || !slot->rays_ok || slot->face != face;
    /* Only a ray that hit a voxel can go stale, and only if that voxel's slab changed. */
    if (!all && !turned && !m->filled_any &&
        (m->changed_count == 0 || slot->voxel_hits == 0 || slabs_unchanged(m, slot)))
        return 0;
    double o[3];
    face_origin(sv, face, o);
    ray_frame f;
    frame_init(&f, m, slot, sv->idx, n);
    const uint8_t *changed = m->changed_bits; /* what the previous step changed */
    const int fresh = m->def.fresh_rays, filled = m->filled_any;
    int64_t traced = 0;
    /* The rays stored for n (it changes only when n turns): one that joins
     * them is not traced yet. */
    int lo, hi;
    melt_ray_range(m->samples, m->def.fresh_rays, n, &lo, &hi);
    if (!all && turned) {
        for (int j = lo; j < slot->lo && j <= hi; ++j) hit[j] = RAY_NONE;
        for (int j = slot->hi + 1 > lo ? slot->hi + 1 : lo; j <= hi; ++j) hit[j] = RAY_NONE;
    }
    slot->lo = (uint16_t)lo;
    slot->hi = (uint16_t)hi;
    if (!all && !turned && !filled) {
        /* The common case, in a loop of its own: only the rays whose hit
         * voxel the previous step changed are cast again. The slabs of the
         * hits are listed on the way, if they are not (they hold while no
         * ray is cast again). */
        const int listing = slot->n_slabs == MELT_SLABS_UNKNOWN;
        if (listing) slot->n_slabs = 0;
        for (int j = lo; j <= hi; ++j) {
            int32_t h = hit[j];
            if (h >= 0 && listing) list_slab(slot, h);
            if (h < 0 || !voxel_changed(changed, h)) continue;
            double ct = frame_cos(&f, j), dir[3];
            if (ct <= 0) {
                hit[j] = RAY_NONE;
                continue;
            }
            frame_turn(&f, j, dir);
            cast_on(m, o, dir, hit + j, dist + j);
            ++traced;
        }
    }
    /* Otherwise every ray is visited: each is added to the sums as it is
     * passed (its cosine is needed for both). */
    ray_acc acc = acc_init(m, 1, need_objects, -INFINITY);
    for (int j = lo; j <= hi && (all || turned || filled); ++j) {
        int32_t h = hit[j];
        int stale = all || (h >= 0 && voxel_changed(changed, h));
        double dir[3];
        double ct = fresh ? frame_direction(&f, j, dir) : frame_cos(&f, j);
        /* Untraced directions come into the hemisphere only when n turns. */
        if (stale || (h == RAY_NONE ? turned : filled)) {
            /* Outside the hemisphere (half of a new voxel's directions): not
             * traced now, traced if n turns toward it. */
            const int outside = ct <= 0 && (stale || h == RAY_NONE);
            if (!fresh && !outside) frame_turn(&f, j, dir);
            if (outside) {
                hit[j] = RAY_NONE;
            } else if (stale || h == RAY_NONE || ray_meets_box(o, dir, m->filled_box)) {
                if (ct <= 0) {
                    hit[j] = RAY_NONE;
                } else {
                    if (stale && !all && !filled) cast_on(m, o, dir, hit + j, dist + j);
                    else cast(m, o, dir, hit + j, dist + j);
                    ++traced;
                }
            }
        }
        acc_ray(m, &acc, j, hit[j], dist + j, ct);
    }
    if (traced > 0 || all) slot->n_slabs = MELT_SLABS_UNKNOWN; /* the hits changed */
    if (traced == 0 && !all && !turned) return 0; /* the sums still hold */
    if (!(all || turned || filled)) acc = ray_sums(m, &f, slot, hit, dist, -INFINITY, 1, need_objects);
    /* Objects keep their temperatures, so their sum holds until a ray
     * changes; without object rays this step none (obj_min -inf: summed
     * when used). */
    slot->obj_sum = need_objects ? acc.obj : 0.0;
    slot->obj_min = need_objects ? acc.coldest : -INFINITY;
    slot->voxel_hits = acc.voxels;
    slot->sky = acc.sky / sky_divisor(m);
    slot->rays_ok = 1;
    slot->face = (uint8_t)face;
    return traced;
}

/* Stamps the bricks and slabs holding a voxel the previous step changed. */
static void mark_changed_bricks(snow_melt *m)
{
    uint32_t now = (uint32_t)m->melt_step;
    for (int64_t i = 0; i < m->changed_count; ++i) {
        int64_t idx = m->changed_list[i];
        int x = (int)(idx % m->nx), y = (int)(idx / m->nx % m->ny), z = (int)(idx / m->plane);
        int64_t b = ((int64_t)(z >> MELT_BRICK_SHIFT) * m->by + (y >> MELT_BRICK_SHIFT)) * m->bx + (x >> MELT_BRICK_SHIFT);
        m->brick_changed[b] = now;
        m->slab_changed[idx >> MELT_SLAB_SHIFT] = now;
    }
}

/* Did a voxel in the normal's window of (x, y, z) change in the previous step? */
static int window_changed(const snow_melt *m, int x, int y, int z)
{
    enum { R = MELT_NORMAL_RADIUS, S = MELT_BRICK_SHIFT };
    uint32_t now = (uint32_t)m->melt_step;
    int lo[3] = {x - R, y - R, z - R}, hi[3] = {x + R, y + R, z + R};
    const int n[3] = {m->nx, m->ny, m->nz};
    for (int a = 0; a < 3; ++a) {
        lo[a] = lo[a] < 0 ? 0 : lo[a];
        hi[a] = hi[a] > n[a] - 1 ? n[a] - 1 : hi[a];
    }
    for (int bz = lo[2] >> S; bz <= hi[2] >> S; ++bz)
        for (int by = lo[1] >> S; by <= hi[1] >> S; ++by)
            for (int bx = lo[0] >> S; bx <= hi[0] >> S; ++bx)
                if (m->brick_changed[((int64_t)bz * m->by + by) * m->bx + bx] == now) return 1;
    return 0;
}

/* The smoothed normal of a surface voxel, recomputed only where its window
 * changed; returns whether it turned (or is new). */
static int update_normal(snow_melt *m, const melt_surface *sv, melt_slot *slot)
{
    int x = sv->x, y = sv->y, z = sv->z;
    if (slot->normal_ok && !m->def.full_work && (m->changed_count == 0 || !window_changed(m, x, y, z))) return 0;
    double n[3];
    melt_normal(m->grid->material, m->rows, m->nx, m->ny, m->nz, x, y, z, n);
    /* A new slot's turn, once per slot: here on all threads, not where slots are taken (serially). */
    if (!slot->normal_ok && !m->def.fresh_rays) voxel_turn(m, sv->idx, slot->turn);
    int turned = !slot->normal_ok || n[0] != slot->normal[0] || n[1] != slot->normal[1] || n[2] != slot->normal[2];
    for (int a = 0; a < 3; ++a) slot->normal[a] = n[a];
    slot->normal_ok = 1;
    return turned;
}

snow_status melt_rays_update(snow_melt *m, const double sun[3])
{
    float min_t;
    SNOW_FORWARD(find_surface(m, &min_t));
    bounds_update(m);
    mark_changed_bricks(m);
    const snow_melt_def *d = &m->def;
    const uint8_t *mat = m->grid->material;
    const float *temp = m->grid->temperature;
    int need_objects = d->objects && (d->full_work || m->object_max_t > min_t);
    int need_hemisphere = d->sky || need_objects;
    int sun_up = d->sun && sun[2] > 0;
    double h_face = d->air ? d->air_transfer * m->d : 0.0;
    double nu = (d->sun || d->sky) ? d->nu : 0.0, xi = d->objects ? d->xi : 0.0;
    int64_t rays = 0;
    int64_t count = m->surf_count;
    /* The Strang split's relaxation factor of half a sub-step (melt_heat),
     * here where each voxel's rate is made. */
    SNOW_FORWARD(melt_heat_surface(m));
    const int strang = !d->explicit_update;
    const double h = strang ? melt_heat_substep(m) : 0.0;
#pragma omp parallel if (count > 256) reduction(+ : rays)
    {
        /* The rate takes a few values (it depends on the voxel's count of
         * air faces), in runs along the surface: the last one's exp is kept. */
        double last_k = NAN, last_decay = 0.0;
#pragma omp for schedule(dynamic, 64)
        for (int64_t i = 0; i < count; ++i) {
            melt_surface *sv = &m->surf[i];
            melt_slot *slot = &m->slots[sv->slot];
            /* The slots lie in the order they were taken, not the surface's:
             * ask for a coming voxel's cached hits now, or every voxel waits on
             * a memory latency for its first one. */
            if (i + PREFETCH_AHEAD < count) {
                const int32_t s_ahead = m->surf[i + PREFETCH_AHEAD].slot;
                const int32_t *h_ahead = m->ray_hit + (size_t)s_ahead * m->samples;
                for (int k = 0; k < m->samples; k += 16) SNOW_PREFETCH(h_ahead + k);
                SNOW_PREFETCH(&m->slots[s_ahead]);
                SNOW_PREFETCH((const char *)&m->slots[s_ahead] + 64);
            }
            int turned = update_normal(m, sv, slot);
            const double *n = slot->normal;
            double b = melt_exposure(sv->air_mask, n);
            sv->b = b;
            double t = temp[sv->idx];
            if (need_hemisphere) rays += refresh_slot(m, sv, slot, n, turned, need_objects);
            else slot->rays_ok = 0; /* changes go unseen now: recast when next needed */
            /* Eq. 8 with the sky's weight fixed by n (SPEC section 5). */
            double seen = 0.0;
            if (sun_up) {
                double ct = n[0] * sun[0] + n[1] * sun[1] + n[2] * sun[2];
                if (ct > 0) {
                    double o[3], l; /* the sun ray's origin: only for a voxel facing the sun */
                    ray_origin(sv, n, o);
                    ++rays;
                    if (melt_trace(mat, m->nx, m->ny, m->nz, &m->bounds, o, sun, &l) == MELT_RAY_SKY)
                        seen += d->t_sun * ct;
                }
            }
            if (d->sky) seen += d->sky_rays * d->t_sky * slot->sky;
            sv->t_s = b * seen / (d->sky_rays + 1);
            /* Eq. 9 as a mean; an object counts when it is warmer than the voxel. */
            double tb = 0.0;
            if (need_objects && t < slot->obj_min) {
                tb = b * slot->obj_sum / object_divisor(m); /* every object hit is warmer: the cached sum */
            } else if (need_objects) {
                ray_frame f;
                frame_init(&f, m, slot, sv->idx, n);
                const size_t at = (size_t)sv->slot * m->samples;
                tb = b * ray_sums(m, &f, slot, m->ray_hit + at, m->ray_dist + at, t, 0, 1).obj / object_divisor(m);
            }
            sv->t_b = tb;
            /* Eq. 10 and 11 as one relaxation toward t_eq at rate k_relax. */
            double g_sum = nu + xi + sv->n_air * h_face;
            sv->k_relax = g_sum / m->heat_cap;
            sv->t_eq = g_sum > 0 ? (nu * sv->t_s + xi * tb + sv->n_air * h_face * d->t_air) / g_sum : t;
            if (strang) {
                const double k = sv->k_relax;
                if (!(k == last_k)) {
                    last_k = k;
                    last_decay = exp(-k * 0.5 * h);
                }
                m->relax_teq[i] = sv->t_eq;
                m->relax_decay[i] = last_decay;
            }
        }
    }
    m->profile.rays += rays;
    for (int64_t i = 0; i < m->changed_count; ++i) m->changed_bits[m->changed_list[i] >> 3] = 0;
    return SNOW_OK;
}

/* Queries of the accumulation stage, plain and fast (accumulate_world.h).
 *
 * Fast structures: per voxel one word `near` that answers both "in contact"
 * (a solid 26-neighbour) and "touches snow older than ..." (the earliest
 * deposit step among the snow 26-neighbours: the oldest neighbour is the
 * stickiest) in one look-up; per column the highest solid voxel and its 3x3
 * maximum (a particle above height3 + 1 cannot be in contact, so falls
 * jump). All are exact integers, updated in O(27) per deposited voxel. */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "accumulate_world.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#define INV_SQRT2 0.70710678118654752440
#define INV_SQRT3 0.57735026918962576451

const acc_offset ACC_NEIGHBOURS[26] = {
    {-1, -1, -1, {-INV_SQRT3, -INV_SQRT3, -INV_SQRT3}, {-1, -1, -1}},
    {0, -1, -1, {0.0, -INV_SQRT2, -INV_SQRT2}, {0, -2, -2}},
    {1, -1, -1, {INV_SQRT3, -INV_SQRT3, -INV_SQRT3}, {1, -1, -1}},
    {-1, 0, -1, {-INV_SQRT2, 0.0, -INV_SQRT2}, {-2, 0, -2}},
    {0, 0, -1, {0.0, 0.0, -1.0}, {0, 0, -4}},
    {1, 0, -1, {INV_SQRT2, 0.0, -INV_SQRT2}, {2, 0, -2}},
    {-1, 1, -1, {-INV_SQRT3, INV_SQRT3, -INV_SQRT3}, {-1, 1, -1}},
    {0, 1, -1, {0.0, INV_SQRT2, -INV_SQRT2}, {0, 2, -2}},
    {1, 1, -1, {INV_SQRT3, INV_SQRT3, -INV_SQRT3}, {1, 1, -1}},
    {-1, -1, 0, {-INV_SQRT2, -INV_SQRT2, 0.0}, {-2, -2, 0}},
    {0, -1, 0, {0.0, -1.0, 0.0}, {0, -4, 0}},
    {1, -1, 0, {INV_SQRT2, -INV_SQRT2, 0.0}, {2, -2, 0}},
    {-1, 0, 0, {-1.0, 0.0, 0.0}, {-4, 0, 0}},
    {1, 0, 0, {1.0, 0.0, 0.0}, {4, 0, 0}},
    {-1, 1, 0, {-INV_SQRT2, INV_SQRT2, 0.0}, {-2, 2, 0}},
    {0, 1, 0, {0.0, 1.0, 0.0}, {0, 4, 0}},
    {1, 1, 0, {INV_SQRT2, INV_SQRT2, 0.0}, {2, 2, 0}},
    {-1, -1, 1, {-INV_SQRT3, -INV_SQRT3, INV_SQRT3}, {-1, -1, 1}},
    {0, -1, 1, {0.0, -INV_SQRT2, INV_SQRT2}, {0, -2, 2}},
    {1, -1, 1, {INV_SQRT3, -INV_SQRT3, INV_SQRT3}, {1, -1, 1}},
    {-1, 0, 1, {-INV_SQRT2, 0.0, INV_SQRT2}, {-2, 0, 2}},
    {0, 0, 1, {0.0, 0.0, 1.0}, {0, 0, 4}},
    {1, 0, 1, {INV_SQRT2, 0.0, INV_SQRT2}, {2, 0, 2}},
    {-1, 1, 1, {-INV_SQRT3, INV_SQRT3, INV_SQRT3}, {-1, 1, 1}},
    {0, 1, 1, {0.0, INV_SQRT2, INV_SQRT2}, {0, 2, 2}},
    {1, 1, 1, {INV_SQRT3, INV_SQRT3, INV_SQRT3}, {1, 1, 1}},
};

static inline int is_solid(uint8_t m) { return m != SNOW_AIR; }

int acc_contact_plain(const acc_world *w, int x, int y, int z)
{
    for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                int qx = x + dx, qy = y + dy, qz = z + dz;
                if ((dx | dy | dz) == 0 || !acc_inside(w, qx, qy, qz)) continue;
                if (is_solid(w->mat[acc_at(w, qx, qy, qz)])) return 1;
            }
    return 0;
}

int64_t acc_age_steps(double age)
{
    return age < 9.0e18 ? (int64_t)floor(age) : INT64_MAX;
}

int acc_touches_older_plain(const acc_world *w, int x, int y, int z, int64_t t, int64_t age_steps)
{
    for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                int qx = x + dx, qy = y + dy, qz = z + dz;
                if ((dx | dy | dz) == 0 || !acc_inside(w, qx, qy, qz)) continue;
                size_t q = acc_at(w, qx, qy, qz);
                if (w->mat[q] == SNOW_SNOW && acc_older(w->dep[q], t, age_steps)) return 1;
            }
    return 0;
}

/* What a voxel tells its neighbours' entries of `near`: snow its mark
 * UINT32_MAX - step (the larger, the older; at least 1), another solid 1,
 * air 0. */
static inline uint32_t near_mark(uint8_t m, uint32_t step)
{
    const uint32_t snow = UINT32_MAX - step;
    return m == SNOW_SNOW ? (snow > 1u ? snow : 1u) : (uint32_t)(m != SNOW_AIR);
}

/* p[0..2] = max(p[i], mark), p[3] unchanged. */
static inline void acc_max3_u32(uint32_t *p, uint32_t mark)
{
#if defined(__SSE2__)
    /* Unsigned max from the signed compare of SSE2 (pmaxud needs SSE4.1). */
    const __m128i bias = _mm_set1_epi32((int)0x80000000u);
    const __m128i m = _mm_set_epi32(0, (int)mark, (int)mark, (int)mark);
    __m128i v = _mm_loadu_si128((const __m128i *)(const void *)p);
    __m128i gt = _mm_cmpgt_epi32(_mm_xor_si128(m, bias), _mm_xor_si128(v, bias));
    v = _mm_or_si128(_mm_and_si128(gt, m), _mm_andnot_si128(gt, v));
    _mm_storeu_si128((__m128i *)(void *)p, v);
#else
    for (int i = 0; i < 3; ++i) p[i] = mark > p[i] ? mark : p[i];
#endif
}

void acc_deposit(acc_world *w, int x, int y, int z, int64_t t)
{
    size_t p = acc_at(w, x, y, z);
    w->mat[p] = SNOW_SNOW;
    w->dep[p] = (uint32_t)t;
    if (!w->fast) return;
    const uint32_t mark = near_mark(SNOW_SNOW, (uint32_t)t);
    if (x > 0 && y > 0 && z > 0 && x < w->nx - 1 && y < w->ny - 1 && z < w->nz - 1) {
        /* The 27 voxels are 9 rows of 3, each one 4-wide word (`near`
         * carries ACC_TABLE_PAD spare entries, so the 4th lane past the
         * grid's last voxel is in bounds; it gets its own value back).
         * Usually t is the newest step and only fills a "none" or a
         * "solid, no snow", but a file may hold snow laid at later steps
         * than the grid's clock, hence the max. Branch-free: whether a
         * neighbour already has an older snow neighbour is a coin toss that
         * a branch would mispredict. */
        uint32_t *near = w->near + p - 1;
        for (int r = 0; r < 9; ++r) acc_max3_u32(near + w->row_offset[r], mark);
    } else {
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    int qx = x + dx, qy = y + dy, qz = z + dz;
                    if (!acc_inside(w, qx, qy, qz)) continue;
                    size_t q = acc_at(w, qx, qy, qz);
                    if (mark > w->near[q]) w->near[q] = mark;
                }
    }
    size_t c = (size_t)y * (size_t)w->nx + (size_t)x;
    if (z <= w->height[c]) return;
    w->height[c] = z;
    if (z > w->height_max) w->height_max = z;
    /* The columns this one shelters: those it lies upwind of. */
    for (int k = 1; k <= w->shelter_length; ++k) {
        int dx = x + (int)floor(k * w->upwind[0] + 0.5), dy = y + (int)floor(k * w->upwind[1] + 0.5);
        if (dx < 0 || dy < 0 || dx >= w->nx || dy >= w->ny) break;
        size_t d = (size_t)dy * (size_t)w->nx + (size_t)dx;
        if (z > w->shelter[d]) w->shelter[d] = z;
    }
    const int y0 = y > 0 ? y - 1 : 0, y1 = y < w->ny - 1 ? y + 1 : y;
    const int x0 = x > 0 ? x - 1 : 0, x1 = x < w->nx - 1 ? x + 1 : x;
    for (int qy = y0; qy <= y1; ++qy) {
        int32_t *h3 = w->height3 + (size_t)qy * (size_t)w->nx;
        for (int qx = x0; qx <= x1; ++qx) h3[qx] = z > h3[qx] ? z : h3[qx];
    }
}

/* Position after k line steps from p0: p0 + round(k * fall), per axis. */
static inline int line_at(int p0, double r, int64_t k)
{
    return p0 + (int)floor((double)k * r + 0.5);
}

/* Smallest k >= 0 with line_at(z0, rz, k) <= target (rz < 0, z0 > target). */
static int64_t steps_down_to(int z0, double rz, int target)
{
    int64_t k = (int64_t)floor((double)(z0 - target) / -rz) - 1;
    if (k < 0) k = 0;
    while (k > 0 && line_at(z0, rz, k - 1) <= target) --k;
    while (line_at(z0, rz, k) > target) ++k;
    return k;
}

int acc_sheltered(const acc_world *w, int x, int y, int z)
{
    if (w->shelter_length == 0) return 0;
    if (w->fast) return z <= w->shelter[(size_t)y * (size_t)w->nx + (size_t)x];
    for (int k = 1; k <= w->shelter_length; ++k) {
        int cx = x - (int)floor(k * w->upwind[0] + 0.5), cy = y - (int)floor(k * w->upwind[1] + 0.5);
        if (cx < 0 || cy < 0 || cx >= w->nx || cy >= w->ny) return 0; /* the line has left the grid */
        for (int cz = z; cz < w->nz; ++cz)
            if (is_solid(w->mat[acc_at(w, cx, cy, cz)])) return 1;
    }
    return 0;
}

int acc_drop_to_contact(const acc_world *w, int x, int y, int *pz)
{
    int z = *pz;
    if (w->fast) {
        /* Nothing within reach above height3 + 1, and there the highest
         * solid of the 3x3 columns is a neighbour: in contact. */
        const int32_t h3 = w->height3[(size_t)y * (size_t)w->nx + (size_t)x];
        if (z > h3 + 1) {
            if (h3 == ACC_NO_HEIGHT) return 0;
            *pz = h3 + 1;
            return 1;
        }
    }
    for (; z >= 0; --z)
        if (acc_contact(w, x, y, z)) {
            *pz = z;
            return 1;
        }
    return 0;
}

int acc_fall(const acc_world *w, int *px, int *py, int *pz)
{
    int x = *px, y = *py, z = *pz;
    if (w->straight_down || acc_sheltered(w, x, y, z)) return acc_drop_to_contact(w, x, y, pz);
    const int x0 = x, y0 = y, z0 = z;
    int64_t k = 0;
    if (w->fast && z0 > w->height_max + 1) {
        /* Above every solid (and every shelter): jump to the first step that can touch one. */
        k = steps_down_to(z0, w->fall[2], w->height_max + 1);
        x = line_at(x0, w->fall[0], k);
        y = line_at(y0, w->fall[1], k);
        z = line_at(z0, w->fall[2], k);
    }
    for (;;) {
        if (!acc_inside(w, x, y, z)) return 0;
        if (acc_contact(w, x, y, z)) break;
        if (acc_sheltered(w, x, y, z)) {
            /* In the lee the wind is cut: straight down from here (it stays sheltered). */
            *px = x;
            *py = y;
            *pz = z;
            return acc_drop_to_contact(w, x, y, pz);
        }
        ++k;
        x = line_at(x0, w->fall[0], k);
        y = line_at(y0, w->fall[1], k);
        z = line_at(z0, w->fall[2], k);
    }
    *px = x;
    *py = y;
    *pz = z;
    return 1;
}

/* ---- building the fast structures ---- */

/* The fast table matters only at air voxels that can be reached: nothing
 * above height_max + 1 has a solid neighbour, so the box filter below runs
 * over the slabs z <= height_max + 1 only (plus one slab of input above). */

/* What a row (y, z) of the grid holds: flags ACC_ROW_SOLID (a solid voxel;
 * most rows of a scene are all air, and the tables are zero around them)
 * and ACC_ROW_SNOW (one of them is snow), and the x extent lo..hi of its
 * solids (so the filters skip the air at the row's ends). */
enum { ACC_ROW_SOLID = 1, ACC_ROW_SNOW = 2 };
typedef struct acc_row {
    uint8_t flags;
    int32_t lo, hi;
} acc_row;

/* The 3x3x3 filter runs slab by slab (slabs are independent, so OpenMP
 * splits them; the results are integers, the same for any thread count). */

static void build_heights(acc_world *w, const acc_row *rows)
{
    const size_t columns = (size_t)w->nx * (size_t)w->ny;
    int32_t hmax = ACC_NO_HEIGHT;
    for (size_t c = 0; c < columns; ++c) w->height[c] = ACC_NO_HEIGHT;
    /* Top-down by slabs so the reads stay contiguous. */
    size_t left = columns;
    for (int z = w->nz - 1; z >= 0 && left > 0; --z)
        for (int y = 0; y < w->ny; ++y) {
            const acc_row *f = &rows[(size_t)z * (size_t)w->ny + (size_t)y];
            if (!f->flags) continue;
            const uint8_t *row = w->mat + (size_t)z * w->sz + (size_t)y * w->sy;
            int32_t *h = w->height + (size_t)y * w->sy;
            for (int x = f->lo; x <= f->hi; ++x)
                if (h[x] == ACC_NO_HEIGHT && is_solid(row[x])) {
                    h[x] = z;
                    if (z > hmax) hmax = z;
                    --left;
                }
        }
    w->height_max = hmax;
    for (int y = 0; y < w->ny; ++y)
        for (int x = 0; x < w->nx; ++x) {
            int32_t h = ACC_NO_HEIGHT;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    int qx = x + dx, qy = y + dy;
                    if (qx < 0 || qy < 0 || qx >= w->nx || qy >= w->ny) continue;
                    int32_t hq = w->height[(size_t)qy * (size_t)w->nx + (size_t)qx];
                    if (hq > h) h = hq;
                }
            w->height3[(size_t)y * (size_t)w->nx + (size_t)x] = h;
        }
    if (w->shelter_length == 0) return;
    for (int y = 0; y < w->ny; ++y)
        for (int x = 0; x < w->nx; ++x) {
            int32_t h = ACC_NO_HEIGHT;
            for (int k = 1; k <= w->shelter_length; ++k) {
                int cx = x - (int)floor(k * w->upwind[0] + 0.5), cy = y - (int)floor(k * w->upwind[1] + 0.5);
                if (cx < 0 || cy < 0 || cx >= w->nx || cy >= w->ny) break;
                int32_t hc = w->height[(size_t)cy * (size_t)w->nx + (size_t)cx];
                if (hc > h) h = hc;
            }
            w->shelter[(size_t)y * (size_t)w->nx + (size_t)x] = h;
        }
}

static void build_rows(const acc_world *w, acc_row *rows)
{
    const int nz = w->nz, ny = w->ny, nx = w->nx;
#pragma omp parallel for schedule(static)
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y) {
            const uint8_t *r = w->mat + (size_t)z * w->sz + (size_t)y * w->sy;
            uint8_t any = 0, snow = 0;
            for (int x = 0; x < nx; ++x) { /* AIR is 0; no early exit, so it vectorises */
                any |= r[x];
                snow |= r[x] == SNOW_SNOW;
            }
            acc_row *f = &rows[(size_t)z * (size_t)ny + (size_t)y];
            f->flags = (uint8_t)((any != 0 ? ACC_ROW_SOLID : 0) | (snow ? ACC_ROW_SNOW : 0));
            f->lo = 0;
            f->hi = -1;
            if (!any) continue;
            while (r[f->lo] == SNOW_AIR) ++f->lo;
            f->hi = nx - 1;
            while (r[f->hi] == SNOW_AIR) --f->hi;
        }
}

/* near = the 3x3x3 max of near_mark, for slabs 0..top. An output row whose
 * 9 input rows (z +- 1, y +- 1) are all air stays 0 (calloc); the others
 * take the max of their 9 input rows per x, then of three neighbouring x.
 * (The voxel itself is included: it matters only where it is solid, and no
 * particle is ever there.) */
static void build_near(acc_world *w, const acc_row *rows, int top, uint8_t *scratch)
{
    const int nz = w->nz, nx = w->nx, ny = w->ny;
    const size_t sz = w->sz, sy = w->sy;
#pragma omp parallel for schedule(static)
    for (int z = 0; z <= top; ++z) {
        const int z0 = z > 0 ? z - 1 : 0, z1 = z < nz - 1 ? z + 1 : nz - 1;
        for (int y = 0; y < ny; ++y) {
            const int y0 = y > 0 ? y - 1 : 0, y1 = y < ny - 1 ? y + 1 : ny - 1;
            /* The x extent lo..hi of the solids in the 9 input rows. */
            int lo = nx, hi = -1;
            for (int qz = z0; qz <= z1; ++qz)
                for (int qy = y0; qy <= y1; ++qy) {
                    const acc_row *f = &rows[(size_t)qz * (size_t)ny + (size_t)qy];
                    if (!f->flags) continue;
                    lo = f->lo < lo ? f->lo : lo;
                    hi = f->hi > hi ? f->hi : hi;
                }
            if (hi < 0) continue;
            /* Output a..b: the extent and one voxel either side. */
            const int a = lo > 0 ? lo - 1 : 0, b = hi < nx - 1 ? hi + 1 : nx - 1;
            uint32_t *d = w->near + (size_t)z * sz + (size_t)y * sy;
            uint8_t *solid = scratch + (size_t)omp_get_thread_num() * (size_t)nx;
            memset(solid + a, 0, (size_t)(b - a + 1));
            for (int qz = z0; qz <= z1; ++qz)
                for (int qy = y0; qy <= y1; ++qy) {
                    const uint8_t flags = rows[(size_t)qz * (size_t)ny + (size_t)qy].flags;
                    const size_t r = (size_t)qz * sz + (size_t)qy * sy;
                    const uint8_t *m = w->mat + r;
                    if (flags & ACC_ROW_SNOW) { /* marks of the snow: words */
                        const uint32_t *dep = w->dep + r;
                        for (int x = lo; x <= hi; ++x) {
                            const uint32_t v = near_mark(m[x], dep[x]);
                            d[x] = v > d[x] ? v : d[x];
                        }
                    } else if (flags & ACC_ROW_SOLID) { /* no snow: 0 or 1, in bytes */
                        for (int x = lo; x <= hi; ++x) solid[x] |= m[x] != SNOW_AIR;
                    }
                }
            /* d and solid hold the 3x3 column maxima over lo..hi (0 outside);
             * take the x neighbours in place. */
            uint32_t prev = 0;
            for (int x = a; x <= b; ++x) {
                const uint32_t cur = d[x] > solid[x] ? d[x] : solid[x];
                const uint32_t next = x < b ? (d[x + 1] > solid[x + 1] ? d[x + 1] : solid[x + 1]) : 0;
                const uint32_t v = prev > cur ? prev : cur;
                d[x] = next > v ? next : v;
                prev = cur;
            }
        }
    }
}

snow_status acc_world_prepare(acc_world *w)
{
    if (!w->fast) return SNOW_OK;
    const size_t count = (size_t)w->nz * w->sz, columns = (size_t)w->nx * (size_t)w->ny;
    /* calloc: in a fresh mapping the all-zero pages far above the surface
     * are never touched. */
    w->near = calloc(count + ACC_TABLE_PAD, sizeof *w->near);
    w->height = malloc(columns * sizeof *w->height);
    w->height3 = malloc(columns * sizeof *w->height3);
    w->shelter = w->shelter_length > 0 ? malloc(columns * sizeof *w->shelter) : NULL;
    w->plan_index = calloc(ACC_PLANS, sizeof *w->plan_index); /* 0 = not computed */
    w->plans = malloc((ACC_PLANS_KEPT + 1) * sizeof *w->plans); /* only the used prefix is touched */
    w->plan_count = 0;
    if (!w->near || !w->height || !w->height3 || (w->shelter_length > 0 && !w->shelter) ||
        !w->plan_index || !w->plans) {
        acc_world_release(w);
        return snow_fail(SNOW_ERR_NOMEM, "accumulate: out of memory for the fast path's %zu-voxel tables "
                                         "(use the reference path)", count);
    }
    acc_row *rows = malloc((size_t)w->nz * (size_t)w->ny * sizeof *rows);
    if (rows == NULL) {
        acc_world_release(w);
        return snow_fail(SNOW_ERR_NOMEM, "accumulate: out of memory for the fast path's row flags");
    }
    build_rows(w, rows);
    build_heights(w, rows);
    if (w->height_max == ACC_NO_HEIGHT) {
        free(rows);
        return SNOW_OK;
    }
    const int top = w->height_max + 1 < w->nz ? w->height_max + 1 : w->nz - 1;
    /* One row of solid flags per thread. */
    uint8_t *scratch = malloc((size_t)omp_get_max_threads() * (size_t)w->nx);
    if (scratch == NULL) {
        free(rows);
        acc_world_release(w);
        return snow_fail(SNOW_ERR_NOMEM, "accumulate: out of memory for the fast path's row scratch");
    }
    build_near(w, rows, top, scratch);
    free(scratch);
    free(rows);
    return SNOW_OK;
}

void acc_world_release(acc_world *w)
{
    free(w->near);
    free(w->height);
    free(w->height3);
    free(w->shelter);
    free(w->plans);
    free(w->plan_index);
    w->plans = NULL;
    w->plan_index = NULL;
    w->shelter = NULL;
    w->near = NULL;
    w->height = NULL;
    w->height3 = NULL;
}

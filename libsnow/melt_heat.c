/* Heat in the snow (SPEC section 5, eq. 10-13) and melting.
 *
 * Every snow voxel obeys C dT/dt = sum_k g_k (T_k - T) + G (T_eq - T): the
 * conduction of eq. 12 through its non-air faces plus, on the surface, the
 * radiative and air terms of eq. 10-11 folded into one relaxation toward
 * T_eq at conductance G (t_s and t_b held over the step, as the thesis does).
 *
 * Default: each sub-step relaxes exactly over half of it,
 * T_eq + (T - T_eq) e^(-G h/2C), conducts with forward Euler over all of it,
 * and relaxes the other half (Strang splitting). The sub-step h keeps
 * h sum_k g_k / C <= 1, so every part is a convex combination of old values:
 * the maximum principle holds and the scheme is stable for any dt; h is also
 * at most def.substep, which bounds the splitting error. It converges to the
 * heat equation (first order in time, second in space).
 * explicit_update: the thesis's single forward-Euler step of everything.
 *
 * The state the solver updates is float64 (m->temp, with the ping-pong
 * partner m->t_alt): a sub-step's increment can be far below a float32 ulp
 * of T (at 31 sub-steps per 560 s step a float32 state stalled 4.9e-4 C
 * short of the steady profile between two plates, docs/melt.md). The grid's
 * float32 voxels are that state rounded to nearest, written after every
 * step; the float64 state is saved as /melt/temperature64 for a bitwise
 * resume. Objects and ground keep the float32 temperatures they were given. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "melt_internal.h"

/* Below this many snow voxels a step is too small to share: a parallel
 * region would cost more than it saves (and threads only change speed). */
enum { MELT_PARALLEL_MIN = 2048 };

static const char *STATE_PATH = "melt/temperature64"; /* f64 [nz,ny,nx]: the solver's temperatures */

/* Every voxel's float64 temperature: the saved state where it rounds to the
 * voxel's float32 temperature (a resume), else the float32 value (a new
 * melt, or a voxel whose temperature was changed since the state was saved:
 * the voxels win, as they do over the def's t_* values). */
snow_status melt_heat_init(snow_melt *m)
{
    const float *T = m->grid->temperature;
    m->temp = malloc((size_t)m->count * sizeof *m->temp);
    /* Zeros: t_alt must be finite wherever the conduction may read it before writing. */
    m->t_alt = calloc((size_t)m->count, sizeof *m->t_alt);
    SNOW_RETURN_IF(m->temp == NULL || m->t_alt == NULL, SNOW_ERR_NOMEM,
                   "melt: out of memory for the float64 temperatures of %lld voxels", (long long)m->count);
    snow_dtype dt;
    int ndim;
    int64_t shape[4];
    const double *saved = snow_grid_array(m->grid, STATE_PATH, &dt, &ndim, shape);
    SNOW_RETURN_IF(saved != NULL && (dt != SNOW_DTYPE_F64 || ndim != 3 || shape[0] != m->nz || shape[1] != m->ny ||
                                     shape[2] != m->nx),
                   SNOW_ERR_FORMAT, "melt: /%s must be float64 [nz, ny, nx] like the voxels", STATE_PATH);
    for (int64_t i = 0; i < m->count; ++i) {
        double v = saved != NULL ? saved[i] : T[i];
        /* fabs(v) <= FLT_MAX first: a larger (or NaN) double has no float to compare. */
        m->temp[i] = fabs(v) <= FLT_MAX && (float)v == T[i] ? v : T[i];
    }
    return SNOW_OK;
}

/* Writes the float64 state into the grid. Non-snow voxels hold no state (the
 * conduction only reads them with a zero factor, objects and ground from the
 * float32 voxels): they are saved as their float32 value, so that the
 * saved array is the same whenever it is saved. A sync right after the step
 * that followed the previous one (the progress hook's, every step) writes
 * into the grid's array in place, only what that step could change: the snow
 * (its runs) and the voxels it melted or moved; a second sync at the same
 * step nothing; any other, the whole array. */
snow_status melt_heat_sync(snow_melt *m)
{
    const uint8_t *mat = m->grid->material;
    const float *T = m->grid->temperature;
    snow_dtype dt;
    int ndim;
    int64_t shape[4];
    double *saved = snow_grid_array_data(m->grid, STATE_PATH, &dt, &ndim, shape);
    int ours = saved != NULL && saved == m->synced_data && dt == SNOW_DTYPE_F64 && ndim == 3 && shape[0] == m->nz &&
               shape[1] == m->ny && shape[2] == m->nx;
    /* Synced already at this step (the progress hook's, then the history's): nothing changed since. */
    if (ours && m->synced_step == m->melt_step) return SNOW_OK;
    if (ours && m->synced_step == m->melt_step - 1) {
        for (int64_t i = 0; i < m->changed_count; ++i) {
            int64_t idx = m->changed_list[i];
            saved[idx] = mat[idx] == SNOW_SNOW ? m->temp[idx] : T[idx];
        }
        for (int64_t r = 0; r < m->run_count; ++r) {
            const melt_run *run = &m->runs[r];
            int64_t base = ((int64_t)run->z * m->ny + run->y) * m->nx;
            memcpy(saved + base + run->x0, m->temp + base + run->x0, (size_t)(run->x1 - run->x0) * sizeof *saved);
        }
    } else {
        for (int64_t i = 0; i < m->count; ++i)
            if (mat[i] != SNOW_SNOW) m->temp[i] = T[i];
        const int64_t dims[3] = {m->nz, m->ny, m->nx};
        SNOW_FORWARD(snow_grid_set_array(m->grid, STATE_PATH, SNOW_DTYPE_F64, 3, dims, m->temp));
        saved = snow_grid_array_data(m->grid, STATE_PATH, NULL, NULL, NULL);
    }
    m->synced_data = saved;
    m->synced_step = m->melt_step;
    return SNOW_OK;
}

static snow_status push_run(snow_melt *m, int x0, int x1, int y, int z)
{
    if (m->run_count == m->run_cap) {
        int64_t cap = m->run_cap ? 2 * m->run_cap : 4096;
        melt_run *r = realloc(m->runs, (size_t)cap * sizeof *r);
        SNOW_RETURN_IF(r == NULL, SNOW_ERR_NOMEM, "melt: out of memory for %lld snow runs", (long long)cap);
        m->runs = r;
        m->run_cap = cap;
    }
    melt_run *r = &m->runs[m->run_count++];
    r->x0 = x0;
    r->x1 = x1;
    r->y = y;
    r->z = z;
    r->start = m->snow_count;
    m->snow_count += x1 - x0;
    return SNOW_OK;
}

/* Runs of snow in row (y, z) within [a, b). */
static snow_status scan_row(snow_melt *m, const uint8_t *row, int a, int b, int y, int z)
{
    int x = a;
    while (x < b) {
        while (x < b && row[x] != SNOW_SNOW) ++x;
        int x0 = x;
        while (x < b && row[x] == SNOW_SNOW) ++x;
        if (x > x0) SNOW_FORWARD(push_run(m, x0, x, y, z));
    }
    return SNOW_OK;
}

/* is_snow over the runs: 1 or 0. */
static void mark_runs(snow_melt *m, float v)
{
    for (int64_t r = 0; r < m->run_count; ++r) {
        float *row = m->is_snow + ((int64_t)m->runs[r].z * m->ny + m->runs[r].y) * m->nx;
        for (int x = m->runs[r].x0; x < m->runs[r].x1; ++x) row[x] = v;
    }
}

/* snow_dirty 1: only melting happened (melt_melting cleared is_snow there
 * and marked the runs it melted in), so the new runs lie inside the old
 * ones; 2 (or no runs yet): voxels moved, scan the grid. */
snow_status melt_rebuild_runs(snow_melt *m)
{
    const uint8_t *mat = m->grid->material;
    if (m->is_snow == NULL) {
        m->is_snow = calloc((size_t)m->count, sizeof *m->is_snow);
        SNOW_RETURN_IF(m->is_snow == NULL, SNOW_ERR_NOMEM, "melt: out of memory for %lld voxels",
                       (long long)m->count);
    }
    if (m->snow_dirty == 1) {
        int64_t old_count = m->run_count;
        melt_run *old = malloc((size_t)(old_count > 0 ? old_count : 1) * sizeof *old);
        SNOW_RETURN_IF(old == NULL, SNOW_ERR_NOMEM, "melt: out of memory for the snow runs");
        memcpy(old, m->runs, (size_t)old_count * sizeof *old);
        m->run_count = m->snow_count = 0;
        snow_status rc = SNOW_OK;
        for (int64_t r = 0; rc == SNOW_OK && r < old_count; ++r) {
            /* A run melt_melting melted nothing in stays whole. */
            if (!m->run_melts[r]) {
                rc = push_run(m, old[r].x0, old[r].x1, old[r].y, old[r].z);
                continue;
            }
            const uint8_t *row = mat + ((int64_t)old[r].z * m->ny + old[r].y) * m->nx;
            rc = scan_row(m, row, old[r].x0, old[r].x1, old[r].y, old[r].z);
        }
        free(old);
        SNOW_FORWARD(rc);
    } else {
        mark_runs(m, 0.0f);
        m->run_count = m->snow_count = 0;
        for (int z = 0; z < m->nz; ++z)
            for (int y = 0; y < m->ny; ++y)
                SNOW_FORWARD(scan_row(m, mat + ((int64_t)z * m->ny + y) * m->nx, 0, m->nx, y, z));
        mark_runs(m, 1.0f);
    }
    m->snow_dirty = 0;
    if (m->snow_count > m->fix_cap) {
        double *fg = realloc(m->fix_g, (size_t)m->snow_count * sizeof *fg);
        if (fg) m->fix_g = fg;
        double *ft = realloc(m->fix_t, (size_t)m->snow_count * sizeof *ft);
        if (ft) m->fix_t = ft;
        SNOW_RETURN_IF(!fg || !ft, SNOW_ERR_NOMEM, "melt: out of memory for %lld snow voxels",
                       (long long)m->snow_count);
        m->fix_cap = m->snow_count;
    }
    if (m->run_count + 1 > m->run_surf_cap) {
        int64_t *rs = realloc(m->run_surf, (size_t)(m->run_count + 1) * sizeof *rs);
        if (rs) m->run_surf = rs;
        uint8_t *rk = realloc(m->run_kind, (size_t)(m->run_count + 1) * sizeof *rk);
        if (rk) m->run_kind = rk;
        uint8_t *rm = realloc(m->run_melts, (size_t)(m->run_count + 1) * sizeof *rm);
        if (rm) m->run_melts = rm;
        SNOW_RETURN_IF(!rs || !rk || !rm, SNOW_ERR_NOMEM, "melt: out of memory for %lld snow runs",
                       (long long)m->run_count);
        m->run_surf_cap = m->run_count + 1;
    }
    return SNOW_OK;
}

int melt_substeps(const snow_melt *m, double dt)
{
    double gmax = 0.0;
    for (int k = 0; k < SNOW_MATERIAL_COUNT; ++k)
        if (m->g[k] > gmax) gmax = m->g[k];
    double limit = m->heat_cap / (6.0 * gmax);
    if (m->def.substep < limit) limit = m->def.substep;
    double n = ceil(dt / limit);
    return n < 1 ? 1 : n > SNOW_MELT_SUBSTEPS_MAX ? SNOW_MELT_SUBSTEPS_MAX + 1 : (int)n;
}

/* What the row kernel of a run must look at (run_kind bits). */
enum { RUN_FIXED = 1,   /* some voxel has an object or ground face: fix_g, fix_t */
       RUN_MASKED = 2   /* some y/z neighbour is not snow: is_snow */
};
enum { ROW_HAS_FIXED = 1, ROW_HAS_OTHER = 2 }; /* row_faces */

/* The neighbouring rows of a run: y-1, y+1, z-1, z+1 as voxel indices of
 * their x = 0; beyond a side or the bottom the row itself (mirror), above
 * the top also the row itself (its face then carries t - t = 0: zero flux,
 * as air would). */
static void neighbour_rows(const snow_melt *m, const melt_run *run, int64_t *base, int64_t nb[4])
{
    *base = ((int64_t)run->z * m->ny + run->y) * m->nx;
    nb[0] = run->y > 0 ? *base - m->nx : *base;
    nb[1] = run->y < m->ny - 1 ? *base + m->nx : *base;
    nb[2] = run->z > 0 ? *base - m->plane : *base;
    nb[3] = run->z < m->nz - 1 ? *base + m->plane : *base;
}

static inline int is_fixed(uint8_t k)
{
    return k == SNOW_OBJECT || k == SNOW_GROUND;
}

/* The inside of a run, where both x-neighbours are snow. `masked` and
 * `fixed` are constants in each of the four kernels below: a run whose y/z
 * neighbours are all snow skips the is_snow loads (gs * 1 = gs exactly), a
 * run without object or ground faces the fix_g/fix_t loads (it adds
 * 0 - 0 t, exactly what zero fix_g, fix_t give): the same arithmetic with
 * fewer streams. */
static inline void row_body(int n, const double *restrict tc, const double *restrict ta, const double *restrict tb,
                            const double *restrict td, const double *restrict tu, const float *restrict sa,
                            const float *restrict sb, const float *restrict sd, const float *restrict su,
                            const double *restrict fg, const double *restrict ft, double *restrict o, double gs,
                            const int masked, const int fixed)
{
    for (int x = 0; x < n; ++x) {
        double t = tc[x];
        double acc = gs * (tc[x - 1] - t) + gs * (tc[x + 1] - t);
        if (masked) {
            acc += (gs * sa[x]) * (ta[x] - t) + (gs * sb[x]) * (tb[x] - t);
            acc += (gs * sd[x]) * (td[x] - t) + (gs * su[x]) * (tu[x] - t);
        } else {
            acc += gs * (ta[x] - t) + gs * (tb[x] - t);
            acc += gs * (td[x] - t) + gs * (tu[x] - t);
        }
        double f = fixed ? ft[x] - fg[x] * t : 0.0 - 0.0 * t;
        o[x] = t + (acc + f);
    }
}

/* Each its own function with restrict pointers: twelve streams are more
 * than gcc will check for aliasing before vectorising. Where the compiler
 * can, each is also built for AVX2 and picked at run time (the default
 * build targets plain x86-64, SSE2): element-wise double arithmetic with
 * contraction off, so both give bitwise the same temperatures. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define ROW_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define ROW_CLONES
#endif
#define ROW_ARGS                                                                                                    \
    int n, const double *restrict tc, const double *restrict ta, const double *restrict tb,                      \
        const double *restrict td, const double *restrict tu, const float *restrict sa, const float *restrict sb, \
        const float *restrict sd, const float *restrict su, const double *restrict fg, const double *restrict ft,  \
        double *restrict o, double gs
ROW_CLONES static void row_plain(ROW_ARGS) { row_body(n, tc, ta, tb, td, tu, sa, sb, sd, su, fg, ft, o, gs, 0, 0); }
ROW_CLONES static void row_fixed(ROW_ARGS) { row_body(n, tc, ta, tb, td, tu, sa, sb, sd, su, fg, ft, o, gs, 0, 1); }
ROW_CLONES static void row_masked(ROW_ARGS) { row_body(n, tc, ta, tb, td, tu, sa, sb, sd, su, fg, ft, o, gs, 1, 0); }
ROW_CLONES static void row_masked_fixed(ROW_ARGS) { row_body(n, tc, ta, tb, td, tu, sa, sb, sd, su, fg, ft, o, gs, 1, 1); }
#undef ROW_ARGS

typedef void (*row_kernel)(int, const double *, const double *, const double *, const double *, const double *,
                           const float *, const float *, const float *, const float *, const double *,
                           const double *, double *, double);
static const row_kernel ROW_KERNELS[4] = {row_plain, row_fixed, row_masked, row_masked_fixed};

/* The exact relaxation of a surface voxel over half a sub-step. */
static inline double relax_one(double t_eq, double decay, double t)
{
    return t_eq + (t - t_eq) * decay;
}

/* `times` (1 or 2) relaxations of n consecutive surface voxels: the top of
 * a snow layer is whole runs of them, so this vectorises (in double, the
 * same arithmetic as one voxel at a time). */
ROW_CLONES static void relax_span(int64_t n, double *restrict t, const double *restrict t_eq,
                                  const double *restrict decay, int times)
{
    if (times == 2) {
        for (int64_t i = 0; i < n; ++i) t[i] = relax_one(t_eq[i], decay[i], relax_one(t_eq[i], decay[i], t[i]));
    } else {
        for (int64_t i = 0; i < n; ++i) t[i] = relax_one(t_eq[i], decay[i], t[i]);
    }
}

/* The float32 voxels of a row: the float64 state rounded to nearest. */
ROW_CLONES static void round_row(int64_t n, const double *restrict t, float *restrict out)
{
    for (int64_t i = 0; i < n; ++i) out[i] = (float)t[i];
}

/* Does a snow voxel at t melt, or (latent heat, `fraction`) take latent
 * heat, this step? Above 0 C, or at it without latent heat; NaN melts. */
static inline int melts(double t, int fraction)
{
    return fraction ? !(t <= 0.0) : !(t < 0.0);
}

/* May a voxel of the row melt? Whole rows, no early exit, so that it vectorises. */
ROW_CLONES static int row_may_melt(int64_t n, const double *restrict t, int fraction)
{
    int any = 0;
    for (int64_t i = 0; i < n; ++i) any |= melts(t[i], fraction);
    return any;
}

/* What a neighbouring row of a run holds: ROW_HAS_FIXED if an object or
 * ground voxel, ROW_HAS_OTHER if any voxel is not snow (is_snow is 0 exactly
 * there). Byte ORs over the whole row: codes are 0..3 (the grid is checked
 * every step), OBJECT 2 and GROUND 3 are the codes with bit 1. */
ROW_CLONES static int row_faces(int n, const uint8_t *restrict row)
{
    unsigned any = 0, other = 0;
    for (int i = 0; i < n; ++i) {
        any |= row[i];
        other |= row[i] ^ SNOW_SNOW;
    }
    return (any & 2u ? ROW_HAS_FIXED : 0) | (other ? ROW_HAS_OTHER : 0);
}

/* Adds n faces (the voxels `row`, at temperatures t) to the fixed sums. */
ROW_CLONES static void fixed_sums(int n, const uint8_t *restrict row, const float *restrict t, double go, double gg,
                                  double *restrict fg, double *restrict ft)
{
    for (int i = 0; i < n; ++i) {
        double g = row[i] == SNOW_OBJECT ? go : row[i] == SNOW_GROUND ? gg : 0.0;
        fg[i] += g;
        ft[i] += g * t[i];
    }
}
#undef ROW_CLONES

/* The fixed part of every snow voxel's conduction for a step of `dt`:
 * objects and ground keep their temperatures, so their faces give
 * fix_t - fix_g * T with fix_g = sum g_k dt/C and fix_t = sum g_k dt/C T_k.
 * Computed once per step (the geometry changes once per step), only for
 * runs with such a face; the sub-steps then only look at snow neighbours.
 * Also sets each run's run_kind. The sums add the faces in the order x-1,
 * x+1, y-1, y+1, z-1, z+1; a face with nothing fixed adds exactly zero, so
 * whole rows can be added (vectorised) and the x faces only at the run's
 * two ends (inside a run they are snow). */
static void fixed_faces(snow_melt *m, double dt)
{
    const uint8_t *mat = m->grid->material;
    const float *T = m->grid->temperature;
    const double go = m->g[SNOW_OBJECT] * dt / m->heat_cap, gg = m->g[SNOW_GROUND] * dt / m->heat_cap;
    const int nx = m->nx;
    const int64_t runs = m->run_count;
#pragma omp for schedule(static)
    for (int64_t r = 0; r < runs; ++r) {
        const melt_run *run = &m->runs[r];
        const int x0 = run->x0, n = run->x1 - run->x0;
        int64_t base, nbr[4];
        neighbour_rows(m, run, &base, nbr);
        int faces = 0;
        for (int k = 0; k < 4; ++k) faces |= row_faces(n, mat + nbr[k] + x0);
        const int64_t left = base + x0 - 1, right = base + run->x1;
        const int ends_fixed = (x0 > 0 && is_fixed(mat[left])) || (run->x1 < nx && is_fixed(mat[right]));
        /* Most runs touch no object or ground: their fix_g, fix_t are never read (full_work reads all). */
        int kind = (faces & ROW_HAS_FIXED || ends_fixed ? RUN_FIXED : 0) | (faces & ROW_HAS_OTHER ? RUN_MASKED : 0);
        if (kind & RUN_FIXED || m->def.full_work) {
            double *fg = m->fix_g + run->start, *ft = m->fix_t + run->start;
            for (int i = 0; i < n; ++i) fg[i] = ft[i] = 0.0;
            /* Neighbours across the sides and the bottom mirror to the voxel itself (snow) and the
             * one above the top is air: neither is fixed (neighbour_rows gives the row itself). */
            if (x0 > 0) fixed_sums(1, mat + left, T + left, go, gg, fg, ft);
            if (run->x1 < nx) fixed_sums(1, mat + right, T + right, go, gg, fg + n - 1, ft + n - 1);
            for (int k = 0; k < 4; ++k) fixed_sums(n, mat + nbr[k] + x0, T + nbr[k] + x0, go, gg, fg, ft);
        }
        /* full_work: every run takes the kernel that loads everything (the shortcut test compares). */
        m->run_kind[r] = (uint8_t)(m->def.full_work ? RUN_FIXED | RUN_MASKED : kind);
    }
}

/* One forward-Euler conduction step of length `dt` from `src` into `dst`
 * (eq. 12; full grids, only snow voxels written), with fixed_faces() done
 * for the same dt, followed on the run's surface voxels by `relaxations`
 * (0..2) half-sub-step relaxations: the end of this sub-step's Strang split
 * and the start of the next one, fused so that neither needs a pass of its
 * own. With `voxels` (the last sub-step) the run is also rounded into the
 * grid's float32 temperatures while it is in cache. A neighbour beyond a side or the bottom is the voxel itself (mirror),
 * one above the top is air: both give exactly zero flux. Non-snow
 * neighbours enter only through fix_g/fix_t (their is_snow is 0), so what
 * `src` holds there only has to be finite. Snow faces conduct with
 * gs * is_snow: float loads, where the material bytes would need slow
 * byte-to-float conversions (SSE2). */
static void conduct(snow_melt *m, double dt, const double *src, double *dst, int relaxations, float *voxels)
{
    const double gs = m->g[SNOW_SNOW] * dt / m->heat_cap;
    const int nx = m->nx;
    const int64_t runs = m->run_count;
#pragma omp for schedule(static)
    for (int64_t r = 0; r < runs; ++r) {
        const melt_run *run = &m->runs[r];
        int64_t base, nb[4];
        neighbour_rows(m, run, &base, nb);
        int64_t ym = nb[0], yp = nb[1], zm = nb[2], zp = nb[3];
        /* One pointer per neighbouring row keeps the loads contiguous. */
        const double *tc = src + base, *ta = src + ym, *tb = src + yp, *td = src + zm, *tu = src + zp;
        const float *sn = m->is_snow, *mc = sn + base, *ma = sn + ym, *mb = sn + yp, *md = sn + zm, *mu = sn + zp;
        double *o = dst + base;
        const double *fg = m->fix_g + run->start - run->x0, *ft = m->fix_t + run->start - run->x0;
        /* Inside the run both x-neighbours are snow; its two ends check. */
        int x0 = run->x0, x1 = run->x1;
        for (int end = 0; end < 2; ++end) {
            int x = end ? x1 - 1 : x0;
            if (end && x == x0) break;
            double t = tc[x];
            int xl = x > 0 ? x - 1 : x, xr = x < nx - 1 ? x + 1 : x;
            double acc = (gs * mc[xl]) * (tc[xl] - t) + (gs * mc[xr]) * (tc[xr] - t);
            acc += (gs * ma[x]) * (ta[x] - t) + (gs * mb[x]) * (tb[x] - t);
            acc += (gs * md[x]) * (td[x] - t) + (gs * mu[x]) * (tu[x] - t);
            double f = m->run_kind[r] & RUN_FIXED ? ft[x] - fg[x] * t : 0.0 - 0.0 * t;
            o[x] = t + (acc + f);
        }
        if (x1 - x0 > 2)
            ROW_KERNELS[m->run_kind[r]](x1 - x0 - 2, tc + x0 + 1, ta + x0 + 1, tb + x0 + 1, td + x0 + 1,
                                        tu + x0 + 1, ma + x0 + 1, mb + x0 + 1, md + x0 + 1, mu + x0 + 1,
                                        fg + x0 + 1, ft + x0 + 1, o + x0 + 1, gs);
        for (int64_t i = m->run_surf[r]; relaxations > 0 && i < m->run_surf[r + 1]; i += m->spans[i].n) {
            const melt_span *sp = &m->spans[i];
            relax_span(sp->n, dst + sp->idx, m->relax_teq + sp->first, m->relax_decay + sp->first, relaxations);
        }
        if (voxels != NULL) {
            round_row(x1 - x0, o + x0, voxels + base + x0);
            m->run_melts[r] = (uint8_t)row_may_melt(x1 - x0, o + x0, m->melt_fraction != NULL);
        }
    }
}

/* round_runs and relax are worksharing loops (as is conduct): called inside
 * a parallel region they split their rows among its threads, outside it
 * they run on the calling thread. */
static void round_runs(snow_melt *m, const double *T)
{
    const int64_t runs = m->run_count;
#pragma omp for schedule(static)
    for (int64_t r = 0; r < runs; ++r) {
        const melt_run *run = &m->runs[r];
        int64_t at = ((int64_t)run->z * m->ny + run->y) * m->nx + run->x0;
        round_row(run->x1 - run->x0, T + at, m->grid->temperature + at);
        m->run_melts[r] = (uint8_t)row_may_melt(run->x1 - run->x0, T + at, m->melt_fraction != NULL);
    }
}

static void relax(snow_melt *m, double *T)
{
    const int64_t runs = m->run_count;
#pragma omp for schedule(static)
    for (int64_t r = 0; r < runs; ++r)
        for (int64_t i = m->run_surf[r]; i < m->run_surf[r + 1]; i += m->spans[i].n) {
            const melt_span *sp = &m->spans[i];
            relax_span(sp->n, T + sp->idx, m->relax_teq + sp->first, m->relax_decay + sp->first, 1);
        }
}

snow_status melt_heat_surface(snow_melt *m)
{
    const int64_t ns = m->surf_count;
    if (ns > m->relax_cap) {
        double *te = realloc(m->relax_teq, (size_t)ns * sizeof *te);
        if (te) m->relax_teq = te;
        double *de = realloc(m->relax_decay, (size_t)ns * sizeof *de);
        if (de) m->relax_decay = de;
        SNOW_RETURN_IF(!te || !de, SNOW_ERR_NOMEM, "melt: out of memory for %lld surface voxels", (long long)ns);
        m->relax_cap = ns;
    }
    return SNOW_OK;
}

double melt_heat_substep(const snow_melt *m)
{
    return m->def.dt / melt_substeps(m, m->def.dt);
}

snow_status melt_heat(snow_melt *m, int64_t *substeps)
{
    double *T = m->temp, *A = m->t_alt;
    float *voxels = m->grid->temperature;
    const double dt = m->def.dt;
    const int64_t ns = m->surf_count;
    const int parallel = m->snow_count > MELT_PARALLEL_MIN;
    int n = 1;
    if (!m->def.explicit_update) {
        n = melt_substeps(m, dt);
        SNOW_RETURN_IF(n > m->def.max_substeps, SNOW_ERR_UNSTABLE,
                       "melt dt = %g s needs %d conduction sub-steps, more than max_substeps = %d (allowed 1..%d)",
                       dt, n, m->def.max_substeps, SNOW_MELT_SUBSTEPS_MAX);
    }
    if (m->def.explicit_update) {
#pragma omp parallel if (parallel)
        {
            fixed_faces(m, dt);
            conduct(m, dt, T, A, 0, NULL);
#pragma omp for schedule(static)
            for (int64_t i = 0; i < ns; ++i) {
                const melt_surface *sv = &m->surf[i];
                A[sv->idx] += dt * sv->k_relax * (sv->t_eq - T[sv->idx]);
            }
            round_runs(m, A);
        }
        m->temp = A;
        m->t_alt = T;
        *substeps = 1;
        return SNOW_OK;
    }
    const double h = melt_heat_substep(m); /* dt / n, the length the rays phase made the decays for */
    /* Strang splitting: half a relaxation, the conduction, half a relaxation
     * (the rays phase made each surface voxel's t_eq and half-sub-step
     * factor, melt_heat_surface). One team for all sub-steps; each phase is
     * a worksharing loop with its barrier. The sub-steps alternate between
     * temp and t_alt (no copy back; an odd count swaps the two), the last
     * one also rounding into the grid's float32 voxels. */
#pragma omp parallel if (parallel)
    {
        fixed_faces(m, h);
        relax(m, T);
        for (int s = 0; s < n; ++s)
            conduct(m, h, s % 2 ? A : T, s % 2 ? T : A, s == n - 1 ? 1 : 2, s == n - 1 ? voxels : NULL);
    }
    if (n % 2) {
        m->temp = A;
        m->t_alt = T;
    }
    *substeps = n;
    return SNOW_OK;
}

int64_t melt_melting(snow_melt *m)
{
    uint8_t *mat = m->grid->material;
    double *T = m->temp;
    float *voxels = m->grid->temperature;
    uint32_t *dep = m->grid->deposit_step;
    float *frac = m->melt_fraction;
    const float t_air = (float)m->def.t_air;
    /* Fraction of L m gained per kelvin above 0 C. */
    const double per_kelvin = m->def.snow_heat_capacity / m->def.latent_heat_value;
    const int64_t runs = m->run_count;
    const uint32_t now = (uint32_t)(m->melt_step + 1);
    int64_t melted = 0;
    /* The runs on all threads (split as the heat split them, whose last
     * pass flagged them), then the melted voxels listed serially in run
     * order: the same list for any thread count. */
#pragma omp parallel for schedule(static) reduction(+ : melted) if (m->snow_count > MELT_PARALLEL_MIN)
    for (int64_t r = 0; r < runs; ++r) {
        if (!m->run_melts[r]) continue; /* no voxel above (or at) the threshold: the heat's last pass says */
        const melt_run *run = &m->runs[r];
        int64_t base = ((int64_t)run->z * m->ny + run->y) * m->nx, n = 0;
        for (int64_t idx = base + run->x0; idx < base + run->x1; ++idx) {
            if (!melts(T[idx], frac != NULL)) continue;
            if (frac != NULL) {
                frac[idx] += (float)(per_kelvin * T[idx]);
                T[idx] = 0.0;
                voxels[idx] = 0.0f;
                if (frac[idx] < 1.0f) continue;
                frac[idx] = 0.0f;
            }
            mat[idx] = SNOW_AIR;
            m->is_snow[idx] = 0.0f;
            voxels[idx] = t_air;
            if (dep) dep[idx] = 0;
            m->changed[idx] = now; /* the first change of the step (melt_mark_changed's stamp) */
            ++n;
        }
        m->run_melts[r] = (uint8_t)(n > 0); /* now: it melted a voxel (melt_rebuild_runs) */
        melted += n;
    }
    /* A run held only snow: its air now is what melted, each voxel once. */
    for (int64_t r = 0; r < runs && melted > 0; ++r) {
        if (!m->run_melts[r]) continue;
        const melt_run *run = &m->runs[r];
        int64_t base = ((int64_t)run->z * m->ny + run->y) * m->nx;
        for (int64_t idx = base + run->x0; idx < base + run->x1; ++idx)
            if (mat[idx] == SNOW_AIR) melt_list_changed(m, idx);
    }
    if (melted > 0 && m->snow_dirty == 0) m->snow_dirty = 1;
    return melted;
}

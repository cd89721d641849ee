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
 * explicit_update: the thesis's single forward-Euler step of everything. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "melt_internal.h"

/* Below this many snow voxels a step is too small to share: a parallel
 * region would cost more than it saves (and threads only change speed). */
enum { MELT_PARALLEL_MIN = 2048 };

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

/* snow_dirty 1: only melting happened, so the new runs lie inside the old
 * ones; 2 (or no runs yet): voxels moved, scan the grid. */
snow_status melt_rebuild_runs(snow_melt *m)
{
    const uint8_t *mat = m->grid->material;
    if (m->snow_dirty == 1) {
        int64_t old_count = m->run_count;
        melt_run *old = malloc((size_t)(old_count > 0 ? old_count : 1) * sizeof *old);
        SNOW_RETURN_IF(old == NULL, SNOW_ERR_NOMEM, "melt: out of memory for the snow runs");
        memcpy(old, m->runs, (size_t)old_count * sizeof *old);
        m->run_count = m->snow_count = 0;
        snow_status rc = SNOW_OK;
        for (int64_t r = 0; rc == SNOW_OK && r < old_count; ++r) {
            const uint8_t *row = mat + ((int64_t)old[r].z * m->ny + old[r].y) * m->nx;
            rc = scan_row(m, row, old[r].x0, old[r].x1, old[r].y, old[r].z);
        }
        free(old);
        SNOW_FORWARD(rc);
    } else {
        m->run_count = m->snow_count = 0;
        for (int z = 0; z < m->nz; ++z)
            for (int y = 0; y < m->ny; ++y)
                SNOW_FORWARD(scan_row(m, mat + ((int64_t)z * m->ny + y) * m->nx, 0, m->nx, y, z));
    }
    m->snow_dirty = 0;
    if (m->snow_count > m->t_new_cap) {
        float *t = realloc(m->t_new, (size_t)m->snow_count * sizeof *t);
        if (t) m->t_new = t;
        float *fg = realloc(m->fix_g, (size_t)m->snow_count * sizeof *fg);
        if (fg) m->fix_g = fg;
        float *ft = realloc(m->fix_t, (size_t)m->snow_count * sizeof *ft);
        if (ft) m->fix_t = ft;
        SNOW_RETURN_IF(!t || !fg || !ft, SNOW_ERR_NOMEM, "melt: out of memory for %lld snow temperatures",
                       (long long)m->snow_count);
        m->t_new_cap = m->snow_count;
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

/* Snow neighbours conduct with gs; air with 0. One select, which gcc
 * if-converts, so the row loop vectorises (a table lookup does not). */
static inline float snow_face(uint8_t k, float gs)
{
    return k == SNOW_SNOW ? gs : 0.0f;
}

/* The fixed part of every snow voxel's conduction for a step of `dt`:
 * objects and ground keep their temperatures, so their faces give
 * fix_t - fix_g * T with fix_g = sum g_k dt/C and fix_t = sum g_k dt/C T_k.
 * Computed once per step (the geometry changes once per step); the
 * sub-steps then only look at snow neighbours. */
static void fixed_faces(snow_melt *m, double dt)
{
    const uint8_t *mat = m->grid->material;
    const float *T = m->grid->temperature;
    const double go = m->g[SNOW_OBJECT] * dt / m->heat_cap, gg = m->g[SNOW_GROUND] * dt / m->heat_cap;
    const int nx = m->nx, ny = m->ny, nz = m->nz;
    const int64_t plane = m->plane, runs = m->run_count;
#pragma omp for schedule(static)
    for (int64_t r = 0; r < runs; ++r) {
        const melt_run *run = &m->runs[r];
        int64_t base = ((int64_t)run->z * ny + run->y) * nx;
        for (int x = run->x0; x < run->x1; ++x) {
            int64_t idx = base + x;
            /* Neighbours across the sides and the bottom mirror to the voxel itself (snow) and the
             * one above the top is air: neither is fixed. */
            int64_t nb[6];
            int n = 0;
            if (x > 0) nb[n++] = idx - 1;
            if (x < nx - 1) nb[n++] = idx + 1;
            if (run->y > 0) nb[n++] = idx - nx;
            if (run->y < ny - 1) nb[n++] = idx + nx;
            if (run->z > 0) nb[n++] = idx - plane;
            if (run->z < nz - 1) nb[n++] = idx + plane;
            double fg = 0.0, ft = 0.0;
            for (int k = 0; k < n; ++k) {
                uint8_t mk = mat[nb[k]];
                double g = mk == SNOW_OBJECT ? go : mk == SNOW_GROUND ? gg : 0.0;
                fg += g;
                ft += g * T[nb[k]];
            }
            int64_t p = run->start + (x - run->x0);
            m->fix_g[p] = (float)fg;
            m->fix_t[p] = (float)ft;
        }
    }
}

/* The inside of a run, where both x-neighbours are snow. Its own function
 * with restrict pointers: twelve streams are more than gcc will check for
 * aliasing before vectorising. */
static void row_inside(int n, const float *restrict tc, const float *restrict ta, const float *restrict tb,
                       const float *restrict td, const float *restrict tu, const uint8_t *restrict ma,
                       const uint8_t *restrict mb, const uint8_t *restrict md, const uint8_t *restrict mu,
                       const float *restrict fg, const float *restrict ft, float *restrict o, float gs)
{
    for (int x = 0; x < n; ++x) {
        float t = tc[x];
        float acc = gs * (tc[x - 1] - t) + gs * (tc[x + 1] - t);
        acc += snow_face(ma[x], gs) * (ta[x] - t) + snow_face(mb[x], gs) * (tb[x] - t);
        acc += snow_face(md[x], gs) * (td[x] - t) + snow_face(mu[x], gs) * (tu[x] - t);
        o[x] = t + (acc + (ft[x] - fg[x] * t));
    }
}

/* One forward-Euler conduction step of length `dt` into t_new (eq. 12),
 * with fixed_faces() done for the same dt. A neighbour beyond a side or the
 * bottom is the voxel itself (mirror), one above the top is air: both give
 * exactly zero flux. */
static void conduct(snow_melt *m, double dt)
{
    const uint8_t *mat = m->grid->material;
    const float *T = m->grid->temperature;
    float *out = m->t_new;
    const float gs = (float)(m->g[SNOW_SNOW] * dt / m->heat_cap);
    const int nx = m->nx, ny = m->ny, nz = m->nz;
    const int64_t plane = m->plane;
    const int64_t runs = m->run_count;
#pragma omp for schedule(static)
    for (int64_t r = 0; r < runs; ++r) {
        const melt_run *run = &m->runs[r];
        int64_t base = ((int64_t)run->z * ny + run->y) * nx;
        int64_t ym = run->y > 0 ? base - nx : base, yp = run->y < ny - 1 ? base + nx : base;
        int64_t zm = run->z > 0 ? base - plane : base, zp = run->z < nz - 1 ? base + plane : base;
        /* One pointer per neighbouring row keeps the loads contiguous. */
        const float *tc = T + base, *ta = T + ym, *tb = T + yp, *td = T + zm, *tu = T + zp;
        const uint8_t *mc = mat + base, *ma = mat + ym, *mb = mat + yp, *md = mat + zm, *mu = mat + zp;
        float *o = out + run->start - run->x0;
        const float *fg = m->fix_g + run->start - run->x0, *ft = m->fix_t + run->start - run->x0;
        /* Inside the run both x-neighbours are snow; its two ends check. */
        int x0 = run->x0, x1 = run->x1;
        for (int end = 0; end < 2; ++end) {
            int x = end ? x1 - 1 : x0;
            if (end && x == x0) break;
            float t = tc[x];
            int xl = x > 0 ? x - 1 : x, xr = x < nx - 1 ? x + 1 : x;
            float acc = snow_face(mc[xl], gs) * (tc[xl] - t) + snow_face(mc[xr], gs) * (tc[xr] - t);
            acc += snow_face(ma[x], gs) * (ta[x] - t) + snow_face(mb[x], gs) * (tb[x] - t);
            acc += snow_face(md[x], gs) * (td[x] - t) + snow_face(mu[x], gs) * (tu[x] - t);
            o[x] = t + (acc + (ft[x] - fg[x] * t));
        }
        if (x1 - x0 > 2)
            row_inside(x1 - x0 - 2, tc + x0 + 1, ta + x0 + 1, tb + x0 + 1, td + x0 + 1, tu + x0 + 1, ma + x0 + 1,
                       mb + x0 + 1, md + x0 + 1, mu + x0 + 1, fg + x0 + 1, ft + x0 + 1, o + x0 + 1, gs);
    }
}

/* conduct, write_back and relax are worksharing loops: called inside a
 * parallel region they split their rows among its threads, outside it they
 * run on the calling thread. */
static void write_back(snow_melt *m)
{
    float *T = m->grid->temperature;
    const int64_t runs = m->run_count;
#pragma omp for schedule(static)
    for (int64_t r = 0; r < runs; ++r) {
        const melt_run *run = &m->runs[r];
        int64_t base = ((int64_t)run->z * m->ny + run->y) * m->nx;
        memcpy(T + base + run->x0, m->t_new + run->start, (size_t)(run->x1 - run->x0) * sizeof(float));
    }
}

static void relax(snow_melt *m)
{
    float *T = m->grid->temperature;
    const int64_t ns = m->surf_count;
#pragma omp for schedule(static)
    for (int64_t i = 0; i < ns; ++i) {
        const melt_surface *sv = &m->surf[i];
        T[sv->idx] = (float)(sv->t_eq + (T[sv->idx] - sv->t_eq) * sv->decay);
    }
}

snow_status melt_heat(snow_melt *m, int64_t *substeps)
{
    float *T = m->grid->temperature;
    const double dt = m->def.dt;
    const int64_t ns = m->surf_count;
    const int parallel = m->snow_count > MELT_PARALLEL_MIN;
    if (m->def.explicit_update) {
#pragma omp parallel if (parallel)
        {
            fixed_faces(m, dt);
            conduct(m, dt);
#pragma omp for schedule(static)
            for (int64_t i = 0; i < ns; ++i) {
                const melt_surface *sv = &m->surf[i];
                m->t_new[sv->pos] += (float)(dt * sv->k_relax * (sv->t_eq - T[sv->idx]));
            }
            write_back(m);
        }
        *substeps = 1;
        return SNOW_OK;
    }
    int n = melt_substeps(m, dt);
    SNOW_RETURN_IF(n > m->def.max_substeps, SNOW_ERR_UNSTABLE,
                   "melt dt = %g s needs %d conduction sub-steps, more than max_substeps = %d (allowed 1..%d)",
                   dt, n, m->def.max_substeps, SNOW_MELT_SUBSTEPS_MAX);
    double h = dt / n;
    /* Strang splitting: half a relaxation, the conduction, half a relaxation;
     * the exact relaxation factor of half a sub-step, per surface voxel. */
    for (int64_t i = 0; i < ns; ++i) m->surf[i].decay = exp(-m->surf[i].k_relax * 0.5 * h);
    /* One team for all sub-steps; each phase is a worksharing loop with its barrier. */
#pragma omp parallel if (parallel)
    {
        fixed_faces(m, h);
        for (int s = 0; s < n; ++s) {
            relax(m);
            conduct(m, h);
            write_back(m);
            relax(m);
        }
    }
    *substeps = n;
    return SNOW_OK;
}

int64_t melt_melting(snow_melt *m)
{
    uint8_t *mat = m->grid->material;
    float *T = m->grid->temperature;
    uint32_t *dep = m->grid->deposit_step;
    /* Fraction of L m gained per kelvin above 0 C. */
    const double per_kelvin = m->def.snow_heat_capacity / m->def.latent_heat_value;
    int64_t melted = 0;
    for (int64_t r = 0; r < m->run_count; ++r) {
        const melt_run *run = &m->runs[r];
        int64_t base = ((int64_t)run->z * m->ny + run->y) * m->nx;
        for (int64_t idx = base + run->x0; idx < base + run->x1; ++idx) {
            if (m->melt_fraction != NULL) {
                if (T[idx] <= 0.0f) continue;
                m->melt_fraction[idx] += (float)(per_kelvin * T[idx]);
                T[idx] = 0.0f;
                if (m->melt_fraction[idx] < 1.0f) continue;
                m->melt_fraction[idx] = 0.0f;
            } else if (T[idx] < 0.0f) {
                continue;
            }
            mat[idx] = SNOW_AIR;
            T[idx] = (float)m->def.t_air;
            if (dep) dep[idx] = 0;
            melt_mark_changed(m, idx);
            ++melted;
        }
    }
    if (melted > 0 && m->snow_dirty == 0) m->snow_dirty = 1;
    return melted;
}

/* The melt stage: set-up, the fixed sequence of phases of a step (rays,
 * heat, melting, collapse; each timed), the melt clock and provenance. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "melt_internal.h"

static const char *CLOCK_PATH = "melt/clock";            /* f64 [2]: melt seconds, melt steps */
static const char *FRACTION_PATH = "melt/melt_fraction"; /* f32 [nz,ny,nx]: latent heat taken / (L m) */
static const char *SUN_PATH = "melt/sun";                /* f64 [2]: sun azimuth, elevation at the clock, degrees */

void melt_mark_changed(snow_melt *m, int64_t idx)
{
    uint32_t now = (uint32_t)(m->melt_step + 1);
    if (m->changed[idx] == now) return;
    m->changed[idx] = now;
    melt_list_changed(m, idx);
}

void melt_list_changed(snow_melt *m, int64_t idx)
{
    if (m->changed_count == m->changed_cap) {
        int64_t cap = m->changed_cap ? 2 * m->changed_cap : 4096;
        int64_t *p = realloc(m->changed_list, (size_t)cap * sizeof *p);
        if (p == NULL) {
            m->failed = SNOW_ERR_NOMEM;
            return;
        }
        m->changed_list = p;
        m->changed_cap = cap;
    }
    m->changed_list[m->changed_count++] = idx;
}

static snow_status init_temperature(snow_melt *m)
{
    snow_grid *g = m->grid;
    if (g->temperature != NULL) return SNOW_OK; /* the file's values win */
    SNOW_FORWARD(snow_grid_add_temperature(g, (float)m->def.t_air));
    const float fill[SNOW_MATERIAL_COUNT] = {(float)m->def.t_air, (float)m->def.t_snow_initial,
                                             (float)m->def.t_object, (float)m->def.t_ground};
    for (int64_t i = 0; i < m->count; ++i) g->temperature[i] = fill[g->material[i]];
    return SNOW_OK;
}

static snow_status load_state(snow_melt *m)
{
    snow_dtype dt;
    int ndim;
    int64_t shape[4];
    const double *clock = snow_grid_array(m->grid, CLOCK_PATH, &dt, &ndim, shape);
    if (clock != NULL) {
        SNOW_RETURN_IF(dt != SNOW_DTYPE_F64 || ndim != 1 || shape[0] != 2, SNOW_ERR_FORMAT,
                       "melt: /%s must be float64 [2] (melt seconds, melt steps)", CLOCK_PATH);
        SNOW_RETURN_IF(!snow_is_finite(clock[0]) || clock[0] < 0 || !(clock[1] >= 0 && clock[1] < 4e9) ||
                           clock[1] != floor(clock[1]),
                       SNOW_ERR_FORMAT, "melt: /%s = (%g, %g) is not a clock (seconds >= 0, whole steps)",
                       CLOCK_PATH, clock[0], clock[1]);
        m->elapsed = clock[0];
        m->melt_step = (int64_t)clock[1];
    }
    if (!m->def.latent_heat) return SNOW_OK;
    m->melt_fraction = calloc((size_t)m->count, sizeof *m->melt_fraction);
    SNOW_RETURN_IF(m->melt_fraction == NULL, SNOW_ERR_NOMEM, "melt: out of memory for the latent heat state");
    const float *frac = snow_grid_array(m->grid, FRACTION_PATH, &dt, &ndim, shape);
    if (frac != NULL) {
        SNOW_RETURN_IF(dt != SNOW_DTYPE_F32 || ndim != 3 || shape[0] != m->nz || shape[1] != m->ny ||
                           shape[2] != m->nx,
                       SNOW_ERR_FORMAT, "melt: /%s must be float32 [nz, ny, nx] like the voxels", FRACTION_PATH);
        for (int64_t i = 0; i < m->count; ++i) {
            SNOW_RETURN_IF(!(frac[i] >= 0.0f && frac[i] < 1.0f), SNOW_ERR_FORMAT,
                           "melt: /%s[%lld] = %g is outside [0, 1)", FRACTION_PATH, (long long)i, frac[i]);
            m->melt_fraction[i] = frac[i];
        }
    }
    return SNOW_OK;
}

snow_status snow_melt_create(snow_grid *grid, const snow_melt_def *def, snow_melt **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "snow_melt_create: out is NULL");
    *out = NULL;
    SNOW_RETURN_IF(grid == NULL, SNOW_ERR_ARGUMENT, "snow_melt_create: grid is NULL");
    SNOW_FORWARD(snow_melt_def_validate(def));
    SNOW_FORWARD(snow_grid_validate(grid)); /* material codes and finite temperatures: a caller may have written any */
    SNOW_RETURN_IF(grid->count > MELT_HIT_SNOW, SNOW_ERR_LIMIT, "melt: %lld voxels; the ray cache indexes at most %d",
                   (long long)grid->count, (int)MELT_HIT_SNOW);
    if (def->explicit_update) {
        double cond, update;
        SNOW_FORWARD(snow_melt_explicit_limits(def, grid->voxel_size, &cond, &update));
        SNOW_RETURN_IF(def->dt > update, SNOW_ERR_UNSTABLE,
                       "melt: the explicit update is unstable for dt = %g s; its limit here is %g s "
                       "(conduction alone: %g s); drop explicit_update for the unconditionally stable default",
                       def->dt, update, cond);
    }
    snow_melt *m = calloc(1, sizeof *m);
    SNOW_RETURN_IF(m == NULL, SNOW_ERR_NOMEM, "melt: out of memory");
    m->grid = grid;
    m->def = *def;
    m->nx = grid->nx;
    m->ny = grid->ny;
    m->nz = grid->nz;
    m->count = grid->count;
    m->plane = (int64_t)grid->nx * grid->ny;
    m->d = grid->voxel_size;
    m->heat_cap = def->snow_heat_capacity * def->snow_density * m->d * m->d * m->d;
    /* Eq. 12: lambda_vk A/d with lambda_vk the mean of both sides, A = d^2. */
    m->g[SNOW_AIR] = 0.0;
    m->g[SNOW_SNOW] = def->snow_conductivity * m->d;
    m->g[SNOW_OBJECT] = 0.5 * (def->snow_conductivity + def->object_conductivity) * m->d;
    m->g[SNOW_GROUND] = 0.5 * (def->snow_conductivity + def->ground_conductivity) * m->d;
    melt_sun_def(def, &m->sun);
    m->first_step = 1;
    m->snow_dirty = 2;
    m->created = omp_get_wtime();
    snow_status rc = init_temperature(m);
    if (rc == SNOW_OK) rc = load_state(m);
    if (rc == SNOW_OK) rc = melt_heat_init(m);
    if (rc == SNOW_OK) {
        m->changed = calloc((size_t)m->count, sizeof *m->changed);
        m->stamp = calloc((size_t)m->count, sizeof *m->stamp);
        if (m->changed == NULL || m->stamp == NULL) rc = snow_fail(SNOW_ERR_NOMEM, "melt: out of memory for %lld voxels",
                                                                   (long long)m->count);
    }
    if (rc == SNOW_OK) rc = melt_rays_init(m);
    if (rc == SNOW_OK) rc = melt_rebuild_runs(m);
    if (rc != SNOW_OK) {
        snow_melt_free(m);
        return rc;
    }
    melt_bounds_init(m);
    if (m->bounds.occ != NULL && (m->rows = malloc(sizeof *m->rows)) != NULL) melt_rows_init(m->rows, m->bounds.occ);
    m->object_max_t = -INFINITY;
    for (int64_t i = 0; i < m->count; ++i) {
        uint8_t k = grid->material[i];
        if ((k == SNOW_OBJECT || k == SNOW_GROUND) && grid->temperature[i] > m->object_max_t)
            m->object_max_t = grid->temperature[i];
    }
    m->profile.initial_snow = m->snow_count;
    m->profile.remaining = m->snow_count;
    *out = m;
    return SNOW_OK;
}

/* The sun at the middle of the step (SPA, melt_sun.c). */
static snow_status sun_now(const snow_melt *m, double sun[3])
{
    snow_sun s;
    SNOW_FORWARD(snow_sun_position(&m->sun, m->elapsed + 0.5 * m->def.dt, &s));
    memcpy(sun, s.direction, sizeof s.direction);
    return SNOW_OK;
}

snow_status snow_melt_step(snow_melt *m)
{
    SNOW_RETURN_IF(m == NULL, SNOW_ERR_ARGUMENT, "snow_melt_step: melt is NULL");
    /* Between steps a caller (a callback) may have written any value into
     * the arrays; a code >= 4 would stall the collapse. One cheap pass, on all threads. */
    SNOW_FORWARD(grid_validate(m->grid, 1));
    double t0 = omp_get_wtime();
    double sun[3];
    SNOW_FORWARD(sun_now(m, sun));
    if (m->snow_dirty) SNOW_FORWARD(melt_rebuild_runs(m));
    SNOW_FORWARD(melt_rays_update(m, sun));
    double t1 = omp_get_wtime();
    int64_t sub = 0;
    SNOW_FORWARD(melt_heat(m, &sub));
    double t2 = omp_get_wtime();
    m->changed_count = 0;
    m->profile.melted += melt_melting(m);
    SNOW_RETURN_IF(m->failed != SNOW_OK, m->failed, "melt: out of memory for changed voxels");
    if (m->snow_dirty) SNOW_FORWARD(melt_rebuild_runs(m));
    double t3 = omp_get_wtime();
    if (m->def.collapse) {
        int full = m->first_step || m->def.full_work;
        if (full || m->changed_count > 0) SNOW_FORWARD(melt_collapse(m, full));
        if (m->snow_dirty) SNOW_FORWARD(melt_rebuild_runs(m));
    }
    double t4 = omp_get_wtime();
    m->first_step = 0;
    m->elapsed += m->def.dt;
    m->melt_step += 1;
    SNOW_FORWARD(snow_grid_set_clock(m->grid, m->grid->time + m->def.dt, m->grid->step + 1));
    snow_melt_profile *p = &m->profile;
    p->rays_s += t1 - t0;
    p->conduction_s += t2 - t1;
    p->melting_s += t3 - t2;
    p->collapse_s += t4 - t3;
    p->total_s += t4 - t0;
    p->steps += 1;
    p->substeps += sub;
    p->remaining = m->snow_count;
    return SNOW_OK;
}

snow_status snow_melt_sync(snow_melt *m)
{
    SNOW_RETURN_IF(m == NULL, SNOW_ERR_ARGUMENT, "snow_melt_sync: melt is NULL");
    const double clock[2] = {m->elapsed, (double)m->melt_step};
    const int64_t two = 2;
    SNOW_FORWARD(snow_grid_set_array(m->grid, CLOCK_PATH, SNOW_DTYPE_F64, 1, &two, clock));
    /* The sun at the clock, so that a state saved between steps (snowtool
     * melt --states) is lit by its own sun, not the last run's (docs/format.md). */
    snow_sun sun;
    SNOW_FORWARD(snow_sun_position(&m->sun, m->elapsed, &sun));
    const double angles[2] = {sun.azimuth, sun.elevation};
    SNOW_FORWARD(snow_grid_set_array(m->grid, SUN_PATH, SNOW_DTYPE_F64, 1, &two, angles));
    SNOW_FORWARD(melt_heat_sync(m));
    if (m->melt_fraction != NULL) {
        const int64_t shape[3] = {m->nz, m->ny, m->nx};
        SNOW_FORWARD(snow_grid_set_array(m->grid, FRACTION_PATH, SNOW_DTYPE_F32, 3, shape, m->melt_fraction));
    }
    return SNOW_OK;
}

snow_status snow_melt_record(snow_melt *m)
{
    SNOW_FORWARD(snow_melt_sync(m));
    const snow_melt_def *d = &m->def;
    snow_history_entry *e;
    /* The sun at the melt clock: what a picture of this grid is lit by (render). */
    snow_sun sun;
    SNOW_FORWARD(snow_sun_position(&m->sun, m->elapsed, &sun));
    SNOW_FORWARD(snow_grid_history_append(m->grid, "melt", &e));
    /* The parameters from the def's table, then what the run did ("steps":
     * the steps taken, which an interrupted run makes fewer than asked). */
    SNOW_FORWARD(melt_record_def(d, e));
    const struct { const char *key; double v; } reals[] = {
        {"sun_azimuth", sun.azimuth}, {"sun_elevation", sun.elevation}, {"melt_time_s", m->elapsed},
        {"rays_s", m->profile.rays_s}, {"conduction_s", m->profile.conduction_s},
        {"melting_s", m->profile.melting_s}, {"collapse_s", m->profile.collapse_s},
        {"wall_time_s", omp_get_wtime() - m->created},
    };
    const struct { const char *key; int64_t v; } ints[] = {
        {"steps", m->profile.steps}, {"melt_step", m->melt_step}, {"substeps", m->profile.substeps},
        {"initial_snow", m->profile.initial_snow}, {"melted", m->profile.melted}, {"lost", m->profile.lost},
        {"remaining", m->profile.remaining}, {"interrupted", m->interrupted},
    };
    for (size_t i = 0; i < sizeof reals / sizeof reals[0]; ++i)
        SNOW_FORWARD(snow_history_set_double(e, reals[i].key, reals[i].v));
    for (size_t i = 0; i < sizeof ints / sizeof ints[0]; ++i)
        SNOW_FORWARD(snow_history_set_int(e, ints[i].key, ints[i].v));
    return SNOW_OK;
}

void snow_melt_get_profile(const snow_melt *m, snow_melt_profile *out)
{
    if (m == NULL || out == NULL) return;
    *out = m->profile;
}

void snow_melt_free(snow_melt *m)
{
    if (m == NULL) return;
    free(m->runs);
    free(m->temp);
    free(m->t_alt);
    free(m->is_snow);
    free(m->run_surf);
    free(m->run_kind);
    free(m->run_melts);
    free(m->relax_teq);
    free(m->relax_decay);
    free(m->spans);
    free(m->fix_g);
    free(m->fix_t);
    free(m->surf);
    free(m->scan_mask);
    free(m->scan_first);
    free(m->scan_new);
    free(m->slot_of);
    free(m->slots);
    free(m->ray_hit);
    free(m->ray_dist);
    free(m->dirs);
    free(m->rows);
    melt_bounds_free(&m->bounds);
    free(m->free_slots);
    free(m->brick_changed);
    free(m->slab_changed);
    free(m->changed);
    free(m->changed_list);
    free(m->changed_bits);
    free(m->stamp);
    free(m->queue);
    free(m->members);
    free(m->melt_fraction);
    free(m);
}

snow_status snow_melt_run(snow_grid *grid, const snow_melt_def *def, snow_melt_profile *profile)
{
    snow_melt *m;
    SNOW_FORWARD(snow_melt_create(grid, def, &m));
    snow_status rc = SNOW_OK;
    int done = 0;
    for (; rc == SNOW_OK && done < def->steps && !m->interrupted; ++done) {
        rc = snow_melt_step(m);
        /* The hook sees a whole step, synced: it may save the grid as a frame. */
        if (rc == SNOW_OK && def->progress.fn != NULL) {
            rc = snow_melt_sync(m);
            if (rc == SNOW_OK && def->progress.fn(def->progress.user, "melt", done + 1, def->steps) != 0)
                m->interrupted = 1;
        }
    }
    /* Interrupted or not, the grid holds whole steps: record them (and the
     * clock), so that the rest can be run on it (docs/melt.md, "Interrupted runs"). */
    if (rc == SNOW_OK) rc = snow_melt_record(m);
    if (rc == SNOW_OK && m->interrupted)
        rc = snow_fail(SNOW_ERR_STATE,
                       "melt: interrupted after %d of %d steps (the grid holds them and its history says so)", done,
                       def->steps);
    if (profile != NULL) snow_melt_get_profile(m, profile);
    snow_melt_free(m);
    return rc;
}

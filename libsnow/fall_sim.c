/* The snowfall simulation object: making it, stepping it, handing out its
 * state and storing it in a grid with its provenance (SPEC 2, 3). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <omp.h>

#include "fall_internal.h"

void snow_fall_free(snow_fall *sim)
{
    if (sim == NULL) return;
    fall_field_free(&sim->field);
    if (sim->scratch != NULL)
        for (int t = 0; t < sim->threads; ++t) {
            free(sim->scratch[t].candidates);
            free(sim->scratch[t].stamp);
        }
    free(sim->scratch);
    free(sim->fixed);
    free(sim->contact);
    free(sim->brick);
    free(sim->pos);
    free(sim->vel);
    free(sim->spawn);
    free(sim->state);
    free(sim->id);
    free(sim->out_pos);
    free(sim->out_vel);
    free(sim->out_state);
    free(sim->tmp3);
    free(sim->tmp_id);
    free(sim->dest);
    free(sim->tmp_state);
    free(sim->events);
    free(sim->sort_count);
    free(sim->landing_pos);
    free(sim->landing_spawn);
    free(sim->landing_step);
    free(sim);
}

static snow_status allocate(snow_fall *sim)
{
    size_t n = (size_t)sim->n;
    int64_t cells = (int64_t)FALL_HASH_MAX * FALL_HASH_MAX * FALL_HASH_MAX;
    sim->contact = malloc((size_t)snow_grid_voxel_count(sim->grid));
    sim->brick_n[0] = (sim->nx + FALL_BRICK - 1) / FALL_BRICK;
    sim->brick_n[1] = (sim->ny + FALL_BRICK - 1) / FALL_BRICK;
    sim->brick_n[2] = (sim->nz + FALL_BRICK - 1) / FALL_BRICK;
    sim->brick = malloc((size_t)sim->brick_n[0] * sim->brick_n[1] * sim->brick_n[2]);
    sim->pos = malloc(3 * n * sizeof(double));
    sim->vel = malloc(3 * n * sizeof(double));
    sim->spawn = malloc(3 * n * sizeof(double));
    sim->state = malloc(n);
    sim->id = malloc(n * sizeof(int64_t));
    sim->out_pos = malloc(3 * n * sizeof(double));
    sim->out_vel = malloc(3 * n * sizeof(double));
    sim->out_state = malloc(n);
    sim->tmp3 = malloc(3 * n * sizeof(double));
    sim->tmp_id = malloc(n * sizeof(int64_t));
    sim->dest = malloc(n * sizeof(int64_t));
    sim->tmp_state = malloc(n);
    sim->events = malloc(n * sizeof *sim->events);
    sim->sort_count = malloc((size_t)(cells + 1) * sizeof(int64_t));
    sim->threads = omp_get_max_threads();
    sim->scratch = calloc((size_t)sim->threads, sizeof *sim->scratch);
    SNOW_RETURN_IF(sim->contact == NULL || sim->brick == NULL || sim->pos == NULL || sim->vel == NULL || sim->spawn == NULL ||
                       sim->state == NULL || sim->id == NULL || sim->out_pos == NULL || sim->out_vel == NULL ||
                       sim->out_state == NULL || sim->tmp3 == NULL || sim->tmp_id == NULL || sim->dest == NULL ||
                       sim->tmp_state == NULL || sim->events == NULL || sim->sort_count == NULL ||
                       sim->scratch == NULL,
                   SNOW_ERR_NOMEM, "fall: out of memory for %lld flakes", (long long)sim->n);
    return SNOW_OK;
}

static snow_status allocate_scratch(snow_fall *sim)
{
    size_t cap = (size_t)(sim->field.capacity > 0 ? sim->field.capacity : 1);
    for (int t = 0; t < sim->threads; ++t) {
        sim->scratch[t].candidates = malloc(cap * sizeof(int));
        sim->scratch[t].stamp = calloc(cap, sizeof(int64_t));
        sim->scratch[t].mark = 0;
        SNOW_RETURN_IF(sim->scratch[t].candidates == NULL || sim->scratch[t].stamp == NULL, SNOW_ERR_NOMEM,
                       "fall: out of memory for the per-thread vortex lists");
    }
    return SNOW_OK;
}

snow_status snow_fall_create(const snow_grid *grid, const snow_fall_def *def, snow_fall **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "fall: out is NULL");
    *out = NULL;
    SNOW_FORWARD(fall_validate(def, grid));
    snow_fall *sim = calloc(1, sizeof *sim);
    SNOW_RETURN_IF(sim == NULL, SNOW_ERR_NOMEM, "fall: out of memory");
    sim->def = *def;
    sim->grid = grid;
    snow_grid_shape(grid, &sim->nx, &sim->ny, &sim->nz);
    sim->d = snow_grid_voxel_size(grid);
    snow_grid_origin(grid, sim->origin);
    sim->hi[0] = sim->origin[0] + sim->nx * sim->d;
    sim->hi[1] = sim->origin[1] + sim->ny * sim->d;
    sim->hi[2] = sim->origin[2] + sim->nz * sim->d;
    sim->n = def->flakes;
    sim->grid_time0 = snow_grid_time(grid);
    sim->grid_step0 = snow_grid_step(grid);
    snow_status rc = SNOW_OK;
    if (def->fixed_count > 0) {
        sim->fixed = malloc((size_t)def->fixed_count * sizeof *sim->fixed);
        if (sim->fixed == NULL) rc = snow_fail(SNOW_ERR_NOMEM, "fall: out of memory");
        else memcpy(sim->fixed, def->fixed, (size_t)def->fixed_count * sizeof *sim->fixed);
    }
    sim->def.fixed = sim->fixed;
    if (rc == SNOW_OK) rc = allocate(sim);
    if (rc == SNOW_OK) rc = fall_contact_mask(sim);
    if (rc == SNOW_OK && def->use_start && fall_point_contact(sim, def->start[0], def->start[1], def->start[2]))
        rc = snow_fail(SNOW_ERR_ARGUMENT, "fall: start (%g, %g, %g) m lies in or next to a solid voxel (need free air)",
                       def->start[0], def->start[1], def->start[2]);
    if (rc == SNOW_OK) rc = fall_field_init(&sim->field, sim);
    if (rc == SNOW_OK) rc = allocate_scratch(sim);
    if (rc != SNOW_OK) {
        snow_fall_free(sim);
        return rc;
    }
    for (int64_t i = 0; i < sim->n; ++i) {
        sim->id[i] = i;
        fall_flake_spawn(sim, i, 0, 1);
        if (sim->state[i] == FALL_EVENT_LOST) {
            sim->state[i] = SNOW_FLAKE_LOST;
            sim->lost++;
        }
    }
    fall_publish(sim);
    *out = sim;
    return SNOW_OK;
}

static snow_status record_landing(snow_fall *sim, int64_t slot)
{
    if (sim->landing_count == sim->landing_capacity) {
        int64_t cap = sim->landing_capacity ? 2 * sim->landing_capacity : 1024;
        double *pos = realloc(sim->landing_pos, (size_t)cap * 3 * sizeof(double));
        if (pos != NULL) sim->landing_pos = pos;
        double *spawn = realloc(sim->landing_spawn, (size_t)cap * 3 * sizeof(double));
        if (spawn != NULL) sim->landing_spawn = spawn;
        int64_t *step = realloc(sim->landing_step, (size_t)cap * sizeof(int64_t));
        if (step != NULL) sim->landing_step = step;
        SNOW_RETURN_IF(pos == NULL || spawn == NULL || step == NULL, SNOW_ERR_NOMEM,
                       "fall: out of memory for %lld landing records", (long long)cap);
        sim->landing_capacity = cap;
    }
    int64_t j = sim->landing_count++;
    memcpy(&sim->landing_pos[3 * j], &sim->pos[3 * slot], 3 * sizeof(double));
    memcpy(&sim->landing_spawn[3 * j], &sim->spawn[3 * slot], 3 * sizeof(double));
    sim->landing_step[j] = sim->step;
    return SNOW_OK;
}

static int by_id(const void *a, const void *b)
{
    int64_t x = ((const fall_event *)a)->id, y = ((const fall_event *)b)->id;
    return (x > y) - (x < y);
}

snow_status snow_fall_advance(snow_fall *sim, int64_t steps)
{
    SNOW_RETURN_IF(sim == NULL, SNOW_ERR_ARGUMENT, "fall: simulation is NULL");
    SNOW_RETURN_IF(steps < 0, SNOW_ERR_ARGUMENT, "fall: steps %lld is negative (allowed >= 0)", (long long)steps);
    /* The grid is read at every step; a caller may have changed it since
     * the last call (one cheap pass). */
    SNOW_FORWARD(snow_grid_validate(sim->grid));
    const snow_fall_def *d = &sim->def;
    for (int64_t s = 0; s < steps; ++s) {
        SNOW_FORWARD(fall_field_update(&sim->field, sim, d->dt));
        fall_flakes_step(sim);
        /* Events after the parallel region, in flake order: the landing
         * list is the same for any thread count. */
        int64_t events = 0;
        for (int64_t i = 0; i < sim->n; ++i)
            if (sim->state[i] == FALL_EVENT_LANDED || sim->state[i] == FALL_EVENT_LOST) {
                sim->events[events].id = sim->id[i];
                sim->events[events++].slot = i;
            }
        qsort(sim->events, (size_t)events, sizeof *sim->events, by_id);
        for (int64_t e = 0; e < events; ++e) {
            int64_t i = sim->events[e].slot;
            if (sim->state[i] == FALL_EVENT_LANDED) {
                SNOW_FORWARD(record_landing(sim, i));
                sim->state[i] = SNOW_FLAKE_LANDED;
            } else {
                sim->lost++;
                sim->state[i] = SNOW_FLAKE_LOST;
            }
        }
        sim->step++;
        sim->time = (double)sim->step * d->dt;
        if (d->on_step != NULL) fall_publish(sim);
        if (d->on_step != NULL &&
            d->on_step(d->on_step_user, sim->step, sim->n, sim->out_pos, sim->out_state) != 0)
            return snow_fail(SNOW_ERR_STATE, "fall: interrupted by the step callback at step %lld",
                             (long long)sim->step);
        if (d->progress.fn != NULL && d->progress.fn(d->progress.user, "fall", s + 1, steps) != 0)
            return snow_fail(SNOW_ERR_STATE, "fall: interrupted at step %lld", (long long)sim->step);
    }
    if (d->on_step == NULL) fall_publish(sim);
    return SNOW_OK;
}

int64_t snow_fall_step_count(const snow_fall *sim) { return sim->step; }
double snow_fall_time(const snow_fall *sim) { return sim->time; }
int64_t snow_fall_flake_count(const snow_fall *sim) { return sim->n; }
const double *snow_fall_positions(const snow_fall *sim) { return sim->out_pos; }
const double *snow_fall_velocities(const snow_fall *sim) { return sim->out_vel; }
const uint8_t *snow_fall_states(const snow_fall *sim) { return sim->out_state; }
int64_t snow_fall_landing_count(const snow_fall *sim) { return sim->landing_count; }
const double *snow_fall_landing_positions(const snow_fall *sim) { return sim->landing_pos; }
const double *snow_fall_landing_spawns(const snow_fall *sim) { return sim->landing_spawn; }
const int64_t *snow_fall_landing_steps(const snow_fall *sim) { return sim->landing_step; }
int64_t snow_fall_lost_count(const snow_fall *sim) { return sim->lost; }

void snow_fall_summary(const snow_fall *sim, double *velocity_variance, double *drift_rms)
{
    double sum[2] = {0, 0}, sum2 = 0;
    int64_t n = 0;
    for (int64_t i = 0; i < sim->n; ++i) {
        if (sim->state[i] != SNOW_FLAKE_FALLING) continue;
        const double *v = &sim->vel[3 * i];
        sum[0] += v[0];
        sum[1] += v[1];
        sum2 += v[0] * v[0] + v[1] * v[1];
        ++n;
    }
    *velocity_variance = n > 0 ? sum2 / n - (sum[0] * sum[0] + sum[1] * sum[1]) / ((double)n * n) : 0.0;
    double d2 = 0;
    for (int64_t j = 0; j < sim->landing_count; ++j)
        for (int k = 0; k < 2; ++k) {
            double e = sim->landing_pos[3 * j + k] - sim->landing_spawn[3 * j + k];
            d2 += e * e;
        }
    *drift_rms = sim->landing_count > 0 ? sqrt(d2 / sim->landing_count) : 0.0;
}

int snow_fall_vortices(const snow_fall *sim, snow_vortex *out, int capacity)
{
    const fall_field *f = &sim->field;
    for (int i = 0; i < f->count && i < capacity && out != NULL; ++i) {
        snow_vortex *v = &out[i];
        v->centre[0] = f->cx[i]; v->centre[1] = f->cy[i]; v->centre[2] = f->cz[i];
        v->axis[0] = f->ax[i]; v->axis[1] = f->ay[i]; v->axis[2] = f->az[i];
        v->radius = f->radius[i];
        v->omega = f->omega[i];
        v->fixed = i < f->fixed_count;
    }
    return f->count;
}

void snow_fall_wind(const snow_fall *sim, const double p[3], double u[3])
{
    fall_field_eval(&sim->field, p[0], p[1], p[2], -1, u);
}

static snow_status store_f32(snow_grid *grid, const char *path, const double *data, int64_t rows)
{
    float *buf = malloc((size_t)(rows > 0 ? rows : 1) * 3 * sizeof(float));
    SNOW_RETURN_IF(buf == NULL, SNOW_ERR_NOMEM, "fall: out of memory writing %s", path);
    for (int64_t i = 0; i < 3 * rows; ++i) buf[i] = (float)data[i];
    const int64_t shape[2] = {rows, 3};
    snow_status rc = snow_grid_set_array(grid, path, SNOW_DTYPE_F32, 2, shape, buf);
    free(buf);
    return rc;
}

static snow_status store_vortices(const snow_fall *sim, snow_grid *grid)
{
    const fall_field *f = &sim->field;
    int64_t k = f->count;
    double *vec = malloc((size_t)(k > 0 ? k : 1) * 3 * sizeof(double));
    uint8_t *fixed = malloc((size_t)(k > 0 ? k : 1));
    snow_status rc = vec == NULL || fixed == NULL ? snow_fail(SNOW_ERR_NOMEM, "fall: out of memory") : SNOW_OK;
    const int64_t shape2[2] = {k, 3}, shape1[1] = {k};
    if (rc == SNOW_OK) {
        for (int64_t i = 0; i < k; ++i) { vec[3 * i] = f->cx[i]; vec[3 * i + 1] = f->cy[i]; vec[3 * i + 2] = f->cz[i]; }
        rc = snow_grid_set_array(grid, "vortices/centre", SNOW_DTYPE_F64, 2, shape2, vec);
    }
    if (rc == SNOW_OK) {
        for (int64_t i = 0; i < k; ++i) { vec[3 * i] = f->ax[i]; vec[3 * i + 1] = f->ay[i]; vec[3 * i + 2] = f->az[i]; }
        rc = snow_grid_set_array(grid, "vortices/axis", SNOW_DTYPE_F64, 2, shape2, vec);
    }
    if (rc == SNOW_OK) rc = snow_grid_set_array(grid, "vortices/radius", SNOW_DTYPE_F64, 1, shape1, f->radius);
    if (rc == SNOW_OK) rc = snow_grid_set_array(grid, "vortices/omega", SNOW_DTYPE_F64, 1, shape1, f->omega);
    if (rc == SNOW_OK) {
        for (int64_t i = 0; i < k; ++i) fixed[i] = i < f->fixed_count;
        rc = snow_grid_set_array(grid, "vortices/fixed", SNOW_DTYPE_U8, 1, shape1, fixed);
    }
    free(vec);
    free(fixed);
    return rc;
}

static snow_status store_history(const snow_fall *sim, snow_grid *grid, double wall_time_s)
{
    const snow_fall_def *d = &sim->def;
    snow_history_entry *e = NULL;
    SNOW_FORWARD(snow_grid_history_append(grid, "fall", &e));
    SNOW_FORWARD(fall_record_def(d, e));
    /* The choices by name, as the files before the table had them; steps:
     * the steps taken. */
    SNOW_FORWARD(snow_history_set_string(e, "integrator", snow_fall_integrator_name(d->integrator)));
    SNOW_FORWARD(snow_history_set_string(e, "wind_profile", d->wind_profile == SNOW_FALL_PROFILE_LOG ? "log" : "uniform"));
    SNOW_FORWARD(snow_history_set_int(e, "steps", sim->step));
    SNOW_FORWARD(snow_history_set_int(e, "fixed_count", d->fixed_count));
    if (d->fixed_count > 0) {
        /* centre[3], axis[3], radius, omega per fixed vortex. */
        double *v = malloc((size_t)d->fixed_count * 8 * sizeof(double));
        SNOW_RETURN_IF(v == NULL, SNOW_ERR_NOMEM, "fall: out of memory");
        for (int i = 0; i < d->fixed_count; ++i) {
            memcpy(&v[8 * i], d->fixed[i].centre, 3 * sizeof(double));
            memcpy(&v[8 * i + 3], d->fixed[i].axis, 3 * sizeof(double));
            v[8 * i + 6] = d->fixed[i].radius;
            v[8 * i + 7] = d->fixed[i].omega;
        }
        snow_status rc = snow_history_set_doubles(e, "fixed_vortices", 8 * d->fixed_count, v);
        free(v);
        SNOW_FORWARD(rc);
    }
    SNOW_FORWARD(snow_history_set_int(e, "landings", sim->landing_count));
    SNOW_FORWARD(snow_history_set_int(e, "lost", sim->lost));
    SNOW_FORWARD(snow_history_set_double(e, "simulated_time_s", sim->time));
    SNOW_FORWARD(snow_history_set_double(e, "wall_time_s", wall_time_s));
    return SNOW_OK;
}

snow_status snow_fall_store(const snow_fall *sim, snow_grid *grid, double wall_time_s)
{
    SNOW_RETURN_IF(sim == NULL || grid == NULL, SNOW_ERR_ARGUMENT, "fall store: simulation or grid is NULL");
    int nx, ny, nz;
    snow_grid_shape(grid, &nx, &ny, &nz);
    SNOW_RETURN_IF(nx != sim->nx || ny != sim->ny || nz != sim->nz, SNOW_ERR_ARGUMENT,
                   "fall store: grid is %dx%dx%d but the simulation ran on %dx%dx%d", nx, ny, nz, sim->nx, sim->ny,
                   sim->nz);
    SNOW_FORWARD(store_f32(grid, "flakes/position", sim->out_pos, sim->n));
    SNOW_FORWARD(store_f32(grid, "flakes/velocity", sim->out_vel, sim->n));
    uint8_t *landed = malloc((size_t)sim->n);
    SNOW_RETURN_IF(landed == NULL, SNOW_ERR_NOMEM, "fall: out of memory");
    for (int64_t i = 0; i < sim->n; ++i) landed[i] = sim->out_state[i] == SNOW_FLAKE_LANDED;
    const int64_t shape_n[1] = {sim->n};
    snow_status rc = snow_grid_set_array(grid, "flakes/landed", SNOW_DTYPE_U8, 1, shape_n, landed);
    free(landed);
    SNOW_FORWARD(rc);
    SNOW_FORWARD(store_f32(grid, "landings/position", sim->landing_pos, sim->landing_count));
    SNOW_FORWARD(store_f32(grid, "landings/spawn", sim->landing_spawn, sim->landing_count));
    const int64_t shape_m[1] = {sim->landing_count};
    SNOW_FORWARD(snow_grid_set_array(grid, "landings/step", SNOW_DTYPE_I64, 1, shape_m, sim->landing_step));
    SNOW_FORWARD(store_vortices(sim, grid));
    SNOW_FORWARD(store_history(sim, grid, wall_time_s));
    return snow_grid_set_clock(grid, sim->grid_time0 + sim->time, sim->grid_step0 + sim->step);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

snow_status snow_fall_run(snow_grid *grid, const snow_fall_def *def)
{
    double started = now_s();
    snow_fall *sim = NULL;
    SNOW_FORWARD(snow_fall_create(grid, def, &sim));
    snow_status rc = snow_fall_advance(sim, def->steps);
    if (rc == SNOW_OK) rc = snow_fall_store(sim, grid, now_s() - started);
    snow_fall_free(sim);
    return rc;
}

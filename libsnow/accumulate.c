/* The accumulation stage (SPEC section 4): parameters, eqs. 4 and 6, the
 * particle loop and its provenance. The particle rules are in
 * accumulate_particle.c, the plain and fast queries in accumulate_world.c. */
#include <math.h>
#include <string.h>
#include <time.h>

#include "snow/accumulate.h"
#include "accumulate_particle.h"
#include "accumulate_world.h"
#include "param_internal.h"

#define SNOW_PARAM_STRUCT snow_accumulate_def
static const snow_param_info accumulate_params[] = {SNOW_ACCUMULATE_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(accumulate, accumulate_params)
#undef SNOW_PARAM_STRUCT

snow_accumulate_def snow_accumulate_def_default(void)
{
    snow_accumulate_def def;
    memset(&def, 0, sizeof def);
    snow_param_table_defaults(accumulate_params, snow_accumulate_param_count(), &def);
    def.cookie = SNOW_COOKIE;
    return def;
}

double snow_accumulate_migration_limit(const snow_accumulate_def *def)
{
    return pow(0.133 * def->ka, def->alpha * (def->ts - def->tc)); /* eq. 4 */
}

double snow_accumulate_adhesion_time(const snow_accumulate_def *def, int nx)
{
    double kb = def->kb > 0.0 ? def->kb : (double)nx;
    return kb * kb * pow(3.0, def->beta * (def->td - def->tg)); /* eq. 6 */
}

snow_status snow_accumulate_def_validate(const snow_accumulate_def *def)
{
    SNOW_CHECK_DEF(def, "snow_accumulate_def");
    SNOW_FORWARD(snow_param_table_check(accumulate_params, snow_accumulate_param_count(), def, "accumulate"));
    SNOW_RETURN_IF(def->kb > 0.0 && def->kb < 1.0, SNOW_ERR_ARGUMENT,
                   "accumulate: kb = %g must be 0 (the grid's nx) or in 1..%d voxels", def->kb, SNOW_ACCUMULATE_K_MAX);
    SNOW_RETURN_IF(def->wind[2] > 0.9, SNOW_ERR_ARGUMENT,
                   "accumulate: wind[2] (up) = %g is outside the allowed range [-%d, 0.9] fall speeds (particles "
                   "must descend)", def->wind[2], SNOW_ACCUMULATE_WIND_MAX);
    return SNOW_OK;
}

static snow_status validate(const snow_accumulate_def *def, const snow_grid *g)
{
    SNOW_FORWARD(snow_accumulate_def_validate(def));
    double d = snow_accumulate_migration_limit(def), a = snow_accumulate_adhesion_time(def, g->nx);
    SNOW_RETURN_IF(!snow_is_finite(d), SNOW_ERR_ARGUMENT,
                   "accumulate: the migration limit D = (0.133 ka)^(alpha (ts - tc)) overflows; "
                   "choose ka, alpha, ts, tc that give a finite D");
    SNOW_RETURN_IF(!snow_is_finite(a), SNOW_ERR_ARGUMENT,
                   "accumulate: the adhesion time A = kb^2 3^(beta (td - tg)) overflows; "
                   "choose kb, beta, td, tg that give a finite A");
    SNOW_RETURN_IF(!snow_is_finite(def->catch_factor * a), SNOW_ERR_ARGUMENT,
                   "accumulate: catch_factor * A overflows; choose a smaller A");
    SNOW_RETURN_IF(g->step < 0 || g->step + def->particles > (int64_t)UINT32_MAX - 1, SNOW_ERR_LIMIT,
                   "accumulate: the grid is at step %lld and %lld more particles would pass step %lu, "
                   "the largest a deposit_step (uint32) holds here", (long long)g->step,
                   (long long)def->particles, (unsigned long)UINT32_MAX - 1);
    return SNOW_OK;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static snow_status record(snow_grid *g, const snow_accumulate_def *def, const snow_accumulate_result *r,
                          int interrupted, double wall)
{
    snow_history_entry *e;
    SNOW_FORWARD(snow_grid_history_append(g, "accumulate", &e));
    SNOW_FORWARD(snow_param_table_record(accumulate_params, snow_accumulate_param_count(), def, e));
    SNOW_FORWARD(snow_history_set_double(e, "kb", def->kb > 0.0 ? def->kb : (double)g->nx)); /* the one used */
    SNOW_FORWARD(snow_history_set_double(e, "catch_time", r->catch_time));
    SNOW_FORWARD(snow_history_set_double(e, "migration_limit", r->migration_limit));
    SNOW_FORWARD(snow_history_set_double(e, "adhesion_time", r->adhesion_time));
    SNOW_FORWARD(snow_history_set_int(e, "first_step", r->first_step));
    SNOW_FORWARD(snow_history_set_int(e, "last_step", r->last_step));
    SNOW_FORWARD(snow_history_set_int(e, "particles_deposited", r->deposited));
    SNOW_FORWARD(snow_history_set_int(e, "particles_lost", r->lost));
    SNOW_FORWARD(snow_history_set_int(e, "interrupted", interrupted));
    SNOW_FORWARD(snow_history_set_double(e, "wall_time_s", wall));
    return SNOW_OK;
}

void acc_world_init(acc_world *w, snow_grid *g, const snow_accumulate_def *def)
{
    memset(w, 0, sizeof *w);
    w->nx = g->nx;
    w->ny = g->ny;
    w->nz = g->nz;
    w->sy = (size_t)g->nx;
    w->sz = (size_t)g->nx * (size_t)g->ny;
    w->mat = g->material;
    w->dep = g->deposit_step;
    for (int i = 0; i < 26; ++i)
        w->offset[i] = ((ptrdiff_t)ACC_NEIGHBOURS[i].dz * (ptrdiff_t)g->ny + ACC_NEIGHBOURS[i].dy) * (ptrdiff_t)g->nx +
                       ACC_NEIGHBOURS[i].dx;
    for (int r = 0; r < 9; ++r) /* (dz, dy) = (r / 3 - 1, r % 3 - 1): r = 4 is the voxel's own row */
        w->row_offset[r] = (ptrdiff_t)(r / 3 - 1) * (ptrdiff_t)w->sz + (ptrdiff_t)(r % 3 - 1) * (ptrdiff_t)w->sy;
    w->migration_limit = snow_accumulate_migration_limit(def);
    w->adhesion_time = snow_accumulate_adhesion_time(def, g->nx);
    w->catch_time = def->catch_factor * w->adhesion_time;
    w->adhesion_steps = acc_age_steps(w->adhesion_time);
    w->catch_steps = acc_age_steps(w->catch_time);
    w->threshold = def->slide_threshold;
    w->landing_fall = def->landing_fall;
    w->seed = def->seed;
    w->fast = !def->reference;
    /* The line stepper moves one voxel per step along the largest component. */
    const double v[3] = {def->wind[0], def->wind[1], def->wind[2] - 1.0};
    double vmax = fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
    for (int a = 0; a < 3; ++a) {
        w->wind[a] = def->wind[a];
        w->fall[a] = v[a] / vmax;
    }
    w->straight_down = v[0] == 0.0 && v[1] == 0.0;
    double hmax = fmax(fabs(v[0]), fabs(v[1]));
    if (!w->straight_down && def->shelter_length > 0) {
        w->shelter_length = def->shelter_length;
        w->upwind[0] = v[0] / hmax;
        w->upwind[1] = v[1] / hmax;
    }
}

/* Particles whose spawn voxels are drawn together. */
enum { ACC_SPAWN_BATCH = 64 };

snow_status snow_accumulate(snow_grid *g, const snow_accumulate_def *def, snow_accumulate_result *result)
{
    SNOW_RETURN_IF(g == NULL, SNOW_ERR_ARGUMENT, "accumulate: grid is NULL");
    SNOW_FORWARD(snow_grid_validate(g)); /* a caller may have written any code into the arrays */
    SNOW_FORWARD(validate(def, g));
    const double started = now_s();
    SNOW_FORWARD(snow_grid_add_deposit_step(g));

    acc_world w;
    acc_world_init(&w, g, def);
    SNOW_FORWARD(acc_world_prepare(&w));

    snow_accumulate_result r;
    memset(&r, 0, sizeof r);
    r.migration_limit = w.migration_limit;
    r.adhesion_time = w.adhesion_time;
    r.catch_time = w.catch_time;
    r.first_step = g->step + 1;
    r.last_step = g->step;
    const int64_t report_every = def->particles / 200 > 0 ? def->particles / 200 : 1;
    int interrupted = 0;
    int start[ACC_SPAWN_BATCH][3];
    for (int64_t i = 0; i < def->particles; ++i) {
        int64_t t = g->step + 1 + i;
        /* Spawn voxels a batch ahead: they depend on the seed and t only,
         * and the random numbers of neighbouring steps, computed back to
         * back, overlap in the pipeline instead of each waiting for its own. */
        const int slot = (int)(i % ACC_SPAWN_BATCH);
        if (slot == 0)
            for (int k = 0; k < ACC_SPAWN_BATCH && i + k < def->particles; ++k) acc_spawn(&w, t + k, start[k]);
        if (acc_particle_from(&w, t, start[slot][0], start[slot][1], start[slot][2])) ++r.deposited;
        else ++r.lost;
        r.last_step = t;
        if (def->progress.fn != NULL && ((i + 1) % report_every == 0 || i + 1 == def->particles) &&
            def->progress.fn(def->progress.user, "accumulate", i + 1, def->particles) != 0) {
            interrupted = 1;
            break;
        }
    }
    acc_world_release(&w);
    SNOW_FORWARD(snow_grid_set_clock(g, g->time, r.last_step));
    SNOW_FORWARD(record(g, def, &r, interrupted, now_s() - started));
    if (result != NULL) *result = r;
    SNOW_RETURN_IF(interrupted, SNOW_ERR_STATE,
                   "accumulate: interrupted after %lld of %lld particles (the grid keeps them; its history says so)",
                   (long long)(r.deposited + r.lost), (long long)def->particles);
    return SNOW_OK;
}

/* Flakes (SPEC 3.2): M dv/dt = C (u(x) - v) + f_r + M g integrated in blocks
 * of FALL_BLOCK flakes (the SIMD loop runs over a block, vortices outside),
 * contact stop, loss through the faces, respawn through the inflow faces. */
#include <math.h>
#include <string.h>

#include <omp.h>

#include "fall_internal.h"

/* Spawn tries before a flake gives up on finding free air. */
enum { SPAWN_TRIES = 32 };
/* Blocks below which a step runs on the calling thread alone. */
enum { FALL_PARALLEL_BLOCKS = 64 };

snow_status fall_contact_mask(snow_fall *sim)
{
    /* Contact: the voxel or one of its 26 neighbours is solid (SPEC 1).
     * Outside the side faces and the bottom the scene is mirrored, which
     * adds no solid the in-grid neighbours do not already show; above the
     * top is sky. */
    const uint8_t *m = snow_grid_material_const(sim->grid);
    const snow_grid *g = sim->grid;
    int nx = sim->nx, ny = sim->ny, nz = sim->nz;
#pragma omp parallel for schedule(static) if ((int64_t)nx * ny * nz >= 65536)
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x) {
                uint8_t hit = 0;
                for (int dz = -1; dz <= 1 && !hit; ++dz) {
                    int zz = z + dz;
                    if (zz < 0 || zz >= nz) continue;
                    for (int dy = -1; dy <= 1 && !hit; ++dy) {
                        int yy = y + dy;
                        if (yy < 0 || yy >= ny) continue;
                        for (int dx = -1; dx <= 1 && !hit; ++dx) {
                            int xx = x + dx;
                            if (xx < 0 || xx >= nx) continue;
                            hit = m[snow_index(g, xx, yy, zz)] != SNOW_AIR;
                        }
                    }
                }
                sim->contact[snow_index(g, x, y, z)] = hit;
            }
    /* Bricks of FALL_BRICK^3 voxels that hold any contact voxel: a flake in
     * open air is settled from this small table without touching the mask. */
    memset(sim->brick, 0, (size_t)sim->brick_n[0] * sim->brick_n[1] * sim->brick_n[2]);
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x)
                if (sim->contact[snow_index(g, x, y, z)])
                    sim->brick[((size_t)(z / FALL_BRICK) * sim->brick_n[1] + (size_t)(y / FALL_BRICK)) * sim->brick_n[0] +
                               (size_t)(x / FALL_BRICK)] = 1;
    return SNOW_OK;
}

/* -1 outside the grid box, else 1 if the point's voxel is in contact. */
static inline int contact_at(const snow_fall *sim, double x, double y, double z)
{
    double fx = (x - sim->origin[0]) / sim->d, fy = (y - sim->origin[1]) / sim->d, fz = (z - sim->origin[2]) / sim->d;
    if (!(fx >= 0 && fy >= 0 && fz >= 0 && fx < sim->nx && fy < sim->ny && fz < sim->nz)) return -1;
    int ix = (int)fx, iy = (int)fy, iz = (int)fz;
    size_t brick = ((size_t)(iz / FALL_BRICK) * sim->brick_n[1] + (size_t)(iy / FALL_BRICK)) * sim->brick_n[0] +
                   (size_t)(ix / FALL_BRICK);
    return sim->brick[brick] && sim->contact[snow_index(sim->grid, ix, iy, iz)];
}

int fall_point_contact(const snow_fall *sim, double x, double y, double z)
{
    return contact_at(sim, x, y, z) == 1;
}

/* The face a respawned flake enters through (0 = an x face, 1 = a y face,
 * 2 = the top), chosen with probability proportional to the inflow through
 * it: terminal speed times the top's area, |wind_x| times an x face's area,
 * |wind_y| times a y face's. In a steady wind the upwind faces then feed
 * the air the wind empties, as in accumulation (SPEC 4, spawn region). */
static int inflow_face(const snow_fall *sim, double pick)
{
    const snow_fall_def *d = &sim->def;
    double len[3] = {sim->hi[0] - sim->origin[0], sim->hi[1] - sim->origin[1], sim->hi[2] - sim->origin[2]};
    double flux[3] = {fabs(d->wind[0]) * len[1] * len[2], fabs(d->wind[1]) * len[0] * len[2],
                      d->mass * d->gravity / d->drag * len[0] * len[1]};
    double total = flux[0] + flux[1] + flux[2];
    if (!(total > 0)) return 2;
    double at = pick * total;
    return at < flux[0] ? 0 : at < flux[0] + flux[1] ? 1 : 2;
}

void fall_flake_spawn(snow_fall *sim, int64_t slot, int64_t draw, int initial)
{
    const snow_fall_def *d = &sim->def;
    int64_t id = sim->id[slot];
    double *p = &sim->pos[3 * slot];
    int found = 0;
    if (d->use_start) {
        memcpy(p, d->start, 3 * sizeof(double));
        found = !fall_point_contact(sim, p[0], p[1], p[2]);
    }
    uint64_t stream = FALL_TAG_SPAWN | (uint64_t)id;
    for (int t = 0; t < SPAWN_TRIES && !found && !d->use_start; ++t) {
        double u[4];
        uint64_t ctr = ((uint64_t)draw * SPAWN_TRIES + (uint64_t)t) * 2;
        snow_rng_uniform2(d->seed, stream, ctr, u);
        snow_rng_uniform2(d->seed, stream, ctr + 1, u + 2);
        for (int k = 0; k < 3; ++k) p[k] = sim->origin[k] + u[k] * (sim->hi[k] - sim->origin[k]);
        /* Initially anywhere (a snowfall already under way); later in the
         * middle half of the first voxel layer inside an inflow face. */
        if (!initial) {
            int face = inflow_face(sim, u[3]);
            double depth = sim->d * (0.25 + 0.5 * u[face]);
            p[face] = face == 2 || d->wind[face] < 0 ? sim->hi[face] - depth : sim->origin[face] + depth;
        }
        found = contact_at(sim, p[0], p[1], p[2]) == 0;
    }
    memcpy(&sim->spawn[3 * slot], p, 3 * sizeof(double));
    double *v = &sim->vel[3 * slot];
    if (d->use_velocity) {
        memcpy(v, d->velocity, 3 * sizeof(double));
    } else {
        fall_field_eval(&sim->field, p[0], p[1], p[2], -1, v);
        v[2] -= d->mass * d->gravity / d->drag;
    }
    /* No free air to start in (a grid solid to the top): counted as lost. */
    sim->state[slot] = found ? SNOW_FLAKE_FALLING : FALL_EVENT_LOST;
}

static void permute3(double *data, double *tmp, const int64_t *dest, int64_t n)
{
    for (int64_t i = 0; i < n; ++i) memcpy(&tmp[3 * dest[i]], &data[3 * i], 3 * sizeof(double));
    memcpy(data, tmp, (size_t)n * 3 * sizeof(double));
}

/* Moves the slots into hash-cell order (a stable counting sort, so the new
 * order is a function of the old one and the positions alone). */
static void sort_flakes(snow_fall *sim)
{
    const fall_field *f = &sim->field;
    int64_t cells = (int64_t)f->n[0] * f->n[1] * f->n[2], n = sim->n;
    int64_t *count = sim->sort_count;
    memset(count, 0, (size_t)(cells + 1) * sizeof *count);
    for (int64_t i = 0; i < n; ++i) {
        const double *p = &sim->pos[3 * i];
        count[fall_field_cell(f, p[0], p[1], p[2]) + 1]++;
    }
    for (int64_t c = 0; c < cells; ++c) count[c + 1] += count[c];
    /* dest[i]: the new slot of slot i. */
    int64_t *dest = sim->dest;
    for (int64_t i = 0; i < n; ++i) {
        const double *p = &sim->pos[3 * i];
        dest[i] = count[fall_field_cell(f, p[0], p[1], p[2])]++;
    }
    permute3(sim->pos, sim->tmp3, dest, n);
    permute3(sim->vel, sim->tmp3, dest, n);
    permute3(sim->spawn, sim->tmp3, dest, n);
    for (int64_t i = 0; i < n; ++i) sim->tmp_state[dest[i]] = sim->state[i];
    memcpy(sim->state, sim->tmp_state, (size_t)n);
    for (int64_t i = 0; i < n; ++i) sim->tmp_id[dest[i]] = sim->id[i];
    memcpy(sim->id, sim->tmp_id, (size_t)n * sizeof *sim->id);
}

void fall_publish(snow_fall *sim)
{
#pragma omp parallel for schedule(static) if (sim->n >= FALL_PARALLEL_BLOCKS * FALL_BLOCK)
    for (int64_t i = 0; i < sim->n; ++i) {
        int64_t id = sim->id[i];
        memcpy(&sim->out_pos[3 * id], &sim->pos[3 * i], 3 * sizeof(double));
        memcpy(&sim->out_vel[3 * id], &sim->vel[3 * i], 3 * sizeof(double));
        sim->out_state[id] = sim->state[i];
    }
}

/* Per-step constants of the integrators. */
typedef struct step_consts {
    double dt, k;        /* k = C/M, 1/s */
    double decay;        /* exp(-k dt) */
    double rise;         /* 1 - exp(-k dt) */
    double force_scale;  /* sigma / sqrt(dt) / M: random acceleration per unit normal */
    double gravity;
} step_consts;

typedef struct block {
    int count;
    int64_t slot[FALL_BLOCK];
    double x[FALL_BLOCK], y[FALL_BLOCK], z[FALL_BLOCK];
    double vx[FALL_BLOCK], vy[FALL_BLOCK], vz[FALL_BLOCK];
    double ax[FALL_BLOCK], ay[FALL_BLOCK], az[FALL_BLOCK];   /* g + f_r/M, constant over the step */
    double nx[FALL_BLOCK], ny[FALL_BLOCK], nz[FALL_BLOCK];   /* new position */
    double wx[FALL_BLOCK], wy[FALL_BLOCK], wz[FALL_BLOCK];   /* new velocity */
} block;

static void integrate_first_order(const snow_fall *sim, fall_scratch *s, const step_consts *c, block *b)
{
    double ux[FALL_BLOCK], uy[FALL_BLOCK], uz[FALL_BLOCK];
    fall_field_eval_block(&sim->field, s, b->count, b->x, b->y, b->z, ux, uy, uz);
    const double dt = c->dt, k = c->k;
    const int n = b->count;
    switch (sim->def.integrator) {
    case SNOW_FALL_EULER:
#pragma omp simd
        for (int i = 0; i < n; ++i) {
            b->nx[i] = b->x[i] + dt * b->vx[i];
            b->ny[i] = b->y[i] + dt * b->vy[i];
            b->nz[i] = b->z[i] + dt * b->vz[i];
            b->wx[i] = b->vx[i] + dt * (k * (ux[i] - b->vx[i]) + b->ax[i]);
            b->wy[i] = b->vy[i] + dt * (k * (uy[i] - b->vy[i]) + b->ay[i]);
            b->wz[i] = b->vz[i] + dt * (k * (uz[i] - b->vz[i]) + b->az[i]);
        }
        break;
    case SNOW_FALL_SEMI_IMPLICIT: {
        const double inv = 1.0 / (1.0 + dt * k);
#pragma omp simd
        for (int i = 0; i < n; ++i) {
            b->wx[i] = (b->vx[i] + dt * (k * ux[i] + b->ax[i])) * inv;
            b->wy[i] = (b->vy[i] + dt * (k * uy[i] + b->ay[i])) * inv;
            b->wz[i] = (b->vz[i] + dt * (k * uz[i] + b->az[i])) * inv;
            b->nx[i] = b->x[i] + dt * b->wx[i];
            b->ny[i] = b->y[i] + dt * b->wy[i];
            b->nz[i] = b->z[i] + dt * b->wz[i];
        }
        break;
    }
    default: { /* exponential: v -> v_inf = u + a/k with rate k, exactly */
        const double e = c->decay, rise_k = c->rise / k, inv_k = 1.0 / k;
#pragma omp simd
        for (int i = 0; i < n; ++i) {
            double ix = ux[i] + b->ax[i] * inv_k, iy = uy[i] + b->ay[i] * inv_k, iz = uz[i] + b->az[i] * inv_k;
            double dx = b->vx[i] - ix, dy = b->vy[i] - iy, dz = b->vz[i] - iz;
            b->nx[i] = b->x[i] + ix * dt + dx * rise_k;
            b->ny[i] = b->y[i] + iy * dt + dy * rise_k;
            b->nz[i] = b->z[i] + iz * dt + dz * rise_k;
            b->wx[i] = ix + dx * e;
            b->wy[i] = iy + dy * e;
            b->wz[i] = iz + dz * e;
        }
        break;
    }
    }
}

/* Classical RK4 on (x, v) with the wind sampled at each stage's position. */
static void integrate_rk4(const snow_fall *sim, fall_scratch *s, const step_consts *c, block *b)
{
    const int n = b->count;
    const double dt = c->dt, k = c->k, h6 = dt / 6.0;
    double sx[FALL_BLOCK], sy[FALL_BLOCK], sz[FALL_BLOCK];      /* stage position */
    double tx[FALL_BLOCK], ty[FALL_BLOCK], tz[FALL_BLOCK];      /* stage velocity */
    double ux[FALL_BLOCK], uy[FALL_BLOCK], uz[FALL_BLOCK];
    double kx[FALL_BLOCK], ky[FALL_BLOCK], kz[FALL_BLOCK];      /* stage dv/dt */
    for (int i = 0; i < n; ++i) {
        sx[i] = b->x[i]; sy[i] = b->y[i]; sz[i] = b->z[i];
        tx[i] = b->vx[i]; ty[i] = b->vy[i]; tz[i] = b->vz[i];
        b->nx[i] = b->ny[i] = b->nz[i] = 0.0;
        b->wx[i] = b->wy[i] = b->wz[i] = 0.0;
    }
    static const double weight[4] = {1.0, 2.0, 2.0, 1.0};
    static const double advance[4] = {0.5, 0.5, 1.0, 0.0};
    for (int stage = 0; stage < 4; ++stage) {
        fall_field_eval_block(&sim->field, s, n, sx, sy, sz, ux, uy, uz);
        const double w = weight[stage], h = advance[stage] * dt;
#pragma omp simd
        for (int i = 0; i < n; ++i) {
            kx[i] = k * (ux[i] - tx[i]) + b->ax[i];
            ky[i] = k * (uy[i] - ty[i]) + b->ay[i];
            kz[i] = k * (uz[i] - tz[i]) + b->az[i];
            /* Sums of slopes: position slope is the stage velocity. */
            b->nx[i] += w * tx[i]; b->ny[i] += w * ty[i]; b->nz[i] += w * tz[i];
            b->wx[i] += w * kx[i]; b->wy[i] += w * ky[i]; b->wz[i] += w * kz[i];
            double stx = tx[i], sty = ty[i], stz = tz[i];
            sx[i] = b->x[i] + h * stx; sy[i] = b->y[i] + h * sty; sz[i] = b->z[i] + h * stz;
            tx[i] = b->vx[i] + h * kx[i]; ty[i] = b->vy[i] + h * ky[i]; tz[i] = b->vz[i] + h * kz[i];
        }
    }
#pragma omp simd
    for (int i = 0; i < n; ++i) {
        b->nx[i] = b->x[i] + h6 * b->nx[i]; b->ny[i] = b->y[i] + h6 * b->ny[i]; b->nz[i] = b->z[i] + h6 * b->nz[i];
        b->wx[i] = b->vx[i] + h6 * b->wx[i]; b->wy[i] = b->vy[i] + h6 * b->wy[i]; b->wz[i] = b->vz[i] + h6 * b->wz[i];
    }
}

/* Walks the chord from the old to the new position in steps of at most one
 * voxel (so no solid voxel can be jumped over: each sample's voxel is a
 * 26-neighbour of the previous one, which had no contact) and stops at the
 * first sample in contact, or where the chord leaves the grid. */
static uint8_t settle(const snow_fall *sim, const double from[3], double to[3], double vel[3])
{
    double seg[3] = {to[0] - from[0], to[1] - from[1], to[2] - from[2]};
    double len = sqrt(seg[0] * seg[0] + seg[1] * seg[1] + seg[2] * seg[2]);
    if (!isfinite(len)) {
        /* Only a diverging explicit step (allow_unstable) gets here: the
         * flake is lost where it last was, at rest, not at infinity. */
        memcpy(to, from, 3 * sizeof(double));
        vel[0] = vel[1] = vel[2] = 0.0;
        return FALL_EVENT_LOST;
    }
    double t_exit = 1.0;
    for (int k = 0; k < 3; ++k) {
        double t = seg[k] > 0 ? (sim->hi[k] - from[k]) / seg[k] : seg[k] < 0 ? (sim->origin[k] - from[k]) / seg[k] : 1.0;
        if (t < t_exit) t_exit = t;
    }
    double span = len * t_exit;
    int64_t samples = span > sim->d ? (int64_t)ceil(span / sim->d) : 1;
    for (int64_t s = 1; s <= samples; ++s) {
        double t = s == samples ? t_exit : t_exit * (double)s / (double)samples;
        double p[3];
        for (int k = 0; k < 3; ++k) p[k] = t == 1.0 ? to[k] : from[k] + t * seg[k];
        int contact = contact_at(sim, p[0], p[1], p[2]);
        if (contact < 0) {
            memcpy(to, p, sizeof p);
            return FALL_EVENT_LOST;
        }
        if (contact) {
            memcpy(to, p, sizeof p);
            vel[0] = vel[1] = vel[2] = 0.0;
            return FALL_EVENT_LANDED;
        }
    }
    /* The last sample sits on the exit face (rounding may put it a hair
     * inside): the flake has left. */
    return t_exit < 1.0 ? FALL_EVENT_LOST : SNOW_FLAKE_FALLING;
}

/* A 32-bit word -> uniform on [-sqrt 3, sqrt 3): mean 0, variance 1. */
static inline double kick(uint32_t word)
{
    return ((double)word + 0.5) * (2.0 * 1.7320508075688772 / 4294967296.0) - 1.7320508075688772;
}

static void step_block(const snow_fall *sim, fall_scratch *s, const step_consts *c, int64_t first, int64_t last)
{
    const snow_fall_def *d = &sim->def;
    block b;
    b.count = 0;
    for (int64_t j = first; j < last; ++j) {
        if (sim->state[j] != SNOW_FLAKE_FALLING) continue;
        int64_t id = sim->id[j];
        int i = b.count++;
        b.slot[i] = j;
        b.x[i] = sim->pos[3 * j]; b.y[i] = sim->pos[3 * j + 1]; b.z[i] = sim->pos[3 * j + 2];
        b.vx[i] = sim->vel[3 * j]; b.vy[i] = sim->vel[3 * j + 1]; b.vz[i] = sim->vel[3 * j + 2];
        b.ax[i] = 0.0; b.ay[i] = 0.0; b.az[i] = -c->gravity;
        if (d->random_force > 0) {
            /* f_r / M: three uniform kicks of mean 0 and variance 1 (scaled
             * to std sigma/sqrt(dt)/M), from one Philox block keyed by
             * (seed, flake, step). Uniform rather than normal: only the first
             * two moments matter for weak convergence (docs/fall.md), and
             * Box-Muller's logs and sines cost 40 % of a step. */
            uint32_t w[4];
            snow_rng_u32x4(d->seed, FALL_TAG_FORCE | (uint64_t)id, (uint64_t)sim->step, w);
            b.ax[i] += c->force_scale * kick(w[0]);
            b.ay[i] += c->force_scale * kick(w[1]);
            b.az[i] += c->force_scale * kick(w[2]);
        }
    }
    if (b.count == 0) return;
    if (d->integrator == SNOW_FALL_RK4) integrate_rk4(sim, s, c, &b);
    else integrate_first_order(sim, s, c, &b);
    for (int i = 0; i < b.count; ++i) {
        int64_t j = b.slot[i];
        double from[3] = {b.x[i], b.y[i], b.z[i]}, to[3] = {b.nx[i], b.ny[i], b.nz[i]};
        double v[3] = {b.wx[i], b.wy[i], b.wz[i]};
        uint8_t state = settle(sim, from, to, v);
        memcpy(&sim->pos[3 * j], to, sizeof to);
        memcpy(&sim->vel[3 * j], v, sizeof v);
        sim->state[j] = state;
    }
}

void fall_flakes_step(snow_fall *sim)
{
    const snow_fall_def *d = &sim->def;
    int64_t blocks = (sim->n + FALL_BLOCK - 1) / FALL_BLOCK;
    int threads = omp_get_max_threads() < sim->threads ? omp_get_max_threads() : sim->threads;
    if (d->respawn) {
        /* Each slot's spawn reads only the field and its own RNG stream. */
#pragma omp parallel for schedule(static) num_threads(threads) if (blocks >= FALL_PARALLEL_BLOCKS)
        for (int64_t i = 0; i < sim->n; ++i)
            if (sim->state[i] != SNOW_FLAKE_FALLING) fall_flake_spawn(sim, i, sim->step + 1, 0);
    }
    if (sim->step % FALL_SORT_EVERY == 0) sort_flakes(sim);

    step_consts c;
    c.dt = d->dt;
    c.k = d->drag / d->mass;
    c.decay = exp(-c.k * c.dt);
    c.rise = -expm1(-c.k * c.dt);
    c.force_scale = d->random_force / sqrt(c.dt) / d->mass;
    c.gravity = d->gravity;
    /* A few blocks are not worth waking the team (results do not depend
     * on it: each flake's step is independent of its block's neighbours). */
#pragma omp parallel for schedule(static) num_threads(threads) if (blocks >= FALL_PARALLEL_BLOCKS)
    for (int64_t bi = 0; bi < blocks; ++bi) {
        int64_t first = bi * FALL_BLOCK, last = first + FALL_BLOCK < sim->n ? first + FALL_BLOCK : sim->n;
        step_block(sim, &sim->scratch[omp_get_thread_num()], &c, first, last);
    }
}

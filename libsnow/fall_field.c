/* The wind field of SPEC 3.1: a laminar part plus Rankine vortices with a
 * compact window, their life cycle, and a spatial hash so that u(p) touches
 * only the vortices whose window can reach p. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "fall_internal.h"

/* Moving vortices below which the advection stays on one thread (waking
 * the team costs more than a sparse field's few thousand lookups). */
enum { ADVECT_PARALLEL_VORTICES = 2048 };

/* Tries to find a free voxel for a new vortex before giving up on it. */
enum { BIRTH_TRIES = 32 };
/* RNG counters of a birth, after the 2 * BIRTH_TRIES used for the centre. */
enum { BIRTH_CTR_SHAPE = 2 * BIRTH_TRIES, BIRTH_CTR_AXIS = BIRTH_CTR_SHAPE + 1 };

/* Velocity of one vortex at q = p - c (SPEC 3.1): s(r) e w(|q|) with
 * s(r) e = (s(r)/r) (a x q), s/r = omega inside the core and omega R^2/r^2
 * outside, w = (1 - |q|^2/(k R)^2)^2 inside the window. No square root is
 * needed. Both the scalar and the block path use exactly this expression,
 * so they agree bitwise. */
static inline void rankine(double qx, double qy, double qz, double ax, double ay, double az, double r2core,
                           double w2, double inv_w2, double omega_r2, double *ux, double *uy, double *uz)
{
    double crx = ay * qz - az * qy;
    double cry = az * qx - ax * qz;
    double crz = ax * qy - ay * qx;
    double r2 = crx * crx + cry * cry + crz * crz;
    double q2 = qx * qx + qy * qy + qz * qz;
    /* 1 - |q|^2/W^2 as (W^2 - min(|q|^2, W^2)) / W^2: exactly 0 outside,
     * and a select between two variables, which gcc keeps branch-free (a
     * select against the constant 1 it turns back into a branch). */
    double q2in = q2 < w2 ? q2 : w2;
    double one_t = (w2 - q2in) * inv_w2;
    double w = one_t * one_t;
    /* omega R^2 / max(r^2, R^2) is omega inside the core (to an ulp); one
     * unconditional division keeps the loop free of branches, so it
     * vectorises (a division only taken outside the core may not be
     * speculated under the default trapping-math rules). */
    double g = omega_r2 / (r2 > r2core ? r2 : r2core) * w;
    *ux += g * crx;
    *uy += g * cry;
    *uz += g * crz;
}

static void derive(fall_field *f, int i)
{
    double r = f->radius[i], w = f->window * r;
    f->r2[i] = r * r;
    f->w2[i] = w * w;
    f->inv_w2[i] = 1.0 / (w * w);
    f->omega_r2[i] = f->omega[i] * r * r;
}

static void copy_vortex(fall_field *f, int to, int from)
{
    f->cx[to] = f->cx[from]; f->cy[to] = f->cy[from]; f->cz[to] = f->cz[from];
    f->ax[to] = f->ax[from]; f->ay[to] = f->ay[from]; f->az[to] = f->az[from];
    f->radius[to] = f->radius[from];
    f->omega[to] = f->omega[from];
    f->r2[to] = f->r2[from];
    f->w2[to] = f->w2[from];
    f->inv_w2[to] = f->inv_w2[from];
    f->omega_r2[to] = f->omega_r2[from];
}

static int voxel_solid(const snow_fall *sim, double x, double y, double z)
{
    double fx = (x - sim->origin[0]) / sim->d, fy = (y - sim->origin[1]) / sim->d, fz = (z - sim->origin[2]) / sim->d;
    if (!(fx >= 0 && fy >= 0 && fz >= 0 && fx < sim->nx && fy < sim->ny && fz < sim->nz)) return 0;
    const uint8_t *m = snow_grid_material_const(sim->grid);
    return m[snow_index(sim->grid, (int)fx, (int)fy, (int)fz)] != SNOW_AIR;
}

static int inside_box(const snow_fall *sim, double x, double y, double z)
{
    return x >= sim->origin[0] && y >= sim->origin[1] && z >= sim->origin[2] && x < sim->hi[0] && y < sim->hi[1] &&
           z < sim->hi[2];
}

/* Step 0, birth: a random free-air centre, axis uniform on the sphere,
 * radius and peak speed uniform in their ranges, random sign. All numbers
 * are keyed by the birth's serial number, so births are reproducible. */
static void birth(fall_field *f, const snow_fall *sim)
{
    const snow_fall_def *d = &sim->def;
    uint64_t stream = FALL_TAG_VORTEX | (uint64_t)f->births++;
    double c[3];
    int found = 0;
    for (int t = 0; t < BIRTH_TRIES && !found; ++t) {
        double u[4];
        snow_rng_uniform2(d->seed, stream, (uint64_t)(2 * t), u);
        snow_rng_uniform2(d->seed, stream, (uint64_t)(2 * t + 1), u + 2);
        for (int k = 0; k < 3; ++k) c[k] = sim->origin[k] + u[k] * (sim->hi[k] - sim->origin[k]);
        found = inside_box(sim, c[0], c[1], c[2]) && !voxel_solid(sim, c[0], c[1], c[2]);
    }
    if (!found) return; /* a grid with almost no air: the population stays below target */
    double shape[2], axis[2];
    snow_rng_uniform2(d->seed, stream, BIRTH_CTR_SHAPE, shape);
    snow_rng_uniform2(d->seed, stream, BIRTH_CTR_AXIS, axis);
    int i = f->count++;
    f->cx[i] = c[0]; f->cy[i] = c[1]; f->cz[i] = c[2];
    double cos_t = 2.0 * axis[0] - 1.0, sin_t = sqrt(fmax(0.0, 1.0 - cos_t * cos_t));
    double phi = 6.283185307179586 * axis[1];
    f->ax[i] = sin_t * cos(phi); f->ay[i] = sin_t * sin(phi); f->az[i] = cos_t;
    /* One uniform gives both the sign (which half) and the radius (where
     * in that half). */
    double u0 = 2.0 * shape[0];
    double sign = u0 < 1.0 ? 1.0 : -1.0;
    if (u0 >= 1.0) u0 -= 1.0;
    double radius = d->radius_min + u0 * (d->radius_max - d->radius_min);
    double speed = d->speed_min + shape[1] * (d->speed_max - d->speed_min);
    f->radius[i] = radius;
    f->omega[i] = sign * speed / radius;
    derive(f, i);
}

static void free_arrays(fall_field *f)
{
    double **arrays[] = {&f->cx, &f->cy, &f->cz, &f->ax, &f->ay, &f->az, &f->radius, &f->omega, &f->r2, &f->w2, &f->inv_w2,
                         &f->omega_r2};
    for (size_t k = 0; k < sizeof arrays / sizeof arrays[0]; ++k) {
        free(*arrays[k]);
        *arrays[k] = NULL;
    }
}

void fall_field_free(fall_field *f)
{
    free_arrays(f);
    free(f->cell_start);
    free(f->cell_items);
    f->cell_start = f->cell_items = NULL;
}

snow_status fall_field_init(fall_field *f, const snow_fall *sim)
{
    const snow_fall_def *d = &sim->def;
    memset(f, 0, sizeof *f);
    f->capacity = d->fixed_count + d->vortices;
    size_t cap = (size_t)(f->capacity > 0 ? f->capacity : 1);
    double **arrays[] = {&f->cx, &f->cy, &f->cz, &f->ax, &f->ay, &f->az, &f->radius, &f->omega, &f->r2, &f->w2, &f->inv_w2,
                         &f->omega_r2};
    for (size_t k = 0; k < sizeof arrays / sizeof arrays[0]; ++k) {
        *arrays[k] = malloc(cap * sizeof(double));
        if (*arrays[k] == NULL) {
            fall_field_free(f);
            return snow_fail(SNOW_ERR_NOMEM, "fall: out of memory for %d vortices", f->capacity);
        }
    }
    /* Laminar part; adding +0.0 turns a -0.0 component into +0.0 so sums
     * over vortices never depend on which zero contributions they include. */
    for (int k = 0; k < 3; ++k) f->wind[k] = d->wind[k] + 0.0;
    f->profile = d->wind_profile;
    f->log_z0 = log(d->roughness);
    f->log_norm = 1.0 / log(d->reference_height / d->roughness);
    f->ground_z = sim->origin[2];
    f->window = d->window;
    for (int i = 0; i < d->fixed_count; ++i) {
        const snow_vortex *v = &d->fixed[i];
        double len = sqrt(v->axis[0] * v->axis[0] + v->axis[1] * v->axis[1] + v->axis[2] * v->axis[2]);
        int j = f->count++;
        f->cx[j] = v->centre[0]; f->cy[j] = v->centre[1]; f->cz[j] = v->centre[2];
        f->ax[j] = v->axis[0] / len; f->ay[j] = v->axis[1] / len; f->az[j] = v->axis[2] / len;
        f->radius[j] = v->radius;
        f->omega[j] = v->omega;
        derive(f, j);
    }
    f->fixed_count = f->count;

    /* Hash cells of half the largest newborn window (about 3x the true
     * window volume is scanned per point), at most FALL_HASH_MAX per axis. */
    double extent = 0, cell = 0.5 * d->window * d->radius_max;
    for (int k = 0; k < 3; ++k) {
        f->lo[k] = sim->origin[k];
        extent = fmax(extent, sim->hi[k] - sim->origin[k]);
    }
    cell = fmax(cell, extent / FALL_HASH_MAX);
    f->inv_cell = 1.0 / cell;
    int64_t cells = 1;
    for (int k = 0; k < 3; ++k) {
        double count = ceil((sim->hi[k] - sim->origin[k]) * f->inv_cell);
        f->n[k] = count < 1 ? 1 : count > FALL_HASH_MAX ? FALL_HASH_MAX : (int)count;
        cells *= f->n[k];
    }
    f->cell_start = calloc((size_t)cells + 1, sizeof(int));
    if (f->cell_start == NULL) {
        fall_field_free(f);
        return snow_fail(SNOW_ERR_NOMEM, "fall: out of memory for the vortex hash");
    }
    while (f->count < f->capacity) {
        int before = f->count;
        birth(f, sim);
        if (f->count == before && f->births > 4 * (int64_t)f->capacity + BIRTH_TRIES) break;
    }
    return fall_field_rehash(f);
}

static int axis_cell(const fall_field *f, int k, double v)
{
    double c = (v - f->lo[k]) * f->inv_cell;
    if (!(c >= 0)) return 0; /* also NaN */
    return c >= f->n[k] ? f->n[k] - 1 : (int)c;
}

int fall_field_cell(const fall_field *f, double x, double y, double z)
{
    return (axis_cell(f, 2, z) * f->n[1] + axis_cell(f, 1, y)) * f->n[0] + axis_cell(f, 0, x);
}

snow_status fall_field_rehash(fall_field *f)
{
    int cells = f->n[0] * f->n[1] * f->n[2];
    memset(f->cell_start, 0, ((size_t)cells + 1) * sizeof(int));
    int64_t total = 0;
    for (int pass = 0; pass < 2; ++pass) {
        for (int i = 0; i < f->count; ++i) {
            double reach = f->window * f->radius[i], c[3] = {f->cx[i], f->cy[i], f->cz[i]};
            int lo[3], hi[3];
            for (int k = 0; k < 3; ++k) {
                lo[k] = axis_cell(f, k, c[k] - reach);
                hi[k] = axis_cell(f, k, c[k] + reach);
            }
            for (int z = lo[2]; z <= hi[2]; ++z)
                for (int y = lo[1]; y <= hi[1]; ++y)
                    for (int x = lo[0]; x <= hi[0]; ++x) {
                        int cell = (z * f->n[1] + y) * f->n[0] + x;
                        if (pass == 0) {
                            f->cell_start[cell + 1]++;
                            ++total;
                        } else {
                            f->cell_items[f->cell_start[cell]++] = i; /* ascending i per cell */
                        }
                    }
        }
        if (pass == 0) {
            SNOW_RETURN_IF(total > INT32_MAX, SNOW_ERR_LIMIT, "fall: the vortex hash needs %lld entries (> 2^31)",
                           (long long)total);
            if (total > f->item_capacity) {
                int *grown = realloc(f->cell_items, (size_t)total * sizeof(int));
                SNOW_RETURN_IF(grown == NULL, SNOW_ERR_NOMEM, "fall: out of memory for the vortex hash");
                f->cell_items = grown;
                f->item_capacity = (int)total;
            }
            for (int c = 0; c < cells; ++c) f->cell_start[c + 1] += f->cell_start[c];
        }
    }
    /* The fill pass advanced every start to the next cell's; shift back. */
    for (int c = cells; c > 0; --c) f->cell_start[c] = f->cell_start[c - 1];
    f->cell_start[0] = 0;
    return SNOW_OK;
}

void fall_field_laminar(const fall_field *f, double z, double u[3])
{
    double scale = 1.0;
    if (f->profile == SNOW_FALL_PROFILE_LOG) {
        double h = z - f->ground_z;
        double lz0 = f->log_z0;
        scale = h > exp(lz0) ? (log(h) - lz0) * f->log_norm : 0.0;
    }
    u[0] = f->wind[0] * scale;
    u[1] = f->wind[1] * scale;
    u[2] = f->wind[2];
}

void fall_field_eval(const fall_field *f, double x, double y, double z, int skip, double u[3])
{
    fall_field_laminar(f, z, u);
    int cell = fall_field_cell(f, x, y, z);
    for (int k = f->cell_start[cell]; k < f->cell_start[cell + 1]; ++k) {
        int i = f->cell_items[k];
        if (i == skip) continue;
        rankine(x - f->cx[i], y - f->cy[i], z - f->cz[i], f->ax[i], f->ay[i], f->az[i], f->r2[i], f->w2[i],
                f->inv_w2[i], f->omega_r2[i], &u[0], &u[1], &u[2]);
    }
}

/* Candidate lists up to this long are insertion-sorted. */
enum { SHORT_LIST = 64 };

static int ascending(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

void fall_field_eval_block(const fall_field *f, fall_scratch *s, int count, const double *x, const double *y,
                           const double *z, double *ux, double *uy, double *uz)
{
    int cells[FALL_BLOCK], ncell = 0;
    for (int i = 0; i < count && f->count > 0; ++i) {
        int c = fall_field_cell(f, x[i], y[i], z[i]);
        /* Sorted blocks mostly repeat the previous point's cell. */
        int seen = ncell > 0 && cells[ncell - 1] == c;
        for (int k = 0; k < ncell - 1 && !seen; ++k) seen = cells[k] == c;
        if (!seen) cells[ncell++] = c;
    }
    int nc = 0;
    s->mark++;
    for (int k = 0; k < ncell; ++k)
        for (int j = f->cell_start[cells[k]]; j < f->cell_start[cells[k] + 1]; ++j) {
            int v = f->cell_items[j];
            if (s->stamp[v] != s->mark) {
                s->stamp[v] = s->mark;
                s->candidates[nc++] = v;
            }
        }
    /* Ascending vortex order, as in fall_field_eval: the same sum. The
     * lists of several cells are each ascending; a long merged list is
     * re-read from the stamps in index order (O(count)) or sorted, never
     * insertion-sorted (quadratic where every cell holds most vortices). */
    if (ncell > 1 && nc > SHORT_LIST && 4 * (int64_t)nc >= f->count) {
        nc = 0;
        for (int v = 0; v < f->count; ++v)
            if (s->stamp[v] == s->mark) s->candidates[nc++] = v;
    } else if (ncell > 1 && nc > SHORT_LIST) {
        qsort(s->candidates, (size_t)nc, sizeof *s->candidates, ascending);
    } else if (ncell > 1)
        for (int a = 1; a < nc; ++a) {
            int v = s->candidates[a], b = a - 1;
            while (b >= 0 && s->candidates[b] > v) {
                s->candidates[b + 1] = s->candidates[b];
                --b;
            }
            s->candidates[b + 1] = v;
        }
    for (int i = 0; i < count; ++i) {
        double u[3];
        fall_field_laminar(f, z[i], u);
        ux[i] = u[0];
        uy[i] = u[1];
        uz[i] = u[2];
    }
    for (int k = 0; k < nc; ++k) {
        int v = s->candidates[k];
        const double cx = f->cx[v], cy = f->cy[v], cz = f->cz[v], ax = f->ax[v], ay = f->ay[v], az = f->az[v];
        const double r2 = f->r2[v], w2 = f->w2[v], inv_w2 = f->inv_w2[v], omega_r2 = f->omega_r2[v];
#pragma omp simd
        for (int i = 0; i < count; ++i)
            rankine(x[i] - cx, y[i] - cy, z[i] - cz, ax, ay, az, r2, w2, inv_w2, omega_r2, &ux[i], &uy[i], &uz[i]);
    }
}

/* Step 3's velocities: the field of the others at every moving centre
 * (fixed_count..count-1) into vel[3 * (i - fixed_count)]. The centres are
 * grouped by hash cell, up to FALL_BLOCK at a time, through the flakes'
 * block kernel, so a block shares one candidate list and the inner loop runs
 * over its centres. A vortex's own term is exactly +-0 there (q = 0 gives a zero
 * cross product), and so is every candidate whose window misses the point,
 * so each sum is the scalar lookup's, in the same ascending order: bitwise
 * the same velocities, on any thread count (each centre is one thread's). */
static snow_status advect(fall_field *f, const snow_fall *sim, double *vel)
{
    int first = f->fixed_count, moving = f->count - first;
    if (f->plain_advection || moving < FALL_BLOCK) {
        for (int i = first; i < f->count; ++i)
            fall_field_eval(f, f->cx[i], f->cy[i], f->cz[i], i, &vel[3 * (i - first)]);
        return SNOW_OK;
    }
    int cells = f->n[0] * f->n[1] * f->n[2];
    int *start = calloc((size_t)cells + 1, sizeof *start);
    int *order = malloc((size_t)moving * sizeof *order);
    int *cell = malloc((size_t)moving * sizeof *cell);
    if (start == NULL || order == NULL || cell == NULL) {
        free(start);
        free(order);
        free(cell);
        return snow_fail(SNOW_ERR_NOMEM, "fall: out of memory moving %d vortices", moving);
    }
    /* Counting sort by cell (stable: ascending index within a cell); a
     * block is up to FALL_BLOCK centres of one cell, so its candidate list
     * is exactly that cell's (no merge): the scalar lookup's work, with
     * the list read once per block and the centres as the SIMD loop. */
    for (int k = 0; k < moving; ++k) {
        int i = first + k;
        cell[k] = fall_field_cell(f, f->cx[i], f->cy[i], f->cz[i]);
        start[cell[k] + 1]++;
    }
    for (int c = 0; c < cells; ++c) start[c + 1] += start[c];
    int blocks = 0;
    for (int c = 0; c < cells; ++c) blocks += (start[c + 1] - start[c] + FALL_BLOCK - 1) / FALL_BLOCK;
    int *block_first = malloc((size_t)blocks * sizeof *block_first);
    if (block_first == NULL) {
        free(start);
        free(order);
        free(cell);
        return snow_fail(SNOW_ERR_NOMEM, "fall: out of memory moving %d vortices", moving);
    }
    for (int c = 0, b = 0; c < cells; ++c)
        for (int k = start[c]; k < start[c + 1]; k += FALL_BLOCK) block_first[b++] = k;
    for (int k = 0; k < moving; ++k) order[start[cell[k]]++] = first + k;
    /* start[c] is now the end of cell c: the end of a block is the nearer
     * of its first + FALL_BLOCK and its cell's end. */
    int threads = omp_get_max_threads() < sim->threads ? omp_get_max_threads() : sim->threads;
#pragma omp parallel for schedule(dynamic, 4) num_threads(threads) if (moving >= ADVECT_PARALLEL_VORTICES)
    for (int b = 0; b < blocks; ++b) {
        int lo = block_first[b], cell_end = start[cell[order[lo] - first]];
        int count = cell_end - lo < FALL_BLOCK ? cell_end - lo : FALL_BLOCK;
        double x[FALL_BLOCK], y[FALL_BLOCK], z[FALL_BLOCK], ux[FALL_BLOCK], uy[FALL_BLOCK], uz[FALL_BLOCK];
        for (int k = 0; k < count; ++k) {
            int i = order[lo + k];
            x[k] = f->cx[i];
            y[k] = f->cy[i];
            z[k] = f->cz[i];
        }
        fall_field_eval_block(f, &sim->scratch[omp_get_thread_num()], count, x, y, z, ux, uy, uz);
        for (int k = 0; k < count; ++k) {
            double *u = &vel[3 * (order[lo + k] - first)];
            u[0] = ux[k];
            u[1] = uy[k];
            u[2] = uz[k];
        }
    }
    free(block_first);
    free(start);
    free(cell);
    free(order);
    return SNOW_OK;
}

/* Step 4: a centre that would enter a solid voxel is mirrored at the face it
 * crossed, one axis at a time; if a corner still traps it, it stays put. */
static void bounce(const snow_fall *sim, const double from[3], double to[3])
{
    double p[3] = {from[0], from[1], from[2]};
    for (int k = 0; k < 3; ++k) {
        double q[3] = {p[0], p[1], p[2]};
        q[k] = to[k];
        if (voxel_solid(sim, q[0], q[1], q[2])) {
            /* The face between the last free voxel and the solid one. */
            double cell_from = floor((p[k] - sim->origin[k]) / sim->d);
            double face = sim->origin[k] + sim->d * (to[k] > p[k] ? cell_from + 1.0 : cell_from);
            q[k] = 2.0 * face - to[k];
            if (voxel_solid(sim, q[0], q[1], q[2])) q[k] = p[k];
        }
        p[k] = q[k];
    }
    to[0] = p[0]; to[1] = p[1]; to[2] = p[2];
}

snow_status fall_field_update(fall_field *f, const snow_fall *sim, double dt)
{
    const snow_fall_def *d = &sim->def;
    int free_count = f->count - f->fixed_count;
    if (free_count == 0 && d->vortices == 0) return SNOW_OK;
    /* 1 growth and decay, 2 death (keeping the survivors' order). */
    double shrink = exp(-d->decay * dt), grow = exp(d->growth * dt);
    int kept = f->fixed_count;
    for (int i = f->fixed_count; i < f->count; ++i) {
        f->omega[i] *= shrink;
        f->radius[i] *= grow;
        derive(f, i);
        if (fabs(f->omega[i]) * f->radius[i] < d->death_speed) continue;
        if (kept != i) copy_vortex(f, kept, i);
        ++kept;
    }
    f->count = kept;
    SNOW_FORWARD(fall_field_rehash(f));
    /* 3 motion with the field of the others at the old centres (all centres
     * read before any moves), 4 bounce; a centre leaving the grid dies. */
    int moving = f->count - f->fixed_count;
    if (moving > 0) {
        double *vel = malloc((size_t)moving * 3 * sizeof(double));
        SNOW_RETURN_IF(vel == NULL, SNOW_ERR_NOMEM, "fall: out of memory moving %d vortices", moving);
        snow_status rc = advect(f, sim, vel);
        if (rc != SNOW_OK) {
            free(vel);
            return rc;
        }
        kept = f->fixed_count;
        for (int i = f->fixed_count; i < f->count; ++i) {
            const double *u = &vel[3 * (i - f->fixed_count)];
            double from[3] = {f->cx[i], f->cy[i], f->cz[i]};
            double to[3] = {from[0] + dt * u[0], from[1] + dt * u[1], from[2] + dt * u[2]};
            bounce(sim, from, to);
            if (!inside_box(sim, to[0], to[1], to[2])) continue;
            f->cx[i] = to[0]; f->cy[i] = to[1]; f->cz[i] = to[2];
            if (kept != i) copy_vortex(f, kept, i);
            ++kept;
        }
        f->count = kept;
        free(vel);
    }
    /* 0 birth back up to the target (done last, so newborns are hashed for
     * the flakes' step that follows). */
    int64_t give_up = f->births + 4 * (int64_t)d->vortices + BIRTH_TRIES;
    while (f->count < f->capacity && f->births < give_up) birth(f, sim);
    return fall_field_rehash(f);
}

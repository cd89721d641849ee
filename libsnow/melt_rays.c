/* What a surface snow voxel sees (SPEC section 5, eq. 8 and 9): the sun
 * ray, and hemisphere rays around its normal toward the sky dome and the
 * objects. Every ray is an exact Amanatides-Woo voxel traversal.
 *
 * The hemisphere rays of a voxel are a fixed, stratified set keyed by
 * (seed, voxel index, ray index): their result depends only on the geometry,
 * so it is cached per surface voxel and a ray is traced again only when its
 * blocker changed, when new snow appeared in its path's reach, or when the
 * voxel's smoothed normal (melt_normal.c: a function of its 9^3 window)
 * changed its snapped direction (melt_snap_normal), the axis and origin of
 * the hemisphere; the sun ray uses the smoothed normal itself. Everything
 * stays a function of the current geometry, so a resumed run (empty cache)
 * gives the same bits. With fresh_rays the
 * thesis's n + m unstratified random rays are drawn anew every step. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "melt_internal.h"

static const double PI = 3.14159265358979323846;
static const uint64_t RAY_TAG = (uint64_t)0x4d454c54u << 32; /* "MELT" in the stream's high bits */
/* The ray starts on the voxel's boundary along the normal, just inside. */
static const double ORIGIN_OFFSET = 0.499;
enum { FRESH_SHIFT = 20 }; /* counter = generation << 20 | ray (samples <= 4096) */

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

static void ray_origin(int64_t idx, const snow_melt *m, const double n[3], double o[3])
{
    int x = (int)(idx % m->nx), y = (int)(idx / m->nx % m->ny), z = (int)(idx / m->plane);
    double inf = fabs(n[0]);
    if (fabs(n[1]) > inf) inf = fabs(n[1]);
    if (fabs(n[2]) > inf) inf = fabs(n[2]);
    o[0] = x + 0.5 + ORIGIN_OFFSET * n[0] / inf;
    o[1] = y + 0.5 + ORIGIN_OFFSET * n[1] / inf;
    o[2] = z + 0.5 + ORIGIN_OFFSET * n[2] / inf;
}

/* Hemisphere ray j around n: uniform in solid angle (cos(theta) uniform),
 * stratified in cos(theta) unless fresh. Frame: Duff et al., JCGT 6(1) 2017. */
static double ray_direction(const snow_melt *m, int64_t idx, int j, int count, const double n[3], double dir[3])
{
    double u[2];
    uint64_t gen = m->def.fresh_rays ? (uint64_t)m->melt_step + 1 : 0;
    snow_rng_uniform2(m->def.seed, RAY_TAG ^ (uint64_t)idx, gen << FRESH_SHIFT | (uint64_t)j, u);
    double ct = m->def.fresh_rays ? u[0] : (j + u[0]) / count;
    double st = sqrt(1.0 - ct * ct), phi = 2.0 * PI * u[1];
    double sign = n[2] >= 0 ? 1.0 : -1.0;
    double a = -1.0 / (sign + n[2]), b = n[0] * n[1] * a;
    const double t1[3] = {1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]};
    const double t2[3] = {b, sign + n[1] * n[1] * a, -n[1]};
    for (int k = 0; k < 3; ++k) dir[k] = st * cos(phi) * t1[k] + st * sin(phi) * t2[k] + ct * n[k];
    return ct;
}

/* The parameter t at which the ray o + t dir leaves the box [lo, hi);
 * -1 if it misses it. */
static double box_exit(const double o[3], const double dir[3], const double lo[3], const double hi[3])
{
    double t0 = -INFINITY, t1 = INFINITY;
    for (int a = 0; a < 3; ++a) {
        if (dir[a] == 0) {
            if (o[a] < lo[a] || o[a] >= hi[a]) { t0 = 1; t1 = -1; break; }
            continue;
        }
        double ta = (lo[a] - o[a]) / dir[a], tb = (hi[a] - o[a]) / dir[a];
        if (ta > tb) { double s = ta; ta = tb; tb = s; }
        if (ta > t0) t0 = ta;
        if (tb < t1) t1 = tb;
    }
    return t0 <= t1 ? t1 : -1.0;
}

void melt_bounds_init(snow_melt *m)
{
    /* za: the median column top, so that the box holds only what rises
     * above the general level (a lantern or a post above its snow field). */
    const uint8_t *mat = m->grid->material;
    int64_t *hist = calloc((size_t)m->nz + 1, sizeof *hist);
    int *top = malloc((size_t)m->plane * sizeof *top);
    melt_bounds *b = &m->bounds;
    if (hist == NULL || top == NULL) {
        /* No skipping: za above the grid. */
        b->za = m->nz;
        for (int a = 0; a < 3; ++a) { b->lo[a] = 0; b->hi[a] = 0; }
        free(hist);
        free(top);
        return;
    }
    for (int64_t c = 0; c < m->plane; ++c) {
        int h = 0;
        for (int z = m->nz - 1; z >= 0; --z)
            if (mat[z * m->plane + c] != SNOW_AIR) { h = z + 1; break; }
        top[c] = h;
        hist[h] += 1;
    }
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
    free(top);
}

int64_t melt_trace(const uint8_t *mat, int nx, int ny, int nz, const melt_bounds *b, const double o[3],
                   const double dir[3], double *dist)
{
    double box_out = box_exit(o, dir, b->lo, b->hi);
    int v[3], step[3];
    double t_max[3], t_delta[3];
    for (int a = 0; a < 3; ++a) {
        v[a] = (int)floor(o[a]);
        if (dir[a] > 0) {
            step[a] = 1;
            t_delta[a] = 1.0 / dir[a];
            t_max[a] = (v[a] + 1 - o[a]) / dir[a];
        } else if (dir[a] < 0) {
            step[a] = -1;
            t_delta[a] = -1.0 / dir[a];
            t_max[a] = (v[a] - o[a]) / dir[a];
        } else {
            step[a] = 0;
            t_delta[a] = t_max[a] = INFINITY;
        }
    }
    /* The same steps as a loop over axis indices, in scalars: the compiler
     * keeps them in registers (about 1.5x faster, the same bits). */
    const int64_t sx = step[0], sy = (int64_t)step[1] * nx, sz = (int64_t)step[2] * nx * ny;
    int x = v[0], y = v[1], z = v[2];
    double tx = t_max[0], ty = t_max[1], tz = t_max[2];
    const double dx = t_delta[0], dy = t_delta[1], dz = t_delta[2];
    int64_t idx = ((int64_t)z * ny + y) * nx + x;
    /* A rising ray escapes once above za and out of the box: t >= t_escape there. */
    const double t_escape = step[2] >= 0 ? box_out : INFINITY;
    const int za = b->za;
    double t;
    for (;;) {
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
                return z < 0 ? MELT_RAY_BOTTOM : MELT_RAY_SKY;
            }
            if (z >= za && t >= t_escape) break;
            idx += sz;
        }
        if (mat[idx] != SNOW_AIR) {
            *dist = t;
            return idx;
        }
    }
    /* Left through a side, or escaped: the dome. */
    *dist = t;
    return MELT_RAY_SKY;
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

static snow_status grow_slots(snow_melt *m, int32_t need)
{
    if (need <= m->slot_cap) return SNOW_OK;
    int32_t cap = m->slot_cap ? m->slot_cap : 1024;
    while (cap < need) cap *= 2;
    melt_slot *s = realloc(m->slots, (size_t)cap * sizeof *s);
    if (s) m->slots = s;
    int32_t *h = realloc(m->ray_hit, (size_t)cap * m->samples * sizeof *h);
    if (h) m->ray_hit = h;
    float *w = realloc(m->ray_weight, (size_t)cap * m->samples * sizeof *w);
    if (w) m->ray_weight = w;
    int32_t *f = realloc(m->free_slots, (size_t)cap * sizeof *f);
    if (f) m->free_slots = f;
    SNOW_RETURN_IF(!s || !h || !w || !f, SNOW_ERR_NOMEM, "melt: out of memory for %d ray cache slots", cap);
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
    m->slots[s].normal_ok = 0; /* no normal yet: compute it and cast everything */
    m->slots[s].rays_ok = 0;
    m->slot_of[idx] = s;
    *out = s;
    return SNOW_OK;
}

snow_status melt_rays_init(snow_melt *m)
{
    m->samples = m->def.fresh_rays ? (m->def.sky_rays > m->def.object_rays ? m->def.sky_rays : m->def.object_rays)
                                   : m->def.samples;
    m->slot_of = malloc((size_t)m->count * sizeof *m->slot_of);
    SNOW_RETURN_IF(m->slot_of == NULL, SNOW_ERR_NOMEM, "melt: out of memory for the ray cache index");
    for (int64_t i = 0; i < m->count; ++i) m->slot_of[i] = -1;
    m->bx = ((m->nx - 1) >> MELT_BRICK_SHIFT) + 1;
    m->by = ((m->ny - 1) >> MELT_BRICK_SHIFT) + 1;
    m->bz = ((m->nz - 1) >> MELT_BRICK_SHIFT) + 1;
    m->brick_changed = calloc((size_t)m->bx * m->by * m->bz, sizeof *m->brick_changed);
    SNOW_RETURN_IF(m->brick_changed == NULL, SNOW_ERR_NOMEM, "melt: out of memory for the normal cache");
    return SNOW_OK;
}

/* Collects the surface voxels of the current snow and gives each a slot. */
static snow_status find_surface(snow_melt *m, float *min_t)
{
    const uint8_t *mat = m->grid->material;
    const float *temp = m->grid->temperature;
    m->surf_count = 0;
    *min_t = INFINITY;
    for (int64_t r = 0; r < m->run_count; ++r) {
        const melt_run *run = &m->runs[r];
        for (int x = run->x0; x < run->x1; ++x) {
            int64_t idx = ((int64_t)run->z * m->ny + run->y) * m->nx + x;
            uint8_t mask = 0;
            int n_air = 0;
            for (int k = 0; k < 6; ++k)
                if (neighbour(m, mat, idx, x, run->y, run->z, k) == SNOW_AIR) {
                    mask |= (uint8_t)(1u << k);
                    ++n_air;
                }
            if (n_air == 0) continue;
            if (m->surf_count == m->surf_cap) {
                int64_t cap = m->surf_cap ? 2 * m->surf_cap : 4096;
                melt_surface *s = realloc(m->surf, (size_t)cap * sizeof *s);
                SNOW_RETURN_IF(s == NULL, SNOW_ERR_NOMEM, "melt: out of memory for %lld surface voxels",
                               (long long)cap);
                m->surf = s;
                m->surf_cap = cap;
            }
            melt_surface *sv = &m->surf[m->surf_count++];
            sv->idx = idx;
            sv->pos = run->start + (x - run->x0);
            sv->air_mask = mask;
            sv->n_air = (uint8_t)n_air;
            if (m->slot_of[idx] < 0) SNOW_FORWARD(take_slot(m, idx, &sv->slot));
            sv->slot = m->slot_of[idx];
            if (temp[idx] < *min_t) *min_t = temp[idx];
        }
    }
    /* Slots of voxels that are no longer on the surface go back. */
    for (int32_t s = 0; s < m->slot_count; ++s) {
        int64_t idx = m->slots[s].idx;
        if (idx < 0) continue;
        if (mat[idx] != SNOW_SNOW) {
            melt_free_slot(m, idx);
            continue;
        }
        int x = (int)(idx % m->nx), y = (int)(idx / m->nx % m->ny), z = (int)(idx / m->plane);
        int surface = 0;
        for (int k = 0; k < 6 && !surface; ++k) surface = neighbour(m, mat, idx, x, y, z, k) == SNOW_AIR;
        if (!surface) melt_free_slot(m, idx);
    }
    return SNOW_OK;
}

/* Traces the hemisphere rays of one surface voxel that need it; returns
 * the number traced. */
static int64_t refresh_slot(snow_melt *m, melt_surface *sv, const double n[3], const double o[3])
{
    melt_slot *slot = &m->slots[sv->slot];
    const uint8_t *mat = m->grid->material;
    int count = m->samples;
    int32_t *hit = m->ray_hit + (size_t)sv->slot * count;
    float *w = m->ray_weight + (size_t)sv->slot * count;
    int all = m->def.fresh_rays || m->def.full_work || !slot->rays_ok;
    /* Nothing changed in the last step: every cached ray still holds. */
    if (!all && m->changed_count == 0 && !m->filled_any) return 0;
    uint32_t now = (uint32_t)m->melt_step; /* stamp of the changes made by the previous step */
    int64_t traced = 0;
    for (int j = 0; j < count; ++j) {
        int stale = all || (hit[j] >= 0 && m->changed[hit[j]] == now);
        if (!stale && !m->filled_any) continue;
        double dir[3];
        double ct = ray_direction(m, sv->idx, j, count, n, dir);
        if (!stale && !ray_meets_box(o, dir, m->filled_box)) continue;
        double l;
        int64_t h = melt_trace(mat, m->nx, m->ny, m->nz, &m->bounds, o, dir, &l);
        ++traced;
        hit[j] = (int32_t)h;
        if (h == MELT_RAY_SKY) w[j] = (float)ct;
        else if (h >= 0 && mat[h] != SNOW_SNOW) w[j] = (float)(m->def.c / (m->def.c + l * l) * ct);
        else w[j] = 0.0f;
    }
    if (traced > 0 || all) {
        int n_sky = m->def.fresh_rays ? m->def.sky_rays : count;
        double sum = 0.0;
        for (int j = 0; j < n_sky; ++j)
            if (hit[j] == MELT_RAY_SKY) sum += w[j];
        slot->sky = sum / n_sky;
        slot->rays_ok = 1;
        /* Objects keep their temperatures, so this sum holds until a ray changes. */
        int n_obj = m->def.fresh_rays ? m->def.object_rays : count;
        const float *temp = m->grid->temperature;
        double obj = 0.0;
        float coldest = INFINITY;
        for (int j = 0; j < n_obj; ++j) {
            int64_t h = hit[j];
            if (h < 0 || mat[h] == SNOW_SNOW) continue;
            obj += (double)w[j] * temp[h];
            if (temp[h] < coldest) coldest = temp[h];
        }
        slot->obj_sum = obj;
        slot->obj_min = coldest;
    }
    return traced;
}

/* Stamps the bricks holding a voxel the previous step changed. */
static void mark_changed_bricks(snow_melt *m)
{
    uint32_t now = (uint32_t)m->melt_step;
    for (int64_t i = 0; i < m->changed_count; ++i) {
        int64_t idx = m->changed_list[i];
        int x = (int)(idx % m->nx), y = (int)(idx / m->nx % m->ny), z = (int)(idx / m->plane);
        int64_t b = ((int64_t)(z >> MELT_BRICK_SHIFT) * m->by + (y >> MELT_BRICK_SHIFT)) * m->bx + (x >> MELT_BRICK_SHIFT);
        m->brick_changed[b] = now;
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
 * changed; a new normal invalidates the cached rays. */
static void update_normal(snow_melt *m, const melt_surface *sv, melt_slot *slot)
{
    int x = (int)(sv->idx % m->nx), y = (int)(sv->idx / m->nx % m->ny), z = (int)(sv->idx / m->plane);
    if (slot->normal_ok && !m->def.full_work && (m->changed_count == 0 || !window_changed(m, x, y, z))) return;
    double n[3];
    melt_normal(m->grid->material, m->nx, m->ny, m->nz, x, y, z, n);
    double r[3];
    melt_snap_normal(n, r);
    if (!slot->normal_ok || r[0] != slot->ray_normal[0] || r[1] != slot->ray_normal[1] || r[2] != slot->ray_normal[2]) {
        for (int a = 0; a < 3; ++a) slot->ray_normal[a] = r[a];
        slot->rays_ok = 0;
    }
    for (int a = 0; a < 3; ++a) slot->normal[a] = n[a];
    slot->normal_ok = 1;
}

snow_status melt_rays_update(snow_melt *m, const double sun[3])
{
    float min_t;
    SNOW_FORWARD(find_surface(m, &min_t));
    mark_changed_bricks(m);
    const snow_melt_def *d = &m->def;
    const uint8_t *mat = m->grid->material;
    const float *temp = m->grid->temperature;
    int need_objects = d->objects && (d->full_work || m->object_max_t > min_t);
    int need_hemisphere = d->sky || need_objects;
    int sun_up = d->sun && sun[2] > 0;
    int n_obj = d->fresh_rays ? d->object_rays : m->samples;
    double h_face = d->air ? d->air_transfer * m->d : 0.0;
    double nu = (d->sun || d->sky) ? d->nu : 0.0, xi = d->objects ? d->xi : 0.0;
    int64_t rays = 0;
    int64_t count = m->surf_count;
#pragma omp parallel for schedule(dynamic, 64) reduction(+ : rays) if (count > 256)
    for (int64_t i = 0; i < count; ++i) {
        melt_surface *sv = &m->surf[i];
        melt_slot *slot = &m->slots[sv->slot];
        update_normal(m, sv, slot);
        const double *n = slot->normal;
        double o[3];
        ray_origin(sv->idx, m, n, o);
        double b = melt_exposure(sv->air_mask, n);
        sv->b = b;
        double t = temp[sv->idx];
        if (need_hemisphere) {
            double ro[3];
            ray_origin(sv->idx, m, slot->ray_normal, ro);
            rays += refresh_slot(m, sv, slot->ray_normal, ro);
        }
        else slot->rays_ok = 0; /* changes go unseen now: recast when next needed */
        /* Eq. 8 with the sky's weight fixed by n (SPEC section 5). */
        double seen = 0.0;
        if (sun_up) {
            double ct = n[0] * sun[0] + n[1] * sun[1] + n[2] * sun[2];
            if (ct > 0) {
                double l;
                ++rays;
                if (melt_trace(mat, m->nx, m->ny, m->nz, &m->bounds, o, sun, &l) == MELT_RAY_SKY) seen += d->t_sun * ct;
            }
        }
        if (d->sky) seen += d->sky_rays * d->t_sky * m->slots[sv->slot].sky;
        sv->t_s = b * seen / (d->sky_rays + 1);
        /* Eq. 9 as a mean; an object counts when it is warmer than the voxel. */
        double tb = 0.0;
        if (need_objects && t < m->slots[sv->slot].obj_min) {
            tb = b * m->slots[sv->slot].obj_sum / n_obj;  /* every object hit is warmer: the cached sum */
        } else if (need_objects) {
            const int32_t *hit = m->ray_hit + (size_t)sv->slot * m->samples;
            const float *w = m->ray_weight + (size_t)sv->slot * m->samples;
            for (int j = 0; j < n_obj; ++j) {
                int64_t h = hit[j];
                if (h >= 0 && mat[h] != SNOW_SNOW && temp[h] > t) tb += (double)w[j] * temp[h];
            }
            tb = b * tb / n_obj;
        }
        sv->t_b = tb;
        /* Eq. 10 and 11 as one relaxation toward t_eq at rate k_relax. */
        double g_sum = nu + xi + sv->n_air * h_face;
        sv->k_relax = g_sum / m->heat_cap;
        sv->t_eq = g_sum > 0 ? (nu * sv->t_s + xi * tb + sv->n_air * h_face * d->t_air) / g_sum : t;
    }
    m->profile.rays += rays;
    return SNOW_OK;
}

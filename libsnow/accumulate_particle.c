/* One virtual snow particle per time step (SPEC section 4, thesis 3.4):
 * spawn, fall, migrate, support, deposit. Written once against the queries
 * of accumulate_world.h, so the plain and the fast path lay the same voxels. */
#include <math.h>

#include "accumulate_particle.h"

/* Stage tag in the stream's high bits; the low 32 bits are the step. */
#define ACC_STREAM_TAG 0x41434300ull /* "ACC" */

/* Tip rule: "tiny support" = at most this many solid voxels among the 3x3
 * below (a point: 1, a one-voxel ridge: 3; a flat top: 9, its edge: 6). */
enum { ACC_TIP_SUPPORT_MAX = 3 };

/* Smallest F . o/|o| (units of |g|) that counts as a direction to move in. */
static const double ACC_MIN_SCORE = 1e-9;

static inline int clampi(int v, int n) { return v < 0 ? 0 : v >= n ? n - 1 : v; }

static inline int solid_at(const acc_world *w, int x, int y, int z)
{
    return w->mat[acc_at(w, x, y, z)] != SNOW_AIR;
}

static inline int solid_below(const acc_world *w, int x, int y, int z)
{
    return z > 0 && solid_at(w, x, y, z - 1);
}

/* Free for a move: outside the grid counts as free (the particle leaves). */
static inline int free_at(const acc_world *w, int x, int y, int z)
{
    return !acc_inside(w, x, y, z) || !solid_at(w, x, y, z);
}

/* 3D Sobel gradient of the solid indicator at (x, y, z), mirror boundary
 * (SPEC section 1); the voxel itself is air and adds nothing. */
static void sobel(const acc_world *w, int x, int y, int z, int grad[3])
{
    int gx = 0, gy = 0, gz = 0;
    if (w->fast && x > 0 && y > 0 && z > 0 && x < w->nx - 1 && y < w->ny - 1 && z < w->nz - 1) {
        /* Fast path inside the grid: the separable form, 27 look-ups, no
         * mirroring; the same integers as the plain sum below. */
        static const int wt[3] = {1, 2, 1};
        const uint8_t *p = w->mat + acc_at(w, x, y, z);
        int sx[3][3]; /* (dz, dy) rows smoothed along x: s(-1) + 2 s(0) + s(1) */
        for (int dz = 0; dz < 3; ++dz)
            for (int dy = 0; dy < 3; ++dy) {
                const uint8_t *r = p + ((ptrdiff_t)(dz - 1) * (ptrdiff_t)w->sz + (ptrdiff_t)(dy - 1) * (ptrdiff_t)w->sy);
                int a = r[-1] != SNOW_AIR, b = r[0] != SNOW_AIR, c = r[1] != SNOW_AIR;
                gx += wt[dy] * wt[dz] * (c - a);
                sx[dz][dy] = a + 2 * b + c;
            }
        for (int k = 0; k < 3; ++k) {
            gy += wt[k] * (sx[k][2] - sx[k][0]);
            gz += wt[k] * (sx[2][k] - sx[0][k]);
        }
    } else {
        for (int i = 0; i < 26; ++i) {
            const acc_offset *o = &ACC_NEIGHBOURS[i];
            if (!solid_at(w, clampi(x + o->dx, w->nx), clampi(y + o->dy, w->ny), clampi(z + o->dz, w->nz))) continue;
            gx += o->sobel[0];
            gy += o->sobel[1];
            gz += o->sobel[2];
        }
    }
    grad[0] = gx;
    grad[1] = gy;
    grad[2] = gz;
}

/* F from an integer Sobel gradient; `lee`: the wind is cut (shelter). */
static void force_from_gradient(const acc_world *w, const int igrad[3], int lee, double force[3], int *wind_drives)
{
    const double grad[3] = {igrad[0], igrad[1], igrad[2]};
    const double g[3] = {0.0, 0.0, -1.0};
    double len = sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]);
    double wind[3], n[3] = {0.0, 0.0, 0.0};
    for (int a = 0; a < 3; ++a) wind[a] = lee ? 0.0 : w->wind[a];
    /* n = -grad/|grad|; keep only the parts of gravity and wind along the
     * surface (with no surface seen, n = 0 and the full force acts). */
    if (len > 0.0) {
        const double inv = 1.0 / len;
        for (int a = 0; a < 3; ++a) n[a] = -grad[a] * inv;
    }
    double g_n = g[0] * n[0] + g[1] * n[1] + g[2] * n[2];
    double w_n = wind[0] * n[0] + wind[1] * n[1] + wind[2] * n[2];
    double w_t2 = 0.0;
    for (int a = 0; a < 3; ++a) {
        double wt = wind[a] - w_n * n[a];
        force[a] = (g[a] - g_n * n[a]) + wt;
        w_t2 += wt * wt;
    }
    if (wind_drives != NULL) *wind_drives = sqrt(w_t2) > w->threshold;
}

void acc_migration_force(const acc_world *w, int x, int y, int z, double force[3], int *wind_drives)
{
    int grad[3];
    sobel(w, x, y, z, grad);
    force_from_gradient(w, grad, w->shelter_length > 0 && acc_sheltered(w, x, y, z), force, wind_drives);
}

/* The free neighbour whose direction best matches `force` (F . o/|o| above
 * ACC_MIN_SCORE), or -1. Gravity only lowers a particle: unless the wind
 * alone could move it, a move that neither descends nor leaves the support
 * (dz >= 0 onto a voxel with solid below) is not admissible, so a particle in
 * a concave corner (the foot of a wall) stays instead of being pushed along
 * the flat floor by the tilt the wall gives the Sobel normal. */
static int best_move(const acc_world *w, int x, int y, int z, const double force[3], int wind_drives)
{
    const acc_offset *o = ACC_NEIGHBOURS;
    int best = -1;
    /* A match must be positive beyond rounding: F = (1/2, 0, -1/2) against
     * (1, -1, 1)/sqrt 3 gives 1e-16, an upward move no force asks for. */
    double best_score = ACC_MIN_SCORE;
    for (int i = 0; i < 26; ++i) {
        double score = force[0] * o[i].unit[0] + force[1] * o[i].unit[1] + force[2] * o[i].unit[2];
        if (!(score > best_score)) continue;
        int qx = x + o[i].dx, qy = y + o[i].dy, qz = z + o[i].dz;
        if (!free_at(w, qx, qy, qz)) continue;
        if (!wind_drives && o[i].dz >= 0 && acc_inside(w, qx, qy, qz) && solid_below(w, qx, qy, qz)) continue;
        best = i;
        best_score = score;
    }
    return best;
}

/* The plan of the gradient at (x, y, z) (fast path), computed on first use
 * from the same force_from_gradient() the plain path calls. */
static const acc_plan *plan_at(acc_world *w, int x, int y, int z)
{
    int grad[3];
    sobel(w, x, y, z, grad);
    const int lee = w->shelter_length > 0 && acc_sheltered(w, x, y, z);
    size_t key = (((size_t)lee * ACC_GRAD_SPAN + (size_t)(grad[0] + ACC_GRAD_MAX)) * ACC_GRAD_SPAN +
                  (size_t)(grad[1] + ACC_GRAD_MAX)) * ACC_GRAD_SPAN + (size_t)(grad[2] + ACC_GRAD_MAX);
    if (w->plan_index[key] != 0) return &w->plans[w->plan_index[key] - 1];
    acc_plan *p = &w->plans[w->plan_count];
    if (w->plan_count < ACC_PLANS_KEPT) w->plan_index[key] = (uint16_t)++w->plan_count;
    double f[3], score[26];
    int wind_drives;
    force_from_gradient(w, grad, lee, f, &wind_drives);
    p->above = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]) > w->threshold;
    p->wind_drives = (uint8_t)wind_drives;
    int n = 0;
    for (int i = 0; i < 26; ++i) {
        const acc_offset *o = &ACC_NEIGHBOURS[i];
        double s = f[0] * o->unit[0] + f[1] * o->unit[1] + f[2] * o->unit[2];
        if (!(s > ACC_MIN_SCORE)) continue;
        /* Insertion by descending score; an equal score stays behind the
         * lower index, as best_move's strict comparison keeps the first. */
        int k = n++;
        while (k > 0 && s > score[k - 1]) {
            score[k] = score[k - 1];
            p->order[k] = p->order[k - 1];
            --k;
        }
        score[k] = s;
        p->order[k] = (uint8_t)i;
    }
    p->n = (uint8_t)n;
    return p;
}

/* best_move() from a plan: the first free admissible move in score order. */
static int planned_move(const acc_world *w, int x, int y, int z, const acc_plan *p)
{
    const acc_offset *o = ACC_NEIGHBOURS;
    for (int k = 0; k < p->n; ++k) {
        int i = p->order[k];
        int qx = x + o[i].dx, qy = y + o[i].dy, qz = z + o[i].dz;
        if (!free_at(w, qx, qy, qz)) continue;
        if (!p->wind_drives && o[i].dz >= 0 && acc_inside(w, qx, qy, qz) && solid_below(w, qx, qy, qz)) continue;
        return i;
    }
    return -1;
}

static int support_count(const acc_world *w, int x, int y, int z)
{
    if (z == 0) return 0;
    int n = 0;
    if (w->fast && x > 0 && y > 0 && x < w->nx - 1 && y < w->ny - 1) {
        const uint8_t *p = w->mat + acc_at(w, x, y, z);
        for (int i = 0; i < 9; ++i) n += p[w->offset[i]] != SNOW_AIR; /* the layer below */
        return n;
    }
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
            if (acc_inside(w, x + dx, y + dy, z - 1)) n += solid_at(w, x + dx, y + dy, z - 1);
    return n;
}

/* Tip rule: one of the free horizontal neighbours, uniformly, or -1. */
static int random_horizontal(const acc_world *w, int x, int y, int z, int64_t t, uint64_t *draw)
{
    const acc_offset *o = ACC_NEIGHBOURS;
    int choices[8], n = 0;
    for (int i = 0; i < 26; ++i)
        if (o[i].dz == 0 && free_at(w, x + o[i].dx, y + o[i].dy, z)) choices[n++] = i;
    if (n == 0) return -1;
    double u[2];
    snow_rng_uniform2(w->seed, ACC_STREAM_TAG << 32 | (uint64_t)t, (*draw)++, u);
    int pick = (int)(u[0] * n);
    return choices[pick < n ? pick : n - 1];
}

/* Sticky snow among the 17 neighbours level with or below (x, y, z): where a
 * caught particle may settle, hanging on the side of the sticky snow rather
 * than below it. Asked only while a caught particle settles (rare), so both
 * paths look at the voxels. */
static int sticky_beside_or_below(const acc_world *w, int x, int y, int z, int64_t t)
{
    for (int i = 0; i < 26; ++i) {
        const acc_offset *o = &ACC_NEIGHBOURS[i];
        int qx = x + o->dx, qy = y + o->dy, qz = z + o->dz;
        if (o->dz > 0 || !acc_inside(w, qx, qy, qz)) continue;
        size_t q = acc_at(w, qx, qy, qz);
        if (w->mat[q] == SNOW_SNOW && acc_sticky_at(w, w->dep[q], t)) return 1;
    }
    return 0;
}

/* Spawn voxel: the top face, plus the upwind side faces under horizontal
 * wind, each face weighted by the flux of particles through it. */
static void spawn(const acc_world *w, int64_t t, int *x, int *y, int *z)
{
    double u[2];
    snow_rng_uniform2(w->seed, ACC_STREAM_TAG << 32 | (uint64_t)t, 0, u);
    const double top = (double)w->nx * w->ny * -w->fall[2];
    const double side_x = (double)w->ny * w->nz * fabs(w->fall[0]);
    const double side_y = (double)w->nx * w->nz * fabs(w->fall[1]);
    double pick = u[0] * (top + side_x + side_y);
    if (pick < top || (side_x == 0.0 && side_y == 0.0)) {
        int64_t i = (int64_t)(u[1] * ((double)w->nx * w->ny));
        if (i >= (int64_t)w->nx * w->ny) i = (int64_t)w->nx * w->ny - 1;
        *x = (int)(i % w->nx);
        *y = (int)(i / w->nx);
        *z = w->nz - 1;
    } else if (pick < top + side_x) {
        int64_t i = (int64_t)(u[1] * ((double)w->ny * w->nz));
        if (i >= (int64_t)w->ny * w->nz) i = (int64_t)w->ny * w->nz - 1;
        *x = w->fall[0] > 0 ? 0 : w->nx - 1;
        *y = (int)(i % w->ny);
        *z = (int)(i / w->ny);
    } else {
        int64_t i = (int64_t)(u[1] * ((double)w->nx * w->nz));
        if (i >= (int64_t)w->nx * w->nz) i = (int64_t)w->nx * w->nz - 1;
        *x = (int)(i % w->nx);
        *y = w->fall[1] > 0 ? 0 : w->ny - 1;
        *z = (int)(i / w->nx);
    }
}

void acc_spawn(const acc_world *w, int64_t t, int start[3])
{
    spawn(w, t, &start[0], &start[1], &start[2]);
}

/* After a fall from z_from to z: a fall of at least landing_fall voxels that
 * ends below the last landing is a new landing, and the particle slides
 * anew (L = 0). Without it a particle that used up its moves on a ledge
 * drops to the foot and stays wherever it lands, even on the one-voxel
 * ridge such particles build along the drip line of an overhang
 * (docs/accumulate.md). "Below the last landing" makes the landings descend,
 * so a particle cannot cycle (climb with the wind, fall, restart) forever. */
static void landed(const acc_world *w, int z_from, int z, int *landing_z, double *L)
{
    if (w->landing_fall > 0 && z_from - z >= w->landing_fall && z < *landing_z) {
        *L = 0.0;
        *landing_z = z;
    }
}

int acc_particle_from(acc_world *w, int64_t t, int x, int y, int z)
{
    uint64_t draw = 1;
    if (!acc_inside(w, x, y, z)) return 0;
    /* Spawned inside a solid: e.g. the grid is full to the top (the fast
     * path knows the air above every solid without a look-up). */
    if (!(w->fast && z > w->height_max) && solid_at(w, x, y, z)) return 0;
    /* 2. fall */
    if (!acc_fall(w, &x, &y, &z)) return 0;
    const acc_offset *o = ACC_NEIGHBOURS;
    double L = 0.0;
    int landing_z = z; /* where it last landed: after the fall from the sky */
    /* 3. migrate while not held by sticky snow, force above threshold, L <= D */
    for (;;) {
        /* Stop (1), read with two ages (docs/accumulate.md, "the Tc cut-off"):
         * a particle that still has moves left is in motion and is caught
         * only by snow older than catch_factor * A; once its moves are used
         * up (L > D) it rests against any sticky snow (older than A). A cold
         * cloud's particles (large D) stay in motion longer, so they pass a
         * young sticky rim and slide off. */
        const int64_t hold_age = L > w->migration_limit ? w->adhesion_steps : w->catch_steps;
        if (acc_touches_older(w, x, y, z, t, hold_age)) {
            /* Held: it settles down the sticky face it touches, as long as the
             * voxel below is free and it still touches sticky snow there, so
             * caught particles pack instead of hanging where they first
             * touched (the porous-coral defect, docs/accumulate.md). */
            while (z > 0 && !solid_below(w, x, y, z) && sticky_beside_or_below(w, x, y, z - 1, t)) --z;
            break;
        }
        if (!solid_below(w, x, y, z)) {
            /* 4. support: only a particle resting on something slides; one in
             * contact with air below drops straight down first (L unchanged,
             * unless the drop is long enough to be a new landing). */
            const int z_from = z;
            do {
                if (!acc_drop_step(w, x, y, &z)) return 0;
            } while (!solid_below(w, x, y, z) && !acc_touches_older(w, x, y, z, t, hold_age));
            landed(w, z_from, z, &landing_z, &L);
            continue;
        }
        if (L > w->migration_limit) break;
        int move = -1, above;
        if (w->fast) {
            const acc_plan *plan = plan_at(w, x, y, z);
            above = plan->above;
            if (above) move = planned_move(w, x, y, z, plan);
        } else {
            double f[3];
            int wind_drives;
            acc_migration_force(w, x, y, z, f, &wind_drives);
            above = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]) > w->threshold;
            if (above) move = best_move(w, x, y, z, f, wind_drives);
        }
        if (!above && L < w->migration_limit && support_count(w, x, y, z) <= ACC_TIP_SUPPORT_MAX)
            move = random_horizontal(w, x, y, z, t, &draw);
        if (move < 0) break;
        L += 1.0;
        x += o[move].dx;
        y += o[move].dy;
        z += o[move].dz;
        if (!acc_inside(w, x, y, z)) return 0;
        if (!acc_contact(w, x, y, z)) {
            const int z_from = z;
            if (!acc_fall(w, &x, &y, &z)) return 0;
            landed(w, z_from, z, &landing_z, &L);
        }
    }
    /* 5. deposit */
    acc_deposit(w, x, y, z, t);
    return 1;
}

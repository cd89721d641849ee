/* Flake models (SPEC section 6, "Registration"): each crystal habit as a
 * union of convex prisms in the flake frame, inside the unit sphere with a
 * 5 % margin so the texel box [-1, 1]^3 holds it. Hexagons have a corner on
 * +x, so the mirrors x -> -x, y -> -y, z -> -z are symmetries of the
 * single crystals (flake_fold_point relies on it). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "flake_internal.h"

static const double PI = 3.14159265358979323846;
static const double EXTENT = 0.95;   /* outer radius of a crystal, flake radii */

/* Where a crystal goes: p_frame = scale * R p_local + offset. */
typedef struct placement {
    double r[3][3];
    double scale;
    double offset[3];
} placement;

static snow_status grow(flake_geom *g)
{
    if (g->count < g->capacity) return SNOW_OK;
    int cap = g->capacity ? 2 * g->capacity : 64;
    flake_piece *p = realloc(g->pieces, (size_t)cap * sizeof *p);
    SNOW_RETURN_IF(p == NULL, SNOW_ERR_NOMEM, "flake: out of memory for %d model pieces", cap);
    g->pieces = p;
    g->capacity = cap;
    return SNOW_OK;
}

static void apply(const placement *pl, const double v[3], double out[3])
{
    for (int a = 0; a < 3; ++a)
        out[a] = pl->scale * (pl->r[a][0] * v[0] + pl->r[a][1] * v[1] + pl->r[a][2] * v[2]) + pl->offset[a];
}

/* Adds the prism of a convex counter-clockwise polygon (k corners, local xy)
 * extruded over z0..z1 (local), placed by `pl`. */
static snow_status add_prism(flake_geom *g, const double (*poly)[2], int k, double z0, double z1,
                             const placement *pl)
{
    SNOW_FORWARD(grow(g));
    flake_piece *p = &g->pieces[g->count++];
    memset(p, 0, sizeof *p);
    double ln[FLAKE_PLANES_MAX][3], lc[FLAKE_PLANES_MAX];
    for (int e = 0; e < k; ++e) {
        const double *a = poly[e], *b = poly[(e + 1) % k];
        double dx = b[0] - a[0], dy = b[1] - a[1], len = sqrt(dx * dx + dy * dy);
        ln[e][0] = dy / len, ln[e][1] = -dx / len, ln[e][2] = 0.0;
        lc[e] = ln[e][0] * a[0] + ln[e][1] * a[1];
    }
    ln[k][0] = ln[k][1] = 0.0, ln[k][2] = 1.0, lc[k] = z1;
    ln[k + 1][0] = ln[k + 1][1] = 0.0, ln[k + 1][2] = -1.0, lc[k + 1] = -z0;
    p->planes = k + 2;
    for (int i = 0; i < p->planes; ++i) {
        /* n_w = R n, c_w = s c + n_w . offset (R is a rotation). */
        for (int a = 0; a < 3; ++a)
            p->n[i][a] = pl->r[a][0] * ln[i][0] + pl->r[a][1] * ln[i][1] + pl->r[a][2] * ln[i][2];
        p->c[i] = pl->scale * lc[i] + p->n[i][0] * pl->offset[0] + p->n[i][1] * pl->offset[1] +
                  p->n[i][2] * pl->offset[2];
    }
    for (int a = 0; a < 3; ++a) p->lo[a] = INFINITY, p->hi[a] = -INFINITY;
    for (int e = 0; e < k; ++e)
        for (int s = 0; s < 2; ++s) {
            double v[3] = {poly[e][0], poly[e][1], s ? z1 : z0}, w[3];
            apply(pl, v, w);
            for (int a = 0; a < 3; ++a) {
                if (w[a] < p->lo[a]) p->lo[a] = w[a];
                if (w[a] > p->hi[a]) p->hi[a] = w[a];
            }
        }
    return SNOW_OK;
}

/* A placement `pl` rotated further about the local z axis by `angle`. */
static placement spun(const placement *pl, double angle)
{
    placement out = *pl;
    double c = cos(angle), s = sin(angle);
    for (int a = 0; a < 3; ++a) {
        out.r[a][0] = pl->r[a][0] * c + pl->r[a][1] * s;
        out.r[a][1] = -pl->r[a][0] * s + pl->r[a][1] * c;
    }
    return out;
}

static snow_status add_hexagon(flake_geom *g, double radius, double z0, double z1, const placement *pl)
{
    double poly[6][2];
    for (int i = 0; i < 6; ++i) {
        poly[i][0] = radius * cos(i * PI / 3.0);
        poly[i][1] = radius * sin(i * PI / 3.0);
    }
    return add_prism(g, (const double (*)[2])poly, 6, z0, z1, pl);
}

/* A bar of half-width w from local point (x0, y0) along angle `dir`, length len. */
static snow_status add_bar(flake_geom *g, double x0, double y0, double dir, double len, double w, double z0,
                           double z1, const placement *pl)
{
    double ux = cos(dir), uy = sin(dir), vx = -uy, vy = ux;
    double poly[4][2] = {{x0 - w * vx, y0 - w * vy},
                         {x0 + len * ux - w * vx, y0 + len * uy - w * vy},
                         {x0 + len * ux + w * vx, y0 + len * uy + w * vy},
                         {x0 + w * vx, y0 + w * vy}};
    return add_prism(g, (const double (*)[2])poly, 4, z0, z1, pl);
}

static snow_status build_plate(flake_geom *g, const snow_flake_model_def *d, const placement *pl)
{
    return add_hexagon(g, EXTENT, -0.5 * d->thickness, 0.5 * d->thickness, pl);
}

static snow_status build_sector(flake_geom *g, const snow_flake_model_def *d, const placement *pl)
{
    double z0 = -0.5 * d->thickness, z1 = 0.5 * d->thickness;
    SNOW_FORWARD(add_hexagon(g, 0.22, z0, z1, pl));
    /* Paddles widen outward; corners stay inside EXTENT. */
    const double r0 = 0.12, r1 = 0.9, w0 = d->arm_width, w1 = 0.28;
    for (int a = 0; a < 6; ++a) {
        placement arm = spun(pl, a * PI / 3.0);
        double poly[4][2] = {{r0, -w0}, {r1, -w1}, {r1, w1}, {r0, w0}};
        SNOW_FORWARD(add_prism(g, (const double (*)[2])poly, 4, z0, z1, &arm));
    }
    return SNOW_OK;
}

static snow_status build_dendrite(flake_geom *g, const snow_flake_model_def *d, const placement *pl)
{
    double z0 = -0.5 * d->thickness, z1 = 0.5 * d->thickness, w = d->arm_width;
    SNOW_FORWARD(add_hexagon(g, 0.12, z0, z1, pl));
    for (int a = 0; a < 6; ++a) {
        placement arm = spun(pl, a * PI / 3.0);
        SNOW_FORWARD(add_bar(g, 0.0, 0.0, 0.0, EXTENT - w, w, z0, z1, &arm));
        if (d->branch <= 0.0) continue;
        /* Fern-like side branches along the hexagonal axes at +-60 degrees,
         * longest near the core; both sides alike keeps the mirror symmetry. */
        for (int j = 0; j < 6; ++j) {
            double s = 0.2 + 0.12 * j;
            double len = d->branch * 0.9 * (EXTENT - s);
            for (int it = 0; it < 60; ++it) {
                double tx = s + 0.5 * len, ty = 0.8660254037844386 * len;
                if (sqrt(tx * tx + ty * ty) + w <= EXTENT) break;
                len *= 0.95;
            }
            if (len < 2.0 * w) continue;
            SNOW_FORWARD(add_bar(g, s, 0.0, PI / 3.0, len, 0.75 * w, z0, z1, &arm));
            SNOW_FORWARD(add_bar(g, s, 0.0, -PI / 3.0, len, 0.75 * w, z0, z1, &arm));
        }
    }
    return SNOW_OK;
}

static snow_status build_column(flake_geom *g, const snow_flake_model_def *d, const placement *pl)
{
    return add_hexagon(g, d->column_radius * EXTENT, -EXTENT, EXTENT, pl);
}

/* A uniformly random rotation from three uniforms (Shoemake 1992). */
static void random_rotation(const double u[3], double r[3][3])
{
    double a = sqrt(1.0 - u[0]), b = sqrt(u[0]);
    double w = a * sin(2.0 * PI * u[1]), x = a * cos(2.0 * PI * u[1]);
    double y = b * sin(2.0 * PI * u[2]), z = b * cos(2.0 * PI * u[2]);
    r[0][0] = 1 - 2 * (y * y + z * z), r[0][1] = 2 * (x * y - w * z), r[0][2] = 2 * (x * z + w * y);
    r[1][0] = 2 * (x * y + w * z), r[1][1] = 1 - 2 * (x * x + z * z), r[1][2] = 2 * (y * z - w * x);
    r[2][0] = 2 * (x * z - w * y), r[2][1] = 2 * (y * z + w * x), r[2][2] = 1 - 2 * (x * x + y * y);
}

/* Crystals of radius 0.4..0.55 at random places and orientations whose
 * outer radius stays inside EXTENT; dendrites and sector plates alternate. */
static snow_status build_aggregate(flake_geom *g, const snow_flake_model_def *d)
{
    for (int i = 0; i < d->crystals; ++i) {
        double u[2], v[2], q[2];
        snow_rng_uniform2(d->seed, FLAKE_TAG_MODEL | (uint64_t)i, 0, u);
        snow_rng_uniform2(d->seed, FLAKE_TAG_MODEL | (uint64_t)i, 1, v);
        snow_rng_uniform2(d->seed, FLAKE_TAG_MODEL | (uint64_t)i, 2, q);
        placement pl;
        double rot[3] = {u[0], u[1], v[0]};
        random_rotation(rot, pl.r);
        pl.scale = 0.4 + 0.15 * v[1];
        /* Centre: a random direction, at a distance that keeps the crystal inside. */
        double cz = 2.0 * q[0] - 1.0, phi = 2.0 * PI * q[1], sz = sqrt(1.0 - cz * cz);
        double reach = (EXTENT - pl.scale * EXTENT) * (i == 0 ? 0.0 : 0.5 + 0.5 * u[1]);
        pl.offset[0] = reach * sz * cos(phi), pl.offset[1] = reach * sz * sin(phi), pl.offset[2] = reach * cz;
        snow_flake_model_def sub = *d;
        sub.branch = 0.6 * d->branch;
        SNOW_FORWARD(i % 2 == 0 ? build_dendrite(g, &sub, &pl) : build_sector(g, &sub, &pl));
    }
    return SNOW_OK;
}

snow_status flake_geom_build(const snow_flake_model_def *def, flake_geom *g)
{
    memset(g, 0, sizeof *g);
    placement id;
    memset(&id, 0, sizeof id);
    id.r[0][0] = id.r[1][1] = id.r[2][2] = 1.0;
    id.scale = 1.0;
    snow_status rc = SNOW_OK;
    g->symmetric = def->type != SNOW_FLAKE_TYPE_AGGREGATE;
    switch (def->type) {
    case SNOW_FLAKE_TYPE_PLATE: rc = build_plate(g, def, &id); break;
    case SNOW_FLAKE_TYPE_SECTOR: rc = build_sector(g, def, &id); break;
    case SNOW_FLAKE_TYPE_DENDRITE: rc = build_dendrite(g, def, &id); break;
    case SNOW_FLAKE_TYPE_COLUMN: rc = build_column(g, def, &id); break;
    default: rc = build_aggregate(g, def); break;
    }
    if (rc != SNOW_OK) flake_geom_free(g);
    return rc;
}

void flake_geom_free(flake_geom *g)
{
    free(g->pieces);
    memset(g, 0, sizeof *g);
}

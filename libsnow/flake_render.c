/* Many flakes through a pinhole camera (SPEC section 6, "Rendering" and
 * "Many flakes"). Per frame: each instance gets its rotation, radius and
 * flake-frame light direction; its bounding sphere (grown by its motion
 * over the shutter) is projected and binned into 16x16-pixel tiles, each
 * tile's list sorted by the sphere's near distance - a screen-space grid
 * over the flakes' bounding spheres, exact for primary rays. Per pixel
 * sample the tile's flakes are composited front to back: a flake under
 * `impostor_pixels` as a square splat of its impostor's opacity area, a
 * larger one by marching its texel in its own frame, each stopping at the
 * background depth; the pixel stops when its transmittance drops below
 * 1e-3. Overlapping flakes are composited one after the other in
 * near-distance order, not interleaved. Every pixel is a pure function of
 * the inputs, so any thread count gives the same image. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "flake_internal.h"

static const double PI = 3.14159265358979323846;
static const double DEG = 3.14159265358979323846 / 180.0;

enum { TILE = 16 };

typedef struct view {
    double origin[3], forward[3], right[3], up[3];
    double tan_half, aspect, focal;   /* focal: pixels per unit tangent, vertically */
    int width, height;
} view;

typedef struct instance {
    double c[3], v[3];     /* centre at mid-shutter, m; velocity, m/s */
    double r[3][3];        /* flake frame -> scene */
    double radius;         /* m */
    double sphere;         /* bounding radius of the material, m */
    double light[3];       /* toward the sun, flake frame */
    double near;           /* distance from the camera to the grown sphere, m */
    int x0, x1, y0, y1;    /* pixel box, inclusive */
    int impostor;
    double imp_side, imp_alpha, imp_shade; /* splat: side (px), opacity, mean shade */
    double imp_cx, imp_cy;                 /* splat centre (pixels) at mid-shutter */
    int imp_moving;                        /* 1: the centre moves during the shutter */
    double ambient;        /* mean two-sided albedo of its material */
    double sun_light;      /* part of the direct sun that reaches it (scene shadows) */
    const snow_flake_texel *tex;
} instance;

typedef struct entry {
    double near;
    int64_t id;
} entry;

static int entry_cmp(const void *a, const void *b)
{
    const entry *x = a, *y = b;
    if (x->near < y->near) return -1;
    if (x->near > y->near) return 1;
    return x->id < y->id ? -1 : x->id > y->id;
}

static void normalize(double v[3])
{
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int k = 0; k < 3; ++k) v[k] /= l;
}

static void cross(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* The camera of snow_render (render_camera.c): vertical fov, +z up, north
 * up when looking straight down; pixel (px + sx, py + sy), row 0 on top. */
static snow_status view_setup(const snow_render_camera *cam, view *v)
{
    SNOW_RETURN_IF(cam == NULL, SNOW_ERR_ARGUMENT, "flake: camera is NULL");
    SNOW_RETURN_IF(cam->width < 1 || cam->width > SNOW_RENDER_SIZE_MAX, SNOW_ERR_ARGUMENT,
                   "flake: camera width = %d pixels is outside the allowed range 1..%d", cam->width,
                   SNOW_RENDER_SIZE_MAX);
    SNOW_RETURN_IF(cam->height < 1 || cam->height > SNOW_RENDER_SIZE_MAX, SNOW_ERR_ARGUMENT,
                   "flake: camera height = %d pixels is outside the allowed range 1..%d", cam->height,
                   SNOW_RENDER_SIZE_MAX);
    SNOW_RETURN_IF(!(cam->fov >= 1.0 && cam->fov <= 170.0), SNOW_ERR_ARGUMENT,
                   "flake: camera fov = %g degrees is outside the allowed range 1..170", cam->fov);
    for (int k = 0; k < 3; ++k) {
        SNOW_RETURN_IF(!snow_is_finite(cam->position[k]) || !snow_is_finite(cam->look_at[k]), SNOW_ERR_ARGUMENT,
                       "flake: camera position[%d] or look_at[%d] is not finite", k, k);
        v->origin[k] = cam->position[k];
        v->forward[k] = cam->look_at[k] - cam->position[k];
    }
    double dist = sqrt(dot(v->forward, v->forward));
    SNOW_RETURN_IF(!(dist > 0.0), SNOW_ERR_ARGUMENT, "flake: camera look_at must differ from its position");
    normalize(v->forward);
    double world_up[3] = {0.0, 0.0, 1.0};
    if (fabs(v->forward[2]) > 1.0 - 1e-12) world_up[1] = 1.0, world_up[2] = 0.0;
    cross(v->forward, world_up, v->right);
    normalize(v->right);
    cross(v->right, v->forward, v->up);
    v->tan_half = tan(0.5 * cam->fov * DEG);
    v->width = cam->width;
    v->height = cam->height;
    v->aspect = (double)cam->width / cam->height;
    v->focal = 0.5 * cam->height / v->tan_half;
    return SNOW_OK;
}

static void view_ray(const view *v, double fx, double fy, double dir[3])
{
    double x = (2.0 * fx / v->width - 1.0) * v->tan_half * v->aspect;
    double y = (1.0 - 2.0 * fy / v->height) * v->tan_half;
    for (int k = 0; k < 3; ++k) dir[k] = v->forward[k] + x * v->right[k] + y * v->up[k];
    normalize(dir);
}

/* Range of tangents (p.axis / p.forward) covered by a sphere; 0 if none. */
static int tangent_range(double x, double z, double rs, double *lo, double *hi)
{
    double l = sqrt(x * x + z * z);
    if (l <= rs) {
        *lo = -INFINITY, *hi = INFINITY;
        return 1;
    }
    double th = atan2(x, z), be = asin(rs / l);
    double a = th - be, b = th + be;
    if (a >= 0.5 * PI || b <= -0.5 * PI) return 0;
    *lo = a <= -0.5 * PI ? -INFINITY : tan(a);
    *hi = b >= 0.5 * PI ? INFINITY : tan(b);
    return 1;
}

static void quat_matrix(double w, double x, double y, double z, double r[3][3])
{
    r[0][0] = 1 - 2 * (y * y + z * z), r[0][1] = 2 * (x * y - w * z), r[0][2] = 2 * (x * z + w * y);
    r[1][0] = 2 * (x * y + w * z), r[1][1] = 1 - 2 * (x * x + z * z), r[1][2] = 2 * (y * z - w * x);
    r[2][0] = 2 * (x * z - w * y), r[2][1] = 2 * (y * z + w * x), r[2][2] = 1 - 2 * (x * x + y * y);
}

static void matmul(double a[3][3], double b[3][3], double o[3][3])
{
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) o[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
}

/* A falling crystal from the seed: spun about its axis, its plane tilted
 * up to tilt_max from horizontal about a random horizontal axis; a
 * column lies with its axis horizontal first. */
static void seeded_rotation(const snow_flake_render_def *d, int64_t id, int type, double r[3][3])
{
    double u[2], w[2];
    snow_rng_uniform2(d->seed, FLAKE_TAG_INSTANCE | (uint64_t)id, 0, u);
    snow_rng_uniform2(d->seed, FLAKE_TAG_INSTANCE | (uint64_t)id, 1, w);
    double spin = 2.0 * PI * u[0], tilt = d->tilt_max * DEG * u[1], az = 2.0 * PI * w[0];
    double s = sin(0.5 * spin), c = cos(0.5 * spin), st = sin(0.5 * tilt), ct = cos(0.5 * tilt);
    double rz[3][3], rt[3][3], m[3][3];
    quat_matrix(c, 0.0, 0.0, s, rz);
    quat_matrix(ct, st * cos(az), st * sin(az), 0.0, rt);
    matmul(rt, rz, m);
    if (type == SNOW_FLAKE_TYPE_COLUMN) {
        double rx[3][3];
        quat_matrix(sqrt(0.5), sqrt(0.5), 0.0, 0.0, rx);
        matmul(m, rx, r);
    } else {
        memcpy(r, m, sizeof m);
    }
}

static double seeded_radius(const snow_flake_render_def *d, int64_t id)
{
    double u[2];
    snow_rng_uniform2(d->seed, FLAKE_TAG_INSTANCE | (uint64_t)id, 2, u);
    return d->radius * (1.0 + d->radius_spread * (2.0 * u[0] - 1.0));
}

/* Makes `in` (at p from the camera, depth z along the view, distance
 * dist) a splat of its impostor's opacity area seen along the centre ray,
 * and its pixel box the tight box of the splat square at the ends and the
 * middle of the shutter. Returns 0 if it crosses the camera plane during
 * the shutter: too close for an impostor anyway, and not drawn. */
static int impostor_splat(const snow_flake_render_def *d, const view *v, const double p[3], double z, double dist,
                          instance *in, double *fx0, double *fx1, double *fy0, double *fy1)
{
    double wf[3], dir[3] = {p[0] / dist, p[1] / dist, p[2] / dist};
    for (int k = 0; k < 3; ++k) wf[k] = in->r[0][k] * dir[0] + in->r[1][k] * dir[1] + in->r[2][k] * dir[2];
    int vi[4], li[4];
    double vw[4], lw[4], area = 0.0, sh = 0.0;
    flake_dir_weights(wf, vi, vw);
    flake_dir_weights(in->light, li, lw);
    for (int i = 0; i < 4; ++i) {
        area += vw[i] * in->tex->imp_area[vi[i]];
        for (int j = 0; j < 4; ++j)
            sh += vw[i] * lw[j] * in->tex->imp_shade[(size_t)vi[i] * SNOW_FLAKE_DIRECTIONS + li[j]];
    }
    double px_per_m = v->focal / z;
    double apx = area * in->radius * in->radius * px_per_m * px_per_m;
    in->impostor = 1;
    in->imp_side = apx > 1.0 ? sqrt(apx) : 1.0;
    in->imp_alpha = apx / (in->imp_side * in->imp_side);
    in->imp_shade = sh;
    double hs = 0.5 * in->imp_side, half = 0.5 * d->shutter, half_w = v->tan_half * v->aspect;
    in->imp_moving = half > 0.0 && dot(in->v, in->v) > 0.0;
    *fx0 = *fy0 = INFINITY, *fx1 = *fy1 = -INFINITY;
    for (int e = -1; e <= 1; ++e) {
        double q[3];
        for (int k = 0; k < 3; ++k) q[k] = p[k] + e * half * in->v[k];
        double qz = dot(q, v->forward);
        if (!(qz > 0.0)) return 0;
        double cx = (dot(q, v->right) / qz / half_w + 1.0) * 0.5 * v->width;
        double cy = (1.0 - dot(q, v->up) / qz / v->tan_half) * 0.5 * v->height;
        if (e == 0) in->imp_cx = cx, in->imp_cy = cy;
        if (cx - hs - 0.5 < *fx0) *fx0 = cx - hs - 0.5;
        if (cx + hs + 0.5 > *fx1) *fx1 = cx + hs + 0.5;
        if (cy - hs - 0.5 < *fy0) *fy0 = cy - hs - 0.5;
        if (cy + hs + 0.5 > *fy1) *fy1 = cy + hs + 0.5;
    }
    return 1;
}

/* Sets up instance `id`; returns a status code (no message: may run in a
 * parallel region) and *visible. */
static snow_status setup_instance(const snow_flake_render_def *d, const snow_flake_scene *s, const view *v,
                                  const double sun[3], int64_t id, instance *in, int *visible)
{
    *visible = 0;
    int type = s->type ? s->type[id] : d->type;
    if (type < 0 || type >= SNOW_FLAKE_TYPE_COUNT || d->texels[type] == NULL) return SNOW_ERR_ARGUMENT;
    in->tex = d->texels[type];
    for (int k = 0; k < 3; ++k) {
        in->c[k] = s->position[3 * id + k];
        in->v[k] = s->velocity ? s->velocity[3 * id + k] : 0.0;
        if (!snow_is_finite(in->c[k]) || !snow_is_finite(in->v[k])) return SNOW_ERR_ARGUMENT;
    }
    const int64_t key = s->id ? s->id[id] : id;
    if (key < 0) return SNOW_ERR_ARGUMENT;
    in->radius = s->radius ? s->radius[id] : seeded_radius(d, key);
    if (!snow_is_finite(in->radius) || !(in->radius > 0.0)) return SNOW_ERR_ARGUMENT;
    in->sun_light = s->sun_light ? s->sun_light[id] : 1.0;
    if (!(in->sun_light >= 0.0 && in->sun_light <= 1.0)) return SNOW_ERR_ARGUMENT;
    if (s->rotation) {
        const float *q = &s->rotation[4 * id];
        double l = sqrt((double)q[0] * q[0] + (double)q[1] * q[1] + (double)q[2] * q[2] + (double)q[3] * q[3]);
        if (!snow_is_finite(l) || !(l > 1e-12)) return SNOW_ERR_ARGUMENT;
        quat_matrix(q[0] / l, q[1] / l, q[2] / l, q[3] / l, in->r);
    } else {
        seeded_rotation(d, key, type, in->r);
    }
    for (int k = 0; k < 3; ++k)
        in->light[k] = in->r[0][k] * sun[0] + in->r[1][k] * sun[1] + in->r[2][k] * sun[2];
    in->ambient = 0.5 * (in->tex->reflectance + in->tex->transmittance);
    in->sphere = in->radius * in->tex->bound;
    double grown = in->sphere + 0.5 * d->shutter * sqrt(dot(in->v, in->v));
    double p[3] = {in->c[0] - v->origin[0], in->c[1] - v->origin[1], in->c[2] - v->origin[2]};
    double z = dot(p, v->forward), x = dot(p, v->right), y = dot(p, v->up);
    if (z + grown <= 0.0) return SNOW_OK;
    double xl, xh, yl, yh;
    if (!tangent_range(x, z, grown, &xl, &xh) || !tangent_range(y, z, grown, &yl, &yh)) return SNOW_OK;
    double half_w = v->tan_half * v->aspect;
    double fx0 = (xl / half_w + 1.0) * 0.5 * v->width, fx1 = (xh / half_w + 1.0) * 0.5 * v->width;
    double fy0 = (1.0 - yh / v->tan_half) * 0.5 * v->height, fy1 = (1.0 - yl / v->tan_half) * 0.5 * v->height;
    double dist = sqrt(dot(p, p));
    in->near = dist - grown > 0.0 ? dist - grown : 0.0;
    in->impostor = 0;
    double rpx = z > grown ? in->radius * v->focal / z : INFINITY;
    if (rpx < d->impostor_pixels && !impostor_splat(d, v, p, z, dist, in, &fx0, &fx1, &fy0, &fy1)) return SNOW_OK;
    if (!(fx1 >= 0.0) || !(fy1 >= 0.0) || !(fx0 < v->width) || !(fy0 < v->height)) return SNOW_OK;
    in->x0 = fx0 < 0.0 ? 0 : (int)fx0;
    in->x1 = fx1 >= v->width ? v->width - 1 : (int)fx1;
    in->y0 = fy0 < 0.0 ? 0 : (int)fy0;
    in->y1 = fy1 >= v->height ? v->height - 1 : (int)fy1;
    *visible = 1;
    return SNOW_OK;
}

/* Composites instance `in` into one pixel sample; returns 1 when the
 * sample became opaque. */
static int draw_instance(const snow_flake_render_def *d, const view *v, const instance *in, const double o[3],
                         const double dir[3], double fx, double fy, double tau, double offset, double depth,
                         double *T, double col[3])
{
    double c[3] = {in->c[0] + tau * in->v[0], in->c[1] + tau * in->v[1], in->c[2] + tau * in->v[2]};
    double oc[3] = {o[0] - c[0], o[1] - c[1], o[2] - c[2]};
    double sun_w = 0.0, amb_w = 0.0;
    if (in->impostor) {
        double cx = in->imp_cx, cy = in->imp_cy;
        if (in->imp_moving) {
            double z = -dot(oc, v->forward);
            if (!(z > 0.0)) return 0;
            cx = (-dot(oc, v->right) / z / (v->tan_half * v->aspect) + 1.0) * 0.5 * v->width;
            cy = (1.0 - (-dot(oc, v->up) / z) / v->tan_half) * 0.5 * v->height;
        }
        double hs = 0.5 * in->imp_side, a = in->imp_alpha;
        if (d->spp == 1) {
            /* One sample: the square's overlap with the pixel, so the
             * splat keeps the impostor's opacity area exactly. */
            double ox = fmin(fx + 0.5, cx + hs) - fmax(fx - 0.5, cx - hs);
            double oy = fmin(fy + 0.5, cy + hs) - fmax(fy - 0.5, cy - hs);
            if (!(ox > 0.0 && oy > 0.0)) return 0;
            a *= ox * oy;
        } else if (!(fx >= cx - hs && fx < cx + hs && fy >= cy - hs && fy < cy + hs)) {
            return 0;
        }
        if (sqrt(dot(oc, oc)) > depth) return 0;
        sun_w = *T * a * in->imp_shade;
        amb_w = *T * a;
        *T *= 1.0 - a;
    } else {
        double b = dot(oc, dir), cc = dot(oc, oc) - in->sphere * in->sphere, disc = b * b - cc;
        if (disc < 0.0) return 0;
        double sq = sqrt(disc);
        if (-b + sq <= 0.0 || -b - sq > depth) return 0;
        double of[3], df[3];
        for (int k = 0; k < 3; ++k) {
            of[k] = (in->r[0][k] * oc[0] + in->r[1][k] * oc[1] + in->r[2][k] * oc[2]) / in->radius;
            df[k] = in->r[0][k] * dir[0] + in->r[1][k] * dir[1] + in->r[2][k] * dir[2];
        }
        double s0, s1;
        if (!flake_clip_box(of, df, &s0, &s1)) return 0;
        if (s0 < 0.0) s0 = 0.0;
        double smax = depth / in->radius;
        if (s1 > smax) s1 = smax;
        if (!(s0 < s1)) return 0;
        flake_ray fr;
        flake_ray_init(&fr, in->tex, df, in->light);
        flake_march(&fr, of, s0, s1, d->step * in->tex->h, offset, T, &sun_w, &amb_w);
    }
    for (int k = 0; k < 3; ++k)
        col[k] += d->exposure * (d->sun_color[k] * sun_w * in->sun_light + d->sky_color[k] * in->ambient * amb_w);
    return *T < FLAKE_MIN_TRANSMITTANCE;
}

static snow_status check_inputs(const snow_flake_render_def *def, const snow_flake_scene *scene, const void *rgb)
{
    SNOW_FORWARD(flake_check_render_def(def));
    SNOW_RETURN_IF(scene == NULL, SNOW_ERR_ARGUMENT, "flake: flake scene is NULL");
    SNOW_RETURN_IF(scene->count < 0 || scene->count > ((int64_t)1 << 40), SNOW_ERR_ARGUMENT,
                   "flake: scene count = %lld is outside the allowed range 0..2^40", (long long)scene->count);
    SNOW_RETURN_IF(scene->count > 0 && scene->position == NULL, SNOW_ERR_ARGUMENT,
                   "flake: scene position is NULL with %lld flakes", (long long)scene->count);
    SNOW_RETURN_IF(rgb == NULL, SNOW_ERR_ARGUMENT, "flake: image is NULL");
    for (int t = 0; t < SNOW_FLAKE_TYPE_COUNT; ++t)
        if (def->texels[t] != NULL)
            SNOW_RETURN_IF(def->texels[t]->type != t, SNOW_ERR_ARGUMENT,
                           "flake: texels[%d] holds a %s texel; it must be a %s one", t,
                           snow_flake_type_name(def->texels[t]->type), snow_flake_type_name(t));
    return SNOW_OK;
}

/* Names what is wrong with flake `id` (called after the parallel setup). */
static snow_status report_instance(const snow_flake_render_def *d, const snow_flake_scene *s, int64_t id)
{
    int type = s->type ? s->type[id] : d->type;
    SNOW_RETURN_IF(type < 0 || type >= SNOW_FLAKE_TYPE_COUNT, SNOW_ERR_ARGUMENT,
                   "flake: flake %lld has type %d, outside the allowed range 0..%d", (long long)id, type,
                   SNOW_FLAKE_TYPE_COUNT - 1);
    SNOW_RETURN_IF(d->texels[type] == NULL, SNOW_ERR_ARGUMENT,
                   "flake: flake %lld is a %s but the def has no texel for that type (texels[%d] is NULL)",
                   (long long)id, snow_flake_type_name(type), type);
    return snow_fail(SNOW_ERR_ARGUMENT,
                     "flake: flake %lld has a non-finite position or velocity, a radius that is not > 0, "
                     "a zero rotation quaternion, a negative id or a sun_light outside 0..1",
                     (long long)id);
}

/* One frame from set-up to the last tile; frame_free releases it all. */
typedef struct frame {
    const snow_flake_render_def *def;
    const snow_flake_scene *scene;
    view v;
    int threads;
    double sun[3];         /* toward the sun, scene frame */
    int64_t n;             /* flakes */
    instance *inst;        /* [n] */
    uint8_t *vis;          /* [n] 1: in front of the camera and inside the picture */
    int tx, ty;            /* tiles across and down */
    int64_t ntiles;
    int64_t *start;        /* [ntiles + 1]: tile t's entries are list[start[t] .. start[t + 1]) */
    entry *list;           /* the tiles' flakes, each tile's sorted by near distance */
    int64_t visible, impostors;
} frame;

static void frame_free(frame *f)
{
    free(f->inst);
    free(f->vis);
    free(f->start);
    free(f->list);
}

/* Checks the inputs and sets up the view and the sun; allocates nothing. */
static snow_status frame_begin(frame *f, const snow_flake_render_def *def, const snow_flake_scene *scene,
                               const snow_render_camera *camera, const float *rgb)
{
    SNOW_FORWARD(check_inputs(def, scene, rgb));
    SNOW_FORWARD(view_setup(camera, &f->v));
    f->def = def;
    f->scene = scene;
    f->threads = def->threads > 0 ? def->threads : omp_get_max_threads();
    f->sun[0] = sin(def->sun_azimuth * DEG) * cos(def->sun_elevation * DEG);
    f->sun[1] = cos(def->sun_azimuth * DEG) * cos(def->sun_elevation * DEG);
    f->sun[2] = sin(def->sun_elevation * DEG);
    f->n = scene->count;
    return SNOW_OK;
}

/* Every flake's instance, in parallel; the first bad flake is named. */
static snow_status setup_instances(frame *f)
{
    const int64_t n = f->n;
    f->inst = malloc((size_t)(n > 0 ? n : 1) * sizeof *f->inst);
    f->vis = malloc((size_t)(n > 0 ? n : 1));
    SNOW_RETURN_IF(f->inst == NULL || f->vis == NULL, SNOW_ERR_NOMEM,
                   "flake: out of memory for %lld flake instances", (long long)n);
    /* The first bad flake by a min reduction: a named critical section
     * would export an unprefixed lock symbol (.gomp_critical_user_NAME). */
    int64_t bad = INT64_MAX;
    const snow_flake_render_def *def = f->def;
    const snow_flake_scene *scene = f->scene;
    const view *v = &f->v;
    const double *sun = f->sun;
    instance *inst = f->inst;
    uint8_t *vis = f->vis;
#pragma omp parallel for schedule(static) num_threads(f->threads) reduction(min : bad)
    for (int64_t i = 0; i < n; ++i) {
        int visible = 0;
        snow_status rc = setup_instance(def, scene, v, sun, i, &inst[i], &visible);
        vis[i] = (uint8_t)visible;
        if (rc != SNOW_OK && i < bad) bad = i;
    }
    return bad != INT64_MAX ? report_instance(def, scene, bad) : SNOW_OK;
}

/* Bins the visible flakes into 16x16-pixel tiles (serial: each list comes
 * out in flake order), then sorts each tile's list by near distance. */
static snow_status bin_tiles(frame *f)
{
    const view *v = &f->v;
    const instance *inst = f->inst;
    const int tx = (v->width + TILE - 1) / TILE, ty = (v->height + TILE - 1) / TILE;
    const int64_t ntiles = (int64_t)tx * ty;
    f->tx = tx, f->ty = ty, f->ntiles = ntiles;
    int64_t *start = f->start = calloc((size_t)ntiles + 1, sizeof *start);
    SNOW_RETURN_IF(start == NULL, SNOW_ERR_NOMEM, "flake: out of memory for %lld tiles", (long long)ntiles);
    for (int64_t i = 0; i < f->n; ++i) {
        if (!f->vis[i]) continue;
        ++f->visible;
        f->impostors += inst[i].impostor;
        for (int y = inst[i].y0 / TILE; y <= inst[i].y1 / TILE; ++y)
            for (int x = inst[i].x0 / TILE; x <= inst[i].x1 / TILE; ++x) ++start[(int64_t)y * tx + x + 1];
    }
    for (int64_t t = 0; t < ntiles; ++t) start[t + 1] += start[t];
    entry *list = f->list = malloc((size_t)(start[ntiles] > 0 ? start[ntiles] : 1) * sizeof *list);
    int64_t *fill = malloc((size_t)ntiles * sizeof *fill);
    if (list == NULL || fill == NULL) {
        free(fill);
        return snow_fail(SNOW_ERR_NOMEM, "flake: out of memory for the tile lists");
    }
    memcpy(fill, start, (size_t)ntiles * sizeof *fill);
    for (int64_t i = 0; i < f->n; ++i) {
        if (!f->vis[i]) continue;
        for (int y = inst[i].y0 / TILE; y <= inst[i].y1 / TILE; ++y)
            for (int x = inst[i].x0 / TILE; x <= inst[i].x1 / TILE; ++x) {
                entry *e = &list[fill[(int64_t)y * tx + x]++];
                e->near = inst[i].near;
                e->id = i;
            }
    }
    free(fill);
#pragma omp parallel for schedule(dynamic, 4) num_threads(f->threads)
    for (int64_t t = 0; t < ntiles; ++t)
        qsort(list + start[t], (size_t)(start[t + 1] - start[t]), sizeof *list, entry_cmp);
    return SNOW_OK;
}

/* Pixel (px, py) over its `spp` samples: the tile's flakes `el[0..ne)`
 * composited front to back over the background `rgb`, stopping at the
 * background depth dz. */
static void draw_pixel(const frame *f, const entry *el, int64_t ne, int px, int py, double dz, float *rgb)
{
    const snow_flake_render_def *def = f->def;
    const view *v = &f->v;
    const size_t pix = (size_t)py * v->width + px;
    double sum[3] = {0.0, 0.0, 0.0}, tsum = 0.0;
    for (int s = 0; s < def->spp; ++s) {
        double fx = px + 0.5, fy = py + 0.5, tau = 0.0, offset = 0.5;
        if (def->spp > 1 || def->shutter > 0.0) {
            double u[2], w[2];
            snow_rng_uniform2(def->seed, FLAKE_TAG_PIXEL | (uint64_t)pix, 2 * (uint64_t)s, u);
            snow_rng_uniform2(def->seed, FLAKE_TAG_PIXEL | (uint64_t)pix, 2 * (uint64_t)s + 1, w);
            if (def->spp > 1) fx = px + u[0], fy = py + u[1], offset = w[1];
            tau = def->shutter * (w[0] - 0.5);
        }
        double dir[3], T = 1.0, col3[3] = {0.0, 0.0, 0.0};
        view_ray(v, fx, fy, dir);
        for (int64_t e = 0; e < ne; ++e) {
            if (el[e].near > dz) break;
            const instance *in = &f->inst[el[e].id];
            if (px < in->x0 || px > in->x1 || py < in->y0 || py > in->y1) continue;
            if (draw_instance(def, v, in, v->origin, dir, fx, fy, tau, offset, dz, &T, col3)) break;
        }
        for (int k = 0; k < 3; ++k) sum[k] += col3[k];
        tsum += T;
    }
    const double inv = 1.0 / def->spp;
    for (int k = 0; k < 3; ++k) rgb[3 * pix + k] = (float)(sum[k] * inv + tsum * inv * rgb[3 * pix + k]);
}

static void draw_tile(const frame *f, int row, int col, float *rgb, const float *depth)
{
    const int64_t t = (int64_t)row * f->tx + col;
    const entry *el = f->list + f->start[t];
    const int64_t ne = f->start[t + 1] - f->start[t];
    if (ne == 0) return;
    for (int py = row * TILE; py < (row + 1) * TILE && py < f->v.height; ++py)
        for (int px = col * TILE; px < (col + 1) * TILE && px < f->v.width; ++px) {
            double dz = depth ? depth[(size_t)py * f->v.width + px] : INFINITY;
            if (dz > 0.0) draw_pixel(f, el, ne, px, py, dz, rgb);
        }
}

/* The tiles row by row, each row's in parallel, with a progress report
 * (the caller's chance to stop) after each row. */
static snow_status draw_tiles(const frame *f, float *rgb, const float *depth)
{
    const snow_progress *pr = &f->def->progress;
    for (int row = 0; row < f->ty; ++row) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(f->threads)
        for (int col = 0; col < f->tx; ++col) draw_tile(f, row, col, rgb, depth);
        SNOW_RETURN_IF(pr->fn && pr->fn(pr->user, "flake render", row + 1, f->ty), SNOW_ERR_STATE,
                       "flake: render interrupted");
    }
    return SNOW_OK;
}

static void frame_stats(const frame *f, snow_flake_stats *stats)
{
    stats->visible = f->visible;
    stats->impostors = f->impostors;
    stats->marched = f->visible - f->impostors;
    stats->tile_entries = f->start[f->ntiles];
}

snow_status snow_flake_render(const snow_flake_render_def *def, const snow_flake_scene *scene,
                              const snow_render_camera *camera, float *rgb, const float *depth,
                              snow_flake_stats *stats)
{
    frame f = {0};
    snow_status rc = frame_begin(&f, def, scene, camera, rgb);
    if (rc == SNOW_OK && stats) memset(stats, 0, sizeof *stats);
    if (rc == SNOW_OK) rc = setup_instances(&f);
    if (rc == SNOW_OK) rc = bin_tiles(&f);
    /* The counts of what was binned, whether or not the drawing completes. */
    if (rc == SNOW_OK && stats) frame_stats(&f, stats);
    if (rc == SNOW_OK) rc = draw_tiles(&f, rgb, depth);
    frame_free(&f);
    return rc;
}

static double srgb_to_linear(double c)
{
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

static uint8_t linear_to_srgb(double l)
{
    if (!(l > 0.0)) return 0;
    if (l >= 1.0) return 255;
    double c = l <= 0.0031308 ? 12.92 * l : 1.055 * pow(l, 1.0 / 2.4) - 0.055;
    return (uint8_t)floor(255.0 * c + 0.5);
}

snow_status snow_flake_render_srgb(const snow_flake_render_def *def, const snow_flake_scene *scene,
                                   const snow_render_camera *camera, uint8_t *rgb, const float *depth,
                                   snow_flake_stats *stats)
{
    SNOW_FORWARD(check_inputs(def, scene, rgb));
    view v;
    SNOW_FORWARD(view_setup(camera, &v));
    const size_t np = (size_t)v.width * v.height * 3;
    float *lin = malloc(np * sizeof *lin);
    SNOW_RETURN_IF(lin == NULL, SNOW_ERR_NOMEM, "flake: out of memory for a %dx%d image", v.width, v.height);
    float lut[256];
    for (int i = 0; i < 256; ++i) lut[i] = (float)srgb_to_linear(i / 255.0);
    for (size_t i = 0; i < np; ++i) lin[i] = lut[rgb[i]];
    snow_status rc = snow_flake_render(def, scene, camera, lin, depth, stats);
    if (rc == SNOW_OK)
        for (size_t i = 0; i < np; ++i) rgb[i] = linear_to_srgb(lin[i]);
    free(lin);
    return rc;
}

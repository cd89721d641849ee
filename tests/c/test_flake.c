/* The falling-flake renderer (SPEC section 6): the registration kernel
 * against the exact projected area of a thin hexagonal plate per voxel
 * (closed form) and the face-on / edge-on ratio; D(w) = D(-w) exactly;
 * interpolation that returns the stored values at the nodes; the improved
 * texel within its quantisation error of the full one; the folds of the
 * hexagonal symmetry; coverage of a rendered plate and its impostor
 * against the hexagon's area; depth occlusion; the Nakaya mapping; clear
 * errors; and determinism of texels and frames for 1 vs 2 threads. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "check_suite.h"
#include "flake_internal.h"

static const double PI = 3.14159265358979323846;

static snow_flake_texel *make_texel(int type, int n, int bundle, int threads)
{
    snow_flake_model_def m = snow_flake_model_def_default();
    m.type = type;
    snow_flake_texel_def d = snow_flake_texel_def_default();
    d.resolution = n;
    d.bundle = bundle;
    d.impostor_rays = 24;
    d.threads = threads;
    snow_flake_texel *t = NULL;
    ck_assert_msg(snow_flake_texel_create(&m, &d, &t) == SNOW_OK, "%s", snow_last_error());
    return t;
}

/* ---- Closed form: exact projected area of the plate piece in a voxel. */

/* Clips a convex polygon (k points) to x*a + y*b <= c (Sutherland-Hodgman). */
static int clip_poly(double (*in)[2], int k, double a, double b, double c, double (*out)[2])
{
    int m = 0;
    for (int i = 0; i < k; ++i) {
        const double *p = in[i], *q = in[(i + 1) % k];
        double fp = a * p[0] + b * p[1] - c, fq = a * q[0] + b * q[1] - c;
        if (fp <= 0) out[m][0] = p[0], out[m][1] = p[1], ++m;
        if ((fp < 0) != (fq < 0) && fp != fq) {
            double s = fp / (fp - fq);
            out[m][0] = p[0] + s * (q[0] - p[0]);
            out[m][1] = p[1] + s * (q[1] - p[1]);
            ++m;
        }
    }
    return m;
}

/* Hexagon (circumradius R, corner on +x) inside the square [x0,x1]x[y0,y1]:
 * area and extent along unit in-plane direction e. */
static void hex_piece(double R, double x0, double x1, double y0, double y1, const double e[2], double *area,
                      double *width)
{
    double a[24][2], b[24][2];
    for (int i = 0; i < 6; ++i) a[i][0] = R * cos(i * PI / 3), a[i][1] = R * sin(i * PI / 3);
    int k = 6;
    k = clip_poly(a, k, 1, 0, x1, b);
    k = clip_poly(b, k, -1, 0, -x0, a);
    k = clip_poly(a, k, 0, 1, y1, b);
    k = clip_poly(b, k, 0, -1, -y0, a);
    double s = 0.0, lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < k; ++i) {
        s += a[i][0] * a[(i + 1) % k][1] - a[(i + 1) % k][0] * a[i][1];
        double p = a[i][0] * e[0] + a[i][1] * e[1];
        if (p < lo) lo = p;
        if (p > hi) hi = p;
    }
    *area = k >= 3 ? 0.5 * fabs(s) : 0.0;
    *width = k >= 3 ? hi - lo : 0.0;
}

/* alpha of the closed form: (A_v |n.w| + t W_v |n x w|) / (h^2 (|wx|+|wy|+|wz|)). */
static double closed_alpha(double R, double t, int n, int i, int j, const double w[3])
{
    double h = 2.0 / n, st = sqrt(w[0] * w[0] + w[1] * w[1]);
    double e[2] = {st > 0 ? -w[1] / st : 1.0, st > 0 ? w[0] / st : 0.0};
    double area, width;
    hex_piece(R, -1 + h * i, -1 + h * (i + 1), -1 + h * j, -1 + h * (j + 1), e, &area, &width);
    double a = (area * fabs(w[2]) + t * width * st) / (h * h * (fabs(w[0]) + fabs(w[1]) + fabs(w[2])));
    return a > 1.0 ? 1.0 : a;
}

START_TEST(plate_closed_form)
{
    const int n = 15, b = 48, mid = n / 2;
    snow_flake_model_def m = snow_flake_model_def_default();
    m.type = SNOW_FLAKE_TYPE_PLATE;
    m.thickness = 0.04;   /* < h = 0.133: the plate lies inside the middle layer */
    flake_geom g;
    ck_assert_int_eq(flake_geom_build(&m, &g), SNOW_OK);
    const double R = 0.95, t = m.thickness;
    const double th60 = 60 * PI / 180;
    const double dirs[4][3] = {{0, 0, 1}, {1, 0, 0}, {0.8660254037844386, 0.5, 0},
                               {sin(th60) * cos(0.3), sin(th60) * sin(0.3), cos(th60)}};
    double cross[4] = {0}, cross_ref[4] = {0}, worst = 0.0;
    for (int d = 0; d < 4; ++d)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                double a = flake_bundle_alpha(&g, n, i, j, mid, dirs[d], b);
                double ref = closed_alpha(R, t, n, i, j, dirs[d]);
                double err = fabs(a - ref);
                if (err > worst) worst = err;
                ck_assert_msg(err < 0.05, "dir %d voxel (%d,%d): bundle alpha %g, closed form %g", d, i, j, a, ref);
                double proj = 4.0 / (n * n) * (fabs(dirs[d][0]) + fabs(dirs[d][1]) + fabs(dirs[d][2]));
                cross[d] += a * proj;
                cross_ref[d] += ref * proj;
                /* Layers above and below hold nothing. */
                ck_assert(flake_bundle_alpha(&g, n, i, j, mid + 1, dirs[d], 4) == 0.0);
            }
    /* Face-on the cross-section is the hexagon's area. */
    ck_assert_msg(fabs(cross[0] - 1.5 * sqrt(3.0) * R * R) < 2e-3 * cross[0], "face-on %g vs %g", cross[0],
                  1.5 * sqrt(3.0) * R * R);
    for (int d = 0; d < 4; ++d)
        ck_assert_msg(fabs(cross[d] - cross_ref[d]) < 0.01 * cross_ref[d], "dir %d: cross-section %g vs %g", d,
                      cross[d], cross_ref[d]);
    double ratio = cross[0] / cross[1], ratio_ref = cross_ref[0] / cross_ref[1];
    ck_assert_msg(fabs(ratio / ratio_ref - 1) < 0.01, "face/edge ratio %g vs closed form %g", ratio, ratio_ref);
    /* Summed over voxels, edge-on every voxel's sheet counts: about h / t. */
    ck_assert_msg(fabs(ratio / ((2.0 / n) / t) - 1) < 0.15, "face/edge ratio %g, h/t = %g", ratio, (2.0 / n) / t);
    flake_geom_free(&g);
}
END_TEST

/* The stored texel (nodes, capped log) agrees with the closed form too. */
START_TEST(stored_density_closed_form)
{
    const int n = 15, mid = n / 2;
    snow_flake_model_def m = snow_flake_model_def_default();
    m.type = SNOW_FLAKE_TYPE_PLATE;
    snow_flake_texel_def d = snow_flake_texel_def_default();
    d.resolution = n;
    d.bundle = 32;
    snow_flake_texel *t = NULL;
    ck_assert_int_eq(snow_flake_texel_create(&m, &d, &t), SNOW_OK);
    for (int node = 0; node < SNOW_FLAKE_DIRECTIONS; node += 3) {
        double w[3];
        flake_node_direction(node, w);
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                double D = t->density[flake_vox(n, i, j, mid) * SNOW_FLAKE_DIRECTIONS + node];
                double a = 1.0 - exp(-D / t->inv_chord[node]);
                double ref = closed_alpha(0.95, m.thickness, n, i, j, w);
                if (ref > FLAKE_ALPHA_MAX) ref = FLAKE_ALPHA_MAX;
                ck_assert_msg(fabs(a - ref) < 0.06, "node %d voxel (%d,%d): %g vs %g", node, i, j, a, ref);
            }
    }
    snow_flake_texel_free(t);
}
END_TEST

START_TEST(density_is_even)
{
    for (int type = 0; type < SNOW_FLAKE_TYPE_COUNT; ++type) {
        snow_flake_texel *t = make_texel(type, 11, 6, 0);
        const size_t nv = (size_t)11 * 11 * 11;
        int64_t occupied = 0;
        for (size_t v = 0; v < nv; ++v) {
            occupied += t->occupied[v];
            for (int m = 0; m < SNOW_FLAKE_DIRECTIONS; ++m) {
                float a = t->density[v * SNOW_FLAKE_DIRECTIONS + m];
                float b = t->density[v * SNOW_FLAKE_DIRECTIONS + flake_node_opposite(m)];
                ck_assert_msg(a == b, "type %d voxel %zu node %d: D(w) = %g, D(-w) = %g", type, v, m, a, b);
            }
        }
        ck_assert_msg(occupied > 10, "type %d: only %lld voxels hold material", type, (long long)occupied);
        snow_flake_texel_free(t);
    }
}
END_TEST

START_TEST(nodes_are_unit_directions)
{
    for (int m = 0; m < SNOW_FLAKE_DIRECTIONS; ++m) {
        double w[3];
        flake_node_direction(m, w);
        ck_assert(fabs(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] - 1.0) < 1e-12);
    }
}
END_TEST

START_TEST(opposite_nodes_are_opposite_directions)
{
    for (int m = 0; m < SNOW_FLAKE_DIRECTIONS; ++m) {
        double w[3], o[3];
        flake_node_direction(m, w);
        flake_node_direction(flake_node_opposite(m), o);
        for (int k = 0; k < 3; ++k) ck_assert(fabs(w[k] + o[k]) < 1e-12);
        ck_assert_int_eq(flake_node_opposite(flake_node_opposite(m)), m);
    }
}
END_TEST

START_TEST(a_node_direction_weighs_only_its_node)
{
    for (int m = 0; m < SNOW_FLAKE_DIRECTIONS; ++m) {
        double w[3];
        flake_node_direction(m, w);
        int idx[4];
        double wt[4];
        flake_dir_weights(w, idx, wt);
        double sum = 0.0;
        for (int k = 0; k < 4; ++k) sum += wt[k];
        ck_assert(fabs(sum - 1.0) < 1e-12);
        /* Equator nodes exist in both hemispheres; the weight may sit on the twin. */
        double twin[3], at = 0.0;
        for (int k = 0; k < 4; ++k) {
            flake_node_direction(idx[k], twin);
            if (fabs(twin[0] - w[0]) + fabs(twin[1] - w[1]) + fabs(twin[2] - w[2]) < 1e-12) at += wt[k];
        }
        ck_assert_msg(fabs(at - 1.0) < 1e-9, "node %d weight on itself %g", m, at);
    }
}
END_TEST

START_TEST(interpolation_at_nodes)
{
    snow_flake_texel *t = make_texel(SNOW_FLAKE_TYPE_DENDRITE, 13, 6, 0);
    const int n = t->n;
    int checked = 0;
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                size_t v = flake_vox(n, i, j, k);
                if (!t->occupied[v]) continue;
                double p[3] = {-1 + t->h * (i + 0.5), -1 + t->h * (j + 0.5), -1 + t->h * (k + 0.5)};
                for (int m = 0; m < SNOW_FLAKE_DIRECTIONS; ++m) {
                    double w[3], D;
                    flake_node_direction(m, w);
                    ck_assert_int_eq(snow_flake_texel_density(t, p, w, &D), SNOW_OK);
                    double ref = t->density[v * SNOW_FLAKE_DIRECTIONS + m];
                    ck_assert_msg(fabs(D - ref) <= 1e-6 * (1.0 + ref), "voxel %zu node %d: %g vs %g", v, m, D, ref);
                    /* Shade: lit from a node, seen from above. */
                    double view[3] = {0.0, 0.0, 1.0}, H;
                    ck_assert_int_eq(snow_flake_texel_shade(t, p, view, w, &H), SNOW_OK);
                    const float *ax = &t->axis[3 * v];
                    int side = ax[2] >= 0.0f ? 0 : 1;
                    double href = t->shade[(v * 2 + side) * SNOW_FLAKE_DIRECTIONS + m];
                    ck_assert_msg(fabs(H - href) <= 1e-6, "voxel %zu light node %d: %g vs %g", v, m, H, href);
                }
                ++checked;
            }
    ck_assert(checked > 20);
    snow_flake_texel_free(t);
}
END_TEST

START_TEST(compressed_within_quantisation)
{
    const int types[3] = {SNOW_FLAKE_TYPE_DENDRITE, SNOW_FLAKE_TYPE_COLUMN, SNOW_FLAKE_TYPE_AGGREGATE};
    for (int ti = 0; ti < 3; ++ti) {
        snow_flake_texel *full = make_texel(types[ti], 15, 6, 0), *small = NULL;
        ck_assert_int_eq(snow_flake_texel_compress(full, &small), SNOW_OK);
        snow_flake_texel_info fi, si;
        snow_flake_texel_get_info(full, &fi);
        snow_flake_texel_get_info(small, &si);
        ck_assert_msg(si.bytes * 10 < fi.bytes, "type %d: %lld bytes compressed vs %lld full", types[ti],
                      (long long)si.bytes, (long long)fi.bytes);
        ck_assert_int_eq(si.symmetric, types[ti] != SNOW_FLAKE_TYPE_AGGREGATE);
        const int n = full->n;
        const double da = 0.5 * FLAKE_ALPHA_MAX / 255.0 + 1e-6, dh = 0.5 * small->shade_scale + 1e-6;
        int checked = 0;
        for (int k = 0; k < n; ++k)
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    size_t v = flake_vox(n, i, j, k);
                    double p[3] = {-1 + full->h * (i + 0.5), -1 + full->h * (j + 0.5), -1 + full->h * (k + 0.5)}, q[3];
                    if (!full->occupied[v]) continue;
                    /* Where the fold is the identity the same voxel is stored. */
                    if (small->symmetric && flake_fold_point(p, q) != 0) continue;
                    for (int m = 0; m < SNOW_FLAKE_DIRECTIONS; ++m) {
                        double w[3], D;
                        flake_node_direction(m, w);
                        ck_assert_int_eq(snow_flake_texel_density(small, p, w, &D), SNOW_OK);
                        double af = 1 - exp(-full->density[v * SNOW_FLAKE_DIRECTIONS + m] / full->inv_chord[m]);
                        double as = 1 - exp(-D / full->inv_chord[m]);
                        ck_assert_msg(fabs(af - as) <= da, "type %d voxel %zu node %d: alpha %g vs %g", types[ti], v,
                                      m, af, as);
                    }
                    const float *ax = &full->axis[3 * v];
                    double view[3] = {ax[0], ax[1], ax[2]};
                    double l = sqrt(view[0] * view[0] + view[1] * view[1] + view[2] * view[2]);
                    for (int a = 0; a < 3; ++a) view[a] /= l;
                    for (int m = 0; m < SNOW_FLAKE_DIRECTIONS; ++m) {
                        double w[3], hs;
                        flake_node_direction(m, w);
                        ck_assert_int_eq(snow_flake_texel_shade(small, p, view, w, &hs), SNOW_OK);
                        double hf = full->shade[(v * 2) * SNOW_FLAKE_DIRECTIONS + m];
                        ck_assert_msg(fabs(hf - hs) <= dh, "type %d voxel %zu light %d: H %g vs %g", types[ti], v, m,
                                      hf, hs);
                    }
                    ++checked;
                }
        ck_assert_msg(checked > 5, "type %d: %d voxels compared", types[ti], checked);
        snow_flake_texel_free(full);
        snow_flake_texel_free(small);
    }
}
END_TEST

START_TEST(folds)
{
    /* Every point folds into the wedge; the fold is linear and an isometry. */
    for (int s = 0; s < 2000; ++s) {
        double u[2], w[2];
        snow_rng_uniform2(7, 1, (uint64_t)s, u);
        snow_rng_uniform2(7, 2, (uint64_t)s, w);
        double p[3] = {2 * u[0] - 1, 2 * u[1] - 1, 2 * w[0] - 1}, q[3], r[3];
        int code = flake_fold_point(p, q);
        flake_fold_vector(code, p, r);
        for (int k = 0; k < 3; ++k) ck_assert(fabs(q[k] - r[k]) < 1e-12);
        ck_assert(q[0] >= 0 && q[1] >= 0 && q[2] >= 0);
        ck_assert(q[1] <= q[0] / sqrt(3.0) + 1e-12);
        ck_assert(fabs(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] - q[0] * q[0] - q[1] * q[1] - q[2] * q[2]) < 1e-12);
    }
    /* The symmetric models are invariant: a point and its fold see the same material. */
    snow_flake_model_def m = snow_flake_model_def_default();
    flake_geom g;
    ck_assert_int_eq(flake_geom_build(&m, &g), SNOW_OK);
    ck_assert(g.symmetric);
    int agree = 0, total = 0;
    for (int s = 0; s < 4000; ++s) {
        double u[2], w[2];
        snow_rng_uniform2(9, 1, (uint64_t)s, u);
        snow_rng_uniform2(9, 2, (uint64_t)s, w);
        double p[3] = {2 * u[0] - 1, 2 * u[1] - 1, 0.04 * (w[0] - 0.5)}, q[3];
        flake_fold_point(p, q);
        int in_p = 0, in_q = 0;
        for (int i = 0; i < g.count; ++i) {
            int a = 1, b = 1;
            for (int k = 0; k < g.pieces[i].planes; ++k) {
                const double *nn = g.pieces[i].n[k];
                if (nn[0] * p[0] + nn[1] * p[1] + nn[2] * p[2] > g.pieces[i].c[k] + 1e-9) a = 0;
                if (nn[0] * q[0] + nn[1] * q[1] + nn[2] * q[2] > g.pieces[i].c[k] + 1e-9) b = 0;
            }
            in_p |= a, in_q |= b;
        }
        agree += in_p == in_q;
        ++total;
    }
    ck_assert_int_eq(agree, total);
    flake_geom_free(&g);
}
END_TEST

/* A camera on +z looking down at the origin, 1 m away, fov for s metres across. */
static snow_render_camera down_camera(int size, double span)
{
    snow_render_camera c;
    memset(&c, 0, sizeof c);
    c.position[2] = 1.0;
    c.fov = 2.0 * atan(0.5 * span) * 180.0 / PI;
    c.width = c.height = size;
    return c;
}

/* Coverage (sum of 1 - T) of a plate over a white background, with black
 * flakes, in m^2 at 1 m. */
static double coverage(const snow_flake_texel *t, const float quat[4], double radius, double imp_px, int size,
                       double span)
{
    snow_flake_render_def d = snow_flake_render_def_default();
    d.texels[t->type] = t;
    d.sun_color[0] = d.sun_color[1] = d.sun_color[2] = 0.0;
    d.sky_color[0] = d.sky_color[1] = d.sky_color[2] = 0.0;
    d.impostor_pixels = imp_px;
    float pos[3] = {0, 0, 0}, rad[1] = {(float)radius};
    uint8_t type[1] = {(uint8_t)t->type};
    snow_flake_scene s = {1, pos, NULL, quat, rad, type, NULL, NULL};
    snow_render_camera c = down_camera(size, span);
    float *img = malloc(sizeof(float) * 3 * size * size);
    for (int i = 0; i < 3 * size * size; ++i) img[i] = 1.0f;
    ck_assert_msg(snow_flake_render(&d, &s, &c, img, NULL, NULL) == SNOW_OK, "%s", snow_last_error());
    double sum = 0.0;
    for (int i = 0; i < size * size; ++i) sum += 1.0 - img[3 * i];
    free(img);
    double px = span / size;
    return sum * px * px;
}

START_TEST(render_plate_coverage)
{
    snow_flake_texel *full = make_texel(SNOW_FLAKE_TYPE_PLATE, 21, 8, 0), *small = NULL;
    ck_assert_int_eq(snow_flake_texel_compress(full, &small), SNOW_OK);
    const double r = 0.01, hex = 1.5 * sqrt(3.0) * (0.95 * r) * (0.95 * r);
    const float face[4] = {1, 0, 0, 0};
    const float edge[4] = {(float)sqrt(0.5), (float)sqrt(0.5), 0, 0}; /* plate plane turned to contain the view axis */
    /* Marched, 64 px across the flake. */
    double cf = coverage(full, face, r, 0.0, 96, 0.03), cs = coverage(small, face, r, 0.0, 96, 0.03);
    ck_assert_msg(fabs(cf / hex - 1) < 0.05, "face-on full texel covers %g m^2, hexagon %g", cf, hex);
    ck_assert_msg(fabs(cs / hex - 1) < 0.05, "face-on compressed texel covers %g m^2, hexagon %g", cs, hex);
    double ce = coverage(full, edge, r, 0.0, 96, 0.03);
    ck_assert_msg(ce < 0.25 * cf, "edge-on coverage %g must be far below face-on %g", ce, cf);
    /* Impostor: the same area from the table. Its nearest nodes are 9.5
     * degrees off the axis, where rays cross the plate's rim voxels with
     * chords that vary around the mean chord l, and 1 - (1 - alpha)^(c/l)
     * is concave in c: the texel loses ~5 % of the rim's opacity there
     * (docs/flake.md). */
    double ci = coverage(full, face, r, 64.0, 96, 0.03);
    ck_assert_msg(fabs(ci / hex - 1) < 0.09, "impostor covers %g m^2, hexagon %g", ci, hex);
    double area, shade;
    const double down[3] = {0, 0, -1}, up[3] = {0, 0, 1};
    ck_assert_int_eq(snow_flake_texel_impostor(full, down, up, &area, &shade), SNOW_OK);
    ck_assert_msg(fabs(area / (hex / (r * r)) - 1) < 0.09, "impostor area %g", area);
    ck_assert_msg(shade > 0.5 * full->reflectance, "face lit head-on: mean shade %g", shade);
    snow_flake_texel_free(full);
    snow_flake_texel_free(small);
}
END_TEST

/* A render def that draws every flake of texel t's type by marching it. */
static snow_flake_render_def marching_def(const snow_flake_texel *t)
{
    snow_flake_render_def d = snow_flake_render_def_default();
    d.texels[t->type] = t;
    d.type = t->type;
    d.impostor_pixels = 0.0;
    return d;
}

START_TEST(depth_hides_flakes)
{
    snow_flake_texel *t = make_texel(SNOW_FLAKE_TYPE_SECTOR, 11, 4, 0);
    snow_flake_render_def d = marching_def(t);
    float pos[3] = {0, 0, 0}, rad[1] = {0.01f};
    snow_flake_scene s = {1, pos, NULL, NULL, rad, NULL, NULL, NULL};
    snow_render_camera c = down_camera(32, 0.03);
    float img[32 * 32 * 3], depth[32 * 32];
    for (int k = 0; k < 2; ++k) {
        for (int i = 0; i < 32 * 32 * 3; ++i) img[i] = 0.25f;
        for (int i = 0; i < 32 * 32; ++i) depth[i] = k == 0 ? 0.9f : 1.1f; /* flake at 1 m */
        ck_assert_int_eq(snow_flake_render(&d, &s, &c, img, depth, NULL), SNOW_OK);
        int changed = 0;
        for (int i = 0; i < 32 * 32 * 3; ++i) changed += img[i] != 0.25f;
        if (k == 0) ck_assert_int_eq(changed, 0);
        else ck_assert(changed > 100);
    }
    /* The scene's depth buffer: a ground plane 1 voxel thick seen from above. */
    snow_grid *g = test_grid_new(8, 8, 8, 0.1);
    uint8_t *mat = snow_grid_material(g);
    for (int i = 0; i < 64; ++i) mat[i] = SNOW_GROUND;
    snow_render_camera top;
    memset(&top, 0, sizeof top);
    top.position[0] = top.position[1] = 0.4, top.position[2] = 2.0;
    top.look_at[0] = top.look_at[1] = 0.4;
    top.fov = 10, top.width = top.height = 8;
    float dz[64];
    ck_assert_int_eq(snow_flake_depth(g, &top, dz), SNOW_OK);
    for (int i = 0; i < 64; ++i) ck_assert_msg(fabs(dz[i] - 1.9) < 0.02, "depth %g", dz[i]);
    snow_grid_free(g);
    snow_flake_texel_free(t);
}
END_TEST

/* sun_light scales the sun's term and nothing else: a flake with 0 is the
 * flake under a black sun, one with 1 the flake without the array. */
START_TEST(sun_light_scales_only_the_sun_term)
{
    snow_flake_texel *t = make_texel(SNOW_FLAKE_TYPE_SECTOR, 11, 4, 0);
    snow_flake_render_def d = marching_def(t);
    float pos[3] = {0, 0, 0}, rad[1] = {0.01f}, zero[1] = {0.0f}, one[1] = {1.0f}, bad[1] = {1.5f};
    snow_render_camera c = down_camera(32, 0.03);
    enum { N = 32 * 32 * 3 };
    static float plain[N], lit[N], shadowed[N], no_sun[N];
    snow_flake_scene s = {1, pos, NULL, NULL, rad, NULL, NULL, NULL};
    memset(plain, 0, sizeof plain);
    ck_assert_int_eq(snow_flake_render(&d, &s, &c, plain, NULL, NULL), SNOW_OK);
    s.sun_light = one;
    memset(lit, 0, sizeof lit);
    ck_assert_int_eq(snow_flake_render(&d, &s, &c, lit, NULL, NULL), SNOW_OK);
    ck_assert(memcmp(plain, lit, sizeof lit) == 0);
    s.sun_light = zero;
    memset(shadowed, 0, sizeof shadowed);
    ck_assert_int_eq(snow_flake_render(&d, &s, &c, shadowed, NULL, NULL), SNOW_OK);
    snow_flake_render_def dark = d;
    for (int k = 0; k < 3; ++k) dark.sun_color[k] = 0.0;
    s.sun_light = NULL;
    memset(no_sun, 0, sizeof no_sun);
    ck_assert_int_eq(snow_flake_render(&dark, &s, &c, no_sun, NULL, NULL), SNOW_OK);
    ck_assert(memcmp(shadowed, no_sun, sizeof no_sun) == 0);
    double sum_lit = 0.0, sum_shadowed = 0.0;
    for (int i = 0; i < N; ++i) sum_lit += lit[i], sum_shadowed += shadowed[i];
    ck_assert_msg(sum_shadowed > 0.0 && sum_shadowed < 0.8 * sum_lit, "%g %g", sum_shadowed, sum_lit);
    s.sun_light = bad;
    ck_assert_int_eq(snow_flake_render(&d, &s, &c, lit, NULL, NULL), SNOW_ERR_ARGUMENT);
    ck_assert_msg(strstr(snow_last_error(), "sun_light") != NULL, "%s", snow_last_error());
    snow_flake_texel_free(t);
}
END_TEST

/* The scene's shadow: a 2x2x1 roof (x, y in 0.3..0.5 m, z in 0.6..0.7 m)
 * in an empty 8^3 grid of 0.1 m voxels. Sun overhead: flakes under the
 * roof are in its shadow, one beside it and one above it are not. Sun from
 * the east at 45 degrees: a flake under the roof's east half is lit (its
 * line to the sun leaves from under the roof before rising to it), one
 * west of the roof is shadowed, and so is one outside the grid whose line
 * enters the grid and crosses the roof. */
START_TEST(flakes_in_the_shadow_of_the_scene_get_no_sun)
{
    snow_grid *g = test_grid_new(8, 8, 8, 0.1);
    uint8_t *mat = snow_grid_material(g);
    for (int y = 3; y <= 4; ++y)
        for (int x = 3; x <= 4; ++x) mat[snow_index(g, x, y, 6)] = SNOW_OBJECT;
    snow_flake_render_def d = snow_flake_render_def_default();
    d.sun_elevation = 90.0;
    const float overhead[4][3] = {{0.40f, 0.40f, 0.35f}, {0.15f, 0.40f, 0.35f}, {0.40f, 0.40f, 0.75f},
                                  {0.40f, 0.40f, 0.05f}};
    const float want_overhead[4] = {0, 1, 1, 0};
    float *light = NULL;
    ck_assert_int_eq(flake_sun_light(g, &d, &overhead[0][0], 4, &light), SNOW_OK);
    for (int i = 0; i < 4; ++i) ck_assert_msg(light[i] == want_overhead[i], "overhead %d: %g", i, light[i]);
    free(light);
    d.sun_azimuth = 90.0; /* from the east */
    d.sun_elevation = 45.0;
    /* The line x - x0 = z - z0: from (0.45, 0.45) it is at x = 0.60..0.70
     * when z = 0.6..0.7 (east of the roof); from (0.05, 0.35) and from
     * (-0.25, 0.05) at x = 0.30..0.40 (the roof). */
    const float east[3][3] = {{0.45f, 0.40f, 0.45f}, {0.05f, 0.40f, 0.35f}, {-0.25f, 0.40f, 0.05f}};
    const float want_east[3] = {1, 0, 0};
    ck_assert_int_eq(flake_sun_light(g, &d, &east[0][0], 3, &light), SNOW_OK);
    for (int i = 0; i < 3; ++i) ck_assert_msg(light[i] == want_east[i], "east %d: %g", i, light[i]);
    free(light);
    snow_grid_free(g);
}
END_TEST

START_TEST(nakaya)
{
    snow_flake_model_def m = snow_flake_model_def_default();
    struct { double tc, tg; int type; } cases[] = {
        {-2, -5, SNOW_FLAKE_TYPE_PLATE}, {-5, -5, SNOW_FLAKE_TYPE_COLUMN}, {-8, -5, SNOW_FLAKE_TYPE_COLUMN},
        {-11, -5, SNOW_FLAKE_TYPE_SECTOR}, {-14, -5, SNOW_FLAKE_TYPE_DENDRITE}, {-18, -5, SNOW_FLAKE_TYPE_SECTOR},
        {-20, -5, SNOW_FLAKE_TYPE_PLATE}, {-30, -5, SNOW_FLAKE_TYPE_COLUMN}, {-14, 1, SNOW_FLAKE_TYPE_AGGREGATE}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        ck_assert_int_eq(snow_flake_model_for_temperature(cases[i].tc, cases[i].tg, &m), SNOW_OK);
        ck_assert_msg(m.type == cases[i].type, "tc %g: type %d", cases[i].tc, m.type);
    }
    snow_flake_model_for_temperature(-5, -5, &m);
    ck_assert(m.column_radius < 0.15); /* a needle */
    snow_flake_model_for_temperature(-8, -5, &m);
    ck_assert(m.column_radius >= 0.15);
    ck_assert_int_eq(snow_flake_model_for_temperature(-200, 0, &m), SNOW_ERR_ARGUMENT);
    ck_assert(strstr(snow_last_error(), "tc") != NULL);
    ck_assert_int_eq(snow_flake_type_parse("dendrite"), SNOW_FLAKE_TYPE_DENDRITE);
    ck_assert_int_eq(snow_flake_type_parse("snowman"), -1);
    ck_assert_str_eq(snow_flake_type_name(SNOW_FLAKE_TYPE_AGGREGATE), "aggregate");
    snow_flake_render_def r = snow_flake_render_def_default();
    char buf[1024];
    int len = snow_flake_describe(&r, buf, sizeof buf);
    ck_assert(len > 0 && (size_t)len < sizeof buf);
    ck_assert(strstr(buf, "stage=flake\n") != NULL && strstr(buf, "impostor_pixels=2\n") != NULL);
}
END_TEST

START_TEST(errors)
{
    snow_flake_model_def m = snow_flake_model_def_default();
    snow_flake_texel_def d = snow_flake_texel_def_default();
    snow_flake_texel *t = NULL;
    d.resolution = 16;
    ck_assert_int_eq(snow_flake_texel_create(&m, &d, &t), SNOW_ERR_ARGUMENT);
    ck_assert(strstr(snow_last_error(), "resolution = 16") != NULL);
    ck_assert(t == NULL);
    d = snow_flake_texel_def_default();
    m.thickness = 0.9;
    ck_assert_int_eq(snow_flake_texel_create(&m, &d, &t), SNOW_ERR_ARGUMENT);
    ck_assert(strstr(snow_last_error(), "thickness") != NULL);
    snow_flake_model_def raw;
    memset(&raw, 0, sizeof raw);
    ck_assert_int_eq(snow_flake_texel_create(&raw, &d, &t), SNOW_ERR_DEF);

    snow_flake_render_def r = snow_flake_render_def_default();
    float pos[3] = {0, 0, 0}, img[3] = {0, 0, 0};
    snow_flake_scene s = {1, pos, NULL, NULL, NULL, NULL, NULL, NULL};
    snow_render_camera c = down_camera(1, 0.1);
    ck_assert_int_eq(snow_flake_render(&r, &s, &c, img, NULL, NULL), SNOW_ERR_ARGUMENT);
    ck_assert_msg(strstr(snow_last_error(), "no texel") != NULL, "%s", snow_last_error());
    r.spp = 0;
    ck_assert_int_eq(snow_flake_render(&r, &s, &c, img, NULL, NULL), SNOW_ERR_ARGUMENT);
    ck_assert(strstr(snow_last_error(), "spp") != NULL);
    r = snow_flake_render_def_default();
    c.fov = 0.0;
    snow_flake_scene empty = {0, NULL, NULL, NULL, NULL, NULL, NULL, NULL};
    ck_assert_int_eq(snow_flake_render(&r, &empty, &c, img, NULL, NULL), SNOW_ERR_ARGUMENT);
    ck_assert(strstr(snow_last_error(), "fov") != NULL);
    snow_flake_texel_free(NULL);
}
END_TEST

static void frame(const snow_flake_texel *const *tex, int threads, int spp, double shutter, float *img)
{
    enum { N = 300 };
    static float pos[N * 3], vel[N * 3];
    static uint8_t type[N];
    for (int i = 0; i < N; ++i) {
        double u[2], w[2];
        snow_rng_uniform2(3, (uint64_t)i, 0, u);
        snow_rng_uniform2(3, (uint64_t)i, 1, w);
        pos[3 * i] = (float)(0.4 * u[0] - 0.2), pos[3 * i + 1] = (float)(0.3 * u[1] - 0.15);
        pos[3 * i + 2] = (float)(-0.6 * w[0]);
        vel[3 * i] = 0.1f, vel[3 * i + 1] = 0.0f, vel[3 * i + 2] = -1.0f;
        type[i] = (uint8_t)(i % SNOW_FLAKE_TYPE_COUNT);
    }
    snow_flake_render_def d = snow_flake_render_def_default();
    for (int k = 0; k < SNOW_FLAKE_TYPE_COUNT; ++k) d.texels[k] = tex[k];
    d.threads = threads;
    d.spp = spp;
    d.shutter = shutter;
    d.radius = 0.01;
    d.impostor_pixels = 1.3;
    snow_flake_scene s = {N, pos, vel, NULL, NULL, type, NULL, NULL};
    snow_render_camera c = down_camera(80, 0.5);
    for (int i = 0; i < 80 * 80 * 3; ++i) img[i] = 0.1f;
    snow_flake_stats st;
    ck_assert_msg(snow_flake_render(&d, &s, &c, img, NULL, &st) == SNOW_OK, "%s", snow_last_error());
    ck_assert_msg(st.visible > 100 && st.impostors > 0 && st.marched > 0, "visible %lld, impostors %lld, marched %lld",
                  (long long)st.visible, (long long)st.impostors, (long long)st.marched);
}

START_TEST(determinism)
{
    snow_flake_texel *full[SNOW_FLAKE_TYPE_COUNT], *small[SNOW_FLAKE_TYPE_COUNT];
    for (int k = 0; k < SNOW_FLAKE_TYPE_COUNT; ++k) {
        full[k] = make_texel(k, 11, 4, 1);
        snow_flake_texel *two = make_texel(k, 11, 4, 2);
        const size_t nv = 11 * 11 * 11;
        ck_assert(memcmp(full[k]->density, two->density, nv * SNOW_FLAKE_DIRECTIONS * sizeof(float)) == 0);
        ck_assert(memcmp(full[k]->shade, two->shade, nv * 2 * SNOW_FLAKE_DIRECTIONS * sizeof(float)) == 0);
        ck_assert(memcmp(full[k]->imp_shade, two->imp_shade,
                         SNOW_FLAKE_DIRECTIONS * SNOW_FLAKE_DIRECTIONS * sizeof(float)) == 0);
        snow_flake_texel_free(two);
        ck_assert_int_eq(snow_flake_texel_compress(full[k], &small[k]), SNOW_OK);
    }
    static float a[80 * 80 * 3], b[80 * 80 * 3];
    const snow_flake_texel *const *tex = (const snow_flake_texel *const *)small;
    frame(tex, 1, 1, 0.0, a);
    frame(tex, 2, 1, 0.0, b);
    ck_assert(memcmp(a, b, sizeof a) == 0);
    frame(tex, 1, 4, 0.02, a);   /* motion blur: jittered times from Philox */
    frame(tex, 2, 4, 0.02, b);
    ck_assert(memcmp(a, b, sizeof a) == 0);
    int lit = 0;
    for (int i = 0; i < 80 * 80 * 3; ++i) lit += a[i] > 0.11f;
    ck_assert(lit > 100);
    for (int k = 0; k < SNOW_FLAKE_TYPE_COUNT; ++k) {
        snow_flake_texel_free(full[k]);
        snow_flake_texel_free(small[k]);
    }
}
END_TEST

/* snow_flake_render_grid on a 16^3 grid with a stone wall over the left
 * half of the view: a falling flake in front of the wall and one beside it
 * are drawn, one behind the wall and a landed one are not; the picture is
 * exactly the plain renderer's over the falling subset with the grid's
 * depth buffer; 1 and 2 threads give the same bytes; missing /flakes is
 * SNOW_ERR_STATE naming the dataset, a wrong dtype or shape SNOW_ERR_FORMAT. */
enum { GW = 48, GH = 48 };

static snow_grid *flake_wall_grid(void)
{
    snow_grid *g = test_grid_new(16, 16, 16, 0.1);
    uint8_t *mat = snow_grid_material(g);
    for (int z = 0; z < 16; ++z)
        for (int y = 8; y < 10; ++y)
            for (int x = 0; x < 8; ++x) mat[((size_t)z * 16 + y) * 16 + x] = SNOW_OBJECT;
    return g;
}

/* Flakes: 0 behind the wall, 1 beside it, 2 in front of it, 3 landed. */
static const float WALL_FLAKES[4][3] = {{0.4f, 1.3f, 1.4f}, {1.2f, 1.3f, 0.8f}, {0.4f, 0.4f, 0.4f}, {1.2f, 0.4f, 1.2f}};

static void set_flakes(snow_grid *g, snow_dtype pos_dtype, int columns, int64_t landed_rows)
{
    float vel[4][3] = {{0}};
    double pos64[4][3];
    for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) pos64[i][k] = WALL_FLAKES[i][k];
    uint8_t landed[4] = {0, 0, 0, 1};
    int64_t s3[2] = {4, columns}, s1[1] = {landed_rows};
    ck_assert_int_eq(snow_grid_set_array(g, "flakes/position", pos_dtype, 2, s3,
                                         pos_dtype == SNOW_DTYPE_F64 ? (const void *)pos64 : (const void *)WALL_FLAKES),
                     SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "flakes/velocity", SNOW_DTYPE_F32, 2, (int64_t[2]){4, 3}, vel), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "flakes/landed", SNOW_DTYPE_U8, 1, s1, landed), SNOW_OK);
}

static snow_render_def wall_camera(void)
{
    snow_render_def r = snow_render_def_default();
    r.camera.position[0] = 0.8, r.camera.position[1] = -2.0, r.camera.position[2] = 0.8;
    r.camera.look_at[0] = 0.8, r.camera.look_at[1] = 0.8, r.camera.look_at[2] = 0.8;
    r.camera.fov = 40, r.camera.width = GW, r.camera.height = GH;
    return r;
}

/* Pixels changed from the uniform background within 4 px of where point p projects. */
static int changed_near(const uint8_t *img, const snow_render_def *r, const float p[3])
{
    double z = p[1] - r->camera.position[1], th = tan(0.5 * r->camera.fov * PI / 180.0);
    int cx = (int)((((p[0] - r->camera.position[0]) / z) / th + 1.0) * 0.5 * GW);
    int cy = (int)((1.0 - ((p[2] - r->camera.position[2]) / z) / th) * 0.5 * GH);
    int n = 0;
    for (int y = cy - 4; y <= cy + 4; ++y)
        for (int x = cx - 4; x <= cx + 4; ++x)
            if (x >= 0 && y >= 0 && x < GW && y < GH)
                for (int k = 0; k < 3; ++k) n += img[3 * (y * GW + x) + k] != 90;
    return n;
}

START_TEST(render_grid)
{
    snow_grid *g = flake_wall_grid();
    snow_render_def r = wall_camera();
    snow_flake_grid_def f = snow_flake_grid_def_default();
    f.tg = 1.0; /* wet aggregates: seen from any side */
    f.resolution = 11;
    f.radius = 0.12; /* about 3 px at 3 m */
    f.radius_spread = 0.0;
    f.impostor = 0;
    static uint8_t img[2][GW * GH * 3], ref[GW * GH * 3];

    /* No /flakes: a state error naming the dataset; the picture is untouched. */
    memset(img[0], 90, sizeof img[0]);
    ck_assert_int_eq(snow_flake_render_grid(g, &r, &f, img[0], NULL), SNOW_ERR_STATE);
    ck_assert_msg(strstr(snow_last_error(), "/flakes/position") != NULL, "%s", snow_last_error());
    /* Wrong dtype, wrong shape, rows that disagree. */
    set_flakes(g, SNOW_DTYPE_F64, 3, 4);
    ck_assert_int_eq(snow_flake_render_grid(g, &r, &f, img[0], NULL), SNOW_ERR_FORMAT);
    ck_assert_msg(strstr(snow_last_error(), "dtype") != NULL, "%s", snow_last_error());
    set_flakes(g, SNOW_DTYPE_F32, 2, 4);
    ck_assert_int_eq(snow_flake_render_grid(g, &r, &f, img[0], NULL), SNOW_ERR_FORMAT);
    set_flakes(g, SNOW_DTYPE_F32, 3, 3);
    ck_assert_int_eq(snow_flake_render_grid(g, &r, &f, img[0], NULL), SNOW_ERR_FORMAT);
    ck_assert_msg(strstr(snow_last_error(), "/flakes/landed") != NULL, "%s", snow_last_error());
    /* Bad parameters name themselves. */
    set_flakes(g, SNOW_DTYPE_F32, 3, 4);
    snow_flake_grid_def bad = f;
    bad.tc = -300.0;
    ck_assert_int_eq(snow_flake_render_grid(g, &r, &bad, img[0], NULL), SNOW_ERR_ARGUMENT);
    ck_assert_msg(strstr(snow_last_error(), "tc") != NULL, "%s", snow_last_error());
    bad = f;
    bad.resolution = 12;
    ck_assert_int_eq(snow_flake_render_grid(g, &r, &bad, img[0], NULL), SNOW_ERR_ARGUMENT);

    /* 1 and 2 threads, texel and depth built inside. */
    snow_flake_stats st;
    for (int t = 0; t < 2; ++t) {
        memset(img[t], 90, sizeof img[t]);
        f.threads = t + 1;
        ck_assert_msg(snow_flake_render_grid(g, &r, &f, img[t], &st) == SNOW_OK, "%s", snow_last_error());
    }
    ck_assert(memcmp(img[0], img[1], sizeof img[0]) == 0);
    ck_assert_int_eq(changed_near(img[0], &r, WALL_FLAKES[0]), 0); /* behind the wall */
    ck_assert_int_gt(changed_near(img[0], &r, WALL_FLAKES[1]), 20);
    ck_assert_int_gt(changed_near(img[0], &r, WALL_FLAKES[2]), 20);
    ck_assert_int_eq(changed_near(img[0], &r, WALL_FLAKES[3]), 0); /* landed */
    ck_assert_int_eq(st.visible, 3); /* the landed flake is not even set up */

    /* Reference: the plain renderer over the falling flakes with the same
     * texel, the grid's depth and the flakes' own ids. */
    snow_flake_texel *tex = NULL;
    ck_assert_int_eq(snow_flake_grid_texel(&f, &tex), SNOW_OK);
    snow_flake_render_def d;
    ck_assert_int_eq(snow_flake_grid_render_def(&r, &f, &d), SNOW_OK);
    ck_assert_int_eq(d.type, SNOW_FLAKE_TYPE_AGGREGATE);
    d.texels[d.type] = tex;
    static float depth[GW * GH];
    ck_assert_int_eq(snow_flake_depth(g, &r.camera, depth), SNOW_OK);
    float vel[3][3] = {{0}};
    int64_t ids[3] = {0, 1, 2};
    snow_flake_scene s = {3, &WALL_FLAKES[0][0], &vel[0][0], NULL, NULL, NULL, ids, NULL};
    memset(ref, 90, sizeof ref);
    ck_assert_int_eq(snow_flake_render_srgb(&d, &s, &r.camera, ref, depth, NULL), SNOW_OK);
    ck_assert(memcmp(ref, img[0], sizeof ref) == 0);
    /* A borrowed texel and depth give the same picture again. */
    f.texel = tex;
    f.depth = depth;
    memset(img[1], 90, sizeof img[1]);
    ck_assert_int_eq(snow_flake_render_grid(g, &r, &f, img[1], NULL), SNOW_OK);
    ck_assert(memcmp(ref, img[1], sizeof ref) == 0);
    snow_flake_texel_free(tex);
    snow_grid_free(g);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("flake");
    TCase *tc = tcase_create("flake");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, plate_closed_form);
    tcase_add_test(tc, stored_density_closed_form);
    tcase_add_test(tc, density_is_even);
    tcase_add_test(tc, nodes_are_unit_directions);
    tcase_add_test(tc, opposite_nodes_are_opposite_directions);
    tcase_add_test(tc, a_node_direction_weighs_only_its_node);
    tcase_add_test(tc, interpolation_at_nodes);
    tcase_add_test(tc, compressed_within_quantisation);
    tcase_add_test(tc, folds);
    tcase_add_test(tc, render_plate_coverage);
    tcase_add_test(tc, depth_hides_flakes);
    tcase_add_test(tc, sun_light_scales_only_the_sun_term);
    tcase_add_test(tc, flakes_in_the_shadow_of_the_scene_get_no_sun);
    tcase_add_test(tc, nakaya);
    tcase_add_test(tc, errors);
    tcase_add_test(tc, determinism);
    tcase_add_test(tc, render_grid);
    suite_add_tcase(s, tc);
    return s;
}

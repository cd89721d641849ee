/* The snow-cover renderer (SPEC section 7): background-only empty scenes,
 * the single-scattering closed form for a slab lit head-on, exp(-tau)
 * transmittance through the light volume and along view rays, determinism
 * across thread counts, empty-space skipping that changes nothing, the
 * phase normalisation, the solar position, and clear errors. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check_suite.h"
#include "render_internal.h"
#include "surface_shapes.h"

static const double PI = 3.14159265358979323846;

/* Snow in layers z0..z1-1 over the whole footprint. */
static snow_grid *slab(int n, int nz, int z0, int z1)
{
    snow_grid *g = test_grid_new(n, n, nz, 1.0);
    for (int z = z0; z < z1; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) g->material[snow_index(g, x, y, z)] = SNOW_SNOW;
    return g;
}

/* A plain medium: no noise, one octave, white light. */
static snow_render_def plain_def(void)
{
    snow_render_def d = snow_render_def_default();
    d.bulk_amplitude = 0.0;
    d.grain_amplitude = 0.0;
    for (int k = 0; k < 3; ++k) d.sun_color[k] = 1.0;
    for (int k = 0; k < 3; ++k) d.sky_color[k] = 0.0;
    return d;
}

/* Camera straight above the grid centre looking down, a narrow view. */
static void look_down(snow_render_def *d, const snow_grid *g, int size)
{
    d->camera.position[0] = g->nx / 2.0;
    d->camera.position[1] = g->ny / 2.0;
    d->camera.position[2] = g->nz + 40.0;
    d->camera.look_at[0] = g->nx / 2.0;
    d->camera.look_at[1] = g->ny / 2.0;
    d->camera.look_at[2] = 0.0;
    d->camera.fov = 2.0;
    d->camera.width = d->camera.height = size;
}

static snow_grid *small_lantern(void)
{
    snow_scene_def sd = snow_scene_def_default();
    sd.size = 32;
    sd.snow_depth = 2;
    snow_grid *g = NULL;
    ck_assert_msg(snow_scene_build(&sd, &g) == SNOW_OK, "%s", snow_last_error());
    return g;
}

/* A hand-built tessellated surface (tests/c/surface_shapes.h) until
 * the mesh stage writes the built-in scenes' own. */
static surface_mesh *test_mesh_new(void)
{
    static surface_mesh m;
    surface_mesh_free(&m);
    ck_assert_int_eq(surface_mesh_init(&m, 8192, 16384), 0);
    return &m;
}

static void mesh_store(snow_grid *g, const surface_mesh *m)
{
    ck_assert_msg(surface_store(g, m) == SNOW_OK, "%s", snow_last_error());
}

/* The garden test scene (voxel size 1, origin 0): ground 0..2, a box
 * 10..22 x 10..22 x 2..14 (a "roof" block) with snow on it, a cylinder
 * r 4.3 at (36, 16) up to z 16, snow 2 voxels deep on the ground; the
 * same objects as voxels and, with `triangles`, as a surface. */
static snow_grid *garden(int triangles, surface_mesh **mesh)
{
    snow_grid *g = test_grid_new(48, 32, 28, 1.0);
    const double blo[3] = {10, 10, 2}, bhi[3] = {22, 22, 14};
    for (int z = 0; z < 28; ++z)
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 48; ++x) {
                double px = x + 0.5, py = y + 0.5, pz = z + 0.5;
                uint8_t mat = SNOW_AIR;
                int in_box = px > blo[0] && px < bhi[0] && py > blo[1] && py < bhi[1] && pz > blo[2] && pz < bhi[2];
                int in_cyl = (px - 36) * (px - 36) + (py - 16) * (py - 16) < 4.3 * 4.3 && pz > 2 && pz < 16;
                if (z < 2) mat = SNOW_GROUND;
                else if (in_box || in_cyl) mat = SNOW_OBJECT;
                else if (z < 4) mat = SNOW_SNOW;
                else if (px > blo[0] - 1 && px < bhi[0] + 1 && py > blo[1] - 1 && py < bhi[1] + 1 && pz > bhi[2] && pz < bhi[2] + 3)
                    mat = SNOW_SNOW; /* a cap on the block, overhanging by a voxel */
                g->material[snow_index(g, x, y, z)] = mat;
            }
    if (triangles) {
        surface_mesh *m = *mesh = test_mesh_new();
        const double glo[3] = {0, 0, 0}, ghi[3] = {48, 32, 2}, base[3] = {36, 16, 2};
        surface_box(m, glo, ghi, SNOW_GROUND);
        surface_box(m, blo, bhi, SNOW_OBJECT);
        surface_frustum(m, base, 4.3, 4.3, 14, 48, SNOW_OBJECT);
        mesh_store(g, m);
    }
    return g;
}

START_TEST(empty_scene_is_background)
{
    snow_grid *g = test_grid_new(16, 16, 16, 1.0);
    snow_render_def d = snow_render_def_default();
    d.camera.position[0] = 8.0;
    d.camera.position[1] = -30.0;
    d.camera.position[2] = 12.0;
    d.camera.look_at[0] = d.camera.look_at[1] = d.camera.look_at[2] = 8.0;
    d.camera.width = 64;
    d.camera.height = 48;
    d.spp = 2;
    uint8_t *img = malloc(64 * 48 * 3);
    ck_assert_msg(snow_render_image(g, &d, img) == SNOW_OK, "%s", snow_last_error());
    snow_render_ctx *c;
    ck_assert_int_eq(snow_render_prepare(g, &d, &c), SNOW_OK);
    render_view v;
    ck_assert_int_eq(render_view_setup(c, &d.camera, &v), SNOW_OK);
    int differ = 0;
    for (int py = 0; py < 48; ++py)
        for (int px = 0; px < 64; ++px) {
            /* Every sample of a pixel sees the sky; the mean of the samples'
             * backgrounds is what the pixel holds. */
            double sum[3] = {0, 0, 0};
            for (int s = 0; s < d.spp; ++s) {
                uint32_t r[4];
                snow_rng_u32x4(d.seed, (RENDER_TAG_PIXEL << 32) | (uint64_t)(py * 64 + px), (uint64_t)s, r);
                double dir[3], bg[3];
                render_view_ray(&v, px, py, r[0] / 4294967296.0, r[1] / 4294967296.0, dir);
                render_background(c, dir, bg);
                for (int k = 0; k < 3; ++k) sum[k] += bg[k];
            }
            for (int k = 0; k < 3; ++k)
                differ += img[3 * (py * 64 + px) + k] !=
                          render_encode_srgb(render_tone(c->exposure_scale * sum[k] / d.spp));
        }
    ck_assert_int_eq(differ, 0);
    /* The sky is paler at the horizon than up high. */
    ck_assert_int_gt(img[3 * (47 * 64 + 32)], img[3 * (0 * 64 + 32)] - 1);
    snow_render_free(c);
    free(img);
    snow_grid_free(g);
}
END_TEST

/* Head-on light: sun and view paths coincide, so for ANY density profile
 * along the ray  L = 2 w E p(-1) * integral sigma e^(-2 tau) ds
 *                  = w E p(-1) (1 - e^(-2 tau_total)). */
static void check_slab(double sigma, int thickness, double g_phase, double step, int spp)
{
    snow_grid *g = slab(16, 40, 10, 10 + thickness);
    snow_render_def d = plain_def();
    d.optical_depth = sigma;
    d.albedo = 0.9;
    d.g = g_phase;
    d.sun_azimuth = 0.0;
    d.sun_elevation = 90.0;
    d.step = step;
    d.spp = spp;
    look_down(&d, g, 3);
    snow_render_ctx *c;
    ck_assert_msg(snow_render_prepare(g, &d, &c) == SNOW_OK, "%s", snow_last_error());
    float rad[3 * 3 * 3];
    ck_assert_msg(snow_render_draw_radiance(c, &d.camera, rad) == SNOW_OK, "%s", snow_last_error());
    double tau = sigma * thickness;
    double expected = d.albedo * render_phase_hg(g_phase, -1.0) * (1.0 - exp(-2.0 * tau));
    double got = rad[3 * 4];   /* centre pixel, red */
    ck_assert_msg(fabs(got / expected - 1.0) < 0.02, "sigma %g x %d voxels: L = %g, closed form %g (%.2f%%)",
                  sigma, thickness, got, expected, 100.0 * (got / expected - 1.0));
    snow_render_free(c);
    snow_grid_free(g);
}

/* A homogeneous layer lit from any direction: snow where the coordinate
 * along `axis` (0: a wall facing east, 2: a slab facing up) lies in
 * [lo, lo + thickness); the camera looks straight at its face. Plane-
 * parallel single scattering gives, for ANY density profile across the
 * layer (the integrand is a total derivative of the two transmittances),
 *   L = 2 w E p(cos) mu0 / (mu0 + mu) (1 - e^(-tau (1/mu0 + 1/mu)))
 * with mu = 1 (view along the normal) and mu0 the sun's cosine to the
 * normal. Gives L / closed form - 1 at draft and at final quality. */
static void layer_error(int axis, int n, int lo, int thickness, double sigma, double azimuth, double elevation,
                        double err[2])
{
    int dims[3] = {n, n, n};
    dims[axis] = lo + thickness + 4;
    snow_grid *g = test_grid_new(dims[0], dims[1], dims[2], 1.0);
    for (int z = 0; z < dims[2]; ++z)
        for (int y = 0; y < dims[1]; ++y)
            for (int x = 0; x < dims[0]; ++x) {
                const int v[3] = {x, y, z};
                if (v[axis] >= lo && v[axis] < lo + thickness) g->material[snow_index(g, x, y, z)] = SNOW_SNOW;
            }
    snow_render_def d = plain_def();
    d.optical_depth = sigma;
    d.albedo = 0.9;
    d.g = 0.25;
    d.sun_azimuth = azimuth;
    d.sun_elevation = elevation;
    d.sky_directions = 1;
    snow_render_ctx *c;
    ck_assert_msg(snow_render_prepare(g, &d, &c) == SNOW_OK, "%s", snow_last_error());
    /* Look at a point near the face away from the sun: the light reaching
     * it has come the longest way through the layer, so the finite grid's
     * side faces (sky beyond) matter least. */
    for (int k = 0; k < 3; ++k) {
        double s = k == axis ? 0.0 : c->sun_dir[k];
        d.camera.position[k] = d.camera.look_at[k] =
            fabs(s) > 1e-9 ? dims[k] / 2.0 - (s > 0 ? 1 : -1) * (dims[k] / 2.0 - 4) : dims[k] / 2.0;
    }
    d.camera.position[axis] = dims[axis] + 40.0;
    d.camera.look_at[axis] = 0.0;
    d.camera.fov = 2.0;
    d.camera.width = d.camera.height = 3;
    const double mu0 = c->sun_dir[axis], tau = sigma * thickness;
    double view[3] = {0, 0, 0};
    view[axis] = -1.0;
    const double cos_theta = c->sun_dir[0] * view[0] + c->sun_dir[1] * view[1] + c->sun_dir[2] * view[2];
    const double expected = 2.0 * d.albedo * render_phase_hg(d.g, cos_theta) * mu0 / (mu0 + 1.0) *
                            (1.0 - exp(-tau * (1.0 / mu0 + 1.0)));
    /* Step and spp act on the draw only: one prepared context serves both. */
    for (int q = 0; q < 2; ++q) {
        ck_assert_int_eq(snow_render_set_quality(&c->def, q ? SNOW_RENDER_FINAL : SNOW_RENDER_DRAFT), SNOW_OK);
        float rad[3 * 3 * 3];
        ck_assert_msg(snow_render_draw_radiance(c, &d.camera, rad) == SNOW_OK, "%s", snow_last_error());
        err[q] = rad[3 * 4] / expected - 1.0;
    }
    snow_render_free(c);
    snow_grid_free(g);
}

/* The light sweeps visit the voxels in an order chosen per slice axis and
 * sign; whatever the order, mirroring the scene and the light direction
 * across x or y must mirror the optical depths. */
START_TEST(light_sweep_is_mirror_symmetric)
{
    const int n = 20, nz = 16;
    snow_grid *g = test_grid_new(n, n, nz, 1.0), *mx = test_grid_new(n, n, nz, 1.0), *my = test_grid_new(n, n, nz, 1.0);
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                uint32_t w[4];
                snow_rng_u32x4(5, (uint64_t)snow_index(g, x, y, z), 0, w);
                uint8_t m = z < 2 ? SNOW_GROUND : (w[0] % 3 == 0 ? SNOW_SNOW : SNOW_AIR);
                g->material[snow_index(g, x, y, z)] = m;
                mx->material[snow_index(mx, n - 1 - x, y, z)] = m;
                my->material[snow_index(my, x, n - 1 - y, z)] = m;
            }
    snow_render_def d = plain_def();
    look_down(&d, g, 4);
    snow_render_ctx *c, *cx, *cy;
    ck_assert_int_eq(snow_render_prepare(g, &d, &c), SNOW_OK);
    ck_assert_int_eq(snow_render_prepare(mx, &d, &cx), SNOW_OK);
    ck_assert_int_eq(snow_render_prepare(my, &d, &cy), SNOW_OK);
    /* Light mostly along x, along y, and along z, both signs. */
    static const double dirs[6][3] = {{0.8, 0.3, 0.52}, {-0.8, 0.3, 0.52}, {0.3, 0.8, 0.52},
                                      {0.3, -0.8, 0.52}, {0.2, -0.1, 0.97}, {-0.25, 0.2, 0.95}};
    size_t count = (size_t)n * n * nz;
    float *t = malloc(count * sizeof *t), *tx = malloc(count * sizeof *tx), *ty = malloc(count * sizeof *ty);
    for (int i = 0; i < 6; ++i) {
        double v[3] = {dirs[i][0], dirs[i][1], dirs[i][2]};
        double len = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        for (int k = 0; k < 3; ++k) v[k] /= len;
        const double vx[3] = {-v[0], v[1], v[2]}, vy[3] = {v[0], -v[1], v[2]};
        for (int exact = 0; exact <= 1; ++exact) {
            render_sweep(c, v, t, exact);
            render_sweep(cx, vx, tx, exact);
            render_sweep(cy, vy, ty, exact);
            double worst = 0.0, largest = 0.0;
            for (int z = 0; z < nz; ++z)
                for (int y = 0; y < n; ++y)
                    for (int x = 0; x < n; ++x) {
                        double a = t[snow_index(g, x, y, z)];
                        worst = fmax(worst, fabs(a - tx[snow_index(g, n - 1 - x, y, z)]));
                        worst = fmax(worst, fabs(a - ty[snow_index(g, x, n - 1 - y, z)]));
                        if (a < 1e3) largest = fmax(largest, a);
                    }
            ck_assert_msg(largest > 1.0, "direction %d: the sweep saw no snow", i);
            ck_assert_msg(worst <= 1e-4 * largest, "direction %d exact %d: mirrored depths differ by %g (max %g)",
                          i, exact, worst, largest);
        }
    }
    free(t);
    free(tx);
    free(ty);
    snow_render_free(c);
    snow_render_free(cx);
    snow_render_free(cy);
    snow_grid_free(g);
    snow_grid_free(mx);
    snow_grid_free(my);
}
END_TEST

START_TEST(slab_matches_single_scattering_closed_form)
{
    check_slab(0.25, 12, 0.25, 0.1, 4);   /* tau 3: nearly semi-infinite */
    check_slab(0.1, 6, 0.25, 0.1, 4);     /* tau 0.6: a thin, translucent slab */
    check_slab(0.25, 12, 0.0, 0.5, 1);
    check_slab(0.5, 8, -0.3, 0.25, 2);
    /* The default snow (optical depth 3 per voxel) at both presets' steps. */
    check_slab(3.0, 8, 0.25, 0.5, 1);
    check_slab(3.0, 8, 0.25, 0.25, 8);
    check_slab(1.0, 8, 0.85, 0.5, 1);
}
END_TEST

/* Issue 12: the light sweep overestimated the sun's depth whenever its
 * slice axis was not along the density gradient (-8 % at 30 degrees, -49 %
 * at 5 on a slab; a wall lit from the east was wrong at 60). Every sun
 * direction, both presets, a translucent and the default snow. */
START_TEST(slab_matches_closed_form_for_every_sun)
{
    static const double elevations[] = {5, 10, 20, 40, 60, 90};
    static const double azimuths[] = {0, 45, 120, 250};
    static const double sigmas[] = {3.0, 1.0};
    for (int k = 0; k < 2; ++k)
        for (int e = 0; e < 6; ++e)
            for (int a = 0; a < 4; ++a) {
                double err[2];
                layer_error(2, 32, 2, 6, sigmas[k], azimuths[a], elevations[e], err);
                for (int q = 0; q < 2; ++q)
                    ck_assert_msg(fabs(err[q]) < 0.01, "sigma %g, sun %g/%g, %s: %+.2f %% off the closed form",
                                  sigmas[k], azimuths[a], elevations[e], q ? "final" : "draft", 100 * err[q]);
            }
}
END_TEST

START_TEST(wall_lit_from_the_east_matches_closed_form)
{
    static const double suns[][2] = {{90, 5}, {90, 30}, {90, 60}, {90, 80}, {60, 30}, {120, 60}};
    static const double sigmas[] = {3.0, 1.0};
    for (int k = 0; k < 2; ++k)
        for (int s = 0; s < 6; ++s) {
            double err[2];
            layer_error(0, 32, 2, 6, sigmas[k], suns[s][0], suns[s][1], err);
            for (int q = 0; q < 2; ++q)
                ck_assert_msg(fabs(err[q]) < 0.01, "wall, sigma %g, sun %g/%g, %s: %+.2f %% off the closed form",
                              sigmas[k], suns[s][0], suns[s][1], q ? "final" : "draft", 100 * err[q]);
        }
}
END_TEST

/* Radiance of the centre pixel of a 3x3 narrow view from `from` to `at`. */
static double centre_radiance(snow_render_ctx *c, const double from[3], const double at[3])
{
    snow_render_camera cam;
    memcpy(cam.position, from, sizeof cam.position);
    memcpy(cam.look_at, at, sizeof cam.look_at);
    cam.fov = 1.0;
    cam.width = cam.height = 3;
    float rad[27];
    ck_assert_msg(snow_render_draw_radiance(c, &cam, rad) == SNOW_OK, "%s", snow_last_error());
    return rad[12];
}

/* Issue 14: objects from their triangles. A smooth cylinder lit from the
 * east and seen from the south: every pixel across it is Lambert with the
 * true radial normal (analytic ray-cylinder hit); the voxel staircase of
 * the same cylinder is far off. */
START_TEST(triangles_shade_a_cylinder_smoothly)
{
    double worst[2] = {0, 0};
    for (int tri = 0; tri < 2; ++tri) {
        snow_grid *g = test_grid_new(32, 32, 24, 1.0);
        for (int z = 2; z < 22; ++z)
            for (int y = 0; y < 32; ++y)
                for (int x = 0; x < 32; ++x)
                    if ((x + 0.5 - 16) * (x + 0.5 - 16) + (y + 0.5 - 16) * (y + 0.5 - 16) < 49.0)
                        g->material[snow_index(g, x, y, z)] = SNOW_OBJECT;
        if (tri) {
            surface_mesh *m = test_mesh_new();
            const double base[3] = {16, 16, 2};
            surface_frustum(m, base, 7, 7, 20, 96, SNOW_OBJECT);
            mesh_store(g, m);
        }
        snow_render_def d = plain_def();
        d.sun_azimuth = 90.0;
        d.sun_elevation = 1.0;
        d.sky_directions = 1;
        snow_render_ctx *c;
        ck_assert_msg(snow_render_prepare(g, &d, &c) == SNOW_OK, "%s", snow_last_error());
        ck_assert(tri ? c->mesh != NULL : c->mesh == NULL);
        /* Rays along +y at height 12, x across the lit half. */
        for (double x = 16.2; x < 22.6; x += 0.4) {
            const double from[3] = {x, -60.0, 12.0}, at[3] = {x, 16.0, 12.0};
            double L = centre_radiance(c, from, at);
            double yh = 16.0 - sqrt(49.0 - (x - 16.0) * (x - 16.0));
            double n[3] = {(x - 16.0) / 7.0, (yh - 16.0) / 7.0, 0.0};
            double expected = d.object_albedo[0] * (n[0] * c->sun_dir[0] + n[1] * c->sun_dir[1]);
            worst[tri] = fmax(worst[tri], fabs(L - expected) / d.object_albedo[0]);
        }
        snow_render_free(c);
        snow_grid_free(g);
    }
    /* 96 facets: the interpolated normal is within ~1e-3 of the radial one. */
    ck_assert_msg(worst[1] < 0.01, "triangles: Lambert off by %g of the albedo", worst[1]);
    ck_assert_msg(worst[0] > 0.05, "voxels were expected to be off (staircase), got %g", worst[0]);
}
END_TEST

/* Snow on a block's flat top, black (albedo 0) so only the stone shows:
 * the stone under it gets the sun through the snow's depth along the sun
 * (tau / mu0) and is seen through the snow's depth along the view (tau):
 * L = rho mu0 e^(-tau/mu0) e^(-tau), tau from the marcher's own density.
 * Snow sits on the top face: no gap (tau is the whole layer's) and no
 * voxel face in front of it. */
START_TEST(triangles_under_snow_match_the_attenuated_closed_form)
{
    snow_grid *g = test_grid_new(40, 40, 24, 1.0);
    for (int z = 0; z < 24; ++z)
        for (int y = 0; y < 40; ++y)
            for (int x = 0; x < 40; ++x)
                g->material[snow_index(g, x, y, z)] = z < 12 ? SNOW_OBJECT : (z < 16 ? SNOW_SNOW : SNOW_AIR);
    surface_mesh *m = test_mesh_new();
    const double lo[3] = {0, 0, 0}, hi[3] = {40, 40, 12};
    surface_box(m, lo, hi, SNOW_OBJECT);
    mesh_store(g, m);
    snow_render_def d = plain_def();
    d.optical_depth = 0.1;
    d.albedo = 0.0;
    d.sky_directions = 1;
    d.step = 0.05;
    d.sun_azimuth = 250.0;
    const double elevations[] = {60.0, 20.0};
    for (int e = 0; e < 2; ++e) {
        d.sun_elevation = elevations[e];
        snow_render_ctx *c;
        ck_assert_msg(snow_render_prepare(g, &d, &c) == SNOW_OK, "%s", snow_last_error());
        double tau = 0.0;
        for (double z = 12.0 + 0.5e-3; z < 24.0; z += 1e-3) tau += render_sigma_smooth(c, (double[3]){26.0, 24.0, z}) * 1e-3;
        ck_assert_msg(tau > 0.3 && tau < 0.45, "the layer's depth %g", tau);
        const double mu0 = sin(elevations[e] * PI / 180.0);
        const double expected = d.object_albedo[0] * mu0 * exp(-tau / mu0) * exp(-tau);
        const double L = centre_radiance(c, (double[3]){26.0, 24.0, 60.0}, (double[3]){26.0, 24.0, 0.0});
        ck_assert_msg(fabs(L / expected - 1.0) < 0.01, "sun %g up: L %g, expected %g (%+.2f %%)", elevations[e], L,
                      expected, 100 * (L / expected - 1.0));
        snow_render_free(c);
    }
    snow_grid_free(g);
}
END_TEST

/* A block on the ground under a low western sun: the triangles' shadow
 * falls on the snow east of it (the sun visibility is 0 there and 1 to the
 * west), the snow there is darker than in the sun, and the picture is the
 * same bytes for 1 and 2 threads. */
START_TEST(triangles_cast_shadows_on_the_snow)
{
    surface_mesh *m;
    snow_grid *g = garden(1, &m);
    snow_render_def d = plain_def();
    d.sun_azimuth = 270.0;
    d.sun_elevation = 30.0;
    d.sky_directions = 4;
    snow_render_ctx *c;
    ck_assert_msg(snow_render_prepare(g, &d, &c) == SNOW_OK, "%s", snow_last_error());
    /* The block spans x 10..22, y 10..22, z 2..14 (cap to 17): its shadow
     * reaches ~ 14 / tan 30 = 24 voxels east along the snow at z 3. */
    ck_assert_float_eq_tol(c->sun_vis[render_index(c, 26, 16, 3)], 0.0, 1e-6);
    ck_assert_float_eq_tol(c->sun_vis[render_index(c, 6, 16, 3)], 1.0, 1e-6);
    ck_assert_float_eq_tol(c->sun_vis[render_index(c, 26, 4, 3)], 1.0, 1e-6);
    const double shade = centre_radiance(c, (double[3]){26.5, 16.5, 60}, (double[3]){26.5, 16.5, 0});
    const double sun = centre_radiance(c, (double[3]){26.5, 4.5, 60}, (double[3]){26.5, 4.5, 0});
    ck_assert_msg(shade < 0.2 * sun, "shadow %g vs sun %g", shade, sun);
    snow_render_free(c);
    uint8_t *img[2];
    for (int t = 0; t < 2; ++t) {
        snow_render_def q = snow_render_def_default();
        ck_assert_int_eq(snow_render_view(g, SNOW_RENDER_VIEW_ISO, &q), SNOW_OK);
        q.camera.width = 48;
        q.camera.height = 32;
        q.spp = 2;
        q.threads = t + 1;
        img[t] = malloc(48 * 32 * 3);
        ck_assert_msg(snow_render_image(g, &q, img[t]) == SNOW_OK, "%s", snow_last_error());
    }
    ck_assert(memcmp(img[0], img[1], 48 * 32 * 3) == 0);
    free(img[0]);
    free(img[1]);
    snow_grid_free(g);
}
END_TEST

START_TEST(bad_surface_arrays_fail_clearly)
{
    surface_mesh *m;
    snow_grid *g = garden(1, &m);
    m->t[5][1] = m->nv + 3;
    mesh_store(g, m);
    snow_render_def d = plain_def();
    snow_render_ctx *c = NULL;
    ck_assert_int_eq(snow_render_prepare(g, &d, &c), SNOW_ERR_FORMAT);
    ck_assert_ptr_null(c);
    ck_assert_msg(strstr(snow_last_error(), "surface/triangles[5]") != NULL, "%s", snow_last_error());
    m->t[5][1] = 0;
    m->part_material[1] = SNOW_SNOW;
    mesh_store(g, m);
    ck_assert_int_eq(snow_render_prepare(g, &d, &c), SNOW_ERR_FORMAT);
    ck_assert_msg(strstr(snow_last_error(), "part_material[1]") != NULL, "%s", snow_last_error());
    snow_grid_drop_array(g, "surface/normals");
    ck_assert_int_eq(snow_render_prepare(g, &d, &c), SNOW_ERR_FORMAT);
    ck_assert_msg(strstr(snow_last_error(), "surface/normals") != NULL, "%s", snow_last_error());
    snow_grid_free(g);
}
END_TEST

START_TEST(light_volume_transmittance_is_exp_minus_tau)
{
    /* A laterally uniform slab; the sun 60 degrees up, so slices run along
     * z and the sweep is exact: tau below = sigma * thickness / sin(60). */
    snow_grid *g = slab(48, 32, 12, 24);
    snow_render_def d = plain_def();
    d.optical_depth = 0.25;
    d.sun_azimuth = 30.0;
    d.sun_elevation = 60.0;
    snow_render_ctx *c;
    ck_assert_int_eq(snow_render_prepare(g, &d, &c), SNOW_OK);
    double expected = 0.25 * 12 / sin(60.0 * PI / 180.0);
    /* Far from the faces the sun enters through (it is in the north-east). */
    for (int z = 2; z < 10; z += 3) {
        double tau = c->tau_sun[render_index(c, 8, 8, z)];
        ck_assert_msg(fabs(tau - expected) < 1e-4 * expected, "tau %g, expected %g", tau, expected);
        double T = exp(-render_sun_depth(c, (double[3]){8.3, 8.6, z + 0.7}, 0.0));
        ck_assert_msg(fabs(T - exp(-expected)) < 1e-4, "T %g, expected %g", T, exp(-expected));
    }
    /* Above the slab the sun is unobstructed. */
    ck_assert_float_eq_tol(c->tau_sun[render_index(c, 8, 8, 30)], 0.0, 1e-6);
    snow_render_free(c);
    snow_grid_free(g);
}
END_TEST

START_TEST(view_transmittance_is_exp_minus_tau)
{
    /* A black absorbing slab (albedo 0) in front of the sky: the pixel is
     * the background times exp(-tau). */
    snow_grid *g = slab(16, 40, 10, 22);
    snow_render_def d = plain_def();
    d.albedo = 0.0;
    d.optical_depth = 0.1;
    d.sun_elevation = -10.0;
    for (int k = 0; k < 3; ++k) d.sky_color[k] = 0.5;
    d.step = 0.1;
    d.spp = 4;
    look_down(&d, g, 3);
    snow_render_ctx *c;
    ck_assert_int_eq(snow_render_prepare(g, &d, &c), SNOW_OK);
    float rad[27];
    ck_assert_int_eq(snow_render_draw_radiance(c, &d.camera, rad), SNOW_OK);
    double expected = 1.25 * 0.5 * exp(-0.1 * 12);
    ck_assert_msg(fabs(rad[12] / expected - 1.0) < 0.01, "L %g, expected %g", rad[12], expected);
    snow_render_free(c);
    snow_grid_free(g);
}
END_TEST

static uint8_t *render_lantern(int threads, int skipping, int spp)
{
    snow_grid *g = small_lantern();
    snow_render_def d = snow_render_def_default();
    ck_assert_int_eq(snow_render_view(g, SNOW_RENDER_VIEW_ISO, &d), SNOW_OK);
    d.camera.width = 64;
    d.camera.height = 48;
    d.threads = threads;
    d.empty_space_skipping = skipping;
    d.spp = spp;
    uint8_t *img = malloc(64 * 48 * 3);
    ck_assert_msg(snow_render_image(g, &d, img) == SNOW_OK, "%s", snow_last_error());
    snow_grid_free(g);
    return img;
}

START_TEST(same_picture_for_any_thread_count)
{
    uint8_t *one = render_lantern(1, 1, 2), *two = render_lantern(2, 1, 2);
    ck_assert_int_eq(memcmp(one, two, 64 * 48 * 3), 0);
    /* Not a blank picture: the lantern's snow is bright, the stone darker. */
    int bright = 0, dark = 0;
    for (int i = 0; i < 64 * 48; ++i) {
        int sum = one[3 * i] + one[3 * i + 1] + one[3 * i + 2];
        bright += sum > 600;
        dark += sum < 200;
    }
    ck_assert_int_gt(bright, 50);
    ck_assert_int_gt(dark, 5);
    free(one);
    free(two);
}
END_TEST

START_TEST(empty_space_skipping_changes_nothing)
{
    uint8_t *on = render_lantern(2, 1, 1), *off = render_lantern(2, 0, 1);
    ck_assert_int_eq(memcmp(on, off, 64 * 48 * 3), 0);
    free(on);
    free(off);
}
END_TEST

START_TEST(octaves_only_add_light)
{
    snow_grid *g = small_lantern();
    snow_render_def d = snow_render_def_default();
    ck_assert_int_eq(snow_render_view(g, SNOW_RENDER_VIEW_FRONT, &d), SNOW_OK);
    d.camera.width = 32;
    d.camera.height = 24;
    d.g = 0.85;
    float one[32 * 24 * 3], three[32 * 24 * 3];
    snow_render_ctx *c;
    ck_assert_int_eq(snow_render_prepare(g, &d, &c), SNOW_OK);
    ck_assert_int_eq(snow_render_draw_radiance(c, &d.camera, one), SNOW_OK);
    snow_render_free(c);
    d.octaves = 3;
    ck_assert_int_eq(snow_render_prepare(g, &d, &c), SNOW_OK);
    ck_assert_int_eq(snow_render_draw_radiance(c, &d.camera, three), SNOW_OK);
    snow_render_free(c);
    double gain = 0.0;
    for (int i = 0; i < 32 * 24 * 3; ++i) {
        ck_assert_msg(three[i] >= one[i], "pixel %d: %g < %g", i, three[i], one[i]);
        gain += three[i] - one[i];
    }
    ck_assert(gain > 0.0);
    snow_grid_free(g);
}
END_TEST

START_TEST(phase_is_normalised)
{
    const double gs[] = {-0.5, 0.0, 0.25, 0.85};
    for (int k = 0; k < 4; ++k) {
        /* (1/2) integral over mu in [-1, 1] of p: Simpson, 2e5 intervals. */
        const int n = 200000;
        double s = 0.0;
        for (int i = 0; i <= n; ++i) {
            double mu = -1.0 + 2.0 * i / n;
            double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
            s += w * render_phase_hg(gs[k], mu);
        }
        s *= (2.0 / n) / 3.0 * 0.5;
        ck_assert_msg(fabs(s - 1.0) < 1e-6, "g %g: integral %g", gs[k], s);
    }
}
END_TEST

START_TEST(sky_directions_are_in_the_upper_hemisphere)
{
    double mean_z = 0.0;
    for (int i = 0; i < 64; ++i) {
        double d[3];
        render_sky_direction(i, 64, d);
        ck_assert(d[2] > 0.0);
        ck_assert(fabs(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - 1.0) < 1e-12);
        mean_z += d[2] / 64;
    }
    /* Cosine-distributed: E[cos] = 2/3. */
    ck_assert_msg(fabs(mean_z - 2.0 / 3.0) < 0.01, "mean cos %g", mean_z);
}
END_TEST

/* 20000 samples of the value noise along a skew line. */
static void noise_samples(double *v, int n)
{
    snow_grid *g = test_grid_new(8, 8, 8, 1.0);
    snow_render_def d = snow_render_def_default();
    d.camera.position[0] = d.camera.position[1] = 4.0;
    d.camera.position[2] = 20.0;
    d.camera.look_at[0] = d.camera.look_at[1] = 4.0;
    d.camera.look_at[2] = 0.0;
    snow_render_ctx *c;
    ck_assert_int_eq(snow_render_prepare(g, &d, &c), SNOW_OK);
    for (int i = 0; i < n; ++i) v[i] = render_noise(c->noise, 0.37 * i, 0.61 * i + 3.1, 0.13 * i + 7.7);
    snow_render_free(c);
    snow_grid_free(g);
}

enum { NOISE_SAMPLES = 20000 };

START_TEST(noise_is_bounded)
{
    static double v[NOISE_SAMPLES];
    noise_samples(v, NOISE_SAMPLES);
    for (int i = 0; i < NOISE_SAMPLES; ++i) ck_assert(v[i] >= -1.0 && v[i] <= 1.0);
}
END_TEST

START_TEST(noise_is_centred)
{
    static double v[NOISE_SAMPLES];
    noise_samples(v, NOISE_SAMPLES);
    double mean = 0.0;
    for (int i = 0; i < NOISE_SAMPLES; ++i) mean += v[i] / NOISE_SAMPLES;
    ck_assert_msg(fabs(mean) < 0.02, "mean %g", mean);
}
END_TEST

static void sun_angles(double lat, int day, double hour, double *az, double *el)
{
    double dir[3];
    ck_assert_int_eq(snow_sun_direction(lat, day, hour, dir), SNOW_OK);
    *az = atan2(dir[0], dir[1]) * 180.0 / PI;
    if (*az < 0.0) *az += 360.0;
    *el = asin(dir[2]) * 180.0 / PI;
}

START_TEST(sun_from_the_melt_history)
{
    snow_grid *g = test_grid_new(8, 8, 8, 1.0);
    double az = -1, el = -1;
    ck_assert_int_eq(snow_render_sun_from_history(g, &az, &el), 0);
    ck_assert(az == -1 && el == -1);
    snow_history_entry *e;
    ck_assert_int_eq(snow_grid_history_append(g, "melt", &e), SNOW_OK);
    snow_history_set_double(e, "latitude", 39.7);
    snow_history_set_int(e, "day", 15);
    snow_history_set_double(e, "start_hour", 9.0);
    /* Without a melt clock the grid clock counts: 09:00 + 3 h. */
    snow_grid_set_clock(g, 3.0 * 3600.0, 30);
    double az12, el12;
    sun_angles(39.7, 15, 12.0, &az12, &el12);
    ck_assert_int_eq(snow_render_sun_from_history(g, &az, &el), 1);
    ck_assert_double_eq_tol(az, az12, 1e-9);
    ck_assert_double_eq_tol(el, el12, 1e-9);
    ck_assert(fabs(az - 180.0) < 1.0);   /* solar noon: due south */
    /* The melt clock wins over the grid clock: 09:00 + 1 h. */
    const double clock[2] = {3600.0, 10.0};
    const int64_t two = 2;
    ck_assert_int_eq(snow_grid_set_array(g, "melt/clock", SNOW_DTYPE_F64, 1, &two, clock), SNOW_OK);
    double az10, el10;
    sun_angles(39.7, 15, 10.0, &az10, &el10);
    ck_assert_int_eq(snow_render_sun_from_history(g, &az, &el), 1);
    ck_assert_double_eq_tol(az, az10, 1e-9);
    ck_assert(az < 180.0 && el < el12);   /* morning: south-east and lower */
    /* Angles the melt stage stored win over the clock. */
    snow_history_set_double(e, "sun_azimuth", 100.0);
    snow_history_set_double(e, "sun_elevation", 20.0);
    ck_assert_int_eq(snow_render_sun_from_history(g, &az, &el), 1);
    ck_assert(az == 100.0 && el == 20.0);
    snow_grid_free(g);
}
END_TEST

static void expect_error(const snow_grid *g, const snow_render_def *d, snow_status code, const char *text)
{
    uint8_t img[3 * 16];
    snow_status rc = snow_render_image(g, d, img);
    ck_assert_int_eq(rc, code);
    ck_assert_msg(strstr(snow_last_error(), text) != NULL, "message '%s' lacks '%s'", snow_last_error(), text);
}

/* The small lantern and a valid 4x4 iso view of it. */
static snow_grid *lantern_view(snow_render_def *d)
{
    snow_grid *g = small_lantern();
    *d = snow_render_def_default();
    ck_assert_int_eq(snow_render_view(g, SNOW_RENDER_VIEW_ISO, d), SNOW_OK);
    d->camera.width = 4;
    d->camera.height = 4;
    return g;
}

START_TEST(a_camera_inside_an_object_fails_clearly)
{
    snow_render_def bad;
    snow_grid *g = lantern_view(&bad);
    /* The lantern's shaft: the grid centre, a quarter up. */
    bad.camera.position[0] = bad.camera.position[1] = 0.32;
    bad.camera.position[2] = 0.16;
    expect_error(g, &bad, SNOW_ERR_ARGUMENT, "inside an OBJECT voxel");
    snow_grid_free(g);
}
END_TEST

START_TEST(a_camera_inside_the_ground_fails_clearly)
{
    snow_render_def bad;
    snow_grid *g = lantern_view(&bad);
    bad.camera.position[2] = 0.01;
    bad.camera.position[0] = bad.camera.position[1] = 0.05;
    expect_error(g, &bad, SNOW_ERR_ARGUMENT, "inside a GROUND voxel");
    snow_grid_free(g);
}
END_TEST

START_TEST(a_bad_image_size_fails_clearly)
{
    snow_render_def d, bad;
    snow_grid *g = lantern_view(&d);
    bad = d;
    bad.camera.width = 0;
    expect_error(g, &bad, SNOW_ERR_ARGUMENT, "width = 0 pixels is outside the allowed range 1..16384");
    bad = d;
    bad.camera.height = 0;
    expect_error(g, &bad, SNOW_ERR_ARGUMENT, "height = 0");
    snow_grid_free(g);
}
END_TEST

START_TEST(a_degenerate_camera_fails_clearly)
{
    snow_render_def d, bad;
    snow_grid *g = lantern_view(&d);
    bad = d;
    memcpy(bad.camera.look_at, bad.camera.position, sizeof bad.camera.look_at);
    expect_error(g, &bad, SNOW_ERR_ARGUMENT, "must differ from its position");
    bad = d;
    bad.camera.fov = 0.0;
    expect_error(g, &bad, SNOW_ERR_ARGUMENT, "fov = 0 degrees");
    snow_grid_free(g);
}
END_TEST

START_TEST(bad_render_parameters_fail_clearly)
{
    snow_render_def d, bad;
    snow_grid *g = lantern_view(&d);
    bad = d;
    bad.albedo = 1.5;
    expect_error(g, &bad, SNOW_ERR_ARGUMENT, "albedo = 1.5 is outside the allowed range 0..1");
    bad = d;
    bad.spp = 0;
    expect_error(g, &bad, SNOW_ERR_ARGUMENT, "spp = 0");
    bad = d;
    bad.step = 2.0;
    expect_error(g, &bad, SNOW_ERR_ARGUMENT, "step = 2");
    snow_grid_free(g);
}
END_TEST

START_TEST(an_uninitialised_def_fails_clearly)
{
    snow_render_def bad;
    snow_grid *g = lantern_view(&bad);
    bad.cookie = 0;
    expect_error(g, &bad, SNOW_ERR_DEF, "not initialised");
    snow_grid_free(g);
}
END_TEST

START_TEST(a_camera_inside_snow_is_allowed)
{
    /* Inside snow is allowed: the camera then sees the snow around it. */
    snow_render_def bad;
    snow_grid *g = lantern_view(&bad);
    uint8_t img[3 * 16];
    bad.camera.position[0] = bad.camera.position[1] = 0.05;
    bad.camera.position[2] = 0.045;   /* the 2-voxel layer on the 1-voxel ground */
    ck_assert_msg(snow_render_image(g, &bad, img) == SNOW_OK, "%s", snow_last_error());
    snow_grid_free(g);
}
END_TEST

START_TEST(unknown_presets_are_refused)
{
    snow_render_def bad;
    snow_grid *g = lantern_view(&bad);
    ck_assert_int_eq(snow_render_set_quality(&bad, (snow_render_quality)5), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_render_view(g, (snow_render_view_kind)7, &bad), SNOW_ERR_ARGUMENT);
    snow_grid_free(g);
}
END_TEST

START_TEST(png_is_written_atomically)
{
    uint8_t rgb[2 * 3 * 3];
    for (int i = 0; i < 18; ++i) rgb[i] = (uint8_t)(i * 14);
    const char *path = SNOW_TEST_PATH("render.png");
    ck_assert_msg(snow_png_save(path, 3, 2, rgb, "k=v") == SNOW_OK, "%s", snow_last_error());
    FILE *f = fopen(path, "rb");
    ck_assert_ptr_nonnull(f);
    unsigned char sig[8];
    ck_assert_int_eq(fread(sig, 1, 8, f), 8);
    fclose(f);
    ck_assert_int_eq(memcmp(sig, "\x89PNG\r\n\x1a\n", 8), 0);
    unlink(path);
    ck_assert_int_eq(snow_png_save(SNOW_TEST_PATH("no_such_dir/x.png"), 3, 2, rgb, NULL), SNOW_ERR_IO);
    ck_assert_int_eq(snow_png_save(path, 0, 2, rgb, NULL), SNOW_ERR_ARGUMENT);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("render");
    TCase *t = tcase_create("render");
    tcase_set_timeout(t, 120);
    tcase_add_test(t, empty_scene_is_background);
    tcase_add_test(t, slab_matches_single_scattering_closed_form);
    tcase_add_test(t, slab_matches_closed_form_for_every_sun);
    tcase_add_test(t, wall_lit_from_the_east_matches_closed_form);
    tcase_add_test(t, triangles_shade_a_cylinder_smoothly);
    tcase_add_test(t, triangles_under_snow_match_the_attenuated_closed_form);
    tcase_add_test(t, triangles_cast_shadows_on_the_snow);
    tcase_add_test(t, bad_surface_arrays_fail_clearly);
    tcase_add_test(t, light_volume_transmittance_is_exp_minus_tau);
    tcase_add_test(t, light_sweep_is_mirror_symmetric);
    tcase_add_test(t, view_transmittance_is_exp_minus_tau);
    tcase_add_test(t, same_picture_for_any_thread_count);
    tcase_add_test(t, empty_space_skipping_changes_nothing);
    tcase_add_test(t, octaves_only_add_light);
    tcase_add_test(t, phase_is_normalised);
    tcase_add_test(t, sky_directions_are_in_the_upper_hemisphere);
    tcase_add_test(t, noise_is_bounded);
    tcase_add_test(t, noise_is_centred);
    tcase_add_test(t, sun_from_the_melt_history);
    tcase_add_test(t, a_camera_inside_an_object_fails_clearly);
    tcase_add_test(t, a_camera_inside_the_ground_fails_clearly);
    tcase_add_test(t, a_bad_image_size_fails_clearly);
    tcase_add_test(t, a_degenerate_camera_fails_clearly);
    tcase_add_test(t, bad_render_parameters_fail_clearly);
    tcase_add_test(t, an_uninitialised_def_fails_clearly);
    tcase_add_test(t, a_camera_inside_snow_is_allowed);
    tcase_add_test(t, unknown_presets_are_refused);
    tcase_add_test(t, png_is_written_atomically);
    suite_add_tcase(s, t);
    return s;
}

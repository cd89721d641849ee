/* Render times with the objects' triangles on and off (issue 14.4).
 *
 *   build/bench/render/bench_render_triangles SCENE.h5 [REPS] [PNG_PREFIX]
 *
 * SCENE.h5 is a built-in lantern (bench_render.py's lantern with its
 * accumulated crown, or any `snowtool scene lantern` output). Until the
 * mesh stage writes the built-in scenes' surfaces, this tessellates the
 * lantern's primitives (data/scenes.inc: boxes, frustums, the finial's
 * sphere; the fire box with its windows as six boxes) into the grid's
 * surface arrays. Draft and final 1280x720 iso frames, 2 threads, the two
 * variants interleaved in one run (the machine is shared: compare the
 * ratio); prints CSV rows: variant, quality, median wall s, median CPU s. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "snow/grid.h"
#include "snow/io.h"
#include "snow/render.h"
#include "snow/scene.h"

enum { MAX_V = 200000, MAX_T = 400000 };

typedef struct mesh {
    int nv, nt, np;
    float (*v)[3], (*n)[3];
    int32_t (*t)[3], *part;
    uint8_t part_material[64];
} mesh;

static int vertex(mesh *m, double x, double y, double z, double nx, double ny, double nz)
{
    double len = sqrt(nx * nx + ny * ny + nz * nz);
    if (len == 0.0) len = 1.0, nz = 1.0;
    m->v[m->nv][0] = (float)x, m->v[m->nv][1] = (float)y, m->v[m->nv][2] = (float)z;
    m->n[m->nv][0] = (float)(nx / len), m->n[m->nv][1] = (float)(ny / len), m->n[m->nv][2] = (float)(nz / len);
    return m->nv++;
}

static void tri(mesh *m, int a, int b, int c)
{
    m->t[m->nt][0] = a, m->t[m->nt][1] = b, m->t[m->nt][2] = c;
    m->part[m->nt++] = m->np - 1;
}

static void box(mesh *m, const double lo[3], const double hi[3], uint8_t material)
{
    m->part_material[m->np++] = material;
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
            const int u = (axis + 1) % 3, w = (axis + 2) % 3;
            double nrm[3] = {0, 0, 0};
            nrm[axis] = side ? 1 : -1;
            int q[4];
            for (int k = 0; k < 4; ++k) {
                double p[3];
                p[axis] = side ? hi[axis] : lo[axis];
                p[u] = (k == 1 || k == 2) ? hi[u] : lo[u];
                p[w] = k >= 2 ? hi[w] : lo[w];
                q[k] = vertex(m, p[0], p[1], p[2], nrm[0], nrm[1], nrm[2]);
            }
            if (side) {
                tri(m, q[0], q[1], q[2]);
                tri(m, q[0], q[2], q[3]);
            } else {
                tri(m, q[0], q[2], q[1]);
                tri(m, q[0], q[3], q[2]);
            }
        }
}

/* Frustum on base b, radii r0 (bottom) and r1 (top), height h: smooth side
 * (normals of the cone), flat caps. */
static void frustum(mesh *m, const double b[3], double r0, double r1, double h, int seg)
{
    m->part_material[m->np++] = 2;
    const double PI2 = 6.28318530717958647692, slope = (r0 - r1) / h;
    const int top = vertex(m, b[0], b[1], b[2] + h, 0, 0, 1), bot = vertex(m, b[0], b[1], b[2], 0, 0, -1);
    for (int i = 0; i < seg; ++i) {
        double a0 = PI2 * i / seg, a1 = PI2 * (i + 1) / seg, c0 = cos(a0), s0 = sin(a0), c1 = cos(a1), s1 = sin(a1);
        int p0 = vertex(m, b[0] + r0 * c0, b[1] + r0 * s0, b[2], c0, s0, slope);
        int p1 = vertex(m, b[0] + r0 * c1, b[1] + r0 * s1, b[2], c1, s1, slope);
        int q0 = vertex(m, b[0] + r1 * c0, b[1] + r1 * s0, b[2] + h, c0, s0, slope);
        int q1 = vertex(m, b[0] + r1 * c1, b[1] + r1 * s1, b[2] + h, c1, s1, slope);
        tri(m, p0, p1, q1);
        if (r1 > 0) tri(m, p0, q1, q0);
        if (r1 > 0) {
            int u0 = vertex(m, b[0] + r1 * c0, b[1] + r1 * s0, b[2] + h, 0, 0, 1);
            int u1 = vertex(m, b[0] + r1 * c1, b[1] + r1 * s1, b[2] + h, 0, 0, 1);
            tri(m, top, u0, u1);
        }
        int d0 = vertex(m, b[0] + r0 * c0, b[1] + r0 * s0, b[2], 0, 0, -1);
        int d1 = vertex(m, b[0] + r0 * c1, b[1] + r0 * s1, b[2], 0, 0, -1);
        tri(m, bot, d1, d0);
    }
}

static void sphere(mesh *m, const double c[3], double r, int seg)
{
    m->part_material[m->np++] = 2;
    const double PI = 3.14159265358979323846;
    const int rings = seg / 2, first = m->nv;
    for (int j = 0; j <= rings; ++j)
        for (int i = 0; i <= seg; ++i) {
            double th = PI * j / rings, ph = 2 * PI * i / seg;
            double d[3] = {sin(th) * cos(ph), sin(th) * sin(ph), -cos(th)};
            vertex(m, c[0] + r * d[0], c[1] + r * d[1], c[2] + r * d[2], d[0], d[1], d[2]);
        }
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < seg; ++i) {
            int a = first + j * (seg + 1) + i, b = a + 1, cc = a + seg + 1, d = cc + 1;
            if (j > 0) tri(m, a, b, d);
            if (j < rings - 1) tri(m, a, d, cc);
        }
}

typedef struct part_def {
    const char *scene;
    int shape, material;
    double p[8];
} part_def;

enum { BOX, FRUSTUM, SPHERE };
#define SNOW_AIR 0
#define SNOW_OBJECT 2
static const part_def parts[] = {
#define PART(scene, shape, material, a, b, c, d, e, f, g, h) {scene, shape, material, {a, b, c, d, e, f, g, h}},
#include "scenes.inc"
#undef PART
};

/* The lantern's surface, in metres, for a grid of edge `edge` m whose ground
 * is `ground` m thick. The fire box and its windows become six boxes. */
static void lantern(mesh *m, double edge, double ground)
{
    const double glo[3] = {0, 0, 0}, ghi[3] = {edge, edge, ground};
    box(m, glo, ghi, 3);
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; ++i) {
        const part_def *pt = &parts[i];
        if (strcmp(pt->scene, "lantern") != 0 || pt->material == SNOW_AIR) continue;
        const double *p = pt->p;
        const double at[3] = {p[0] * edge, p[1] * edge, ground + p[2] * edge};
        if (pt->shape == FRUSTUM) {
            frustum(m, at, p[3] * edge, p[4] * edge, p[5] * edge, 96);
        } else if (pt->shape == SPHERE) {
            sphere(m, at, p[3] * edge, 48);
        } else {
            /* The fire box minus the two window boxes (from scenes.inc). */
            const double x0 = p[0], x1 = p[3], z0 = p[2], z1 = p[5], wz0 = 0.40, wz1 = 0.47, w0 = 0.46, w1 = 0.54;
            const double slabs[2][2] = {{z0, wz0}, {wz1, z1}};
            for (int s = 0; s < 2; ++s) {
                double lo[3] = {x0 * edge, x0 * edge, ground + slabs[s][0] * edge};
                double hi[3] = {x1 * edge, x1 * edge, ground + slabs[s][1] * edge};
                box(m, lo, hi, SNOW_OBJECT);
            }
            const double cols[2][2] = {{x0, w0}, {w1, x1}};
            for (int a = 0; a < 2; ++a)
                for (int b = 0; b < 2; ++b) {
                    double lo[3] = {cols[a][0] * edge, cols[b][0] * edge, ground + wz0 * edge};
                    double hi[3] = {cols[a][1] * edge, cols[b][1] * edge, ground + wz1 * edge};
                    box(m, lo, hi, SNOW_OBJECT);
                }
        }
    }
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s SCENE.h5 [REPS] [PNG_PREFIX]\n", argv[0]);
        return 2;
    }
    const int reps = argc > 2 ? atoi(argv[2]) : 3;
    snow_grid *with = NULL, *without = NULL;
    if (snow_grid_load(argv[1], NULL, &without) != SNOW_OK || snow_grid_load(argv[1], NULL, &with) != SNOW_OK) {
        fprintf(stderr, "%s\n", snow_last_error());
        return 3;
    }
    int nx, ny, nz;
    snow_grid_shape(with, &nx, &ny, &nz);
    const double d = snow_grid_voxel_size(with), edge = nx * d;
    mesh m = {0};
    m.v = malloc(sizeof *m.v * MAX_V);
    m.n = malloc(sizeof *m.n * MAX_V);
    m.t = malloc(sizeof *m.t * MAX_T);
    m.part = malloc(sizeof *m.part * MAX_T);
    /* The ground slab of the built-in scenes: round(0.04 n) voxels. */
    lantern(&m, edge, lround(0.04 * nx) * d);
    int64_t sv[2] = {m.nv, 3}, st[2] = {m.nt, 3}, sp[1] = {m.nt}, sm[1] = {m.np};
    if (snow_grid_set_array(with, "surface/vertices", SNOW_DTYPE_F32, 2, sv, m.v) != SNOW_OK ||
        snow_grid_set_array(with, "surface/normals", SNOW_DTYPE_F32, 2, sv, m.n) != SNOW_OK ||
        snow_grid_set_array(with, "surface/triangles", SNOW_DTYPE_I32, 2, st, m.t) != SNOW_OK ||
        snow_grid_set_array(with, "surface/part", SNOW_DTYPE_I32, 1, sp, m.part) != SNOW_OK ||
        snow_grid_set_array(with, "surface/part_material", SNOW_DTYPE_U8, 1, sm, m.part_material) != SNOW_OK) {
        fprintf(stderr, "%s\n", snow_last_error());
        return 1;
    }
    printf("# %d triangles, %d vertices\nvariant,quality,threads,width,height,wall_s,cpu_s,prepare_s\n", m.nt, m.nv);
    uint8_t *rgb = malloc(1280 * 720 * 3);
    for (int q = 0; q < 2; ++q) {
        double wall[2][64], cpu[2][64], prep[2][64];
        for (int r = 0; r < reps && r < 64; ++r)
            for (int v = 0; v < 2; ++v) {
                snow_render_def def = snow_render_def_default();
                snow_render_view(without, SNOW_RENDER_VIEW_ISO, &def);
                def.camera.width = 1280;
                def.camera.height = 720;
                def.threads = 2;
                snow_render_set_quality(&def, q ? SNOW_RENDER_FINAL : SNOW_RENDER_DRAFT);
                clock_t c0 = clock();
                double t0 = now();
                snow_render_ctx *ctx;
                if (snow_render_prepare(v ? with : without, &def, &ctx) != SNOW_OK) {
                    fprintf(stderr, "%s\n", snow_last_error());
                    return 1;
                }
                double t1 = now();
                snow_render_draw(ctx, &def.camera, rgb);
                wall[v][r] = now() - t0;
                prep[v][r] = t1 - t0;
                cpu[v][r] = (double)(clock() - c0) / CLOCKS_PER_SEC;
                snow_render_free(ctx);
                if (r == 0 && argc > 3) {
                    char path[512];
                    snprintf(path, sizeof path, "%s_%s_%s.png", argv[3], v ? "triangles" : "voxels",
                             q ? "final" : "draft");
                    snow_png_save(path, 1280, 720, rgb, NULL);
                }
            }
        for (int v = 0; v < 2; ++v) {
            int n = reps < 64 ? reps : 64;
            qsort(wall[v], n, sizeof(double), cmp);
            qsort(cpu[v], n, sizeof(double), cmp);
            qsort(prep[v], n, sizeof(double), cmp);
            printf("%s,%s,2,1280,720,%.3f,%.3f,%.3f\n", v ? "triangles" : "voxels", q ? "final" : "draft",
                   wall[v][n / 2], cpu[v][n / 2], prep[v][n / 2]);
            fflush(stdout);
        }
    }
    free(rgb);
    free(m.v);
    free(m.n);
    free(m.t);
    free(m.part);
    snow_grid_free(with);
    snow_grid_free(without);
    return 0;
}

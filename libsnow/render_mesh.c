/* Object surfaces from triangles (issue 14, SPEC section 7 "Opaque
 * surfaces"): the grid's surface arrays (surface/vertices, ...) (HELPERS interface: vertices in
 * scene metres, unit vertex normals, counter-clockwise triangles seen from
 * outside, a part per triangle and a material per part) go into an Embree 3
 * scene in the voxel frame. Camera rays stop at the first triangle and are
 * shaded with the interpolated vertex normal; visibility rays toward the
 * sun give the objects' shadows. Where a grid has no surface arrays the
 * renderer keeps its voxel objects. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <embree3/rtcore.h>

#include "render_internal.h"

struct render_mesh {
    RTCDevice device;
    RTCScene scene;
    int64_t nv, nt;
    float *vertices;       /* [nv][3], voxel frame (Embree reads them in place) */
    float *normals;        /* [nv][3] unit vertex normals */
    uint32_t *triangles;   /* [nt][3] */
    uint8_t *material;     /* per triangle: SNOW_OBJECT or SNOW_GROUND */
};

void render_mesh_free(render_mesh *m)
{
    if (m == NULL) return;
    if (m->scene) rtcReleaseScene(m->scene);
    if (m->device) rtcReleaseDevice(m->device);
    free(m->vertices);
    free(m->normals);
    free(m->triangles);
    free(m->material);
    free(m);
}

snow_status render_mesh_build(snow_render_ctx *c, const snow_grid *grid)
{
    c->mesh = NULL;
    if (!snow_surface_present(grid)) return SNOW_OK; /* voxel objects */
    /* snow_surface_validate's checks (types, shapes, rows, finite vertices,
     * unit normals, indices, materials), and the arrays. */
    snow_surface_view s;
    snow_status rc = snow_surface_get(grid, &s);
    if (rc != SNOW_OK) {
        snow_error_prefix("render");
        return rc;
    }
    const int64_t nv = s.vertex_count, nt = s.triangle_count;
    const float *v = s.vertices, *nrm = s.normals;
    const int32_t *tri = s.triangles, *part = s.part;
    const uint8_t *pmat = s.part_material;
    /* Embree counts triangles in 32 bits (the vertices are checked above). */
    SNOW_RETURN_IF(nt > 0x7fffffff, SNOW_ERR_LIMIT, "render: %lld triangles, %lld vertices: too many",
                   (long long)nt, (long long)nv);

    render_mesh *m = calloc(1, sizeof *m);
    SNOW_RETURN_IF(m == NULL, SNOW_ERR_NOMEM, "render: out of memory for the surface");
    m->nv = nv;
    m->nt = nt;
    /* Embree reads vertex buffers 16 bytes at a time: one float of slack. */
    m->vertices = malloc(((size_t)nv * 3 + 1) * sizeof(float));
    m->normals = malloc((size_t)nv * 3 * sizeof(float));
    m->triangles = malloc((size_t)nt * 3 * sizeof(uint32_t));
    m->material = malloc((size_t)nt);
    if (!m->vertices || !m->normals || !m->triangles || !m->material) {
        render_mesh_free(m);
        return snow_fail(SNOW_ERR_NOMEM, "render: out of memory for %lld triangles", (long long)nt);
    }
    const double inv = 1.0 / c->voxel_size;
    for (int64_t i = 0; i < nv; ++i) {
        double len = 0.0;
        for (int k = 0; k < 3; ++k) {
            m->vertices[3 * i + k] = (float)((v[3 * i + k] - c->origin[k]) * inv);
            len += (double)nrm[3 * i + k] * nrm[3 * i + k];
        }
        len = len > 0.0 ? 1.0 / sqrt(len) : 0.0;
        for (int k = 0; k < 3; ++k) m->normals[3 * i + k] = (float)(nrm[3 * i + k] * len);
    }
    m->vertices[3 * nv] = 0.0f;
    for (int64_t i = 0; i < 3 * nt; ++i) m->triangles[i] = (uint32_t)tri[i];
    for (int64_t i = 0; i < nt; ++i) m->material[i] = pmat[part[i]];

    char config[64];
    snprintf(config, sizeof config, "threads=%d", c->threads);
    m->device = rtcNewDevice(config);
    if (m->device == NULL) {
        render_mesh_free(m);
        return snow_fail(SNOW_ERR_STATE, "render: Embree could not start (rtcNewDevice)");
    }
    m->scene = rtcNewScene(m->device);
    /* Robust: rays through shared edges and vertices do not slip through. */
    rtcSetSceneFlags(m->scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(m->scene, RTC_BUILD_QUALITY_HIGH);
    RTCGeometry geom = rtcNewGeometry(m->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, m->vertices, 0,
                               3 * sizeof(float), (size_t)nv);
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m->triangles, 0,
                               3 * sizeof(uint32_t), (size_t)nt);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(m->scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(m->scene);
    if (rtcGetDeviceError(m->device) != RTC_ERROR_NONE) {
        render_mesh_free(m);
        return snow_fail(SNOW_ERR_STATE, "render: Embree could not build the surface of %lld triangles",
                         (long long)nt);
    }
    c->mesh = m;
    return SNOW_OK;
}

/* Outward geometric normal (not unit) of triangle `prim`: the right-hand
 * rule on its counter-clockwise vertices. */
static void face_normal(const render_mesh *m, unsigned prim, double out[3])
{
    const uint32_t *t = m->triangles + 3 * (size_t)prim;
    const float *a = m->vertices + 3 * (size_t)t[0], *b = m->vertices + 3 * (size_t)t[1],
                *d = m->vertices + 3 * (size_t)t[2];
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    out[0] = e1[1] * e2[2] - e1[2] * e2[1];
    out[1] = e1[2] * e2[0] - e1[0] * e2[2];
    out[2] = e1[0] * e2[1] - e1[1] * e2[0];
}

static int closest(const render_mesh *m, const double o[3], const double dir[3], double t0, double t1,
                   struct RTCRayHit *rh)
{
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    memset(rh, 0, sizeof *rh);
    rh->ray.org_x = (float)o[0];
    rh->ray.org_y = (float)o[1];
    rh->ray.org_z = (float)o[2];
    rh->ray.dir_x = (float)dir[0];
    rh->ray.dir_y = (float)dir[1];
    rh->ray.dir_z = (float)dir[2];
    rh->ray.tnear = (float)t0;
    rh->ray.tfar = (float)t1;
    rh->ray.mask = 0xffffffffu;
    rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(m->scene, &ctx, rh);
    return rh->hit.geomID != RTC_INVALID_GEOMETRY_ID;
}

int render_mesh_hit(const render_mesh *m, const double o[3], const double dir[3], double t0, double t1,
                    render_hit *hit)
{
    struct RTCRayHit rh;
    if (!closest(m, o, dir, t0, t1, &rh)) return 0;
    const unsigned prim = rh.hit.primID;
    const uint32_t *t = m->triangles + 3 * (size_t)prim;
    const double u = rh.hit.u, w = rh.hit.v, s = 1.0 - u - w;
    double n[3], len = 0.0;
    for (int k = 0; k < 3; ++k) {
        n[k] = s * m->normals[3 * t[0] + k] + u * m->normals[3 * t[1] + k] + w * m->normals[3 * t[2] + k];
        len += n[k] * n[k];
    }
    double ng[3];
    face_normal(m, prim, ng);
    double glen = sqrt(ng[0] * ng[0] + ng[1] * ng[1] + ng[2] * ng[2]);
    for (int k = 0; k < 3; ++k) ng[k] = glen > 0.0 ? ng[k] / glen : 0.0;
    if (!(len > 1e-24)) {
        memcpy(n, ng, sizeof n);
    } else {
        len = 1.0 / sqrt(len);
        for (int k = 0; k < 3; ++k) n[k] *= len;
    }
    /* Seen from inside (an open mesh's back): both normals toward the ray. */
    if (ng[0] * dir[0] + ng[1] * dir[1] + ng[2] * dir[2] > 0.0)
        for (int k = 0; k < 3; ++k) {
            n[k] = -n[k];
            ng[k] = -ng[k];
        }
    hit->t = rh.ray.tfar;
    memcpy(hit->normal, n, sizeof n);
    memcpy(hit->face, ng, sizeof ng);
    hit->material = m->material[prim];
    return 1;
}

int render_mesh_visible(const render_mesh *m, const double p[3], const double dir[3], double t1)
{
    /* Crossings where the ray leaves a solid (outward normal along the ray)
     * do not block: a point just inside a surface, or a voxel centre inside
     * an object, sees the sun as the surface point above it does. */
    double t0 = 0.0;
    for (int pass = 0; pass < 64; ++pass) {
        struct RTCRayHit rh;
        if (!closest(m, p, dir, t0, t1, &rh)) return 1;
        double ng[3];
        face_normal(m, rh.hit.primID, ng);
        if (ng[0] * dir[0] + ng[1] * dir[1] + ng[2] * dir[2] <= 0.0) return 0;
        t0 = rh.ray.tfar * (1.0 + 1e-6) + 1e-5;
    }
    return 0;
}

/* Whether voxel i needs the sun visibility: a sample with density reads it
 * (its trilinear taps all have a blurred occupancy above 0) and the snow
 * lets some sun through. Elsewhere it is 1 and nothing reads it, or e^-tau
 * is nil there. */
static int wants_visibility(const snow_render_ctx *c, size_t i)
{
    return c->sun_up && c->field[2 * i] > 0.0f && c->tau_sun[i] < 40.0f;
}

snow_status render_build_sun_visibility(snow_render_ctx *c)
{
    const size_t n = (size_t)c->count;
    c->sun_vis = malloc(n * sizeof(float));
    uint8_t *centre = malloc(n);
    if (c->sun_vis == NULL || centre == NULL) {
        free(centre);
        return snow_fail(SNOW_ERR_NOMEM, "render: out of memory for the sun visibility");
    }
    const render_mesh *m = c->mesh;
    const double far = 4.0 * (c->nx + c->ny + c->nz);
    /* Pass 1: one ray from each voxel centre. */
#pragma omp parallel for schedule(dynamic, 1) num_threads(c->threads)
    for (int z = 0; z < c->nz; ++z)
        for (int y = 0; y < c->ny; ++y)
            for (int x = 0; x < c->nx; ++x) {
                const size_t i = render_index(c, x, y, z);
                const double p[3] = {x + 0.5, y + 0.5, z + 0.5};
                centre[i] = wants_visibility(c, i) ? (uint8_t)render_mesh_visible(m, p, c->sun_dir, far) : 1;
            }
    /* Pass 2: where a face neighbour disagrees (a shadow edge), the mean of
     * 2 x 2 rays across the voxel, in the plane normal to the sun: one
     * voxel of box-filtered penumbra instead of a staircase of whole
     * voxels. */
    const double *s = c->sun_dir;
    double u[3] = {s[1], -s[0], 0.0};
    if (fabs(s[2]) > 0.9) u[0] = 1.0, u[1] = 0.0, u[2] = 0.0;
    double len = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (int k = 0; k < 3; ++k) u[k] /= len;
    const double w[3] = {s[1] * u[2] - s[2] * u[1], s[2] * u[0] - s[0] * u[2], s[0] * u[1] - s[1] * u[0]};
#pragma omp parallel for schedule(dynamic, 1) num_threads(c->threads)
    for (int z = 0; z < c->nz; ++z)
        for (int y = 0; y < c->ny; ++y)
            for (int x = 0; x < c->nx; ++x) {
                const size_t i = render_index(c, x, y, z);
                float vis = centre[i];
                int edge = 0;
                const int v[3] = {x, y, z}, dims[3] = {c->nx, c->ny, c->nz};
                for (int a = 0; a < 3 && !edge && wants_visibility(c, i); ++a)
                    for (int d = -1; d <= 1; d += 2) {
                        int q[3] = {v[0], v[1], v[2]};
                        q[a] += d;
                        if (q[a] < 0 || q[a] >= dims[a]) continue;
                        if (centre[render_index(c, q[0], q[1], q[2])] != centre[i]) edge = 1;
                    }
                if (edge) {
                    int seen = 0;
                    for (int k = 0; k < 4; ++k) {
                        const double a = (k & 1) ? 0.25 : -0.25, b = (k & 2) ? 0.25 : -0.25;
                        const double p[3] = {x + 0.5 + a * u[0] + b * w[0], y + 0.5 + a * u[1] + b * w[1],
                                             z + 0.5 + a * u[2] + b * w[2]};
                        seen += render_mesh_visible(m, p, c->sun_dir, far);
                    }
                    vis = 0.25f * (float)seen;
                }
                c->sun_vis[i] = vis;
            }
    free(centre);
    return SNOW_OK;
}

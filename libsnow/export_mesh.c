/* The level-set mesher (docs/export.md, "Snow mesh"): marching tetrahedra on
 * the Kuhn triangulation of the voxel-centre lattice.
 *
 * Why tetrahedra and not the marching-cubes table: the level set of the
 * piecewise-linear interpolant on a simplicial complex is a closed 2-manifold
 * by construction (every cut segment of a tetrahedron face is shared by
 * exactly the two tetrahedra of that face), so the mesh is watertight with
 * no ambiguous cases to resolve; the 15-case cube table has face ambiguities
 * that open holes unless resolved with extra tests (Lewiner et al. 2003).
 * The cost is more triangles (8 per cube on a flat face instead of 2), which
 * the optional decimation removes (docs/export.md has the measured counts).
 *
 * The lattice is padded by one sample of 0 on every side, so a surface that
 * reaches a grid face is closed there. Winding is decided on the integer
 * corner offsets (exact), never on the interpolated points. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "export_internal.h"

/* Crossings are kept this far from the lattice points, so no two vertices
 * coincide (a field value equal to the iso level would otherwise put the
 * crossings of several edges on one point: zero-area triangles). */
static const double T_MIN = 1e-3;

typedef struct mesher {
    int nx, ny, nz;
    const float *field;
    double iso;
    double d, origin[3];
    const uint8_t *material;   /* opaque voxels are hard walls, or NULL */
    const float *temperature;
    const uint32_t *deposit;
    int64_t step;
    int32_t *edge[2];          /* vertex of (lattice point, direction) in the low and high point layer, or -1 */
    size_t layer_points;       /* (nx + 2) (ny + 2) */
    /* output, grown by doubling */
    float *v, *n, *temp, *age;
    int64_t nv, cap_v;
    int32_t *t;
    int64_t nt, cap_t;
    int failed;
} mesher;

/* Field value at lattice point (i, j, k) (voxel indices; 0 outside the grid). */
static double value(const mesher *m, int i, int j, int k)
{
    if (i < 0 || j < 0 || k < 0 || i >= m->nx || j >= m->ny || k >= m->nz) return 0.0;
    return (double)m->field[((size_t)k * (size_t)m->ny + (size_t)j) * (size_t)m->nx + (size_t)i];
}

/* A hard lattice point: beyond the grid, or an opaque voxel when walls are on. */
static int hard(const mesher *m, const int p[3])
{
    if (p[0] < 0 || p[1] < 0 || p[2] < 0 || p[0] >= m->nx || p[1] >= m->ny || p[2] >= m->nz) return 1;
    if (m->material == NULL) return 0;
    uint8_t c = m->material[((size_t)p[2] * (size_t)m->ny + (size_t)p[1]) * (size_t)m->nx + (size_t)p[0]];
    return c == SNOW_OBJECT || c == SNOW_GROUND;
}

/* Central-difference gradient at a lattice point, per voxel. */
static void gradient(const mesher *m, int i, int j, int k, double g[3])
{
    g[0] = 0.5 * (value(m, i + 1, j, k) - value(m, i - 1, j, k));
    g[1] = 0.5 * (value(m, i, j + 1, k) - value(m, i, j - 1, k));
    g[2] = 0.5 * (value(m, i, j, k + 1) - value(m, i, j, k - 1));
}

static int grow(void **p, int64_t *cap, int64_t need, size_t elem)
{
    if (need <= *cap) return 1;
    int64_t c = *cap ? *cap : 4096;
    while (c < need) c *= 2;
    void *q = realloc(*p, (size_t)c * elem);
    if (q == NULL) return 0;
    *p = q;
    *cap = c;
    return 1;
}

/* The vertex on the edge from lattice point a to b (one inside, one not). */
static int32_t make_vertex(mesher *m, const int a[3], const int b[3])
{
    if (m->nv == m->cap_v) {
        size_t c = m->cap_v ? 2 * (size_t)m->cap_v : 4096;
        float *v = realloc(m->v, c * 3 * sizeof(float));
        if (v) m->v = v;
        float *n = v ? realloc(m->n, c * 3 * sizeof(float)) : NULL;
        if (n) m->n = n;
        float *tp = n && m->temperature ? realloc(m->temp, c * sizeof(float)) : NULL;
        if (tp) m->temp = tp;
        float *ag = n && m->deposit ? realloc(m->age, c * sizeof(float)) : NULL;
        if (ag) m->age = ag;
        if (n == NULL || (m->temperature && tp == NULL) || (m->deposit && ag == NULL)) {
            m->failed = 1;
            return -1;
        }
        m->cap_v = (int64_t)c;
    }
    double va = value(m, a[0], a[1], a[2]), vb = value(m, b[0], b[1], b[2]);
    double t = (m->iso - va) / (vb - va);
    t = t < T_MIN ? T_MIN : (t > 1.0 - T_MIN ? 1.0 - T_MIN : t);
    /* Against a wall (an object, the ground or the grid's box) the surface
     * is the wall's face, the edge's midpoint, whatever the blur left in the
     * last voxel: the snow lies on the wall, and the box cuts it square. */
    int walled = hard(m, a) || hard(m, b);
    if (walled) t = 0.5;
    double ga[3], gb[3], g[3], len = 0.0;
    gradient(m, a[0], a[1], a[2], ga);
    gradient(m, b[0], b[1], b[2], gb);
    for (int c = 0; c < 3; ++c) {
        double p = a[c] + 0.5 + t * (b[c] - a[c]);
        m->v[3 * m->nv + c] = (float)(m->origin[c] + m->d * p);
        g[c] = ga[c] + t * (gb[c] - ga[c]);
        len += g[c] * g[c];
    }
    len = sqrt(len);
    /* Outward is down the field. A flat gradient, and a vertex on a wall
     * (where the cut is sharp and the blurred gradient is not), get their
     * normal from the faces afterwards (marked by 0). */
    for (int c = 0; c < 3; ++c) m->n[3 * m->nv + c] = len > 0.0 && !walled ? (float)(-g[c] / len) : 0.0f;
    const int *in = va > m->iso ? a : b;
    size_t at = ((size_t)in[2] * (size_t)m->ny + (size_t)in[1]) * (size_t)m->nx + (size_t)in[0];
    if (m->temperature) m->temp[m->nv] = m->temperature[at];
    if (m->deposit) m->age[m->nv] = (float)(m->step - (int64_t)m->deposit[at]);
    return (int32_t)m->nv++;
}

/* Vertex of the tetrahedron edge between cube corners u and w (corner bits:
 * 1 x, 2 y, 4 z; u's bits a subset of w's) of the cube at (i, j, k);
 * `layer` is the point layer of the cube's low corners. */
static int32_t edge_vertex(mesher *m, int i, int j, int k, int u, int w)
{
    int a[3] = {i + (u & 1), j + ((u >> 1) & 1), k + ((u >> 2) & 1)};
    int b[3] = {i + (w & 1), j + ((w >> 1) & 1), k + ((w >> 2) & 1)};
    int dir = u ^ w;
    size_t slot = ((size_t)(a[1] + 1) * (size_t)(m->nx + 2) + (size_t)(a[0] + 1)) * 7 + (size_t)(dir - 1);
    int32_t *e = &m->edge[(u >> 2) & 1][slot];
    if (*e < 0) *e = make_vertex(m, a, b);
    return *e;
}

static void emit(mesher *m, int32_t a, int32_t b, int32_t c)
{
    if (a < 0 || b < 0 || c < 0) return;
    if (!grow((void **)&m->t, &m->cap_t, m->nt + 1, 3 * sizeof(int32_t))) {
        m->failed = 1;
        return;
    }
    m->t[3 * m->nt] = a;
    m->t[3 * m->nt + 1] = b;
    m->t[3 * m->nt + 2] = c;
    ++m->nt;
}

static void offset(int corner, int o[3])
{
    o[0] = corner & 1;
    o[1] = (corner >> 1) & 1;
    o[2] = (corner >> 2) & 1;
}

/* det[q - p, r - p, s - p] of four cube corners. */
static int orient(int p, int q, int r, int s)
{
    int op[3], a[3], b[3], c[3];
    offset(p, op);
    offset(q, a);
    offset(r, b);
    offset(s, c);
    for (int k = 0; k < 3; ++k) {
        a[k] -= op[k];
        b[k] -= op[k];
        c[k] -= op[k];
    }
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
}

static int32_t ev(mesher *m, int i, int j, int k, int p, int q)
{
    /* The Kuhn edges run from the corner with fewer bits to the one with more. */
    return (p & q) == p ? edge_vertex(m, i, j, k, p, q) : edge_vertex(m, i, j, k, q, p);
}

static double dist2(const mesher *m, int32_t a, int32_t b)
{
    double s = 0.0;
    for (int c = 0; c < 3; ++c) {
        double d = (double)m->v[3 * (size_t)a + c] - (double)m->v[3 * (size_t)b + c];
        s += d * d;
    }
    return s;
}

/* One tetrahedron of corners tc[4] with flags in[4]. */
static void tetrahedron(mesher *m, int i, int j, int k, const int tc[4], const int in[4])
{
    int count = in[0] + in[1] + in[2] + in[3];
    if (count == 0 || count == 4) return;
    if (count == 1 || count == 3) {
        int lone = 0;
        while (in[lone] != (count == 1)) ++lone;
        int o[3], n = 0;
        for (int q = 0; q < 4; ++q)
            if (q != lone) o[n++] = tc[q];
        int L = tc[lone];
        /* det > 0: (LA, LB, LC) faces away from L (docs/export.md). Away from
         * L is outward when L is the inside corner. */
        int away = orient(L, o[0], o[1], o[2]) > 0;
        int32_t a = ev(m, i, j, k, L, o[0]), b = ev(m, i, j, k, L, o[1]), c = ev(m, i, j, k, L, o[2]);
        if (away == (count == 1)) emit(m, a, b, c);
        else emit(m, a, c, b);
        return;
    }
    int ins[2], outs[2], ni = 0, no = 0;
    for (int q = 0; q < 4; ++q) {
        if (in[q]) ins[ni++] = tc[q];
        else outs[no++] = tc[q];
    }
    /* Quad ac, ad, bd, bc (a, b inside; c, d outside). Its orientation at
     * the edge midpoints (exact in half-voxels): the normal of (ac, ad, bd)
     * against the inside-to-outside direction. */
    int oa[3], ob[3], oc[3], od[3];
    offset(ins[0], oa);
    offset(ins[1], ob);
    offset(outs[0], oc);
    offset(outs[1], od);
    int p0[3], p1[3], p2[3], dir[3];
    for (int c = 0; c < 3; ++c) {
        p0[c] = oa[c] + oc[c];
        p1[c] = oa[c] + od[c];
        p2[c] = ob[c] + od[c];
        dir[c] = oc[c] + od[c] - oa[c] - ob[c];
    }
    int e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
    int e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
    int nrm[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    int forward = nrm[0] * dir[0] + nrm[1] * dir[1] + nrm[2] * dir[2] > 0;
    int32_t ac = ev(m, i, j, k, ins[0], outs[0]), ad = ev(m, i, j, k, ins[0], outs[1]);
    int32_t bd = ev(m, i, j, k, ins[1], outs[1]), bc = ev(m, i, j, k, ins[1], outs[0]);
    if (!forward) {
        int32_t s = ad;
        ad = bc;
        bc = s;
    }
    /* The cycle is ac, ad, bd, bc; split along the shorter diagonal. */
    if (ac < 0 || ad < 0 || bd < 0 || bc < 0) return;
    if (dist2(m, ac, bd) <= dist2(m, ad, bc)) {
        emit(m, ac, ad, bd);
        emit(m, ac, bd, bc);
    } else {
        emit(m, ac, ad, bc);
        emit(m, ad, bd, bc);
    }
}

/* The six tetrahedra 0 -> e_a -> e_a + e_b -> 7 of a cube (the Kuhn
 * triangulation: shared faces match across cubes). */
static const int KUHN[6][4] = {
    {0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7},
};

/* Normals left at 0: the area-weighted normal of their faces. */
static void fill_flat_normals(mesher *m)
{
    int any = 0;
    for (int64_t v = 0; v < m->nv && !any; ++v)
        any = m->n[3 * v] == 0.0f && m->n[3 * v + 1] == 0.0f && m->n[3 * v + 2] == 0.0f;
    if (!any) return;
    double *acc = calloc((size_t)m->nv * 3, sizeof(double));
    if (acc == NULL) {
        m->failed = 1;
        return;
    }
    for (int64_t f = 0; f < m->nt; ++f) {
        const float *a = &m->v[3 * (size_t)m->t[3 * f]], *b = &m->v[3 * (size_t)m->t[3 * f + 1]],
                    *c = &m->v[3 * (size_t)m->t[3 * f + 2]];
        double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double nrm[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        for (int q = 0; q < 3; ++q)
            for (int c3 = 0; c3 < 3; ++c3) acc[3 * (size_t)m->t[3 * f + q] + c3] += nrm[c3];
    }
    for (int64_t v = 0; v < m->nv; ++v) {
        float *n = &m->n[3 * v];
        if (n[0] != 0.0f || n[1] != 0.0f || n[2] != 0.0f) continue;
        double *a = &acc[3 * v], len = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        if (len > 0.0)
            for (int c = 0; c < 3; ++c) n[c] = (float)(a[c] / len);
        else
            n[2] = 1.0f;
    }
    free(acc);
}

snow_status export_level_set(const snow_grid *grid, const float *field, double iso, int walls,
                             const float *temperature, const uint32_t *deposit, snow_export_mesh *mesh)
{
    memset(mesh, 0, sizeof *mesh);
    mesher m;
    memset(&m, 0, sizeof m);
    snow_grid_shape(grid, &m.nx, &m.ny, &m.nz);
    m.field = field;
    m.iso = iso;
    m.d = snow_grid_voxel_size(grid);
    snow_grid_origin(grid, m.origin);
    m.material = walls ? snow_grid_material_const(grid) : NULL;
    m.temperature = temperature;
    m.deposit = deposit;
    m.step = snow_grid_step(grid);
    m.layer_points = (size_t)(m.nx + 2) * (size_t)(m.ny + 2);
    m.edge[0] = malloc(m.layer_points * 7 * sizeof(int32_t));
    m.edge[1] = malloc(m.layer_points * 7 * sizeof(int32_t));
    if (m.edge[0] == NULL || m.edge[1] == NULL) {
        free(m.edge[0]);
        free(m.edge[1]);
        return snow_fail(SNOW_ERR_NOMEM, "export: out of memory for the mesher's edge tables");
    }
    memset(m.edge[0], 0xff, m.layer_points * 7 * sizeof(int32_t));
    memset(m.edge[1], 0xff, m.layer_points * 7 * sizeof(int32_t));
    /* Inside samples per x row: a cube row whose four sample rows are all
     * empty has nothing to cut, and one whose rows are all full is cut only
     * at its two ends (the padding). Most rows of a scene are air. */
    int *row = malloc((size_t)m.ny * (size_t)m.nz * sizeof(int));
    if (row == NULL) {
        free(m.edge[0]);
        free(m.edge[1]);
        return snow_fail(SNOW_ERR_NOMEM, "export: out of memory for the mesher's row counts");
    }
    for (size_t r = 0; r < (size_t)m.ny * (size_t)m.nz; ++r) {
        int c = 0;
        for (int i = 0; i < m.nx; ++i) c += field[r * (size_t)m.nx + (size_t)i] > iso;
        row[r] = c;
    }
    for (int k = -1; k < m.nz && !m.failed; ++k) {
        for (int j = -1; j < m.ny; ++j) {
            int lo = 0, full = 1;
            for (int c = 0; c < 4; ++c) {
                int jj = j + (c & 1), kk = k + (c >> 1);
                int r = jj < 0 || kk < 0 || jj >= m.ny || kk >= m.nz ? 0 : row[(size_t)kk * (size_t)m.ny + (size_t)jj];
                lo |= r;
                full &= r == m.nx;
            }
            if (lo == 0) continue;
            int in[8], next = -2; /* next: the i whose low corners in[] holds (the last cube's high ones) */
            for (int i = -1; i < m.nx; ++i) {
                if (full && i == 0) i = m.nx - 1;
                /* Corner c is (i + (c & 1), ...): the high-x corners of cube
                 * i are the low-x corners of cube i + 1. */
                for (int c = 0; c < 8; ++c)
                    in[c] = !(c & 1) && next == i ? in[c + 1] /* read before c + 1 is overwritten */
                                                  : value(&m, i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)) > iso;
                next = i + 1;
                int count = 0;
                for (int c = 0; c < 8; ++c) count += in[c];
                if (count == 0 || count == 8) continue;
                for (int t = 0; t < 6; ++t) {
                    int tin[4] = {in[KUHN[t][0]], in[KUHN[t][1]], in[KUHN[t][2]], in[KUHN[t][3]]};
                    tetrahedron(&m, i, j, k, KUHN[t], tin);
                }
            }
        }
        /* The high point layer becomes the low one of the next cube layer. */
        int32_t *s = m.edge[0];
        m.edge[0] = m.edge[1];
        m.edge[1] = s;
        memset(m.edge[1], 0xff, m.layer_points * 7 * sizeof(int32_t));
    }
    free(row);
    free(m.edge[0]);
    free(m.edge[1]);
    if (!m.failed) fill_flat_normals(&m);
    if (m.failed) {
        free(m.v);
        free(m.n);
        free(m.t);
        free(m.temp);
        free(m.age);
        return snow_fail(SNOW_ERR_NOMEM, "export: out of memory for the mesh");
    }
    mesh->vertex_count = m.nv;
    mesh->triangle_count = m.nt;
    mesh->vertices = m.v;
    mesh->normals = m.n;
    mesh->triangles = m.t;
    mesh->temperature = m.temp;
    mesh->age = m.age;
    return SNOW_OK;
}

void export_mesh_y_up(snow_export_mesh *mesh)
{
    for (int64_t v = 0; v < mesh->vertex_count; ++v) {
        float *arrays[2] = {&mesh->vertices[3 * v], &mesh->normals[3 * v]};
        for (int a = 0; a < 2; ++a) {
            float y = arrays[a][1], z = arrays[a][2];
            arrays[a][1] = z;
            arrays[a][2] = -y;
        }
    }
}

void snow_export_mesh_free(snow_export_mesh *mesh)
{
    if (mesh == NULL) return;
    free(mesh->vertices);
    free(mesh->normals);
    free(mesh->triangles);
    free(mesh->temperature);
    free(mesh->age);
    memset(mesh, 0, sizeof *mesh);
}

double snow_export_mesh_volume(const snow_export_mesh *mesh)
{
    if (mesh == NULL || mesh->triangle_count == 0) return 0.0;
    /* About the first vertex, so far-from-origin scenes keep their digits. */
    const float *o = mesh->vertices;
    double sum = 0.0;
    for (int64_t f = 0; f < mesh->triangle_count; ++f) {
        double p[3][3];
        for (int q = 0; q < 3; ++q)
            for (int c = 0; c < 3; ++c)
                p[q][c] = (double)mesh->vertices[3 * (size_t)mesh->triangles[3 * f + q] + c] - (double)o[c];
        sum += p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) - p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
               p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
    }
    return sum / 6.0;
}

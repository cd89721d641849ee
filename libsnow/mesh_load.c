/* Model files through assimp's C API: every triangle of every mesh instance,
 * node transforms applied, each instance one part. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "mesh_internal.h"

typedef struct loader {
    snow_mesh *m;
    int64_t cap_v, cap_t;
    int oom;
} loader;

static int reserve(loader *l, int64_t nv, int64_t nt)
{
    snow_mesh *m = l->m;
    if (m->nv + nv > l->cap_v) {
        int64_t c = 2 * (m->nv + nv);
        double *v = realloc(m->v, (size_t)c * 3 * sizeof *v);
        if (v == NULL) return 0;
        m->v = v;
        l->cap_v = c;
    }
    if (m->nt + nt > l->cap_t) {
        int64_t c = 2 * (m->nt + nt);
        int32_t *t = realloc(m->t, (size_t)c * 3 * sizeof *t);
        if (t != NULL) m->t = t;
        int32_t *p = t ? realloc(m->part, (size_t)c * sizeof *p) : NULL;
        if (p == NULL) return 0;
        m->part = p;
        l->cap_t = c;
    }
    return 1;
}

/* y = M x for assimp's row-major matrix (translation in a4, b4, c4). */
static void apply(const struct aiMatrix4x4 *M, const struct aiVector3D *x, double y[3])
{
    y[0] = (double)M->a1 * x->x + (double)M->a2 * x->y + (double)M->a3 * x->z + M->a4;
    y[1] = (double)M->b1 * x->x + (double)M->b2 * x->y + (double)M->b3 * x->z + M->b4;
    y[2] = (double)M->c1 * x->x + (double)M->c2 * x->y + (double)M->c3 * x->z + M->c4;
}

static void add_mesh(loader *l, const struct aiMesh *am, const struct aiMatrix4x4 *M)
{
    snow_mesh *m = l->m;
    if (m->nv + am->mNumVertices > INT32_MAX) { l->oom = 1; return; }
    if (!reserve(l, am->mNumVertices, am->mNumFaces)) { l->oom = 1; return; }
    /* A mirroring transform turns the winding over: turn it back. */
    double det = (double)M->a1 * (M->b2 * M->c3 - M->b3 * M->c2) - (double)M->a2 * (M->b1 * M->c3 - M->b3 * M->c1)
                 + (double)M->a3 * (M->b1 * M->c2 - M->b2 * M->c1);
    int mirror = det < 0;
    int64_t base = m->nv;
    for (unsigned i = 0; i < am->mNumVertices; ++i) {
        double p[3];
        apply(M, &am->mVertices[i], p);
        snow_mesh_to_scene(&m->def, p, m->v + 3 * (m->nv + i));
    }
    m->nv += am->mNumVertices;
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
        const struct aiFace *face = &am->mFaces[f];
        if (face->mNumIndices != 3) continue; /* points and lines bound nothing */
        int32_t *t = m->t + 3 * m->nt;
        t[0] = (int32_t)(base + face->mIndices[0]);
        t[1] = (int32_t)(base + face->mIndices[mirror ? 2 : 1]);
        t[2] = (int32_t)(base + face->mIndices[mirror ? 1 : 2]);
        m->part[m->nt++] = m->np;
    }
    m->np++;
}

static void mul(const struct aiMatrix4x4 *A, const struct aiMatrix4x4 *B, struct aiMatrix4x4 *C)
{
    const float *a = &A->a1, *b = &B->a1;
    float *c = &C->a1;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            double s = 0;
            for (int k = 0; k < 4; ++k) s += (double)a[4 * i + k] * b[4 * k + j];
            c[4 * i + j] = (float)s;
        }
}

static void walk(loader *l, const struct aiScene *sc, const struct aiNode *node, const struct aiMatrix4x4 *parent,
                 int depth)
{
    if (depth > 256 || l->oom) return; /* a cycle in a hostile file */
    struct aiMatrix4x4 M;
    mul(parent, &node->mTransformation, &M);
    for (unsigned i = 0; i < node->mNumMeshes && !l->oom; ++i)
        if (node->mMeshes[i] < sc->mNumMeshes) add_mesh(l, sc->mMeshes[node->mMeshes[i]], &M);
    for (unsigned i = 0; i < node->mNumChildren; ++i) walk(l, sc, node->mChildren[i], &M, depth + 1);
}

snow_status snow_mesh_load(const char *path, const snow_mesh_def *def, snow_mesh **out)
{
    SNOW_RETURN_IF(out == NULL || path == NULL, SNOW_ERR_ARGUMENT, "snow_mesh_load: path or out is NULL");
    *out = NULL;
    FILE *probe = fopen(path, "rb");
    SNOW_RETURN_IF(probe == NULL, SNOW_ERR_IO, "%s: cannot be opened for reading", path);
    fclose(probe);
    snow_mesh *m;
    SNOW_FORWARD(snow_mesh_begin(path, def, &m));
    const struct aiScene *sc = aiImportFile(path, aiProcess_Triangulate | aiProcess_SortByPType
                                                      | aiProcess_ValidateDataStructure);
    if (sc == NULL || sc->mRootNode == NULL) {
        snow_status rc = snow_fail(SNOW_ERR_FORMAT, "%s: not a model assimp can read (%s)", path, aiGetErrorString());
        if (sc) aiReleaseImport(sc);
        snow_mesh_free(m);
        return rc;
    }
    loader l = {m, 0, 0, 0};
    struct aiMatrix4x4 I;
    memset(&I, 0, sizeof I);
    I.a1 = I.b2 = I.c3 = I.d4 = 1;
    walk(&l, sc, sc->mRootNode, &I, 0);
    aiReleaseImport(sc);
    if (l.oom) {
        snow_mesh_free(m);
        return snow_fail(SNOW_ERR_NOMEM, "%s: out of memory (or over 2^31 vertices) reading the model", path);
    }
    if (m->nt == 0) {
        snow_mesh_free(m);
        return snow_fail(SNOW_ERR_FORMAT, "%s: the model has no triangles", path);
    }
    return snow_mesh_finish(m, out);
}

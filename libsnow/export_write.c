/* The mesh formats (docs/export.md, "Formats"): binary PLY, OBJ, binary STL
 * and glTF 2.0 binary (GLB), each written through export_file (atomic).
 * Binary numbers are written little-endian whatever the host. */
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "export_internal.h"

static void put_u32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)v;
    p[1] = (unsigned char)(v >> 8);
    p[2] = (unsigned char)(v >> 16);
    p[3] = (unsigned char)(v >> 24);
}

static void put_f32(unsigned char *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, 4);
    put_u32(p, v);
}

static int write_f32s(FILE *f, const float *v, size_t n)
{
    unsigned char b[4 * 64];
    while (n > 0) {
        size_t k = n < 64 ? n : 64;
        for (size_t i = 0; i < k; ++i) put_f32(b + 4 * i, v[i]);
        if (fwrite(b, 4, k, f) != k) return 0;
        v += k;
        n -= k;
    }
    return 1;
}

/* Bytes gathered into blocks of 64 KiB before fwrite: one call per
 * vertex or face row cost as much as the mesh itself. */
typedef struct sink {
    FILE *f;
    size_t n;
    int ok;
    unsigned char b[1 << 16];
} sink;

static unsigned char *sink_room(sink *s, size_t bytes)
{
    if (s->n + bytes > sizeof s->b) {
        s->ok = s->ok && fwrite(s->b, 1, s->n, s->f) == s->n;
        s->n = 0;
    }
    unsigned char *p = s->b + s->n;
    s->n += bytes;
    return p;
}

static void sink_f32s(sink *s, const float *v, size_t n)
{
    unsigned char *p = sink_room(s, 4 * n);
    for (size_t i = 0; i < n; ++i) put_f32(p + 4 * i, v[i]);
}

static int sink_close(sink *s)
{
    int ok = s->ok && fwrite(s->b, 1, s->n, s->f) == s->n;
    free(s);
    return ok;
}

static sink *sink_open(FILE *f)
{
    sink *s = malloc(sizeof *s);
    if (s != NULL) {
        s->f = f;
        s->n = 0;
        s->ok = 1;
    }
    return s;
}

static int write_u32(FILE *f, uint32_t v)
{
    unsigned char b[4];
    put_u32(b, v);
    return fwrite(b, 1, 4, f) == 4;
}

/* Vertex attributes come with the snow mesh (meshes[0]); object vertices
 * get NaN. */
static int all_have(const snow_export_mesh *meshes, int count, int age)
{
    return count > 0 && (age ? meshes[0].age : meshes[0].temperature) != NULL;
}

/* ---- PLY ---- */
static int write_ply(FILE *f, const snow_export_mesh *meshes, int count)
{
    int64_t nv = 0, nt = 0;
    for (int m = 0; m < count; ++m) {
        nv += meshes[m].vertex_count;
        nt += meshes[m].triangle_count;
    }
    int temp = all_have(meshes, count, 0), age = all_have(meshes, count, 1);
    fprintf(f, "ply\nformat binary_little_endian 1.0\ncomment libsnow %s: snow mesh, scene metres\n", snow_version());
    fprintf(f, "comment meshes:");
    for (int m = 0; m < count; ++m) fprintf(f, " %d=%s", m, m == 0 ? "snow" : "objects");
    fprintf(f, "\nelement vertex %lld\nproperty float x\nproperty float y\nproperty float z\n", (long long)nv);
    fprintf(f, "property float nx\nproperty float ny\nproperty float nz\n");
    if (temp) fprintf(f, "property float temperature\n");
    if (age) fprintf(f, "property float age\n");
    fprintf(f, "element face %lld\nproperty list uchar int vertex_indices\nproperty uchar mesh\nend_header\n",
            (long long)nt);
    sink *out = sink_open(f);
    if (out == NULL) return 0;
    for (int m = 0; m < count; ++m) {
        const snow_export_mesh *s = &meshes[m];
        for (int64_t v = 0; v < s->vertex_count; ++v) {
            float row[8];
            int n = 6;
            memcpy(row, &s->vertices[3 * v], 3 * sizeof(float));
            memcpy(row + 3, &s->normals[3 * v], 3 * sizeof(float));
            /* Object vertices have no snow temperature: NaN. */
            if (temp) row[n++] = s->temperature ? s->temperature[v] : NAN;
            if (age) row[n++] = s->age ? s->age[v] : NAN;
            sink_f32s(out, row, (size_t)n);
        }
    }
    int64_t base = 0;
    for (int m = 0; m < count; ++m) {
        const snow_export_mesh *s = &meshes[m];
        for (int64_t t = 0; t < s->triangle_count; ++t) {
            unsigned char *b = sink_room(out, 14);
            b[0] = 3;
            for (int q = 0; q < 3; ++q) put_u32(b + 1 + 4 * q, (uint32_t)(s->triangles[3 * t + q] + base));
            b[13] = (unsigned char)m;
        }
        base += s->vertex_count;
    }
    return sink_close(out);
}

/* ---- OBJ ---- */
static int write_obj(FILE *f, const snow_export_mesh *meshes, const char *const *names, int count)
{
    fprintf(f, "# libsnow %s: snow mesh, metres\n", snow_version());
    int64_t base = 1;
    for (int m = 0; m < count; ++m) {
        const snow_export_mesh *s = &meshes[m];
        fprintf(f, "o %s\n", names[m]);
        for (int64_t v = 0; v < s->vertex_count; ++v)
            fprintf(f, "v %.7g %.7g %.7g\n", s->vertices[3 * v], s->vertices[3 * v + 1], s->vertices[3 * v + 2]);
        for (int64_t v = 0; v < s->vertex_count; ++v)
            fprintf(f, "vn %.6f %.6f %.6f\n", s->normals[3 * v], s->normals[3 * v + 1], s->normals[3 * v + 2]);
        for (int64_t t = 0; t < s->triangle_count; ++t) {
            long long a = s->triangles[3 * t] + base, b = s->triangles[3 * t + 1] + base,
                      c = s->triangles[3 * t + 2] + base;
            if (fprintf(f, "f %lld//%lld %lld//%lld %lld//%lld\n", a, a, b, b, c, c) < 0) return 0;
        }
        base += s->vertex_count;
    }
    return 1;
}

/* ---- STL ---- */
static int write_stl(FILE *f, const snow_export_mesh *meshes, int count)
{
    unsigned char header[80];
    memset(header, 0, sizeof header);
    snprintf((char *)header, sizeof header, "libsnow %s snow mesh, metres", snow_version());
    int64_t nt = 0;
    for (int m = 0; m < count; ++m) nt += meshes[m].triangle_count;
    if (nt > (int64_t)UINT32_MAX) return 0;
    if (fwrite(header, 1, 80, f) != 80 || !write_u32(f, (uint32_t)nt)) return 0;
    sink *out = sink_open(f);
    if (out == NULL) return 0;
    for (int m = 0; m < count; ++m) {
        const snow_export_mesh *s = &meshes[m];
        for (int64_t t = 0; t < s->triangle_count; ++t) {
            const float *p[3];
            for (int q = 0; q < 3; ++q) p[q] = &s->vertices[3 * (size_t)s->triangles[3 * t + q]];
            double e1[3], e2[3];
            for (int c = 0; c < 3; ++c) {
                e1[c] = (double)p[1][c] - p[0][c];
                e2[c] = (double)p[2][c] - p[0][c];
            }
            double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                           e1[0] * e2[1] - e1[1] * e2[0]};
            double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            float row[12];
            for (int c = 0; c < 3; ++c) row[c] = len > 0.0 ? (float)(n[c] / len) : 0.0f;
            for (int q = 0; q < 3; ++q) memcpy(row + 3 + 3 * q, p[q], 3 * sizeof(float));
            sink_f32s(out, row, 12);
            memset(sink_room(out, 2), 0, 2); /* attribute byte count */
        }
    }
    return sink_close(out);
}

/* ---- glTF 2.0 binary ---- */
typedef struct text {
    char *s;
    size_t n, cap;
    int failed;
} text;

static void add(text *t, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static void add(text *t, const char *fmt, ...)
{
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = t->failed ? 0 : vsnprintf(t->s ? t->s + t->n : NULL, t->s ? t->cap - t->n : 0, fmt, ap);
        va_end(ap);
        if (t->failed || n < 0) {
            t->failed = 1;
            return;
        }
        if (t->s && t->n + (size_t)n < t->cap) {
            t->n += (size_t)n;
            return;
        }
        size_t cap = t->cap ? 2 * t->cap : 4096;
        while (cap <= t->n + (size_t)n) cap *= 2;
        char *s = realloc(t->s, cap);
        if (s == NULL) {
            t->failed = 1;
            return;
        }
        t->s = s;
        t->cap = cap;
    }
}

/* One accessor's data in the binary chunk. */
typedef struct gl_view {
    const void *data;
    size_t bytes;
} gl_view;

static int write_glb(FILE *f, const snow_export_mesh *meshes, const char *const *names, int count)
{
    enum { MAX_VIEWS = 2 * 5 };
    gl_view views[MAX_VIEWS];
    int nviews = 0;
    size_t offset = 0;
    text j = {NULL, 0, 0, 0};
    text acc = {NULL, 0, 0, 0}, bv = {NULL, 0, 0, 0}, me = {NULL, 0, 0, 0}, no = {NULL, 0, 0, 0};
    int nmesh = 0;
    for (int m = 0; m < count; ++m) {
        const snow_export_mesh *s = &meshes[m];
        if (s->triangle_count == 0) continue;
        float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (int64_t v = 0; v < s->vertex_count; ++v)
            for (int c = 0; c < 3; ++c) {
                float x = s->vertices[3 * v + c];
                lo[c] = x < lo[c] ? x : lo[c];
                hi[c] = x > hi[c] ? x : hi[c];
            }
        const void *data[5] = {s->vertices, s->normals, s->temperature, s->age, s->triangles};
        const size_t bytes[5] = {(size_t)s->vertex_count * 12, (size_t)s->vertex_count * 12,
                                 (size_t)s->vertex_count * 4, (size_t)s->vertex_count * 4,
                                 (size_t)s->triangle_count * 12};
        int first = nviews;
        for (int a = 0; a < 5; ++a) {
            if (data[a] == NULL) continue;
            int k = nviews;
            views[nviews].data = data[a];
            views[nviews++].bytes = bytes[a];
            add(&bv, "%s{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":%d}", k ? "," : "", offset,
                bytes[a], a == 4 ? 34963 : 34962);
            offset += bytes[a];
            if (a == 0)
                add(&acc,
                    "%s{\"bufferView\":%d,\"componentType\":5126,\"count\":%lld,\"type\":\"VEC3\","
                    "\"min\":[%.9g,%.9g,%.9g],\"max\":[%.9g,%.9g,%.9g]}",
                    k ? "," : "", k, (long long)s->vertex_count, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
            else if (a == 4)
                add(&acc, ",{\"bufferView\":%d,\"componentType\":5125,\"count\":%lld,\"type\":\"SCALAR\"}", k,
                    (long long)s->triangle_count * 3);
            else
                add(&acc, ",{\"bufferView\":%d,\"componentType\":5126,\"count\":%lld,\"type\":\"%s\"}", k,
                    (long long)s->vertex_count, a == 1 ? "VEC3" : "SCALAR");
        }
        /* Accessor k is view k: attributes in the order above. */
        int k = first;
        add(&me, "%s{\"name\":\"%s\",\"primitives\":[{\"attributes\":{\"POSITION\":%d,\"NORMAL\":%d", nmesh ? "," : "",
            names[m], k, k + 1);
        k += 2;
        if (s->temperature) add(&me, ",\"_TEMPERATURE\":%d", k++);
        if (s->age) add(&me, ",\"_AGE\":%d", k++);
        add(&me, "},\"indices\":%d,\"material\":%d,\"mode\":4}]}", k, m == 0 ? 0 : 1);
        add(&no, "%s{\"name\":\"%s\",\"mesh\":%d}", nmesh ? "," : "", names[m], nmesh);
        ++nmesh;
    }
    add(&j, "{\"asset\":{\"version\":\"2.0\",\"generator\":\"libsnow %s\"},\"scene\":0,\"scenes\":[{\"nodes\":[",
        snow_version());
    for (int n = 0; n < nmesh; ++n) add(&j, "%s%d", n ? "," : "", n);
    add(&j, "]}],\"nodes\":[%s],\"meshes\":[%s],", no.s ? no.s : "", me.s ? me.s : "");
    add(&j, "\"materials\":[{\"name\":\"snow\",\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.9,0.92,0.95,1],"
            "\"metallicFactor\":0,\"roughnessFactor\":0.7}},{\"name\":\"object\",\"pbrMetallicRoughness\":"
            "{\"baseColorFactor\":[0.3,0.29,0.27,1],\"metallicFactor\":0,\"roughnessFactor\":0.9}}],");
    add(&j, "\"accessors\":[%s],\"bufferViews\":[%s],\"buffers\":[{\"byteLength\":%zu}]}", acc.s ? acc.s : "",
        bv.s ? bv.s : "", offset);
    int failed = j.failed || acc.failed || bv.failed || me.failed || no.failed;
    free(acc.s);
    free(bv.s);
    free(me.s);
    free(no.s);
    if (failed) {
        free(j.s);
        return 0;
    }
    /* Chunks are 4-byte aligned: JSON padded with spaces, BIN with zeros
     * (every view is a multiple of 4 bytes already). */
    size_t jlen = (j.n + 3) & ~(size_t)3;
    size_t total = 12 + 8 + jlen + 8 + offset;
    int ok = total <= UINT32_MAX && fwrite("glTF", 1, 4, f) == 4 && write_u32(f, 2) && write_u32(f, (uint32_t)total) &&
             write_u32(f, (uint32_t)jlen) && fwrite("JSON", 1, 4, f) == 4 && fwrite(j.s, 1, j.n, f) == j.n;
    for (size_t p = j.n; ok && p < jlen; ++p) ok = fputc(' ', f) != EOF;
    free(j.s);
    ok = ok && write_u32(f, (uint32_t)offset) && fwrite("BIN\0", 1, 4, f) == 4;
    for (int v = 0; ok && v < nviews; ++v) {
        /* float and uint32 views: 4-byte words, little-endian on the way out. */
        ok = write_f32s(f, views[v].data, views[v].bytes / 4);
    }
    return ok;
}

snow_status export_write_mesh(const char *path, snow_export_format format, const snow_export_mesh *meshes,
                              const char *const *names, int count)
{
    export_file out;
    SNOW_FORWARD(export_file_open(&out, path));
    int ok = 0;
    switch (format) {
    case SNOW_EXPORT_PLY: ok = write_ply(out.f, meshes, count); break;
    case SNOW_EXPORT_OBJ: ok = write_obj(out.f, meshes, names, count); break;
    case SNOW_EXPORT_STL: ok = write_stl(out.f, meshes, count); break;
    case SNOW_EXPORT_GLB: ok = write_glb(out.f, meshes, names, count); break;
    default: break;
    }
    if (!ok) {
        export_file_commit(&out, 0);
        return snow_fail(SNOW_ERR_IO, "export: writing '%s' failed (out of memory, or a mesh too large for the format)",
                         path);
    }
    return export_file_commit(&out, 1);
}

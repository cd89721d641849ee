/* A loaded grid sent from the contained load's child to its parent through
 * a pipe (io_contain.c), so the parent never runs HDF5 on the file: the
 * child loads, the parent copies. Both ends are this library in one
 * process image, so fields travel in native byte order and size. The
 * receiver still bounds every count by the load def before allocating: it
 * never trusts the child more than it would trust a file. */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "io_contain.h"

#if SNOW_CONTAIN_FORK
#include <poll.h>
#include <time.h>
#include <unistd.h>

enum { WIRE_MAGIC = 0x534e4f47 /* "SNOG" */, WIRE_END = 0x534e4f45 /* "SNOE" */ };

typedef struct wire_head {
    uint32_t magic;
    int32_t nx, ny, nz;
    double voxel_size, origin[3], time;
    int64_t step;
    int32_t has_temperature, has_deposit_step, array_count, history_count;
} wire_head;

typedef struct wire_array {
    char path[128];
    int32_t dtype, ndim;
    int64_t shape[4];
} wire_array;

typedef struct wire_entry {
    char name[48];
    int32_t attr_count;
} wire_entry;

typedef struct wire_attr {
    char key[64];
    int32_t type, count;
    int64_t i;
    uint64_t string_length; /* SNOW_ATTR_STRING: bytes after, without the NUL */
} wire_attr;

/* ---- the child's end ---- */

int snow_wire_write(int fd, const void *data, size_t size)
{
    const char *p = data;
    while (size > 0) {
        ssize_t w = write(fd, p, size);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return -1;
        p += w;
        size -= (size_t)w;
    }
    return 0;
}

int snow_wire_send_grid(int fd, const snow_grid *g)
{
    wire_head h;
    memset(&h, 0, sizeof h);
    h.magic = WIRE_MAGIC;
    h.nx = g->nx;
    h.ny = g->ny;
    h.nz = g->nz;
    h.voxel_size = g->voxel_size;
    memcpy(h.origin, g->origin, sizeof h.origin);
    h.time = g->time;
    h.step = g->step;
    h.has_temperature = g->temperature != NULL;
    h.has_deposit_step = g->deposit_step != NULL;
    h.array_count = g->array_count;
    h.history_count = g->history_count;
    size_t n = (size_t)g->count;
    if (snow_wire_write(fd, &h, sizeof h) || snow_wire_write(fd, g->material, n)) return -1;
    if (g->temperature && snow_wire_write(fd, g->temperature, n * sizeof(float))) return -1;
    if (g->deposit_step && snow_wire_write(fd, g->deposit_step, n * sizeof(uint32_t))) return -1;
    for (int i = 0; i < g->array_count; ++i) {
        const snow_array *a = &g->arrays[i];
        wire_array w;
        memset(&w, 0, sizeof w);
        memcpy(w.path, a->path, sizeof w.path);
        w.dtype = (int32_t)a->dtype;
        w.ndim = a->ndim;
        int64_t count = 1;
        for (int k = 0; k < 4; ++k) w.shape[k] = a->shape[k];
        for (int k = 0; k < a->ndim; ++k) count *= a->shape[k];
        if (snow_wire_write(fd, &w, sizeof w)
            || snow_wire_write(fd, a->data, (size_t)count * snow_dtype_size(a->dtype)))
            return -1;
    }
    for (int i = 0; i < g->history_count; ++i) {
        const snow_history_entry *e = &g->history[i];
        wire_entry w;
        memset(&w, 0, sizeof w);
        memcpy(w.name, e->name, sizeof w.name);
        w.attr_count = e->attr_count;
        if (snow_wire_write(fd, &w, sizeof w)) return -1;
        for (int k = 0; k < e->attr_count; ++k) {
            const snow_attr *a = &e->attrs[k];
            wire_attr wa;
            memset(&wa, 0, sizeof wa);
            memcpy(wa.key, a->key, sizeof wa.key);
            wa.type = (int32_t)a->type;
            wa.count = a->count;
            wa.i = a->i;
            wa.string_length = a->type == SNOW_ATTR_STRING ? strlen(a->s) : 0;
            if (snow_wire_write(fd, &wa, sizeof wa)) return -1;
            if (a->type == SNOW_ATTR_DOUBLE && snow_wire_write(fd, a->d, (size_t)a->count * sizeof(double)))
                return -1;
            if (a->type == SNOW_ATTR_STRING && snow_wire_write(fd, a->s, wa.string_length)) return -1;
        }
    }
    uint32_t end = WIRE_END;
    return snow_wire_write(fd, &end, sizeof end);
}

/* ---- the parent's end ---- */

double snow_wire_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int snow_wire_read(snow_wire *w, void *data, size_t size)
{
    char *p = data;
    while (size > 0) {
        double left = w->deadline - snow_wire_now();
        if (left <= 0) {
            w->timed_out = 1;
            return -1;
        }
        struct pollfd pfd = {w->fd, POLLIN, 0};
        int ready = poll(&pfd, 1, left > 1e6 ? 1000000000 : (int)(left * 1000.0) + 1);
        if (ready < 0 && errno == EINTR) continue;
        if (ready == 0) continue; /* the deadline check above decides */
        ssize_t r = ready < 0 ? -1 : read(w->fd, p, size);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return -1; /* EOF: the child ended before sending it all */
        p += r;
        size -= (size_t)r;
    }
    return 0;
}

/* A bound broken by what the child sent: it is this library, so only a
 * corrupted child gets here; refuse like a bad file. */
#define WIRE_CHECK(cond, what) \
    do { if (!(cond)) { rc = snow_fail(SNOW_ERR_FORMAT, "the contained load sent a bad %s", (what)); goto done; } } while (0)
#define WIRE_READ(ptr, size) \
    do { if (snow_wire_read(w, (ptr), (size)) != 0) { rc = SNOW_ERR_IO; goto done; } } while (0)

snow_status snow_wire_receive_grid(snow_wire *w, const snow_load_def *def, snow_grid **out)
{
    snow_status rc = SNOW_OK;
    snow_grid *g = NULL;
    void *buf = NULL;
    char *text = NULL;
    wire_head h;
    WIRE_READ(&h, sizeof h);
    WIRE_CHECK(h.magic == WIRE_MAGIC && h.array_count >= 0 && h.history_count >= 0, "grid header");
    snow_grid_def gd = snow_grid_def_default();
    gd.nx = h.nx;
    gd.ny = h.ny;
    gd.nz = h.nz;
    gd.voxel_size = h.voxel_size;
    memcpy(gd.origin, h.origin, sizeof gd.origin);
    gd.max_voxels = def->max_voxels;
    rc = snow_grid_create(&gd, &g);
    if (rc == SNOW_OK) rc = snow_grid_set_clock(g, h.time, h.step);
    if (rc == SNOW_OK && h.has_temperature) rc = snow_grid_add_temperature(g, 0.0f);
    if (rc == SNOW_OK && h.has_deposit_step) rc = snow_grid_add_deposit_step(g);
    if (rc != SNOW_OK) goto done;
    size_t n = (size_t)g->count;
    WIRE_READ(g->material, n);
    if (g->temperature) WIRE_READ(g->temperature, n * sizeof(float));
    if (g->deposit_step) WIRE_READ(g->deposit_step, n * sizeof(uint32_t));
    int64_t budget = def->max_array_bytes;
    for (int i = 0; i < h.array_count; ++i) {
        wire_array a;
        WIRE_READ(&a, sizeof a);
        a.path[sizeof a.path - 1] = '\0';
        size_t elem = snow_dtype_size((snow_dtype)a.dtype);
        WIRE_CHECK(elem > 0 && a.ndim >= 1 && a.ndim <= 4, "array");
        int64_t count = 1;
        for (int k = 0; k < a.ndim; ++k) {
            WIRE_CHECK(a.shape[k] >= 0 && (a.shape[k] == 0 || count <= budget / a.shape[k]), "array shape");
            count *= a.shape[k];
        }
        WIRE_CHECK(count <= budget / (int64_t)elem, "array size");
        budget -= count * (int64_t)elem;
        buf = malloc(count > 0 ? (size_t)count * elem : 1);
        if (buf == NULL) {
            rc = snow_fail(SNOW_ERR_NOMEM, "out of memory for array '%s'", a.path);
            goto done;
        }
        WIRE_READ(buf, (size_t)count * elem);
        rc = snow_grid_set_array(g, a.path, (snow_dtype)a.dtype, a.ndim, a.shape, buf);
        free(buf);
        buf = NULL;
        if (rc != SNOW_OK) goto done;
    }
    for (int i = 0; i < h.history_count; ++i) {
        wire_entry we;
        WIRE_READ(&we, sizeof we);
        we.name[sizeof we.name - 1] = '\0';
        WIRE_CHECK(we.attr_count >= 0 && we.attr_count <= 1 << 20, "history entry");
        snow_history_entry *e = NULL;
        rc = snow_history_adopt(g, we.name, &e);
        for (int k = 0; rc == SNOW_OK && k < we.attr_count; ++k) {
            wire_attr a;
            WIRE_READ(&a, sizeof a);
            a.key[sizeof a.key - 1] = '\0';
            if (a.type == SNOW_ATTR_INT) {
                rc = snow_history_set_int(e, a.key, a.i);
            } else if (a.type == SNOW_ATTR_DOUBLE) {
                WIRE_CHECK(a.count >= 1 && a.count <= 1 << 17, "history value count"); /* 1 MiB attributes */
                buf = malloc((size_t)a.count * sizeof(double));
                if (buf == NULL) { rc = snow_fail(SNOW_ERR_NOMEM, "out of memory for history"); goto done; }
                WIRE_READ(buf, (size_t)a.count * sizeof(double));
                rc = snow_history_set_doubles(e, a.key, a.count, buf);
                free(buf);
                buf = NULL;
            } else {
                WIRE_CHECK(a.type == SNOW_ATTR_STRING && a.string_length <= 1 << 20, "history string");
                text = malloc((size_t)a.string_length + 1);
                if (text == NULL) { rc = snow_fail(SNOW_ERR_NOMEM, "out of memory for history"); goto done; }
                WIRE_READ(text, (size_t)a.string_length);
                text[a.string_length] = '\0';
                rc = snow_history_set_string(e, a.key, text);
                free(text);
                text = NULL;
            }
        }
        if (rc != SNOW_OK) goto done;
    }
    uint32_t end = 0;
    WIRE_READ(&end, sizeof end);
    WIRE_CHECK(end == WIRE_END, "grid end");
done:
    free(buf);
    free(text);
    if (rc != SNOW_OK) {
        snow_grid_free(g);
        return rc;
    }
    *out = g;
    return SNOW_OK;
}

#endif

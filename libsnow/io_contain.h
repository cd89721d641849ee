/* Private to the contained load (io_contain.c, io_contain_wire.c): the
 * pipe between its child and parent. */
#ifndef SNOW_IO_CONTAIN_H
#define SNOW_IO_CONTAIN_H

#include <stddef.h>

#include "io_common.h"

#if defined(_WIN32)
#define SNOW_CONTAIN_FORK 0
#else
#define SNOW_CONTAIN_FORK 1

/* The parent's end of the pipe: reads give up at `deadline` (CLOCK_MONOTONIC
 * seconds), setting timed_out. */
typedef struct snow_wire {
    int fd;
    double deadline;
    int timed_out;
} snow_wire;

/* The child's end: every byte or -1 (EINTR retried). */
int snow_wire_write(int fd, const void *data, size_t size);
/* The grid the child loaded, all of it, then an end mark; -1 on a write error. */
int snow_wire_send_grid(int fd, const snow_grid *g);

/* CLOCK_MONOTONIC, seconds: for deadlines. */
double snow_wire_now(void);
/* Exactly `size` bytes or -1 (EOF or the deadline). */
int snow_wire_read(snow_wire *w, void *data, size_t size);
/* A new grid from snow_wire_send_grid's bytes, each count bounded by `def`
 * before it is allocated. SNOW_ERR_IO without a message: the pipe ended or
 * the deadline passed first (the caller asks the child why). */
snow_status snow_wire_receive_grid(snow_wire *w, const snow_load_def *def, snow_grid **out);

#endif
#endif

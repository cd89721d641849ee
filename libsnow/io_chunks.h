/* Writing a whole chunked dataset by chunks compressed on all threads
 * (io_chunks.c). Private to the writer (io_write.c). */
#ifndef SNOW_IO_CHUNKS_H
#define SNOW_IO_CHUNKS_H

#include "io_common.h"

/* Writes the C-order array `data` (dims[0..rank-1], rank 1..4, elements of
 * `elem` bytes in the dataset's own file type) into the chunked dataset `ds`
 * whose chunks are chunk[0..rank-1] and whose filters are the shuffle (if
 * `shuffled`) then deflate at `level`, as HDF5 would. Call outside any
 * OpenMP region; `what` names the dataset in failure messages. */
snow_status io_write_chunks(hid_t ds, int rank, const hsize_t *dims, const hsize_t *chunk, size_t elem,
                            int shuffled, int level, const void *data, const char *what);

#endif

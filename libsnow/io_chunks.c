/* The chunks of a dataset compressed on all threads and written as they are
 * (H5Dwrite_chunk), instead of HDF5 running its filter pipeline over them one
 * by one on the calling thread: a 128^3 scene file spends most of its save in
 * deflate (docs/format.md, "Compression"). Each chunk goes through the same
 * filters the dataset declares, the way HDF5's own would run them: the
 * shuffle of H5Zshuffle.c (byte k of element i moved to k * n + i) and zlib's
 * compress2 at the declared level (H5Zdeflate.c; here its own steps, with
 * deflate's memory from the slot), so a reader sees the chunks
 * HDF5 itself would have written. Edge chunks are written whole, the part
 * beyond the array zero. The bytes depend on the data alone, not on the
 * number of threads, and the chunks are written in the order of their
 * indices. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <zlib.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "io_chunks.h"

/* H5Dwrite_chunk since HDF5 1.10.3; before it the high-level library's
 * H5DOwrite_chunk (1.8.11), the same call. */
#if H5_VERSION_GE(1, 10, 3)
#define WRITE_CHUNK H5Dwrite_chunk
#else
#include <hdf5_hl.h>
#define WRITE_CHUNK H5DOwrite_chunk
#endif

/* POOL: what deflate asks of its allocator at compress2's settings
 * (window bits 15, memory level 8: 2^17 + 2^17 bytes and its state, zlib's
 * zconf.h), with room to spare. */
enum { MAX_RANK = 4, SLOTS_PER_THREAD = 2, POOL = 320 * 1024 };

/* The buffers of one chunk in flight, all allocated on the calling thread:
 * deflate takes its memory from `pool`, so no worker thread calls malloc.
 * (A thread's first malloc gives it an arena of its own, 64 MiB of address
 * space that a later contained load's child could fill past its
 * RLIMIT_AS budget: docs/security.md.) */
typedef struct chunk_slot {
    hsize_t start[MAX_RANK]; /* the chunk's first element */
    unsigned char *raw, *shuffled, *out, *pool;
    size_t pool_used;
    uLongf out_size;
    int failed;
} chunk_slot;

/* From the pool; past it (a zlib that asks for more than this one) from
 * the heap after all. */
static voidpf pool_alloc(voidpf opaque, uInt items, uInt size)
{
    chunk_slot *slot = opaque;
    const size_t bytes = ((size_t)items * size + 15) / 16 * 16;
    if (bytes > POOL - slot->pool_used) return calloc(items, size);
    void *p = slot->pool + slot->pool_used;
    slot->pool_used += bytes;
    return p;
}

static void pool_free(voidpf opaque, voidpf address)
{
    const chunk_slot *slot = opaque;
    const unsigned char *p = address;
    if (p < slot->pool || p >= slot->pool + POOL) free(address); /* the pool is reset for the next chunk */
}

/* compress2 (zlib's compress.c) with the slot's pool for deflate's memory:
 * the same stream, bit for bit. */
static int deflate_chunk(chunk_slot *slot, const unsigned char *in, uLong in_size, int level)
{
    z_stream z;
    memset(&z, 0, sizeof z);
    z.zalloc = pool_alloc;
    z.zfree = pool_free;
    z.opaque = slot;
    slot->pool_used = 0;
    if (deflateInit(&z, level) != Z_OK) return 0;
    z.next_in = (Bytef *)(uintptr_t)in; /* zlib's API is not const */
    z.avail_in = (uInt)in_size;
    z.next_out = slot->out;
    z.avail_out = (uInt)slot->out_size;
    const int done = deflate(&z, Z_FINISH) == Z_STREAM_END;
    slot->out_size = z.total_out;
    return deflateEnd(&z) == Z_OK && done;
}

/* The first element of chunk number `index` (chunk indices in C order). */
static void chunk_start(int rank, const hsize_t *dims, const hsize_t *chunk, int64_t index, hsize_t *start)
{
    for (int k = rank - 1; k >= 0; --k) {
        const hsize_t per = (dims[k] + chunk[k] - 1) / chunk[k];
        start[k] = (hsize_t)(index % (int64_t)per) * chunk[k];
        index /= (int64_t)per;
    }
}

/* Copies the chunk at `start` out of the C-order array `data` into `raw`
 * (the chunk's own C order), zero where the chunk reaches past the array. */
static void gather(int rank, const hsize_t *dims, const hsize_t *chunk, const hsize_t *start, size_t elem,
                   const unsigned char *data, unsigned char *raw)
{
    const int last = rank - 1;
    const hsize_t row = chunk[last], inside = dims[last] - start[last] < row ? dims[last] - start[last] : row;
    hsize_t at[MAX_RANK] = {0}; /* position of the row within the chunk, leading dimensions */
    for (unsigned char *dst = raw;; dst += row * elem) {
        int beyond = 0;
        hsize_t src = 0;
        for (int k = 0; k < last; ++k) {
            beyond |= start[k] + at[k] >= dims[k];
            src = src * dims[k] + start[k] + at[k];
        }
        src = src * dims[last] + start[last];
        if (beyond) {
            memset(dst, 0, row * elem);
        } else {
            memcpy(dst, data + src * elem, inside * elem);
            memset(dst + inside * elem, 0, (row - inside) * elem);
        }
        int k = last - 1;
        while (k >= 0 && ++at[k] == chunk[k]) at[k--] = 0;
        if (k < 0) break;
    }
}

/* HDF5's shuffle filter on n elements of `elem` bytes. */
static void shuffle(size_t elem, size_t n, const unsigned char *in, unsigned char *out)
{
    for (size_t k = 0; k < elem; ++k) {
        unsigned char *dst = out + k * n;
        for (size_t i = 0; i < n; ++i) dst[i] = in[i * elem + k];
    }
}

static void free_slots(chunk_slot *slots, int count)
{
    for (int s = 0; s < count; ++s) {
        free(slots[s].raw);
        free(slots[s].shuffled);
        free(slots[s].out);
        free(slots[s].pool);
    }
    free(slots);
}

snow_status io_write_chunks(hid_t ds, int rank, const hsize_t *dims, const hsize_t *chunk, size_t elem,
                            int shuffled, int level, const void *data, const char *what)
{
    SNOW_RETURN_IF(rank < 1 || rank > MAX_RANK, SNOW_ERR_ARGUMENT, "%s: rank %d (allowed 1..%d)", what, rank,
                   MAX_RANK);
    int64_t chunks = 1;
    size_t count = 1;
    for (int k = 0; k < rank; ++k) {
        chunks *= (int64_t)((dims[k] + chunk[k] - 1) / chunk[k]);
        count *= (size_t)chunk[k];
    }
    const size_t bytes = count * elem;
    const uLong bound = compressBound((uLong)bytes);
#ifdef _OPENMP
    const int threads = omp_get_max_threads();
#else
    const int threads = 1;
#endif
    int nslots = threads * SLOTS_PER_THREAD;
    if (nslots > chunks) nslots = (int)chunks;
    chunk_slot *slots = calloc((size_t)nslots, sizeof *slots);
    int ok = slots != NULL;
    for (int s = 0; ok && s < nslots; ++s) {
        slots[s].raw = malloc(bytes);
        slots[s].shuffled = shuffled && elem > 1 ? malloc(bytes) : NULL;
        slots[s].out = malloc(bound);
        slots[s].pool = malloc(POOL);
        ok = slots[s].raw != NULL && slots[s].out != NULL && slots[s].pool != NULL &&
             (slots[s].shuffled != NULL || !shuffled || elem == 1);
    }
    if (!ok) {
        if (slots != NULL) free_slots(slots, nslots);
        return snow_fail(SNOW_ERR_NOMEM, "%s: out of memory for %d chunks of %zu bytes", what, nslots, bytes);
    }
    snow_status rc = SNOW_OK;
    for (int64_t first = 0; rc == SNOW_OK && first < chunks; first += nslots) {
        const int batch = chunks - first < nslots ? (int)(chunks - first) : nslots;
        /* Compressed on all threads; HDF5 is called on this one only. */
#pragma omp parallel for schedule(dynamic, 1) if (batch > 1)
        for (int s = 0; s < batch; ++s) {
            chunk_slot *slot = &slots[s];
            chunk_start(rank, dims, chunk, first + s, slot->start);
            gather(rank, dims, chunk, slot->start, elem, data, slot->raw);
            const unsigned char *in = slot->raw;
            if (slot->shuffled != NULL) {
                shuffle(elem, count, slot->raw, slot->shuffled);
                in = slot->shuffled;
            }
            slot->out_size = bound;
            slot->failed = !deflate_chunk(slot, in, (uLong)bytes, level);
        }
        for (int s = 0; rc == SNOW_OK && s < batch; ++s) {
            if (slots[s].failed)
                rc = snow_fail(SNOW_ERR_IO, "%s: zlib could not compress chunk %lld", what, (long long)(first + s));
            else if (WRITE_CHUNK(ds, H5P_DEFAULT, 0, slots[s].start, (size_t)slots[s].out_size, slots[s].out) < 0)
                rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot write chunk %lld", what, (long long)(first + s));
        }
    }
    free_slots(slots, nslots);
    return rc;
}

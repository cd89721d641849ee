/* A check of the file's global heap collections before HDF5 reads any
 * variable-length string from them (docs/security.md).
 *
 * HDF5 up to at least 1.10.8 (Debian 12) trusts the object sizes in a global
 * heap collection ("GCOL"): H5HG__cache_heap_deserialize only asserts that an
 * object fits its collection, and H5HG_read then copies the declared size out
 * of the collection's buffer into a conversion buffer sized from the string's
 * own length. One corrupted size is a heap overflow inside H5Aread. So the
 * loader walks every collection the way HDF5 will and refuses the file when
 * an object does not fit, when a walk would not advance (a zero-sized free
 * object makes HDF5 loop forever), or when an object is larger than HDF5's
 * smallest conversion buffer (H5T_VLEN_MIN_CONF_BUF_SIZE, 4096 bytes): a
 * string no longer than that cannot overflow the buffer whatever length its
 * descriptor claims. */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io_common.h"

enum { BLOCK = 1 << 20, GCOL_MIN_CONV_BUF = 4096 };

static uint64_t decode_le(const unsigned char *p, int n)
{
    uint64_t v = 0;
    for (int k = n - 1; k >= 0; --k) v = (v << 8) | p[k];
    return v;
}

static uint64_t align8(uint64_t x) { return (x + 7u) / 8u * 8u; }

/* The superblock's "size of lengths" (2, 4 or 8; 0 if it cannot be read). */
static int sizeof_lengths(FILE *f, long long base)
{
    unsigned char sb[16];
    if (fseeko(f, (off_t)base, SEEK_SET) != 0 || fread(sb, 1, sizeof sb, f) != sizeof sb) return 0;
    int version = sb[8];
    int n = version <= 1 ? sb[14] : sb[10];
    return n == 2 || n == 4 || n == 8 ? n : 0;
}

/* Walks the collection at `at` exactly as HDF5 will (see above). */
static snow_status check_collection(FILE *f, long long at, long long file_size, int len)
{
    const uint64_t hdr = align8(8u + (uint64_t)len), objhdr = align8(8u + (uint64_t)len);
    unsigned char head[24];
    if (fseeko(f, (off_t)at, SEEK_SET) != 0 || fread(head, 1, 8u + (size_t)len, f) != 8u + (size_t)len)
        return snow_fail(SNOW_ERR_FORMAT, "global heap collection at byte %lld is cut off", at);
    if (head[4] != 1) return SNOW_OK; /* not a version-1 collection: HDF5 refuses it itself */
    const uint64_t size = decode_le(head + 8, len);
    SNOW_RETURN_IF(size < hdr || size > (uint64_t)(file_size - at), SNOW_ERR_FORMAT,
                   "global heap collection at byte %lld: size %llu does not fit the file", at,
                   (unsigned long long)size);
    uint64_t p = hdr;
    while (p < size) {
        if (p + objhdr > size) break; /* a tail too small for a header is free space */
        unsigned char obj[24];
        if (fseeko(f, (off_t)(at + (long long)p), SEEK_SET) != 0
            || fread(obj, 1, (size_t)objhdr, f) != (size_t)objhdr)
            return snow_fail(SNOW_ERR_FORMAT, "global heap collection at byte %lld is cut off", at);
        const unsigned idx = (unsigned)decode_le(obj, 2);
        const uint64_t osize = decode_le(obj + 8, len);
        SNOW_RETURN_IF(idx > 0 && osize > GCOL_MIN_CONV_BUF, SNOW_ERR_FORMAT,
                       "global heap collection at byte %lld: object %u of %llu bytes is longer than "
                       "the %d bytes libsnow lets HDF5 read as a string", at, idx,
                       (unsigned long long)osize, GCOL_MIN_CONV_BUF);
        const uint64_t need = idx > 0 ? objhdr + align8(osize) : osize;
        SNOW_RETURN_IF(need < objhdr || need > size - p, SNOW_ERR_FORMAT,
                       "global heap collection at byte %lld: object %u of %llu bytes does not fit "
                       "the collection of %llu bytes", at, idx, (unsigned long long)osize,
                       (unsigned long long)size);
        p += need;
    }
    return SNOW_OK;
}

snow_status snow_h5_check_global_heaps(const char *path, long long base)
{
    FILE *f = fopen(path, "rb");
    SNOW_RETURN_IF(f == NULL, SNOW_ERR_IO, "cannot open the file: %s", strerror(errno));
    snow_status rc = SNOW_OK;
    unsigned char *buf = malloc(BLOCK + 3);
    int len = sizeof_lengths(f, base);
    long long file_size = -1;
    if (buf == NULL) rc = snow_fail(SNOW_ERR_NOMEM, "out of memory checking the global heap");
    else if (len == 0) rc = snow_fail(SNOW_ERR_FORMAT, "the superblock's size of lengths cannot be read");
    else if (fseeko(f, 0, SEEK_END) != 0 || (file_size = (long long)ftello(f)) < 0)
        rc = snow_fail(SNOW_ERR_IO, "cannot read the file: %s", strerror(errno));
    /* Scan for "GCOL" in blocks that overlap by 3 bytes, so no signature is split. */
    for (long long at = 0; rc == SNOW_OK && at < file_size; at += BLOCK) {
        size_t want = (size_t)(file_size - at < BLOCK + 3 ? file_size - at : BLOCK + 3);
        if (fseeko(f, (off_t)at, SEEK_SET) != 0 || fread(buf, 1, want, f) != want) {
            rc = snow_fail(SNOW_ERR_IO, "cannot read the file: %s", strerror(errno));
            break;
        }
        for (size_t i = 0; rc == SNOW_OK && i + 4 <= want && i < BLOCK; ++i)
            if (buf[i] == 'G' && memcmp(buf + i, "GCOL", 4) == 0)
                rc = check_collection(f, at + (long long)i, file_size, len);
    }
    free(buf);
    fclose(f);
    return rc;
}

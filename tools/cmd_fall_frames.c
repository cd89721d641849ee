/* Side-view PNG frames of falling flakes, written without any image library:
 * a PNG with "stored" (uncompressed) deflate blocks needs only CRC-32 and
 * Adler-32. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmd_fall_frames.h"

enum { FRAME_TARGET_PIXELS = 480, STORED_BLOCK_MAX = 65535 };

static uint32_t crc_update(uint32_t crc, const uint8_t *p, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        crc ^= p[i];
        for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return crc;
}

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16); p[2] = (uint8_t)(v >> 8); p[3] = (uint8_t)v;
}

static int write_chunk(FILE *out, const char *type, const uint8_t *data, size_t n)
{
    uint8_t head[8];
    put_u32(head, (uint32_t)n);
    memcpy(head + 4, type, 4);
    uint32_t crc = crc_update(0xFFFFFFFFu, head + 4, 4);
    crc = crc_update(crc, data, n) ^ 0xFFFFFFFFu;
    uint8_t tail[4];
    put_u32(tail, crc);
    return fwrite(head, 1, 8, out) == 8 && (n == 0 || fwrite(data, 1, n, out) == n) && fwrite(tail, 1, 4, out) == 4;
}

/* RGB8 image -> PNG (zlib stream of stored blocks over filter-0 rows). */
static int write_png(const char *path, const uint8_t *rgb, int width, int height)
{
    size_t row = (size_t)width * 3 + 1, raw_size = row * (size_t)height;
    size_t blocks = (raw_size + STORED_BLOCK_MAX - 1) / STORED_BLOCK_MAX;
    size_t z_size = 2 + blocks * 5 + raw_size + 4;
    uint8_t *raw = malloc(raw_size), *z = malloc(z_size);
    int ok = raw != NULL && z != NULL;
    if (ok) {
        for (int y = 0; y < height; ++y) {
            raw[(size_t)y * row] = 0;
            memcpy(raw + (size_t)y * row + 1, rgb + (size_t)y * width * 3, (size_t)width * 3);
        }
        size_t at = 0;
        z[at++] = 0x78; z[at++] = 0x01;
        uint32_t a = 1, b = 0;
        for (size_t done = 0; done < raw_size;) {
            size_t n = raw_size - done < STORED_BLOCK_MAX ? raw_size - done : STORED_BLOCK_MAX;
            z[at++] = done + n == raw_size ? 1 : 0;
            z[at++] = (uint8_t)n; z[at++] = (uint8_t)(n >> 8);
            z[at++] = (uint8_t)~n; z[at++] = (uint8_t)(~n >> 8);
            memcpy(z + at, raw + done, n);
            for (size_t i = 0; i < n; ++i) {
                a = (a + raw[done + i]) % 65521u;
                b = (b + a) % 65521u;
            }
            at += n;
            done += n;
        }
        put_u32(z + at, (b << 16) | a);
        at += 4;
        uint8_t ihdr[13];
        put_u32(ihdr, (uint32_t)width);
        put_u32(ihdr + 4, (uint32_t)height);
        ihdr[8] = 8; ihdr[9] = 2; ihdr[10] = 0; ihdr[11] = 0; ihdr[12] = 0;
        static const uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
        FILE *out = fopen(path, "wb");
        ok = out != NULL && fwrite(signature, 1, 8, out) == 8 && write_chunk(out, "IHDR", ihdr, 13) &&
             write_chunk(out, "IDAT", z, at) && write_chunk(out, "IEND", NULL, 0);
        if (out != NULL && fclose(out) != 0) ok = 0;
    }
    free(raw);
    free(z);
    return ok;
}

int fall_frames_init(fall_frames *f, const snow_grid *grid, const char *dir, int every)
{
    memset(f, 0, sizeof *f);
    f->dir = dir;
    f->every = every;
    snow_grid_shape(grid, &f->nx, &f->ny, &f->nz);
    f->d = snow_grid_voxel_size(grid);
    snow_grid_origin(grid, f->origin);
    int longest = f->nx > f->nz ? f->nx : f->nz;
    f->scale = longest >= FRAME_TARGET_PIXELS ? 1 : FRAME_TARGET_PIXELS / longest;
    f->width = f->nx * f->scale;
    f->height = f->nz * f->scale;
    size_t pixels = (size_t)f->width * (size_t)f->height;
    f->background = malloc(pixels * 3);
    f->image = malloc(pixels * 3);
    f->depth = malloc((size_t)f->nx * (size_t)f->nz * sizeof(int));
    if (f->background == NULL || f->image == NULL || f->depth == NULL) return -1;
    const uint8_t *m = snow_grid_material_const(grid);
    static const double albedo[4][3] = {{0, 0, 0}, {235, 238, 242}, {110, 108, 104}, {70, 58, 48}};
    for (int z = 0; z < f->nz; ++z)
        for (int x = 0; x < f->nx; ++x) {
            int y = 0;
            while (y < f->ny && m[((size_t)z * f->ny + y) * f->nx + x] == SNOW_AIR) ++y;
            f->depth[z * f->nx + x] = y;
            double rgb[3];
            if (y < f->ny) {
                /* Nearer solids are brighter: a cheap depth cue. */
                double shade = 1.0 - 0.45 * (double)y / f->ny;
                for (int k = 0; k < 3; ++k) rgb[k] = albedo[m[((size_t)z * f->ny + y) * f->nx + x]][k] * shade;
            } else {
                double t = 1.0 - (z + 0.5) / f->nz; /* sky: darker blue at the top */
                rgb[0] = 150 + 76 * t; rgb[1] = 184 + 49 * t; rgb[2] = 222 + 18 * t;
            }
            for (int sy = 0; sy < f->scale; ++sy)
                for (int sx = 0; sx < f->scale; ++sx) {
                    size_t px = (size_t)(f->height - 1 - (z * f->scale + sy)) * f->width + (size_t)(x * f->scale + sx);
                    for (int k = 0; k < 3; ++k) f->background[3 * px + k] = (uint8_t)rgb[k];
                }
        }
    return 0;
}

void fall_frames_free(fall_frames *f)
{
    free(f->background);
    free(f->image);
    free(f->depth);
}

static void dot(fall_frames *f, int cx, int cy, int radius, double alpha)
{
    for (int dy = -radius; dy <= radius; ++dy)
        for (int dx = -radius; dx <= radius; ++dx) {
            int x = cx + dx, y = cy + dy;
            if (x < 0 || y < 0 || x >= f->width || y >= f->height || dx * dx + dy * dy > radius * radius + 1) continue;
            uint8_t *p = &f->image[3 * ((size_t)y * f->width + x)];
            for (int k = 0; k < 3; ++k) p[k] = (uint8_t)(p[k] + alpha * (255 - p[k]));
        }
}

int fall_frames_step(void *user, int64_t step, int64_t flakes, const double *position, const uint8_t *state)
{
    fall_frames *f = user;
    if (step % f->every != 0) return 0;
    memcpy(f->image, f->background, (size_t)f->width * f->height * 3);
    int radius = f->scale >= 4 ? 2 : 1;
    for (int64_t i = 0; i < flakes; ++i) {
        if (state[i] == SNOW_FLAKE_LOST) continue;
        const double *p = &position[3 * i];
        double gx = (p[0] - f->origin[0]) / f->d, gy = (p[1] - f->origin[1]) / f->d, gz = (p[2] - f->origin[2]) / f->d;
        if (!(gx >= 0 && gy >= 0 && gz >= 0 && gx < f->nx && gy < f->ny && gz < f->nz)) continue;
        if (f->depth[(int)gz * f->nx + (int)gx] < (int)gy) continue; /* behind a solid */
        double near = 1.0 - gy / f->ny;
        dot(f, (int)(gx * f->scale), f->height - 1 - (int)(gz * f->scale), near > 0.5 ? radius : radius - 1,
            0.45 + 0.55 * near);
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/fall_%05lld.png", f->dir, (long long)(step / f->every));
    if (!write_png(path, f->image, f->width, f->height)) {
        snprintf(f->error, sizeof f->error, "cannot write frame %s", path);
        return 1;
    }
    f->written++;
    return 0;
}

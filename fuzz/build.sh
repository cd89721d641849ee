#!/usr/bin/env bash
# Builds the libFuzzer target fuzz/build/fuzz_load with clang, ASan and UBSan
# from the library's reader/writer sources (no OpenMP, no PNG: loading needs
# neither). Usage: fuzz/build.sh [clang]
set -euo pipefail
cd "$(dirname "$0")/.."
cc=${1:-clang}
out=fuzz/build
mkdir -p "$out"
printf '#define SNOW_THREAD_LOCAL __thread\n' > "$out/snow_config.h"
# The public headers include snow/version.h, which Meson generates: a stand-in.
mkdir -p "$out/snow"
printf '%s\n' '#ifndef SNOW_VERSION_H' '#define SNOW_VERSION_H' '#define SNOW_VERSION_MAJOR 0' \
  '#define SNOW_VERSION_MINOR 0' '#define SNOW_VERSION_PATCH 0' '#define SNOW_VERSION_STRING "fuzz"' '#endif' \
  > "$out/snow/version.h"
hdf5_cflags=$(pkg-config --cflags hdf5 2>/dev/null || echo -I/usr/include/hdf5/serial)
hdf5_libs=$(pkg-config --libs hdf5 2>/dev/null || echo "-L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5")
# io_write.c uses the high-level library's dimension scales (H5DS), io_chunks.c zlib.
hdf5_libs="-lhdf5_hl $hdf5_libs -lz"
srcs=(status.c param.c grid.c history.c surface.c io_common.c io_heap.c io_contain.c io_contain_wire.c io_atomic.c io_read.c io_write.c io_chunks.c)
# Up to date: nothing to do (dev.sh test calls this every time).
if [ -x "$out/fuzz_load" ] && [ -z "$(find fuzz/fuzz_load.c fuzz/build.sh libsnow include -newer "$out/fuzz_load" -name '*.[ch]' -o -newer "$out/fuzz_load" -name build.sh | head -1)" ]; then
  echo "$out/fuzz_load"
  exit 0
fi
"$cc" -g -O1 -std=c99 -D_POSIX_C_SOURCE=200809L -DSNOW_BUILDING_LIBRARY \
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -Iinclude -Ilibsnow -I"$out" $hdf5_cflags \
  fuzz/fuzz_load.c "${srcs[@]/#/libsnow/}" $hdf5_libs -lm -o "$out/fuzz_load"
echo "$out/fuzz_load"

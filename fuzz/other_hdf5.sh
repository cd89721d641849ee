#!/usr/bin/env bash
# Builds the HDF5 C library from a source tree (e.g. the one the Rust crate
# hdf5-metno-src bundles: 0.9.5 has HDF5 1.14.6, 0.10.4 has 2.2.0; `cargo fetch`
# in a project depending on it puts it under ~/.cargo/registry/src/), C only,
# no tools, tests or high-level library, then fuzz/replay.c against it and
# against the system HDF5, and replays the given files with both (docs/security.md).
# Not part of ./dev.sh: the HDF5 build takes ~8 minutes on 2 cores.
#   fuzz/other_hdf5.sh HDF5_SOURCE_DIR WORK_DIR FILE...
set -euo pipefail
src=$1 work=$2; shift 2
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$work/build"
if [ ! -f "$work/install/lib/libhdf5.so" ]; then
  (cd "$work/build" && cmake "$src" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$work/install" \
     -DBUILD_SHARED_LIBS=ON -DBUILD_STATIC_LIBS=OFF -DBUILD_TESTING=OFF -DHDF5_BUILD_TOOLS=OFF \
     -DHDF5_BUILD_EXAMPLES=OFF -DHDF5_BUILD_HL_LIB=OFF -DHDF5_BUILD_CPP_LIB=OFF -DHDF5_BUILD_FORTRAN=OFF \
     -DHDF5_BUILD_JAVA=OFF -DHDF5_BUILD_UTILS=OFF -DHDF5_ENABLE_Z_LIB_SUPPORT=ON -DHDF5_ENABLE_SZIP_SUPPORT=OFF \
     >/dev/null && make -j"$(nproc)" >/dev/null && make install >/dev/null)
fi
"$root/fuzz/build.sh" >/dev/null # the stand-in headers in fuzz/build/
srcs=(status.c grid.c history.c surface.c io_common.c io_heap.c io_atomic.c io_read.c io_write.c io_chunks.c)
build_replay() { # out hdf5-cflags hdf5-libs...
  local out=$1 cflags=$2; shift 2
  clang -g -O1 -std=c99 -D_POSIX_C_SOURCE=200809L -DSNOW_BUILDING_LIBRARY -fsanitize=address,undefined \
    -I"$root/include" -I"$root/libsnow" -I"$root/fuzz/build" $cflags \
    "$root/fuzz/replay.c" "${srcs[@]/#/$root/libsnow/}" "$@" -lz -lm -o "$out"
}
build_replay "$work/replay_system" "$(pkg-config --cflags hdf5)" $(pkg-config --libs hdf5)
build_replay "$work/replay_other" "-I$work/install/include" -L"$work/install/lib" -Wl,-rpath,"$work/install/lib" -lhdf5
for v in system other; do
  ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1 "$work/replay_$v" "$@" > "$work/replay_$v.tsv" 2>/dev/null || true
  tail -1 "$work/replay_$v.tsv" | sed "s/^/$(head -1 "$work/replay_$v.tsv"): /"
done

#!/usr/bin/env bash
# Set-up, main job and tests for libsnow. Idempotent: a second run with
# nothing changed only checks and rebuilds what changed.
#
#   ./dev.sh main   set up, build, run the main job on a built-in scene -> out/
#   ./dev.sh test   set up, build, run every test (C, sanitizers, Python)
#   ./dev.sh blender  the Blender import-and-render check of the exports alone
set -euo pipefail
cd "$(dirname "$0")"
root=$PWD
venv=$root/.venv

log() { [ -n "${SNOW_QUIET:-}" ] || echo "== $*" >&2; }

debian_packages=(build-essential pkg-config libhdf5-dev zlib1g-dev libpng-dev check python3-venv libassimp-dev clang libclang-rt-dev libembree-dev
  # export (docs/export.md): decimation, OpenVDB (C++, needs Boost headers), and Blender
  # with numpy for its glTF importer, the client the export tests render with.
  g++ libmeshoptimizer-dev libopenvdb-dev libboost-dev blender python3-numpy ffmpeg)

setup_system() {
  local missing=()
  for p in "${debian_packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    log "installing Debian packages: ${missing[*]}"
    local sudo=""
    [ "$(id -u)" = 0 ] || sudo=sudo
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
  fi
}

setup_python() {
  if [ ! -x "$venv/bin/python" ]; then
    log "creating $venv"
    python3 -m venv "$venv"
  fi
  local stamp=$venv/.requirements.stamp
  if [ ! -f "$stamp" ] || [ python/requirements.txt -nt "$stamp" ]; then
    log "installing Python packages"
    "$venv/bin/pip" install -q --upgrade pip
    "$venv/bin/pip" install -q -r python/requirements.txt
    touch "$stamp"
  fi
}

# Configure (once), build and install into the venv: libsnow.so, snowtool,
# headers, pkg-config file and the Python package.
build() {
  local dir=$1; shift
  if [ ! -f "$dir/build.ninja" ]; then
    log "configuring $dir"
    "$venv/bin/meson" setup "$dir" --prefix="$venv" --libdir=lib "$@" >/dev/null
  fi
  "$venv/bin/meson" compile -C "$dir" >/dev/null
}

setup() {
  setup_system
  setup_python
  export PATH=$venv/bin:$PATH
  build build
  "$venv/bin/meson" install -C build --quiet >/dev/null
}

main_job() {
  setup
  mkdir -p out
  local tool=$venv/bin/snowtool
  log "scene: lantern 128^3 with a 4-voxel snow layer"
  "$tool" scene lantern --size 128 --snow-depth 4 -o out/lantern.h5
  "$tool" info out/lantern.h5
  log "preview picture"
  "$venv/bin/python" -m libsnow.preview out/lantern.h5 out/lantern.png --elevation 20
  log "snowfall (SPEC 3): storm frames, calm and storm GIFs"
  "$tool" fall out/lantern.h5 out/lantern_fall.h5 --preset storm --flakes 4000 --steps 200 \
    --frames out/fall_frames --frame-every 20 --flake-radius 0.008 --flake-shutter 0.02
  "$venv/bin/python" -m libsnow.fall_gif out/lantern.h5 out/fall_calm.gif --preset calm
  "$venv/bin/python" -m libsnow.fall_gif out/lantern.h5 out/fall_storm.gif --preset storm
  log "falling flakes (SPEC 6): the snowfall's flakes over the snow cover; calm and storm animations"
  "$tool" render out/lantern_fall.h5 out/lantern_fall_render.png --width 1280 --height 720 \
    --flake-radius 0.006 --flake-shutter 0.02
  "$venv/bin/python" bench/render_flakes/animations.py out
  log "accumulation (SPEC 4): 200k virtual snow particles on the lantern"
  "$tool" accumulate out/lantern_fall.h5 out/lantern_acc.h5 --tc -10 --tg 2 --particles 200000 --seed 1
  "$venv/bin/python" -m libsnow.preview out/lantern_acc.h5 out/lantern_acc.png --elevation 20
  log "export (docs/export.md): the accumulated snow and the lantern as glTF, the snow as VDB and a height map"
  "$tool" export out/lantern_acc.h5 out/lantern_snow.glb --objects --faces 20000
  "$tool" export out/lantern_acc.h5 out/lantern_snow.vdb
  "$tool" export out/lantern_acc.h5 out/lantern_depth.png
  log "melt (SPEC 5): the sun preset (thesis Table 1) on the accumulated lantern, 81 steps"
  "$tool" melt out/lantern_acc.h5 out/lantern_melt.h5 --preset sun --states out/melt_states
  log "render (SPEC 7): the snow cover before and after the melt, and the melt sequence"
  "$tool" render out/lantern_acc.h5 out/lantern_acc_render.png --width 1280 --height 720 --preset final --no-flakes
  "$tool" render out/lantern_melt.h5 out/lantern_melt_render.png --width 1280 --height 720 --preset final --no-flakes --sun 150,35
  "$tool" render --sequence out/melt_states out/melt_png --width 480 --height 360 --no-flakes --quiet
  log "thesis Fig. 12 and Fig. 13: the sun and radiation presets on their own scenes"
  "$tool" scene lantern --size 128 --snow-depth 10 -o out/fig12_lantern.h5 --quiet
  "$tool" melt out/fig12_lantern.h5 out/fig12_sun.h5 --preset sun
  "$tool" scene cylinder --size 64 --snow-depth 10 -o out/fig13_cylinder.h5 --quiet
  "$tool" melt out/fig13_cylinder.h5 out/fig13_radiation.h5 --preset radiation
  "$tool" render out/fig12_sun.h5 out/fig12_sun.png --width 960 --height 720 --preset final --sun 150,35 --quiet
  "$tool" render out/fig13_radiation.h5 out/fig13_radiation.png --width 960 --height 720 --preset final --quiet
  log "a scene from a model file (docs/mesh.md): the garden of data/garden.glb through accumulation, melt, render"
  "$tool" scene --mesh data/garden.glb --size 96 --snow-depth 2 -o out/garden.h5
  "$tool" accumulate out/garden.h5 out/garden_acc.h5 --tc -10 --tg 2 --particles 100000 --seed 1
  "$tool" melt out/garden_acc.h5 out/garden_melt.h5 --preset sun
  "$tool" render out/garden_acc.h5 out/garden_acc_render.png --width 1280 --height 720 --preset final --no-flakes --quiet
  "$tool" render out/garden_melt.h5 out/garden_melt_render.png --width 1280 --height 720 --preset final --no-flakes --sun 150,35 --quiet
  log "done: pictures in out/"
}

run_tests() {
  setup
  log "C unit tests"
  "$venv/bin/meson" test -C build --print-errorlogs
  log "C unit tests under AddressSanitizer and UBSan"
  build build-asan -Dbuildtype=debug -Db_sanitize=address,undefined -Dpython=false
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$venv/bin/meson" test -C build-asan --print-errorlogs --timeout-multiplier 3
  fuzz_smoke
  log "Python tests"
  "$venv/bin/python" -m pytest -q tests/python
}

# The fuzz target on every seed and fixed reproducer in fuzz/corpus and every
# input that crashes HDF5 1.10.8 itself (fuzz/hdf5_1.10_crashes/: contained,
# their ASan reports come from the child), each run once under ASan/UBSan
# (fuzz/README.md). No mutations here: the mutation runs take an hour and are
# made outside the suite (fuzz/README.md).
fuzz_smoke() {
  log "fuzz corpus replay: the contained load under libFuzzer + ASan/UBSan"
  fuzz/build.sh >/dev/null
  local work
  work=$(mktemp -d)
  SNOW_FUZZ_DIR=$work ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1 \
    fuzz/build/fuzz_load -timeout=20 -rss_limit_mb=1500 -malloc_limit_mb=1500 fuzz/corpus/* fuzz/hdf5_1.10_crashes/* 2>"$work/log" \
    || { tail -40 "$work/log" >&2; echo "fuzz corpus replay failed (log in $work/log)" >&2; return 1; }
  echo "fuzz corpus replay: $(ls fuzz/corpus/* fuzz/hdf5_1.10_crashes/* | wc -l) inputs, no crash" >&2
  rm -rf "$work"
}

# Blender importing and rendering the exports alone (also part of `test`).
blender_check() {
  setup
  "$venv/bin/python" -m pytest -q tests/python/test_export_blender.py
}

case "${1:-}" in
  main) main_job ;;
  test) run_tests ;;
  blender) blender_check ;;
  setup) setup ;;
  *) echo "usage: ./dev.sh main|test|setup|blender" >&2; exit 2 ;;
esac

"""Snowfall benchmark (issue 3): accuracy against cost, and throughput against numpy.

1. integrator x dt: rms position error after 0.5 s against an RK4 run
   with a 256x smaller step, in a field of 16 fixed vortices plus laminar
   wind (no noise, no solids), and the ns per flake-step of each run (one
   thread, median of 3).
2. throughput: 1e5 and 1e6 flakes with 0/16/64/256 vortices, 1 and 2
   threads, beside a vectorised numpy implementation of the same model
   (exponential step, Rankine vortices with the window, random force,
   contact from the same mask along the chord, respawn at the top; the
   vortex field frozen, which only favours numpy), measured in the same
   run, twice: "culled" evaluates each vortex only on the flakes inside its
   window (np.flatnonzero), "all" on every flake (plain broadcasting).

Prints CSV and writes it under bench/results/. The C timings are medians of
repeats, each in a fresh process with OMP_NUM_THREADS set.

usage: bench_fall.py [--quick]
"""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import libsnow
from libsnow.fall import LOST

HERE = Path(__file__).resolve().parent
RESULTS = HERE.parent / "results"

# Throughput scene: flat ground, 128^3 voxels of 2 cm (2.56 m), vortices
# small against it (window radius <= 0.2 m), so each flake is near few.
THROUGHPUT_FIELD = dict(radius_min=0.03, radius_max=0.08, speed_min=1.0, speed_max=3.0, window=2.5,
                        wind=(0.3, 0.1, 0.0))


def c_throughput(flakes, vortices, steps, repeats):
    scene = libsnow.Scene.builtin("ground", size=128)
    times = []
    for _ in range(repeats):
        sim = libsnow.Snowfall(scene, flakes=flakes, vortices=vortices, **THROUGHPUT_FIELD)
        sim.advance(1)  # first touch of the memory and the first sort
        started = time.perf_counter()
        sim.advance(steps)
        times.append(time.perf_counter() - started)
    return float(np.median(times)) / (flakes * steps) * 1e9


class NumpyFall:
    """The same model as libsnow.fall with the exponential integrator, in numpy."""

    def __init__(self, scene, sim, seed=7, cull=True):
        self.cull = cull
        d = libsnow._lib.snow_fall_def_default()
        self.k = d.drag / d.mass
        self.gravity = d.gravity
        self.force_scale = d.random_force / d.mass
        self.wind = np.array(THROUGHPUT_FIELD["wind"])
        self.rng = np.random.default_rng(seed)
        solid = scene.material != 0
        pad = np.pad(solid, 1)
        contact = np.zeros_like(solid)
        nz, ny, nx = solid.shape
        for dz in range(3):
            for dy in range(3):
                for dx in range(3):
                    contact |= pad[dz:dz + nz, dy:dy + ny, dx:dx + nx]
        self.contact = contact.ravel()
        self.n = np.array([nx, ny, nz])
        self.d = scene.voxel_size
        self.hi = self.n * self.d
        p = sim.position
        v = sim.velocity
        self.x, self.y, self.z = (np.ascontiguousarray(p[:, k]) for k in range(3))
        self.vx, self.vy, self.vz = (np.ascontiguousarray(v[:, k]) for k in range(3))
        vort = sim.vortices()
        r = vort["radius"]
        w = THROUGHPUT_FIELD["window"] * r
        self.vortices = list(zip(vort["centre"], vort["axis"], r * r, w * w, 1.0 / (w * w), vort["omega"] * r * r))

    def wind_at(self):
        ux = np.full_like(self.x, self.wind[0])
        uy = np.full_like(self.x, self.wind[1])
        uz = np.full_like(self.x, self.wind[2])
        for c, a, r2c, w2, inv_w2, om_r2 in self.vortices:
            qx, qy, qz = self.x - c[0], self.y - c[1], self.z - c[2]
            q2 = qx * qx + qy * qy + qz * qz
            if self.cull:  # only the flakes inside this vortex's window
                idx = np.flatnonzero(q2 < w2)
                if idx.size == 0:
                    continue
                qx, qy, qz, q2 = qx[idx], qy[idx], qz[idx], q2[idx]
            else:
                idx = slice(None)
            crx, cry, crz = a[1] * qz - a[2] * qy, a[2] * qx - a[0] * qz, a[0] * qy - a[1] * qx
            r2 = crx * crx + cry * cry + crz * crz
            one_t = (w2 - np.minimum(q2, w2)) * inv_w2
            g = om_r2 / np.maximum(r2, r2c) * one_t * one_t
            ux[idx] += g * crx
            uy[idx] += g * cry
            uz[idx] += g * crz
        return ux, uy, uz

    def step(self, dt):
        ux, uy, uz = self.wind_at()
        n = self.x.size
        noise = self.rng.standard_normal((3, n)) * (self.force_scale / np.sqrt(dt))
        e, rise_k = np.exp(-self.k * dt), -np.expm1(-self.k * dt) / self.k
        ax, ay, az = noise[0], noise[1], noise[2] - self.gravity
        old = (self.x, self.y, self.z)
        new = []
        for p, v, u, a in ((self.x, self.vx, ux, ax), (self.y, self.vy, uy, ay), (self.z, self.vz, uz, az)):
            vinf = u + a / self.k
            dv = v - vinf
            new.append(p + vinf * dt + dv * rise_k)
            v[...] = vinf + dv * e
        # Contact along the chord in steps of at most one voxel (as in C).
        seg = [b - a for a, b in zip(old, new)]
        length = np.sqrt(seg[0] ** 2 + seg[1] ** 2 + seg[2] ** 2)
        samples = max(1, int(np.ceil(length.max() / self.d)))
        alive = np.ones(n, dtype=bool)
        stop = np.zeros(n, dtype=bool)
        for s in range(1, samples + 1):
            t = s / samples
            pts = [a + t * b for a, b in zip(old, seg)]
            cell = [np.floor(q / self.d).astype(np.int64) for q in pts]
            inside = (cell[0] >= 0) & (cell[1] >= 0) & (cell[2] >= 0) & (cell[0] < self.n[0]) & \
                     (cell[1] < self.n[1]) & (cell[2] < self.n[2])
            alive &= inside
            flat = (np.where(inside, cell[2], 0) * self.n[1] + np.where(inside, cell[1], 0)) * self.n[0] + \
                np.where(inside, cell[0], 0)
            stop |= alive & self.contact[flat]
        self.x, self.y, self.z = new
        done = stop | ~alive
        m = int(done.sum())
        if m:
            u = self.rng.random((3, m))
            self.x[done] = u[0] * self.hi[0]
            self.y[done] = u[1] * self.hi[1]
            self.z[done] = self.hi[2] - self.d * (0.25 + 0.5 * u[2])
            self.vx[done], self.vy[done], self.vz[done] = self.wind[0], self.wind[1], -self.gravity / self.k


def numpy_throughput(flakes, vortices, steps, cull):
    scene = libsnow.Scene.builtin("ground", size=128)
    sim = libsnow.Snowfall(scene, flakes=flakes, vortices=vortices, **THROUGHPUT_FIELD)
    model = NumpyFall(scene, sim, cull=cull)
    model.step(0.01)
    started = time.perf_counter()
    for _ in range(steps):
        model.step(0.01)
    return (time.perf_counter() - started) / (flakes * steps) * 1e9


def accuracy_table(quick):
    """Integrator x dt -> error against a fine RK4 reference, ns per flake-step."""
    scene = libsnow.Scene.from_arrays(np.zeros((32, 32, 32), np.uint8), voxel_size=0.25)  # 8 m of air
    rng = np.random.default_rng(3)
    fixed = [(rng.uniform(2, 6, 3), rng.normal(size=3), rng.uniform(0.3, 0.8), rng.choice([-1, 1]) * rng.uniform(2, 6))
             for _ in range(16)]
    common = dict(flakes=2000 if quick else 5000, vortices=0, fixed_vortices=fixed, random_force=0.0,
                  wind=(0.5, 0.2, 0.0), respawn=False, seed=11)
    total = 0.5
    reference_dt = 0.05 / 256
    ref = libsnow.Snowfall(scene, integrator="rk4", dt=reference_dt, **common)
    ref.advance(int(round(total / reference_dt)))
    ref_pos, ref_state = ref.position, ref.state
    rows = []
    for integrator in ("euler", "semi-implicit", "exponential", "rk4"):
        for dt in (0.1, 0.05, 0.025, 0.0125, 0.00625, 0.003125):
            steps = int(round(total / dt))
            elapsed = []
            for _ in range(3):
                sim = libsnow.Snowfall(scene, integrator=integrator, dt=dt, **common)
                started = time.perf_counter()
                sim.advance(steps)
                elapsed.append(time.perf_counter() - started)
            elapsed = float(np.median(elapsed))
            ok = (sim.state == 0) & (ref_state == 0)
            err = np.sqrt(np.mean(np.sum((sim.position[ok] - ref_pos[ok]) ** 2, axis=1)))
            rows.append((integrator, dt, err, elapsed / (common["flakes"] * steps) * 1e9))
    return rows


def worker(spec):
    spec = json.loads(spec)
    if spec["kind"] == "accuracy":
        print(json.dumps({"rows": [[i, dt, float(e), ns] for i, dt, e, ns in accuracy_table(spec["quick"])]}))
        return
    if spec["kind"] == "c":
        ns = c_throughput(spec["flakes"], spec["vortices"], spec["steps"], spec["repeats"])
    else:
        ns = numpy_throughput(spec["flakes"], spec["vortices"], spec["steps"], spec["cull"])
    print(json.dumps({"ns": ns}))


def run_worker(spec, threads):
    env = {**os.environ, "OMP_NUM_THREADS": str(threads), "OPENBLAS_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, __file__, "--worker", json.dumps(spec)], env=env, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    quick = "--quick" in sys.argv
    RESULTS.mkdir(parents=True, exist_ok=True)
    machine = os.uname().nodename

    lines = ["integrator,dt_s,rms_position_error_m,ns_per_flake_step"]
    for integrator, dt, err, ns in run_worker({"kind": "accuracy", "quick": quick}, 1)["rows"]:
        lines.append(f"{integrator},{dt:g},{err:.3e},{ns:.1f}")
    text = "\n".join(lines)
    print(text)
    (RESULTS / "fall_accuracy.csv").write_text(text + "\n")

    lines = ["flakes,vortices,c_1thread_ns,c_2threads_ns,numpy_culled_ns,numpy_all_ns,"
             "x_culled_1thread,x_all_1thread,x_culled_2threads"]
    sizes = (100000,) if quick else (100000, 1000000)
    for flakes in sizes:
        steps = 20 if flakes <= 100000 else 5
        np_steps = 2 if flakes <= 100000 else 1
        for vortices in (0, 16, 64, 256):
            spec = {"kind": "c", "flakes": flakes, "vortices": vortices, "steps": steps, "repeats": 3}
            c1 = run_worker(spec, 1)["ns"]
            c2 = run_worker(spec, 2)["ns"]
            spec = {"kind": "numpy", "flakes": flakes, "vortices": vortices, "steps": np_steps, "cull": True}
            culled = run_worker(spec, 1)["ns"]
            full = run_worker({**spec, "cull": False}, 1)["ns"]
            lines.append(f"{flakes},{vortices},{c1:.1f},{c2:.1f},{culled:.1f},{full:.1f},"
                         f"{culled / c1:.1f},{full / c1:.1f},{culled / c2:.1f}")
            print(lines[-1], flush=True)
    text = "\n".join(lines)
    (RESULTS / "fall_throughput.csv").write_text(f"# {machine}\n" + text + "\n")


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--worker":
        worker(sys.argv[2])
    else:
        main()

"""When the crowns start, and for which run lengths the Fig. 6 matrix shows
the thesis's pattern (docs/accumulate.md, "the Tc cut-off at Tg = 0").

1. Overhang voxels on the 100^3 post every 20 000 particles up to 200 000,
   for catch_factor 1 (one adhesion age) and 2 (the default), at the cells
   that decide the Tc cut-off.
2. The window: for catch factors 1 ... 3 and three seeds, the run lengths N
   (every 10 000 up to 200 000) at which all 12 cells of Fig. 6 are what the
   thesis reports: a crown (at least CROWN_OVERHANG overhanging voxels, half
   a ring around the 30-wide top) for Tg = 5 at every Tc and for Tg = 0 at
   Tc >= -15, none at Tg = 0, Tc = -20 and at Tg = -5.

Prints Markdown tables and saves CSVs under bench/results/ (about a minute).

    PYTHONPATH=... python bench/accumulate/onset.py
"""
import os
import sys

import libsnow

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from shape import CROWN_OVERHANG, measures, thesis_crown  # noqa: E402

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "results")
CELLS = ((5, (-5, -20)), (0, (-5, -10, -15, -20)), (-5, (-5,)))
TGS, TCS = (5, 0, -5), (-5, -10, -15, -20)


def history(tg, tc, cf, chunk, chunks, seed=1):
    """Overhang after each chunk of one run (runs split in chunks equal one
    whole run: tested)."""
    s = libsnow.Scene.builtin("post", size=100)
    over = []
    for _ in range(chunks):
        libsnow.accumulate(s, tc=tc, tg=tg, particles=chunk, catch_factor=cf, seed=seed)
        over.append(measures(s.material)["overhang"])
    return over


def onset():
    chunk, chunks = 20000, 10
    rows = ["catch_factor,tg,tc," + ",".join(str(chunk * (k + 1)) for k in range(chunks))]
    print("| catch_factor | Tg | Tc | " + " | ".join(f"{chunk * (k + 1) // 1000}k" for k in range(chunks)) + " |")
    print("|---" * (chunks + 3) + "|")
    for cf in (1.0, 2.0):
        for tg, tcs in CELLS:
            for tc in tcs:
                over = history(tg, tc, cf, chunk, chunks)
                rows.append(f"{cf:g},{tg},{tc}," + ",".join(map(str, over)))
                print(f"| {cf:g} | {tg} | {tc} | " + " | ".join(map(str, over)) + " |", flush=True)
    return rows


def window():
    chunk, chunks = 10000, 20
    rows = ["catch_factor,seed,n_matching"]
    print(f"\n| catch_factor | seed | N (thousands) where all 12 cells match the thesis (crown = overhang >= "
          f"{CROWN_OVERHANG}) |\n|---|---|---|")
    for cf in (1.0, 1.5, 2.0, 2.5, 3.0):
        for seed in (1, 2, 3):
            ok = [True] * chunks
            for tg in TGS:
                for tc in TCS:
                    for k, over in enumerate(history(tg, tc, cf, chunk, chunks, seed)):
                        ok[k] = ok[k] and (over >= CROWN_OVERHANG) == thesis_crown(tg, tc)
            ns = [chunk * (k + 1) for k in range(chunks) if ok[k]]
            rows.append(f"{cf:g},{seed}," + " ".join(map(str, ns)))
            print(f"| {cf:g} | {seed} | {', '.join(str(n // 1000) for n in ns) or 'none'} |", flush=True)
    return rows


def main():
    os.makedirs(RESULTS, exist_ok=True)
    for name, rows in (("accumulate_onset.csv", onset()), ("accumulate_window.csv", window())):
        with open(os.path.join(RESULTS, name), "w") as f:
            f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()

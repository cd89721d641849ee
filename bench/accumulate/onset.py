"""When the crown starts: overhang voxels on the 100^3 post every 20 000
particles up to 200 000, for catch_factor 1 (one adhesion age) and 2 (the
default), at the Fig. 6 cells that decide the Tc cut-off (docs/accumulate.md,
"the Tc cut-off at Tg = 0"). Prints a Markdown table and saves a CSV under
bench/results/.

    PYTHONPATH=... python bench/accumulate/onset.py
"""
import os
import sys

import libsnow

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from shape import measures  # noqa: E402

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "results")
CELLS = ((5, (-5, -20)), (0, (-5, -10, -15, -20)), (-5, (-5,)))
CHUNK, CHUNKS = 20000, 10


def main():
    rows = ["catch_factor,tg,tc," + ",".join(str(CHUNK * (k + 1)) for k in range(CHUNKS))]
    print("| catch_factor | Tg | Tc | " + " | ".join(f"{CHUNK * (k + 1) // 1000}k" for k in range(CHUNKS)) + " |")
    print("|---" * (CHUNKS + 3) + "|")
    for cf in (1.0, 2.0):
        for tg, tcs in CELLS:
            for tc in tcs:
                s = libsnow.Scene.builtin("post", size=100)
                over = []
                for _ in range(CHUNKS):
                    # Runs split in chunks equal one whole run (tested), so
                    # this is the history of a single 200 000-particle run.
                    libsnow.accumulate(s, tc=tc, tg=tg, particles=CHUNK, catch_factor=cf)
                    over.append(measures(s.material)["overhang"])
                rows.append(f"{cf:g},{tg},{tc}," + ",".join(map(str, over)))
                print(f"| {cf:g} | {tg} | {tc} | " + " | ".join(map(str, over)) + " |", flush=True)
    os.makedirs(RESULTS, exist_ok=True)
    with open(os.path.join(RESULTS, "accumulate_onset.csv"), "w") as f:
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()

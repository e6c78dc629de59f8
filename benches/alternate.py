#!/usr/bin/env python3
"""Alternating timings of two or more builds, for a machine whose speed drifts: each
round runs every build once, so that all of them see the same minutes.

  python3 benches/alternate.py sweep ROUNDS BIN...
      the 20 000-row Fig. 5 sweep (`sweep --problem problems/paper-fig5.json --param all
      --scale --from 0.5 --to 5 --steps 20000 --json`, output to a file) on 1 and 2
      rayon threads, whole process: min, median and max seconds per build and thread
      count.
  python3 benches/alternate.py parts ROUNDS BENCH...
      `profile_sweep_rows 5000` binaries (`cargo bench --bench profile_sweep_rows
      --no-run` prints the path; copy it aside for each build): min and median of each
      part it prints, µs a row.

Run from the repository root.
"""
import os
import re
import subprocess
import sys
import tempfile
import time

SWEEP = ["sweep", "--problem", "problems/paper-fig5.json", "--param", "all", "--scale",
         "--from", "0.5", "--to", "5", "--steps", "20000", "--json"]


def sweep(rounds, bins):
    times = {}
    with tempfile.TemporaryFile() as out:
        for _ in range(rounds):
            for b in bins:
                for threads in ("1", "2"):
                    env = dict(os.environ, RAYON_NUM_THREADS=threads)
                    out.seek(0)
                    out.truncate()
                    t0 = time.perf_counter()
                    subprocess.run([b] + SWEEP, stdout=out, env=env, check=True)
                    times.setdefault((b, threads), []).append(time.perf_counter() - t0)
    for (b, threads), v in times.items():
        v.sort()
        print(f"{b}, {threads} thread(s): min {v[0]:.4f} s, median {v[len(v) // 2]:.4f} s, "
              f"max {v[-1]:.4f} s")


def parts(rounds, bins):
    res = {}
    for _ in range(rounds):
        for b in bins:
            out = subprocess.run([b, "5000"], capture_output=True, text=True,
                                 check=True).stdout
            for name, v in re.findall(r"([a-z ]+?) ([0-9.]+)", out.split(":", 1)[1]):
                res.setdefault(b, {}).setdefault(name.strip(" ,"), []).append(float(v))
    for b, by_part in res.items():
        cells = []
        for name, v in by_part.items():
            v.sort()
            cells.append(f"{name} min {v[0]:.3f} median {v[len(v) // 2]:.3f}")
        print(f"{b}: " + ", ".join(cells))


def main():
    if len(sys.argv) < 4 or sys.argv[1] not in ("sweep", "parts"):
        sys.exit(__doc__)
    mode, rounds, bins = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    (sweep if mode == "sweep" else parts)(rounds, bins)


if __name__ == "__main__":
    main()

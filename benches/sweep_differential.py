#!/usr/bin/env python3
"""Random sweeps through two vmitune binaries, compared byte for byte: for changes to the
sweep's runs (e.g. how a row counts its later contacts) that must leave every row as it
was. Each sweep scales a log-uniform hand (m_i 0.1-1000 kg, d_i and k_i 0.01-1e4) by 0.2
to 5 in 40 rows, against a log-uniform target (1-1e4 kg, 1e-3-1 m/s) and contact (k_c
1e2-1e7 N/m, d_c 0.01-1e4 N s/m), three in ten under the force rule.

Usage: python3 benches/sweep_differential.py OLD_BIN NEW_BIN SEED N
Prints, for each sweep that differs, its first differing row and the largest relative
change of each number that moves (inf where a value appears, vanishes or is not a
number), then a summary; exit 1 if any differs.
"""
import json
import math
import random
import subprocess
import sys


def flat(x, y, prefix=""):
    """The (key, old, new) leaves of two rows of the same shape."""
    for k in x:
        if isinstance(x[k], dict) and isinstance(y.get(k), dict):
            yield from flat(x[k], y[k], prefix + k + ".")
        else:
            yield prefix + k, x[k], y.get(k)


def main():
    old, new, seed, n = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    rng = random.Random(seed)

    def log_uniform(a, b):
        return 10 ** rng.uniform(math.log10(a), math.log10(b))

    same = differ = failed = 0
    for _ in range(n):
        args = ["sweep"]
        for flag, lo, hi in [("--mi", 0.1, 1e3), ("--di", 0.01, 1e4), ("--ki", 0.01, 1e4),
                             ("--mt", 1, 1e4), ("--v0", 1e-3, 1), ("--kc", 1e2, 1e7),
                             ("--dc", 1e-2, 1e4)]:
            args += [flag, repr(log_uniform(lo, hi))]
        args += ["--param", "all", "--scale", "--from", "0.2", "--to", "5", "--steps", "40",
                 "--json"]
        if rng.random() < 0.3:
            args += ["--separation", "force"]
        a = subprocess.run([old] + args, capture_output=True)
        b = subprocess.run([new] + args, capture_output=True)
        if (a.returncode, a.stdout, a.stderr) == (b.returncode, b.stdout, b.stderr):
            if a.returncode == 0:
                same += 1
            else:
                failed += 1
            continue
        differ += 1
        print("DIFFERS: vmitune " + " ".join(args))
        if a.returncode == 0 and b.returncode == 0:
            rows = list(zip(json.loads(a.stdout)["rows"], json.loads(b.stdout)["rows"]))
            for x, y in rows:
                if x != y:
                    print("  first row that differs:",
                          {k: (x[k], y[k]) for k in x if x[k] != y[k]})
                    break
            moved = {}
            for x, y in rows:
                for key, u, v in flat(x, y):
                    if u != v:
                        if isinstance(u, float) and isinstance(v, float) and u != 0:
                            moved[key] = max(moved.get(key, 0.0), abs(u - v) / abs(u))
                        else:
                            moved[key] = float("inf")
            print("  largest relative change:",
                  ", ".join(f"{k} {m:.1e}" for k, m in sorted(moved.items())))
        else:
            print(f"  exit codes {a.returncode} and {b.returncode}")
    print(f"{n} sweeps: {same} the same bytes, {differ} differ, "
          f"{failed} refused alike by both")
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()

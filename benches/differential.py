#!/usr/bin/env python3
"""Random differential test of two vmitune binaries, for changes that may move numbers.

Usage (from the repository root; needs numpy):

    python3 benches/differential.py OLD_BIN NEW_BIN SEED RUNS

Runs `simulate --json` on RUNS random scenarios (log-uniform hands, targets and contacts,
a tenth of the damping and stiffness values 0, both separation rules) with both binaries,
two at a time, and prints how many outputs are the same bytes; for the others, the runs
whose structure differs (exit code, number of contacts, an outcome or a warning), then
the largest relative change of each number by its JSON path, and those of the first
contact's quantities alone.
"""
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

OLD, NEW = sys.argv[1], sys.argv[2]
SEED, N = int(sys.argv[3]), int(sys.argv[4])
rng = np.random.default_rng(SEED)


def lu(a, b):
    return float(10 ** rng.uniform(np.log10(a), np.log10(b)))


def lz(a, b):
    return 0.0 if rng.random() < 0.1 else lu(a, b)


def f(x):
    return repr(x) if x != 0 else "0"


def scenario():
    return ["--mi", f(lu(1e-2, 1e3)), "--di", f(lz(1e-2, 1e4)), "--ki", f(lz(1e-2, 1e5)),
            "--mt", f(lu(1e-2, 1e4)), "--v0", f(lu(1e-3, 1)), "--kc", f(lu(1e1, 1e7)),
            "--dc", f(lz(1e-2, 1e4)),
            "--separation", str(rng.choice(["penetration", "force"]))]


def walk(a, b, path, out):
    """Differences of two JSON values: (relative change or inf, path, old, new)."""
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            out.append((float("inf"), path + " keys", None, None))
            return
        for k in a:
            walk(a[k], b[k], path + "." + k, out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append((float("inf"), path + " len", len(a), len(b)))
            return
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, path + ("[0]" if i == 0 else "[]"), out)
    elif isinstance(a, float) and isinstance(b, float):
        if a != b:
            scale = max(abs(a), abs(b))
            out.append((abs(a - b) / scale if scale > 0 else 0.0, path, a, b))
    elif a != b:
        out.append((float("inf"), path, a, b))


def run(binary, args):
    r = subprocess.run([binary] + args, capture_output=True, timeout=60)
    return r.returncode, r.stdout, r.stderr


jobs = [["simulate", "--json"] + scenario() for _ in range(N)]
pool = ThreadPoolExecutor(2)
same, structural, worst = 0, [], {}
for args in jobs:
    fo, fn = pool.submit(run, OLD, args), pool.submit(run, NEW, args)
    o, n = fo.result(), fn.result()
    if o == n:
        same += 1
        continue
    if o[0] != n[0] or o[0] != 0:
        structural.append(("exit or stderr", args, o[0], n[0]))
        continue
    out = []
    walk(json.loads(o[1]), json.loads(n[1]), "", out)
    for d, p, a, b in out:
        if d == float("inf"):
            structural.append((p, args, a, b))
        elif d > worst.get(p, (0.0,))[0]:
            worst[p] = (d, " ".join(args))
print(f"{N} runs: {same} the same bytes, {N - same} differ, "
      f"{len({' '.join(s[1]) for s in structural})} of them in structure")
for s in structural[:20]:
    print("structure:", s[0], "| vmitune", " ".join(s[1]), "|", s[2], "->", s[3])
for p, (d, a) in sorted(worst.items(), key=lambda x: -x[1][0])[:15]:
    print(f"{d:.2e} {p} | vmitune {a}")
first = (".first_contact", ".virtual_mass", ".prediction", ".boundary", ".contacts[0]")
print("first contact's quantities:")
for p, (d, a) in sorted(worst.items(), key=lambda x: -x[1][0]):
    if p.startswith(first):
        print(f"  {d:.2e} {p} | vmitune {a}")

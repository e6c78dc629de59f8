#!/usr/bin/env python3
"""Compares two JSON reports (or two CSV files) number by number: the same structure and
strings, and every number within a relative tolerance of the other's (in a CSV file,
relative to its column's largest magnitude). Prints the largest
relative difference and where it is, and every difference in structure or text.

Usage: python3 benches/numeric_diff.py OLD NEW [--rtol 1e-9]
Exit 0 when the files agree to --rtol, 1 otherwise.
"""
import csv
import json
import sys


def rel(a, b):
    if a == b:
        return 0.0
    return abs(a - b) / max(abs(a), abs(b))


def number(x):
    try:
        return float(x)
    except ValueError:
        return None


def walk(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out["text"].append(f"{path}/{k}: only in {'new' if k in b else 'old'}")
            else:
                walk(a[k], b[k], f"{path}/{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out["text"].append(f"{path}: {len(a)} items vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{path}[{i}]", out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        r = rel(float(a), float(b))
        out["n"] += 1
        if r > out["max"][0]:
            out["max"] = (r, path, a, b)
    elif a != b:
        out["text"].append(f"{path}: {a!r} vs {b!r}")


def main():
    args = sys.argv[1:]
    rtol = 1e-9
    if "--rtol" in args:
        i = args.index("--rtol")
        rtol = float(args[i + 1])
        del args[i : i + 2]
    old, new = args
    out = {"n": 0, "max": (0.0, None, None, None), "text": []}
    if old.endswith(".csv"):
        with open(old) as f:
            a = list(csv.reader(f))
        with open(new) as f:
            b = list(csv.reader(f))
        conv = lambda rows: [[number(c) if number(c) is not None else c for c in r] for r in rows]
        a, b = conv(a), conv(b)
        # A column's numbers relative to the column's largest magnitude (a force of
        # 1e-21 N at a contact's end is 0 on the scale of its peak).
        scale = {}
        for r in a + b:
            for j, c in enumerate(r):
                if isinstance(c, float):
                    scale[j] = max(scale.get(j, 0.0), abs(c))
        for i, (ra, rb) in enumerate(zip(a, b)):
            for j, (x, y) in enumerate(zip(ra, rb)):
                if isinstance(x, float) and isinstance(y, float):
                    out["n"] += 1
                    r = abs(x - y) / scale[j] if scale[j] > 0 else 0.0
                    if r > out["max"][0]:
                        out["max"] = (r, f"row {i} column {a[0][j] if j < len(a[0]) else j}", x, y)
                elif x != y:
                    out["text"].append(f"row {i} column {j}: {x!r} vs {y!r}")
        if len(a) != len(b):
            out["text"].append(f"{len(a)} rows vs {len(b)}")
    else:
        with open(old) as f:
            a = json.load(f)
        with open(new) as f:
            b = json.load(f)
        walk(a, b, "", out)
    r, path, x, y = out["max"]
    print(f"{out['n']} numbers; largest relative difference {r:.3g}" + (f" at {path} ({x} vs {y})" if path else ""))
    for t in out["text"]:
        print("text differs:", t)
    sys.exit(0 if r <= rtol and not out["text"] else 1)


if __name__ == "__main__":
    main()

#!/usr/bin/env bash
# Reproduces every figure in BENCHMARKS.md: criterion benches, the solve_ivp peer, thread
# scaling, peak memory and cost scaling of recommend. Run from the repository root on an
# otherwise idle machine: bash benches/run_all.sh
set -euo pipefail
cd "$(dirname "$0")/.."
T="${CARGO_TARGET_DIR:-target}"
B="$T/release/vmitune"
cargo build --release
echo "== machine"; nproc; grep -m1 "model name" /proc/cpuinfo || true; free -g | head -2
echo "== load (other work on the same cores skews the wall-clock figures)"; uptime
echo "== criterion (medians and ranges in target/criterion/*/new/estimates.json)"
cargo bench --bench engine 2>&1 | grep -E "matched|time:|^[a-z_0-9/=]+ *$|Benchmarking [^:]+$" || true
python3 - <<'PY'
import glob, json
import os
t = os.environ.get("CARGO_TARGET_DIR", "target")
for f in sorted(glob.glob(f"{t}/criterion/**/new/estimates.json", recursive=True)):
    d = json.load(open(f))
    name = f.split("criterion/")[1].rsplit("/new/", 1)[0]
    m = d["median"]
    print(f"{name:32s} median {m['point_estimate']/1e3:12.3f} us  95% CI [{m['confidence_interval']['lower_bound']/1e3:.3f}, {m['confidence_interval']['upper_bound']/1e3:.3f}] us")
PY
echo "== every corner of the valid ranges, a whole simulate each (target: each under 50 ms)"
cargo bench --bench corners 2>&1 | grep -E "slowest|over|corners/|time:" || true
echo "== solve_ivp at matched e_R: linear Fig. 5 by RK45; Hunt-Crossley hertz-geometry by RK45, DOP853, Radau (pip install numpy scipy)"
if python3 -c "import numpy, scipy" 2>/dev/null; then python3 benches/solve_ivp.py "$B"; else echo "scipy not installed: pip install numpy scipy"; fi
echo "== first-contact averages against a 30-digit integration (pip install mpmath; about a minute)"
if python3 -c "import mpmath" 2>/dev/null; then
  for p in paper-fig5 paper-fig9 paper-fig10; do python3 benches/averages_reference.py "problems/$p.json" "$B"; done
else
  echo "mpmath not installed: pip install mpmath"
fi
echo "== recommend: wall time on 1 and 2 threads, peak memory (/usr/bin/time -v)"
for run in 1 2 3 4 5; do
  for n in 1 2; do
    /usr/bin/time -v env RAYON_NUM_THREADS=$n "$B" recommend --problem problems/upper-stage-1500kg.json --json > /dev/null 2> /tmp/vmitune-time-$n.txt
    echo "run $run threads=$n: $(grep -E 'Elapsed|Maximum resident' /tmp/vmitune-time-$n.txt | sed 's/^\s*//' | tr '\n' ';')"
  done
done
echo "== recommend cost against grid points and samples (2 threads)"
for g in 8 16 32; do
  s=$( { /usr/bin/time -f %e "$B" recommend --problem problems/upper-stage-1500kg.json --grid $g --samples 1000 > /dev/null; } 2>&1 )
  echo "grid=$g (${g}^3 points), samples=1000: ${s} s"
done
for n in 0 1000 4000; do
  s=$( { /usr/bin/time -f %e "$B" recommend --problem problems/upper-stage-1500kg.json --grid 16 --samples $n > /dev/null; } 2>&1 )
  echo "grid=16, samples=$n: ${s} s"
done
echo "== the Runge-Kutta engine on hertz-geometry: instructions per call (callgrind, repeatable)"
if command -v valgrind > /dev/null; then
  cargo bench --bench profile_nonlinear --no-run 2>/dev/null
  P=$(ls -t "$T"/release/deps/profile_nonlinear-* | grep -v '\.d$' | head -1)
  for w in first_contact full_run averages boundary; do
    c() { valgrind --tool=callgrind --callgrind-out-file=/tmp/vmitune-cg-nl.out "$P" "$1" "$w" 2>&1 | awk '/Collected/ {print $NF}'; }
    a=$(c 50); b=$(c 100)
    echo "$w: $(( (b - a) / 50 )) instructions per call"
  done
fi
echo "== the parts of a sweep row (µs per row, one thread: run, averages, prediction, row, JSON)"
cargo bench --bench profile_sweep_rows 2>/dev/null | tail -1
echo "== sweep rows in a whole process: 20000 rows of the Fig. 5 case into a file (7 runs each, wall seconds)"
OUT=$(mktemp)
# Timed in Python (perf_counter around the process alone, not a `date` around it).
python3 - "$B" "$OUT" <<'PY'
import os, statistics, subprocess, sys, time
b, out = sys.argv[1], sys.argv[2]
cmd = [b, "sweep", "--problem", "problems/paper-fig5.json", "--param", "all", "--scale",
       "--from", "0.5", "--to", "5", "--steps", "20000", "--json"]
med = {}
for n in (1, 2):
    env = dict(os.environ, RAYON_NUM_THREADS=str(n))
    runs = []
    for _ in range(7):
        with open(out, "wb") as f:
            t0 = time.perf_counter()
            subprocess.run(cmd, stdout=f, env=env, check=True)
            runs.append(time.perf_counter() - t0)
    med[n] = statistics.median(runs)
    print(f"threads={n}: median {med[n]:.4f} s, range {min(runs):.4f}-{max(runs):.4f} s")
print(f"2 threads {med[1] / med[2]:.2f}x faster than 1")
PY
/usr/bin/time -f "peak memory, 1 thread: %M kB" env RAYON_NUM_THREADS=1 "$B" sweep --problem problems/paper-fig5.json --param all --scale --from 0.5 --to 5 --steps 20000 --json > "$OUT"
rm -f "$OUT"
if command -v valgrind > /dev/null; then
  P=$(ls -t "$T"/release/deps/profile_sweep_rows-* | grep -v '\.d$' | head -1)
  valgrind --tool=callgrind --callgrind-out-file=/tmp/vmitune-cg-rows.out "$P" 2000 2>&1 | grep -E "refs" | sed 's/^/profile_sweep_rows 2000 instructions: /'
fi
echo "== non-linear recommend (hertz-geometry, defaults), 2 threads (3 runs)"
for run in 1 2 3; do
  s=$( { /usr/bin/time -f %e "$B" recommend --problem problems/hertz-geometry.json --quiet > /dev/null; } 2>&1 )
  echo "run $run: ${s} s"
done
echo "== recommend instruction count (callgrind: repeatable whatever the load; about 3 min)"
if command -v valgrind > /dev/null; then
  valgrind --tool=callgrind --callgrind-out-file=/tmp/vmitune-callgrind.out "$B" recommend --problem problems/upper-stage-1500kg.json --quiet > /dev/null 2> /tmp/vmitune-callgrind.txt
  grep -E "refs" /tmp/vmitune-callgrind.txt
else
  echo "valgrind not installed"
fi

#!/usr/bin/env python3
"""The tool a user would reach for first: scipy.integrate.solve_ivp with a terminal event,
on the paper's Fig. 5 first contact, at the loosest tolerance that matches vmitune's exact
e_R to 1e-9. Prints the median and range of the wall time of one first contact.

Usage: python3 benches/solve_ivp.py [path/to/vmitune]   (needs numpy and scipy)
"""
import json
import statistics
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

BIN = sys.argv[1] if len(sys.argv) > 1 else "target/release/vmitune"
MI, DI, KI, MT, V0, KC, DC = 10.0, 300.0, 50.0, 50.0, 0.1, 50000.0, 30.0

exact = json.loads(
    subprocess.run(
        [BIN, "simulate", "--problem", "problems/paper-fig5.json", "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
)["first_contact"]["e_r"]


def rhs(_t, x):
    xh, xt, vh, vt = x
    f = KC * (xt - xh) + DC * (vt - vh)
    return [vh, vt, (f - DI * vh - KI * xh) / MI, -f / MT]


def end(_t, x):
    return x[1] - x[0]


end.terminal = True
end.direction = -1


def first_contact(tol):
    # Start a hair inside the contact so the event at t = 0 is not taken.
    sol = solve_ivp(rhs, (0.0, 10.0), [0.0, 0.0, 0.0, V0], method="RK45", rtol=tol, atol=tol * 1e-3,
                    events=end, first_step=1e-6)
    return -sol.y_events[0][0][3] / V0


tol = 1e-3
while tol > 1e-14:
    e_r = first_contact(tol)
    if abs(e_r - exact) <= 1e-9:
        break
    tol /= 10 ** 0.5
print(f"matched rtol = {tol:.3e} (atol = rtol·1e-3): e_R = {e_r:.12f}, exact {exact:.12f}, |Δ| = {abs(e_r - exact):.2e}")

times = []
for _ in range(200):
    t0 = time.perf_counter()
    first_contact(tol)
    times.append(time.perf_counter() - t0)
med = statistics.median(times)
print(f"solve_ivp first contact: median {med * 1e6:.1f} us, range [{min(times) * 1e6:.1f}, {max(times) * 1e6:.1f}] us over {len(times)} runs")
print(json.dumps({"solve_ivp_median_us": med * 1e6, "min_us": min(times) * 1e6, "max_us": max(times) * 1e6, "rtol": tol}))

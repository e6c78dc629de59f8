#!/usr/bin/env python3
"""The tool a user would reach for first: scipy.integrate.solve_ivp with a terminal event,
at the loosest tolerance that matches vmitune's e_R to 1e-9, one first contact timed 200
times (median and range of the wall time).

1. Linear: the paper's Fig. 5 first contact (problems/paper-fig5.json) by RK45, against the
   exact engine's closed-form e_R.
2. Non-linear: the Hunt-Crossley first contact of problems/hertz-geometry.json by DOP853 and
   Radau (and RK45 for context), against the Runge-Kutta engine's e_R (integrated to rtol
   1e-12), Radau with the analytic Jacobian. The scenario and the resolved law are read
   from `vmitune simulate --json`. The Rust side of this comparison is criterion's
   `cargo bench --bench engine -- nonlinear/first_contact`.

Usage: python3 benches/solve_ivp.py [path/to/vmitune]   (needs numpy and scipy)
"""
import json
import statistics
import subprocess
import sys
import time

try:
    import numpy as np
    from scipy.integrate import solve_ivp
except ImportError as err:
    sys.exit(f"benches/solve_ivp.py needs numpy and scipy ({err}): pip install numpy scipy")

BIN = sys.argv[1] if len(sys.argv) > 1 else "target/release/vmitune"


def simulate_json(problem):
    return json.loads(
        subprocess.run(
            [BIN, "simulate", "--problem", problem, "--json"],
            check=True, capture_output=True, text=True,
        ).stdout
    )


# ---------------------------------------------------------------------------------------
# 1. Linear: Fig. 5, RK45.

MI, DI, KI, MT, V0, KC, DC = 10.0, 300.0, 50.0, 50.0, 0.1, 50000.0, 30.0

exact = simulate_json("problems/paper-fig5.json")["first_contact"]["e_r"]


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


def timed(run, n):
    """Wall and process CPU times (s) of n calls of run(); the CPU time is what a loaded
    machine's time slicing leaves out of the wall time."""
    wall, cpu = [], []
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.process_time()
        run()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
    return wall, cpu


times, cpu = timed(lambda: first_contact(tol), 200)
med = statistics.median(times)
print(f"solve_ivp first contact: median {med * 1e6:.1f} us, range [{min(times) * 1e6:.1f}, {max(times) * 1e6:.1f}] us over {len(times)} runs")
print(json.dumps({"solve_ivp_median_us": med * 1e6, "min_us": min(times) * 1e6, "max_us": max(times) * 1e6, "rtol": tol}))
print(f"  (process CPU time: median {statistics.median(cpu) * 1e6:.1f} us, range [{min(cpu) * 1e6:.1f}, {max(cpu) * 1e6:.1f}] us)")

# ---------------------------------------------------------------------------------------
# 2. Non-linear: the Hunt-Crossley first contact of problems/hertz-geometry.json.
#
# Along the contact normal (docs/physics.md sections 1 and 8, src/engine/runge_kutta.rs
# `Plant`), in the equilibrium point's frame, with the state y = [x_h, δ, ẋ_h, δ̇] (the
# penetration δ = x_t − x_h integrated directly, as the engine does):
#   m_i·ẍ_h = F − d_i·ẋ_h − k_i·x_h,   m_t·ẍ_t = −F,   δ̈ = ẍ_t − ẍ_h,
#   F = max(0, k·δ₊^n + d·δ₊^p·δ̇^q),   δ₊ = max(δ, 0),
# from δ = 0, δ̇ = v0 (hand at rest at its equilibrium point). Under the `penetration` rule
# the contact ends when δ falls through 0; e_R = −ẋ_t(t_e)/v0.

NL_PROBLEM = "problems/hertz-geometry.json"
nl = simulate_json(NL_PROBLEM)
sc, law = nl["scenario"], nl["contact_law"]["resolved"]
assert sc["separation"] == "penetration" and sc["equilibrium_velocity"] == 0.0
assert not law["adhesive"] and law["rate_exponent"] == 1.0, "the Jacobian below assumes q = 1"
NMI, NDI, NKI, NMT, NV0 = (sc[k] for k in ("hand_mass", "hand_damping", "hand_stiffness", "target_mass", "approach_speed"))
K, N, D, P = law["stiffness"], law["exponent"], law["damping"], law["penetration_exponent"]
NL_EXACT = nl["first_contact"]["e_r"]
NL_DURATION = nl["first_contact"]["duration"]
INV_M = 1.0 / NMI + 1.0 / NMT


def nl_force(delta, rate):
    x = max(delta, 0.0)
    return max(0.0, K * x ** N + D * x ** P * rate)


def nl_rhs(_t, y):
    xh, delta, vh, rate = y
    f = nl_force(delta, rate)
    ah = (f - NDI * vh - NKI * xh) / NMI
    return [vh, rate, ah, -f / NMT - ah]


def nl_jac(_t, y):
    """∂(nl_rhs)/∂y, analytic: F_δ = n·k·δ^(n−1) + p·d·δ^(p−1)·δ̇, F_δ̇ = d·δ^p (0 where clamped)."""
    xh, delta, vh, rate = y
    x = max(delta, 0.0)
    if x > 0.0 and K * x ** N + D * x ** P * rate > 0.0:
        fd = N * K * x ** (N - 1.0) + P * D * x ** (P - 1.0) * rate
        fr = D * x ** P
    else:
        fd = fr = 0.0
    return np.array([
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [-NKI / NMI, fd / NMI, -NDI / NMI, fr / NMI],
        [NKI / NMI, -fd * INV_M, NDI / NMI, -fr * INV_M],
    ])


def nl_end(_t, y):
    return y[1]


nl_end.terminal = True
nl_end.direction = -1  # δ = 0 at t = 0 rises: only the fall through 0 ends the contact.

# Absolute tolerances at the contact's own scales, as the engine sets them: the undamped
# peak penetration δ* = ((n+1)·m̃·v0²/(2k))^(1/(n+1)) for x_h and δ, v0 for the rates.
M_RED = NMI * NMT / (NMI + NMT)
L_SCALE = ((N + 1.0) * M_RED * NV0 ** 2 / (2.0 * K)) ** (1.0 / (N + 1.0))
ATOL_SCALE = np.array([L_SCALE, L_SCALE, NV0, NV0])


def nl_first_contact(method, tol):
    extra = {"jac": nl_jac} if method == "Radau" else {}
    sol = solve_ivp(nl_rhs, (0.0, 100.0 * NL_DURATION), [0.0, 0.0, 0.0, NV0], method=method,
                    rtol=tol, atol=tol * ATOL_SCALE, events=nl_end, **extra)
    assert sol.status == 1, f"{method} at rtol {tol:.1e}: no contact end ({sol.message})"
    t_e, y_e = sol.t_events[0][0], sol.y_events[0][0]
    return -(y_e[2] + y_e[3]) / NV0, t_e, sol


print(f"\nnon-linear ({NL_PROBLEM}): Hunt-Crossley k = {K:.6g}, n = {N}, d = {D!r}, p = {P}, q = 1; "
      f"m_i = {NMI}, d_i = {NDI}, k_i = {NKI}, m_t = {NMT!r}, v0 = {NV0}")
print(f"vmitune (Runge-Kutta engine, rtol 1e-12): e_R = {NL_EXACT:.12f}, first contact {NL_DURATION:.9f} s")
print(f"solve_ivp: terminal event δ falling through 0, atol = rtol·[δ*, δ*, v0, v0] (δ* = {L_SCALE:.4g} m); "
      "rtol searched from 1e-3 down by half decades\n  for the loosest with |Δe_R| ≤ 1e-9 there and one half decade tighter; Radau given the analytic Jacobian (jac=)")
print("wall and process CPU time of one first contact, µs:")
print("method  matched_rtol  |Δe_R|    |Δt_e|    steps  nfev  njev  nlu   runs  median_us  min_us    max_us    cpu_median  cpu_min   cpu_max")
rows = []
for method, runs in (("RK45", 200), ("DOP853", 200), ("Radau", 200)):
    # The error is not monotonic in rtol (a loose tolerance can land within 1e-9 by luck,
    # as Radau does at atol = rtol·1e-3): a tolerance is taken only when the next half decade
    # tighter matches too.
    tol = 1e-3
    while True:
        e_r, t_e, sol = nl_first_contact(method, tol)
        if abs(e_r - NL_EXACT) <= 1e-9 and abs(nl_first_contact(method, tol / 10 ** 0.5)[0] - NL_EXACT) <= 1e-9:
            break
        tol /= 10 ** 0.5
        if tol < 1e-14:
            sys.exit(f"{method}: no tolerance down to 1e-14 matches e_R to 1e-9")
    times, cpu = timed(lambda: nl_first_contact(method, tol), runs)
    med = statistics.median(times)
    row = {"method": method, "rtol": tol, "e_r": e_r, "abs_de_r": abs(e_r - NL_EXACT), "abs_dt_e": abs(t_e - NL_DURATION),
           "steps": len(sol.t) - 1, "nfev": sol.nfev, "njev": sol.njev, "nlu": sol.nlu, "runs": runs,
           "median_us": med * 1e6, "min_us": min(times) * 1e6, "max_us": max(times) * 1e6,
           "cpu_median_us": statistics.median(cpu) * 1e6, "cpu_min_us": min(cpu) * 1e6, "cpu_max_us": max(cpu) * 1e6}
    rows.append(row)
    print(f"{method:7s} {tol:.3e}     {row['abs_de_r']:.2e}  {row['abs_dt_e']:.2e}  {row['steps']:5d}  {sol.nfev:4d}  "
          f"{sol.njev:4d}  {sol.nlu:4d}  {runs:4d}  {row['median_us']:9.1f}  {row['min_us']:8.1f}  {row['max_us']:8.1f}  "
          f"{row['cpu_median_us']:10.1f}  {row['cpu_min_us']:8.1f}  {row['cpu_max_us']:8.1f}")
print(json.dumps({"nonlinear": rows}))

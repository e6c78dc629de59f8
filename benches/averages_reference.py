#!/usr/bin/env python3
"""An independent reference for the first-contact averages of Eqs. (14) and (17) of a
linear contact, in 30-digit arithmetic (mpmath), for comparing with `vmitune simulate
--json` (its `virtual_mass.impulse` and `virtual_mass.energy`).

The contact phase of docs/physics.md section 1 (equilibrium frame, hand from rest, target
at v0, penetration rule), integrated with the inner integrals as states:
    m_i x_h'' = F - d_i x_h' - k_i x_h,   m_t x_t'' = -F,   F = k_c d + d_c d',  d = x_t - x_h,
    I' = F,   W' = x_h' F,
by mpmath's Taylor-series ODE solver; the duration T is the first root of d after the
start (mpmath.findroot on the same solution), and the averages (1/T) int I/x_h' dt and
(1/T) int 2W/x_h'^2 dt by tanh-sinh quadrature. Shares no code with vmitune.

Usage: python3 benches/averages_reference.py PROBLEM.json [VMITUNE_BIN]
(prints the reference and, with the binary, its values and the relative differences).
Needs mpmath (pip install mpmath).
"""
import json
import subprocess
import sys

import mpmath as mp

mp.mp.dps = 30


def reference(p):
    h, t, c = p["hand"], p["target"], p["contact"]
    mi, di, ki = (mp.mpf(h[k]) for k in ("mass", "damping", "stiffness"))
    mt, v0 = mp.mpf(t["mass"]), mp.mpf(t["approach_speed"])
    kc, dc = mp.mpf(c["stiffness"]), mp.mpf(c["damping"])

    def rhs(_, y):
        xh, xt, vh, vt, _i, _w = y
        f = kc * (xt - xh) + dc * (vt - vh)
        return [vh, vt, (f - di * vh - ki * xh) / mi, -f / mt, f, vh * f]

    sol = mp.odefun(rhs, 0, [0, 0, 0, v0, 0, 0])
    # The contact's half period without the hand's own stiffness and damping, a start
    # for the end's search; refined on the solution itself.
    red = mi * mt / (mi + mt)
    guess = mp.pi * mp.sqrt(red / kc)
    delta = lambda s: sol(s)[1] - sol(s)[0]
    # Bracket the first return of the penetration to 0 past its largest value.
    a = guess / 4
    b = a
    while delta(b) > 0:
        a, b = b, b * 1.25
    end = mp.findroot(delta, (a, b), solver="anderson")
    imp = mp.quad(lambda s: sol(s)[4] / sol(s)[2], [0, end / 16, end / 4, end]) / end
    en = mp.quad(lambda s: 2 * sol(s)[5] / sol(s)[2] ** 2, [0, end / 16, end / 4, end]) / end
    return end, imp, en


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    p = json.load(open(sys.argv[1]))
    end, imp, en = reference(p)
    print(f"reference: duration {mp.nstr(end, 20)}, impulse {mp.nstr(imp, 20)}, energy {mp.nstr(en, 20)}")
    if len(sys.argv) > 2:
        out = json.loads(
            subprocess.run(
                [sys.argv[2], "simulate", "--problem", sys.argv[1], "--json"],
                capture_output=True,
                text=True,
                check=True,
            ).stdout
        )
        vm = out["virtual_mass"]
        d = out["first_contact"]["duration"]
        rel = lambda x, r: float(abs(mp.mpf(x) - r) / abs(r))
        print(
            f"vmitune:   duration {d!r} ({rel(d, end):.1e}), impulse {vm['impulse']!r} "
            f"({rel(vm['impulse'], imp):.1e}), energy {vm['energy']!r} ({rel(vm['energy'], en):.1e})"
        )


main()

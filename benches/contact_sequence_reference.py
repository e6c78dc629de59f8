#!/usr/bin/env python3
"""A linear-contact run's sequence of contacts in 50 digits, independent of vmitune.

Usage (needs mpmath):

    python3 benches/contact_sequence_reference.py --mi M --di D --ki K --mt MT --v0 V \
        --kc KC --dc DC --separation penetration|force

the flags of `vmitune simulate` for the hand, the target and the linear contact (the
equilibrium velocity 0). Prints each contact's end, the target's velocity and `δ̇` there,
then whether the run separates for good (no contact within 1e4 s after the last) or
stops at 30 contacts.

The contact phase is `exp(A_c·t)` through the eigenvectors of `A_c` at 50 digits; apart,
the target moves uniformly and the hand by `exp(A_h·t)` (mpmath's `expm`). Events are
found on a grid of 10 000 geometric times (0.46 % apart, over 20 decades) and 5000
uniform ones per phase (1e3 s in contact, 1e4 s apart), then bisected 200 times: a contact ends where `δ ≤ 0` (under the `force`
rule with `d_c > 0`, where `min(δ, F) ≤ 0`) and starts where that gate rises above 0.
At 50 digits the sign of `δ` is not rounding where vmitune's doubles are. The grid can
miss a dip or a bump shorter than its spacing (0.46 % of the time since the phase
started, and at most 0.2 s in contact, 2 s apart): runs with shorter events are outside
its scope. (With 400 geometric times it missed a 4e-4 s force dip at 0.0244 s.)

docs/physics.md section 2 (touching within rounding) quotes it: runs that vmitune once
ended at the 1000-contact cap separate for good after one contact here.
"""
import sys

import mpmath as mp

mp.mp.dps = 50
ARGS = sys.argv[1:]


def arg(name):
    return ARGS[ARGS.index(name) + 1]


mi, di, ki, mt, v0, kc, dc = [
    mp.mpf(arg(k)) for k in ("--mi", "--di", "--ki", "--mt", "--v0", "--kc", "--dc")
]
RULE = arg("--separation")
MAX_CONTACTS = 30
WINDOW_CONTACT, WINDOW_APART = mp.mpf(1e3), mp.mpf(1e4)

# The state is (x_h, x_t, v_h, v_t); F = k_c·δ + d_c·δ̇ pushes the hand and the target apart.
A_C = mp.matrix([
    [0, 0, 1, 0],
    [0, 0, 0, 1],
    [(-ki - kc) / mi, kc / mi, (-di - dc) / mi, dc / mi],
    [kc / mt, -kc / mt, dc / mt, -dc / mt],
])
EIG, VEC = mp.eig(A_C)
VEC_INV = mp.inverse(VEC)
A_H = mp.matrix([[0, 1], [-ki / mi, -di / mi]])


def in_contact(y, t):
    c = VEC_INV * y
    return (VEC * mp.matrix([c[i] * mp.exp(EIG[i] * t) for i in range(4)])).apply(mp.re)


def apart(y, t):
    h = mp.expm(A_H * t) * mp.matrix([y[0], y[2]])
    return mp.matrix([h[0], y[1] + y[3] * t, h[1], y[3]])


def delta(y):
    return y[1] - y[0]


def delta_rate(y):
    return y[3] - y[2]


def gate(y):
    if RULE == "force" and dc > 0:
        return min(delta(y), kc * delta(y) + dc * delta_rate(y))
    return delta(y)


def first_crossing(flow, y0, window, rising):
    """The first time in (0, window] at which gate(flow(y0, t)) is on the new side."""
    new_side = (lambda v: v > 0) if rising else (lambda v: v <= 0)
    grid = sorted(set(
        [window * mp.mpf(10) ** (-k / 500.0) for k in range(10000)]
        + [window * i / 5000 for i in range(1, 5001)]
    ))
    before = mp.mpf(0)
    for t in grid:
        if new_side(gate(flow(y0, t))):
            lo, hi = before, t
            for _ in range(200):
                mid = (lo + hi) / 2
                if new_side(gate(flow(y0, mid))):
                    hi = mid
                else:
                    lo = mid
            return hi
        before = t
    return None


def main():
    y, t, n = mp.matrix([0, 0, 0, v0]), mp.mpf(0), 0
    while n < MAX_CONTACTS:
        n += 1
        end = first_crossing(in_contact, y, WINDOW_CONTACT, False)
        if end is None:
            print(f"contact {n}: no end within {WINDOW_CONTACT} s of its start {mp.nstr(t, 17)}")
            break
        y, t = in_contact(y, end), t + end
        print(f"contact {n}: end {mp.nstr(t, 17)} s, target velocity {mp.nstr(y[3], 17)} m/s, "
              f"δ̇ {mp.nstr(delta_rate(y), 5)} m/s")
        start = first_crossing(apart, y, WINDOW_APART, True)
        if start is None:
            print(f"separated: no contact within {WINDOW_APART} s after it")
            break
        y, t = apart(y, start), t + start
    print("contacts", n)


main()

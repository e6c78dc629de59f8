#!/usr/bin/env python3
"""The first contact's peak force and largest penetration of a linear-contact run in 60
digits, independent of vmitune: the phase matrix's eigenvectors at 60 digits (mpmath),
a scan of 4000 points over [0, T] and a golden-section refinement of each maximum.
Only for a contact that starts at t = 0 from rest and lasts beyond T's maxima (T is
given; the scan does not find where the contact ends).

Usage (needs mpmath): python3 benches/peak_reference.py MI DI KI MT V0 KC DC T
(kg, N·s/m, N/m, kg, m/s, N/m, N·s/m, s), the flags of `vmitune simulate`.
"""
import sys

import mpmath as mp

mp.mp.dps = 60
mi, di, ki, mt, v0, kc, dc, T = [mp.mpf(x) for x in sys.argv[1:9]]
# y = [x_h, x_t, v_h, v_t], F = k_c·(x_t − x_h) + d_c·(v_t − v_h) on the hand.
A = mp.matrix(4, 4)
A[0, 2] = 1
A[1, 3] = 1
A[2, 0] = (-kc - ki) / mi
A[2, 1] = kc / mi
A[2, 2] = (-dc - di) / mi
A[2, 3] = dc / mi
A[3, 0] = kc / mt
A[3, 1] = -kc / mt
A[3, 2] = dc / mt
A[3, 3] = -dc / mt
E, V = mp.eig(A)
c = mp.lu_solve(V, mp.matrix([0, 0, 0, v0]))


def state(t):
    return [sum(V[i, k] * c[k] * mp.exp(E[k] * t) for k in range(4)) for i in range(4)]


def force(t):
    s = state(t)
    return mp.re(kc * (s[1] - s[0]) + dc * (s[3] - s[2]))


def penetration(t):
    s = state(t)
    return mp.re(s[1] - s[0])


N = 4000


def peak(f):
    best = max(range(1, N + 1), key=lambda i: f(T * i / N))
    a, b = T * (best - 1) / N, T * (best + 1) / N
    for _ in range(200):
        m1, m2 = a + (b - a) * 0.382, a + (b - a) * 0.618
        if f(m1) > f(m2):
            b = m2
        else:
            a = m1
    return f((a + b) / 2)


print("peak force", mp.nstr(peak(force), 15), "N; max penetration",
      mp.nstr(peak(penetration), 15), "m")

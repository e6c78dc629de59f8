//! An independent integrator of the realized hand of docs/physics.md section 11, sharing
//! no code with the library: fixed-step classical Runge–Kutta (RK4) between the samples,
//! the same sampled forward-Euler updates and delay line, contact end by bisection on a
//! single RK4 step from the last grid point. The penetration rule only; the contact force
//! the linear contact's or a given law's (`Setup::first_contact_through`).

// Each test file compiles `common` on its own; only tests/realized.rs and
// tests/realized_law.rs use this one.
#![allow(dead_code)]

/// One realized first contact, in the equilibrium point's frame (`u = 0`).
pub struct Setup {
    pub m_i: f64,
    pub d_i: f64,
    pub k_i: f64,
    pub m_t: f64,
    pub k_c: f64,
    pub d_c: f64,
    pub v0: f64,
    pub rate: f64,
    pub delay: usize,
    /// `(ω_s, m_a)`; `None`: the ideal servo.
    pub servo: Option<(f64, f64)>,
    pub phase: f64,
    /// Largest RK4 step, s.
    pub h_max: f64,
}

use std::collections::VecDeque;

/// `[x_h, x_t, ẋ_h, ẋ_t]`.
type S = [f64; 4];

/// The contact force `F(δ, δ̇)` acting while `δ > 0`, N.
pub type Force<'a> = &'a dyn Fn(f64, f64) -> f64;

impl Setup {
    fn deriv(&self, force: Force, s: &S, w: f64) -> S {
        let f = force(s[1] - s[0], s[3] - s[2]);
        let acc_h = match self.servo {
            Some((ws, ma)) => ws * (w - s[2]) + f / ma,
            None => 0.0,
        };
        [s[2], s[3], acc_h, -f / self.m_t]
    }

    fn rk4(&self, force: Force, s: &S, w: f64, h: f64) -> S {
        let add = |a: &S, k: &S, c: f64| {
            [
                a[0] + c * k[0],
                a[1] + c * k[1],
                a[2] + c * k[2],
                a[3] + c * k[3],
            ]
        };
        let k1 = self.deriv(force, s, w);
        let k2 = self.deriv(force, &add(s, &k1, h / 2.0), w);
        let k3 = self.deriv(force, &add(s, &k2, h / 2.0), w);
        let k4 = self.deriv(force, &add(s, &k3, h), w);
        let mut o = *s;
        for i in 0..4 {
            o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        o
    }

    /// The sample: read the force `force(δ, δ̇)` and the hand's state, update the command `w` through
    /// the delay line (one forward-Euler step of the impedance law each period); the ideal
    /// servo's hand takes the command at once.
    fn sample(&self, force: Force, s: &mut S, w: &mut f64, line: &mut VecDeque<f64>) {
        let period = 1.0 / self.rate;
        let f = force(s[1] - s[0], s[3] - s[2]);
        line.push_back(period * (f - self.d_i * s[2] - self.k_i * s[0]) / self.m_i);
        *w += line.pop_front().unwrap();
        if self.servo.is_none() {
            s[2] = *w;
        }
    }

    /// The state `[x_h, x_t, ẋ_h, ẋ_t]` and the command `w` at each of `times` (s,
    /// ascending, within the first contact, none at a sample instant): the RK4 grid of
    /// [`Setup::first_contact`], each time reached by one RK4 step from its grid point.
    pub fn states_at(&self, times: &[f64]) -> Vec<([f64; 4], f64)> {
        let linear: Force = &|delta, rate| self.k_c * delta + self.d_c * rate;
        let period = 1.0 / self.rate;
        let mut s: S = [0.0, 0.0, 0.0, self.v0];
        let mut w = 0.0;
        let mut line: VecDeque<f64> = std::iter::repeat_n(0.0, self.delay).collect();
        let (mut t, mut k) = (0.0, 0u64);
        let mut out = Vec::with_capacity(times.len());
        let mut wanted = times.iter().copied().peekable();
        while wanted.peek().is_some() {
            let next = (k as f64 + self.phase) * period;
            if next <= t {
                self.sample(linear, &mut s, &mut w, &mut line);
                k += 1;
                continue;
            }
            let span = next - t;
            let n = (span / self.h_max).ceil().max(1.0);
            let h = span / n;
            for j in 0..n as usize {
                let tj = t + j as f64 * h;
                while let Some(&tr) = wanted.peek().filter(|&&tr| tr <= tj + h) {
                    out.push((self.rk4(linear, &s, w, tr - tj), w));
                    wanted.next();
                }
                s = self.rk4(linear, &s, w, h);
            }
            t = next;
        }
        out
    }

    /// The first contact's end `(t_e, ẋ_t(t_e), ẋ_h(t_e))`, or `None` if it lasts past
    /// `t_max`.
    pub fn first_contact(&self, t_max: f64) -> Option<(f64, f64, f64)> {
        self.first_contact_with_peak(t_max)
            .map(|(t, vt, vh, _)| (t, vt, vh))
    }

    /// [`Setup::first_contact`] and the largest contact force over the RK4 grid points
    /// and the states just after each sample (where the ideal servo's jump moves the
    /// force), N.
    pub fn first_contact_with_peak(&self, t_max: f64) -> Option<(f64, f64, f64, f64)> {
        self.first_contact_through(&|delta, rate| self.k_c * delta + self.d_c * rate, t_max)
    }

    /// [`Setup::first_contact_with_peak`] with the contact force `force(δ, δ̇)` (N) in
    /// place of the linear contact's (`k_c` and `d_c` unused).
    pub fn first_contact_through(&self, force: Force, t_max: f64) -> Option<(f64, f64, f64, f64)> {
        let force_of = |s: &S| force(s[1] - s[0], s[3] - s[2]);
        let mut peak = force_of(&[0.0, 0.0, 0.0, self.v0]);
        let period = 1.0 / self.rate;
        let mut s: S = [0.0, 0.0, 0.0, self.v0];
        let mut w = 0.0;
        let mut line: VecDeque<f64> = std::iter::repeat_n(0.0, self.delay).collect();
        let mut t = 0.0;
        let mut k = 0u64;
        loop {
            let next = (k as f64 + self.phase) * period;
            if next <= t {
                self.sample(force, &mut s, &mut w, &mut line);
                peak = peak.max(force_of(&s));
                k += 1;
                continue;
            }
            let span = next - t;
            let n = (span / self.h_max).ceil().max(1.0);
            let h = span / n;
            for j in 0..n as usize {
                let s1 = self.rk4(force, &s, w, h);
                if s1[1] - s1[0] <= 0.0 && t + (j as f64) * h > 0.0 {
                    // Bisection on one RK4 step of length σ from the grid point.
                    let (mut lo, mut hi) = (0.0, h);
                    for _ in 0..200 {
                        let mid = 0.5 * (lo + hi);
                        if mid <= lo || mid >= hi {
                            break;
                        }
                        let sm = self.rk4(force, &s, w, mid);
                        if sm[1] - sm[0] > 0.0 {
                            lo = mid
                        } else {
                            hi = mid
                        }
                    }
                    let se = self.rk4(force, &s, w, hi);
                    return Some((t + j as f64 * h + hi, se[3], se[2], peak));
                }
                s = s1;
                peak = peak.max(force_of(&s));
            }
            t = next;
            if t > t_max {
                return None;
            }
        }
    }
}

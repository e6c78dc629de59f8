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

/// The capture sequence of docs/physics.md section 11 ("The realized capture sequence")
/// by the same fixed-step RK4: the run without fingers followed until its gap `−δ`
/// exceeds the capture depth and past the closing, contacts starting and ending by
/// bisection on one RK4 step (the penetration rule), the catch at `t_c`, and the held
/// pair integrated from the two bodies' equations with the target locked to the hand.
pub struct CaptureRef {
    /// `W`, s (`None`: not within `t_max`).
    pub window: Option<f64>,
    /// `v_p`, m/s.
    pub velocity: f64,
    /// `|J|`, N·s.
    pub impulse: f64,
    /// `sup |x_h|` over the held phase followed, m.
    pub held_stroke: f64,
    /// `sup |F|` over the held phase followed (the servo), N.
    pub peak_load: f64,
}

impl Setup {
    /// [`Setup::rk4`] of the linear contact with its force acting only `in_contact`.
    fn rk4_gated(&self, s: &S, w: f64, h: f64, in_contact: bool) -> S {
        let linear = |delta: f64, rate: f64| self.k_c * delta + self.d_c * rate;
        let apart = |_: f64, _: f64| 0.0;
        let force: Force = if in_contact { &linear } else { &apart };
        self.rk4(force, s, w, h)
    }

    /// The first `σ ∈ (0, h]` of one RK4 step from `s` at which `g` turns non-positive
    /// (`g(rk4(s, h)) ≤ 0 < g(s)`), by bisection.
    fn bisect(&self, s: &S, w: f64, h: f64, c: bool, g: impl Fn(&S) -> f64) -> f64 {
        let (mut lo, mut hi) = (0.0, h);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if g(&self.rk4_gated(s, w, mid, c)) > 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        hi
    }

    /// The capture sequence with the gripper closed at `tc` (s) and capture depth
    /// `depth` (m), the run followed to `t_max` (s) at most, the held phase for
    /// `held_time` (s).
    pub fn capture(&self, tc: f64, depth: f64, t_max: f64, held_time: f64) -> CaptureRef {
        let period = 1.0 / self.rate;
        let mut s: S = [0.0, 0.0, 0.0, self.v0];
        let mut contact = true;
        let mut w = 0.0;
        let mut line: std::collections::VecDeque<f64> =
            std::iter::repeat_n(0.0, self.delay).collect();
        let (mut t, mut k) = (0.0f64, 0u64);
        let mut window = None;
        let mut closing: Option<(S, f64, std::collections::VecDeque<f64>, u64)> = None;
        while (window.is_none() || closing.is_none()) && t <= t_max {
            let next = (k as f64 + self.phase) * period;
            if closing.is_none() && tc <= t {
                closing = Some((s, w, line.clone(), k));
            }
            if next <= t {
                let f = if contact {
                    self.k_c * (s[1] - s[0]) + self.d_c * (s[3] - s[2])
                } else {
                    0.0
                };
                let q = (f - self.d_i * s[2] - self.k_i * s[0]) / self.m_i;
                line.push_back(period * q);
                w += line.pop_front().unwrap();
                if self.servo.is_none() {
                    s[2] = w;
                }
                k += 1;
                continue;
            }
            let end = if closing.is_none() {
                next.min(tc)
            } else {
                next
            };
            while t < end {
                let h = self.h_max.min(end - t);
                let s1 = self.rk4_gated(&s, w, h, contact);
                let delta = |x: &S| x[1] - x[0];
                if contact && delta(&s1) <= 0.0 && t > 0.0 {
                    let sig = self.bisect(&s, w, h, true, delta);
                    s = self.rk4_gated(&s, w, sig, true);
                    (t, contact) = (t + sig, false);
                    continue;
                }
                if !contact && delta(&s1) > 0.0 {
                    let sig = self.bisect(&s, w, h, false, |x| -delta(x));
                    s = self.rk4_gated(&s, w, sig, false);
                    (t, contact) = (t + sig, true);
                    continue;
                }
                if !contact && window.is_none() && delta(&s1) + depth < 0.0 {
                    let sig = self.bisect(&s, w, h, false, |x| delta(x) + depth);
                    window = Some(t + sig);
                }
                (s, t) = (s1, if h == end - t { end } else { t + h });
            }
        }
        let (sc, mut w, mut line, mut k) = closing.expect("the closing within t_max");
        let (vh, vt) = (sc[2], sc[3]);
        let velocity = match self.servo {
            Some((_, ma)) => (ma * vh + self.m_t * vt) / (ma + self.m_t),
            None => vh,
        };
        let impulse = (self.m_t * (velocity - vt)).abs();
        // The held pair: the arm m_a·ẍ = m_a·ω_s·(v_c − ẋ) + F and the target m_t·ẍ = −F.
        let acc = |v: f64, w: f64| match self.servo {
            Some((ws, ma)) => ma * ws * (w - v) / (ma + self.m_t),
            None => 0.0,
        };
        let step = |x: f64, v: f64, w: f64, h: f64| -> (f64, f64) {
            if self.servo.is_none() {
                return (x + w * h, w);
            }
            let k1 = (v, acc(v, w));
            let k2 = (v + h / 2.0 * k1.1, acc(v + h / 2.0 * k1.1, w));
            let k3 = (v + h / 2.0 * k2.1, acc(v + h / 2.0 * k2.1, w));
            let k4 = (v + h * k3.1, acc(v + h * k3.1, w));
            (
                x + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0),
                v + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1),
            )
        };
        let (mut x, mut v) = (sc[0], velocity);
        let mut t = tc;
        let mut stroke = x.abs();
        let mut peak = self.m_t * acc(v, w).abs();
        while t < tc + held_time {
            let next = (k as f64 + self.phase) * period;
            if next <= t {
                let f = -self.m_t * acc(v, w);
                let q = (f - self.d_i * v - self.k_i * x) / self.m_i;
                line.push_back(period * q);
                w += line.pop_front().unwrap();
                if self.servo.is_none() {
                    v = w;
                }
                peak = peak.max(self.m_t * acc(v, w).abs());
                k += 1;
                continue;
            }
            while t < next {
                let h = self.h_max.min(next - t);
                let (x1, v1) = step(x, v, w, h);
                if v != 0.0 && (v > 0.0) != (v1 > 0.0) {
                    // The turning point, by bisection on one step.
                    let (mut lo, mut hi) = (0.0, h);
                    for _ in 0..200 {
                        let mid = 0.5 * (lo + hi);
                        if mid <= lo || mid >= hi {
                            break;
                        }
                        if (step(x, v, w, mid).1 > 0.0) == (v > 0.0) {
                            lo = mid
                        } else {
                            hi = mid
                        }
                    }
                    stroke = stroke.max(step(x, v, w, lo).0.abs());
                }
                (x, v) = (x1, v1);
                stroke = stroke.max(x.abs());
                peak = peak.max(self.m_t * acc(v, w).abs());
                t = if h == next - t { next } else { t + h };
            }
        }
        CaptureRef {
            window,
            velocity,
            impulse,
            held_stroke: stroke,
            peak_load: peak,
        }
    }
}

//! Independent reference for the capture sequence of docs/physics.md section 10.
//!
//! Shares no code with the library: plain `f64` inputs, a fixed-step classical
//! Runge–Kutta (RK4) integration of the two bodies (state `[x_h, δ, ẋ_h, δ̇]`, the contact
//! force `k_c·δ + d_c·δ̇` while in contact, penetration rule, `u = 0`), every event (contact
//! start and end, the gap reaching the capture depth, the closing `t_c`, the stationary
//! points of `x_h`) located by bisection on the length of the RK4 step from the last step
//! end, so that it is placed to rounding on the integrated motion. The catch is applied at
//! `t_c` and the held phase `(m_i + m_t)·ẍ + d_i·ẋ + k_i·x = 0` is integrated by the same
//! RK4, its stroke, peak acceleration and last exceedance of the settling tolerance
//! located the same way. No closed form of the motion is used anywhere.
//!
//! Accuracy: the steps are 1/4000 of the shortest time scale of each phase, so the RK4
//! error per unit time is about `(ω·h)^4 ≈ 1e-13` relative, and the events are placed to
//! about 1e-15 in the step; over the few thousand to a few hundred thousand steps of a run
//! the results carry about 1e-10 relative error.
#![allow(dead_code)]

/// One case of the capture sequence (SI units, `u = 0`, penetration rule).
#[derive(Clone, Copy, Debug)]
pub struct CaptureCase {
    pub mi: f64,
    pub di: f64,
    pub ki: f64,
    pub mt: f64,
    pub v0: f64,
    pub kc: f64,
    pub dc: f64,
    /// Capture depth `D`, m.
    pub depth: f64,
    /// `t_c = t_l + t_g`, s.
    pub tc: f64,
    pub max_catch_speed: Option<f64>,
    /// How long the uncaught motion is followed looking for the window's end, s.
    pub horizon: f64,
}

/// The held phase as the reference finds it.
#[derive(Clone, Copy, Debug)]
pub struct RefHeld {
    /// `v_p`, m/s.
    pub velocity: f64,
    /// `sup |x|` over `t ≥ t_c`, m.
    pub stroke: f64,
    /// `sup m_t·|ẍ|`, N.
    pub peak_load: f64,
    /// Time after `t_c` after which `|ẋ| ≤ 0.05·v0` for good; `None`: not within the
    /// integration (undamped).
    pub settling_time: Option<f64>,
}

/// What the reference finds.
#[derive(Clone, Debug)]
pub struct RefCapture {
    /// Contact starts and ends (an end is `None` for a contact still open when the
    /// integration stopped).
    pub contacts: Vec<(f64, Option<f64>)>,
    /// `W`: the first time the gap `−δ` exceeds `D`; `None` within the horizon.
    pub window: Option<f64>,
    /// `[x_h, x_t, ẋ_h, ẋ_t]` at `t_c⁻` (the uncaught motion).
    pub at_tc: [f64; 4],
    /// `sup |x_h|` over `[0, t_c]`.
    pub stroke_before: f64,
    pub captured: bool,
    /// `|J| = m_t·|v_p − ẋ_t(t_c⁻)|` (whether or not captured).
    pub impulse: f64,
    /// The held phase, when captured and the hand has a spring or a damper.
    pub held: Option<RefHeld>,
}

type Y = [f64; 4];

fn axpy(y: &Y, h: f64, k: &Y) -> Y {
    [
        y[0] + h * k[0],
        y[1] + h * k[1],
        y[2] + h * k[2],
        y[3] + h * k[3],
    ]
}

/// The two-body motion: `y = [x_h, δ, ẋ_h, δ̇]`.
fn two_body(c: &CaptureCase, contact: bool, y: &Y) -> Y {
    let f = if contact {
        c.kc * y[1] + c.dc * y[3]
    } else {
        0.0
    };
    let ah = (f - c.di * y[2] - c.ki * y[0]) / c.mi;
    let at = -f / c.mt;
    [y[2], y[3], ah, at - ah]
}

fn rk4(c: &CaptureCase, contact: bool, y: &Y, h: f64) -> Y {
    let k1 = two_body(c, contact, y);
    let k2 = two_body(c, contact, &axpy(y, 0.5 * h, &k1));
    let k3 = two_body(c, contact, &axpy(y, 0.5 * h, &k2));
    let k4 = two_body(c, contact, &axpy(y, h, &k3));
    let mut out = *y;
    for i in 0..4 {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

/// The step length in `(0, h]` at which `f(s)` (a signal of the state after an RK4 step
/// of length `s`) changes sign, given that its sign at `s = h` differs from its sign just
/// after `s = 0`: bisection to the last bit (at most 100 halvings), the end on `h`'s side.
fn bisect_step(step: impl Fn(f64) -> f64, h: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, h);
    let s_hi = step(h) > 0.0;
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if (step(mid) > 0.0) == s_hi {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// The reference capture sequence of `c`.
pub fn reference_capture(c: &CaptureCase) -> RefCapture {
    let m_red = c.mi * c.mt / (c.mi + c.mt);
    let mut scale = std::f64::consts::PI * (m_red / c.kc).sqrt();
    if c.ki > 0.0 {
        scale = scale.min(2.0 * std::f64::consts::PI * (c.mi / c.ki).sqrt());
    }
    if c.dc > 0.0 {
        scale = scale.min(m_red / c.dc);
    }
    if c.di > 0.0 {
        scale = scale.min(c.mi / c.di);
    }
    let h = scale / 4000.0;

    let mut t = 0.0;
    let mut y: Y = [0.0, 0.0, 0.0, c.v0];
    let mut contact = true;
    let mut contacts: Vec<(f64, Option<f64>)> = vec![(0.0, None)];
    let mut window: Option<f64> = None;
    let mut at_tc: Option<Y> = None;
    let mut stroke = 0.0f64;
    let mut stroke_before: Option<f64> = None;
    while window.is_none() || at_tc.is_none() {
        if t >= c.horizon && at_tc.is_some() {
            break;
        }
        let mut hs = h;
        let closing = at_tc.is_none() && t + hs >= c.tc;
        if closing {
            hs = c.tc - t;
        }
        let y1 = rk4(c, contact, &y, hs);
        // The earliest event in the step: (step length, kind).
        // kinds: 0 contact end, 1 contact start, 2 window end.
        let mut first: Option<(f64, u8)> = None;
        let mut consider = |s: f64, kind: u8| {
            if first.is_none_or(|(s0, _)| s < s0) {
                first = Some((s, kind));
            }
        };
        if contact {
            if y1[1] < 0.0 {
                consider(bisect_step(|s| rk4(c, true, &y, s)[1], hs), 0);
            }
        } else {
            if y1[1] > 0.0 {
                consider(bisect_step(|s| rk4(c, false, &y, s)[1], hs), 1);
            }
            if window.is_none() && y1[1] + c.depth < 0.0 {
                consider(bisect_step(|s| rk4(c, false, &y, s)[1] + c.depth, hs), 2);
            }
        }
        let (s, kind) = first.unwrap_or((hs, 3));
        // Stationary points of x_h within [0, s] (at most one in so short a step).
        let ys = rk4(c, contact, &y, s);
        if (ys[2] > 0.0) != (y[2] > 0.0) && y[2] != 0.0 {
            let se = bisect_step(|r| rk4(c, contact, &y, r)[2], s);
            stroke = stroke.max(rk4(c, contact, &y, se)[0].abs());
        }
        stroke = stroke.max(ys[0].abs());
        t += s;
        y = ys;
        match kind {
            0 => {
                y[1] = 0.0;
                contact = false;
                if let Some(last) = contacts.last_mut() {
                    last.1 = Some(t);
                }
            }
            1 => {
                y[1] = 0.0;
                contact = true;
                contacts.push((t, None));
            }
            2 => {
                window = Some(t);
            }
            _ => {
                if closing {
                    t = c.tc;
                }
            }
        }
        // An event landing on t_c itself closes the gripper there too.
        if at_tc.is_none() && t >= c.tc {
            at_tc = Some(y);
        }
        if at_tc.is_some() && stroke_before.is_none() {
            stroke_before = Some(stroke);
        }
    }
    let stroke_before = stroke_before.expect("set with the state at t_c");
    let ys = at_tc.expect("the integration reached t_c");
    let at_tc = [ys[0], ys[0] + ys[1], ys[2], ys[2] + ys[3]];
    let (vh, vt) = (at_tc[2], at_tc[3]);
    let vp = (c.mi * vh + c.mt * vt) / (c.mi + c.mt);
    let impulse = (c.mt * (vp - vt)).abs();
    let escaped = window.is_some_and(|w| w < c.tc);
    let too_fast = c.max_catch_speed.is_some_and(|v| ys[3].abs() > v);
    let captured = !escaped && !too_fast;
    // A free hand (no spring, no damper) drifts for ever: no held phase to integrate.
    let held = (captured && (c.ki > 0.0 || c.di > 0.0)).then(|| reference_held(c, at_tc[0], vp));
    RefCapture {
        contacts,
        window,
        at_tc,
        stroke_before,
        captured,
        impulse,
        held,
    }
}

/// The held oscillator `M·ẍ + d·ẋ + k·x = 0`: `z = [x, ẋ]` → `[ẋ, ẍ]`.
fn held_rhs(m: f64, d: f64, k: f64, z: &[f64; 2]) -> [f64; 2] {
    [z[1], -(d * z[1] + k * z[0]) / m]
}

fn held_rk4(m: f64, d: f64, k: f64, z: &[f64; 2], h: f64) -> [f64; 2] {
    let f = |z: &[f64; 2]| held_rhs(m, d, k, z);
    let k1 = f(z);
    let k2 = f(&[z[0] + 0.5 * h * k1[0], z[1] + 0.5 * h * k1[1]]);
    let k3 = f(&[z[0] + 0.5 * h * k2[0], z[1] + 0.5 * h * k2[1]]);
    let k4 = f(&[z[0] + h * k3[0], z[1] + h * k3[1]]);
    [
        z[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        z[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
    ]
}

/// The held phase from `x(t_c) = x0`, `ẋ(t_c) = vp`, integrated until no later time can
/// set a new extreme or exceed the settling tolerance (the energy `M·ẋ²/2 + k·x²/2`, and
/// that of the acceleration, `M·ȧ²/2 + k·a²/2`, never grow with `d ≥ 0`), or for three
/// periods when undamped.
pub fn reference_held(c: &CaptureCase, x0: f64, vp: f64) -> RefHeld {
    let (m, d, k) = (c.mi + c.mt, c.di, c.ki);
    assert!(k > 0.0 || d > 0.0, "a free pair drifts: no held stroke");
    let tol = 0.05 * c.v0;
    let mut scale = f64::INFINITY;
    if k > 0.0 {
        scale = scale.min(2.0 * std::f64::consts::PI * (m / k).sqrt());
    }
    if d > 0.0 {
        scale = scale.min(m / d);
    }
    let h = scale / 4000.0;
    let t_cap = if d == 0.0 {
        3.0 * scale
    } else {
        // Far beyond any decay of the cases: the energy test stops it long before.
        1e5 * scale
    };
    let acc = |z: &[f64; 2]| -(d * z[1] + k * z[0]) / m;
    let jerk = |z: &[f64; 2]| {
        let a = acc(z);
        -(d * a + k * z[1]) / m
    };
    let mut z = [x0, vp];
    let mut t = 0.0;
    let mut stroke = x0.abs();
    let mut peak = acc(&z).abs();
    // The last time |ẋ| fell to tol (None: above it now; Some(0): never above).
    let mut settled: Option<f64> = if vp.abs() <= tol { Some(0.0) } else { None };
    loop {
        let z1 = held_rk4(m, d, k, &z, h);
        if (z1[1] > 0.0) != (z[1] > 0.0) && z[1] != 0.0 {
            let s = bisect_step(|s| held_rk4(m, d, k, &z, s)[1], h);
            stroke = stroke.max(held_rk4(m, d, k, &z, s)[0].abs());
        }
        let (j0, j1) = (jerk(&z), jerk(&z1));
        if (j1 > 0.0) != (j0 > 0.0) && j0 != 0.0 {
            let s = bisect_step(|s| jerk(&held_rk4(m, d, k, &z, s)), h);
            peak = peak.max(acc(&held_rk4(m, d, k, &z, s)).abs());
        }
        let (e0, e1) = (z[1].abs() - tol, z1[1].abs() - tol);
        if e0 > 0.0 && e1 <= 0.0 {
            let s = bisect_step(|s| held_rk4(m, d, k, &z, s)[1].abs() - tol, h);
            settled = Some(t + s);
        } else if e1 > 0.0 {
            settled = None;
        }
        z = z1;
        t += h;
        stroke = stroke.max(z[0].abs());
        peak = peak.max(acc(&z).abs());
        // Bounds on all later |ẋ|, |x| and |ẍ|.
        let energy = 0.5 * m * z[1] * z[1] + 0.5 * k * z[0] * z[0];
        let v_bound = (2.0 * energy / m).sqrt();
        let x_bound = if k > 0.0 {
            (2.0 * energy / k).sqrt()
        } else {
            // Without a spring, x creeps by ∫|ẋ| = |ẋ|·m/d more at most.
            z[0].abs() + z[1].abs() * m / d
        };
        let a = acc(&z);
        let a_bound = if k > 0.0 {
            let j = jerk(&z);
            ((m * j * j + k * a * a) / k).sqrt()
        } else {
            a.abs()
        };
        let done =
            v_bound <= tol && x_bound <= stroke * (1.0 + 1e-13) && a_bound <= peak * (1.0 + 1e-13);
        if done || t > t_cap {
            break;
        }
    }
    RefHeld {
        velocity: vp,
        stroke,
        peak_load: c.mt * peak,
        settling_time: settled,
    }
}

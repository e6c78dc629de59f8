//! The capture sequence (docs/physics.md section 10): the gripper, the capture window
//! `W`, the inelastic catch and the held target.
//!
//! The run driver ([`crate::simulation`]) locates the window's end (the gap `g = −δ`
//! reaching the capture depth `D`, an event of the phases apart) and the state at the
//! gripper's closing `t_c = t_l + t_g` through the scenario's engine; this module turns
//! them into a [`Capture`]: whether the gripper catches the target, the catch impulse and
//! the held phase `(m_i + m_t)·ẍ + d_i·(ẋ − u) + k_i·(x − x_hd) = 0` in closed form.

pub use crate::grasp::Grasp;
use crate::model::Impedance;
use crate::numerics::{
    brent_root, oscillator_propagator, oscillator_sup, oscillator_velocity_zero,
};
use serde::Serialize;

/// A state `[x_h, x_t, ẋ_h, ẋ_t]` in the equilibrium point's frame (m, m/s).
type State = nalgebra::Vector4<f64>;

/// Why a run has no capture window `W` (the gap never exceeded the capture depth within
/// it); the window then counts as unbounded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OpenWindow {
    /// The run came to rest with the bodies in contact.
    HeldInContact,
    /// The target stays within the capture depth after the run (its free motion followed
    /// to the horizon and to `(1 + MAX_TIME_MARGIN)·t_c` at least, past which no design
    /// requirement can ask for the window).
    WithinDepth,
    /// The run's horizon ended it first.
    Horizon,
    /// The run's contact bound ended it first.
    MaxContacts,
    /// The window's end was not located within the engine's sampling budget.
    Unlocated,
}

impl OpenWindow {
    /// The reason, as reports give it.
    pub fn reason(&self) -> &'static str {
        match self {
            OpenWindow::HeldInContact => {
                "the run came to rest in contact: the gap never exceeds capture_depth"
            }
            OpenWindow::WithinDepth => {
                "the target stays within capture_depth of the hand after the run (its free \
                 motion followed to the horizon, and to 101 × t_c at least)"
            }
            OpenWindow::Horizon => {
                "the run reached the horizon with the target within capture_depth"
            }
            OpenWindow::MaxContacts => {
                "the run stopped at the contact bound with the target within capture_depth"
            }
            OpenWindow::Unlocated => {
                "the gap's reaching capture_depth was not located within the engine's sampling \
                 budget (a fast hand oscillation over a long free flight)"
            }
        }
    }
}

/// What the run driver found of the capture sequence: the window's end and the motion
/// at the closing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspRecord {
    /// The gripper.
    pub grasp: Grasp,
    /// `W`, s: the first time after the first contact at which the gap exceeds `D`;
    /// `Err` with the reason when that does not happen within the run.
    pub window: std::result::Result<f64, OpenWindow>,
    /// The state at `t_c` (equilibrium point's frame) and the stroke of the motion before
    /// it, m; `None` when the run stopped before `t_c` (its horizon or contact bound).
    pub at_closing: Option<(State, f64)>,
}

/// The held phase after the catch (docs/physics.md section 10).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Held {
    /// Velocity of the pair right after the catch relative to `u`, `v_p − u`, m/s.
    pub velocity: f64,
    /// `sup |x_h − x_hd|` over `t ≥ t_c`, m; `None`: unbounded (a free hand drifting).
    pub stroke: Option<f64>,
    /// Time after `t_c` until `|ẋ − u|` stays at most `STOP_TOLERANCE·v0`, s; `None`:
    /// never (an undamped pair oscillating, or a free pair drifting, faster than that).
    pub settling_time: Option<f64>,
    /// `sup m_t·|ẍ|` over the held phase, N.
    pub peak_load: f64,
}

/// Why a gripper did not catch the target.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Miss {
    /// The gap exceeded the capture depth at `W < t_c`.
    Escaped,
    /// `|δ̇(t_c)|` exceeds `max_catch_speed`.
    TooFast,
    /// The run stopped (horizon or contact bound) before `t_c`.
    RunEnded,
}

/// The capture sequence of a run (docs/physics.md section 10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capture {
    /// The gripper.
    pub grasp: Grasp,
    /// `W`, s, or why there is none (then unbounded).
    pub window: std::result::Result<f64, OpenWindow>,
    /// `None` when the fingers hold the target at `t_c`, else why not.
    pub miss: Option<Miss>,
    /// Gap `max(−δ, 0)` at `t_c`, m (`None`: the run ended first).
    pub gap_at_closure: Option<f64>,
    /// `|δ̇(t_c)|`, m/s (`None`: the run ended first).
    pub relative_speed_at_closure: Option<f64>,
    /// `|J| = m_t·|v_p − ẋ_t(t_c⁻)|`, N·s, when caught.
    pub catch_impulse: Option<f64>,
    /// The held phase, when caught.
    pub held: Option<Held>,
    /// Stroke of the motion before `t_c`, m (`None`: the run ended first).
    pub stroke_before: Option<f64>,
}

impl Capture {
    /// The capture of a run from its [`GraspRecord`], with the hand `hand`, target mass
    /// `mt` (kg) and the settling tolerance `settle` (m/s; `STOP_TOLERANCE·v0`).
    pub fn new(record: &GraspRecord, hand: &Impedance, mt: f64, settle: f64) -> Self {
        let grasp = record.grasp;
        let tc = grasp.closing_end();
        let escaped = matches!(record.window, Ok(w) if w < tc);
        let Some((x, stroke_before)) = record.at_closing else {
            return Capture {
                grasp,
                window: record.window,
                miss: Some(if escaped {
                    Miss::Escaped
                } else {
                    Miss::RunEnded
                }),
                gap_at_closure: None,
                relative_speed_at_closure: None,
                catch_impulse: None,
                held: None,
                stroke_before: None,
            };
        };
        let (delta, rate) = (x[1] - x[0], x[3] - x[2]);
        let speed = rate.abs();
        let miss = match record.window {
            _ if escaped => Some(Miss::Escaped),
            _ if grasp.max_catch_speed.is_some_and(|v| speed > v) => Some(Miss::TooFast),
            _ => None,
        };
        let (catch_impulse, held) = if miss.is_none() {
            let mi = hand.mass;
            let vp = (mi * x[2] + mt * x[3]) / (mi + mt);
            let impulse = (mt * (vp - x[3])).abs();
            (Some(impulse), Some(held_phase(hand, mt, x[0], vp, settle)))
        } else {
            (None, None)
        };
        Capture {
            grasp,
            window: record.window,
            miss,
            gap_at_closure: Some((-delta).max(0.0)),
            relative_speed_at_closure: Some(speed),
            catch_impulse,
            held,
            stroke_before: Some(stroke_before),
        }
    }

    /// Whether the fingers hold the target at `t_c`: `W ≥ t_c` (an open window counts as
    /// unbounded) and the speed condition.
    pub fn captured(&self) -> bool {
        self.miss.is_none()
    }

    /// The stroke over the whole sequence, m: the larger of the stroke before `t_c` and
    /// the held stroke; `None` when not caught or unbounded.
    pub fn total_stroke(&self) -> Option<f64> {
        let held = self.held?.stroke?;
        Some(held.max(self.stroke_before?))
    }

    /// The window as a number, infinite when open.
    pub fn window_or_infinite(&self) -> f64 {
        self.window.unwrap_or(f64::INFINITY)
    }

    /// The design requirement's capture utilization `(1 + μ)·(t_l + t_g)/W` for time
    /// margin `μ` (0 for an open window): at most 1 meets it ([`utilization`]).
    pub fn utilization(&self, time_margin: f64) -> f64 {
        utilization(self.grasp.closing_end(), self.window.ok(), time_margin)
    }
}

/// The capture utilization `(1 + μ)·t_c/W` of a closing at `t_c` (s) with window `W` (s;
/// `None`: open, unbounded, utilization 0) and time margin `μ`: at most 1 meets the design
/// requirement `W ≥ (1 + μ)·t_c`.
pub fn utilization(closing_end: f64, window: Option<f64>, time_margin: f64) -> f64 {
    window.map_or(0.0, |w| (1.0 + time_margin) * closing_end / w)
}

/// The held phase from hand deflection `x0` (m) and pair velocity `vp` (m/s, relative
/// to `u`) at the catch: the oscillator `(m_i + m_t)·ẍ + d_i·ẋ + k_i·x = 0` in closed
/// form; it has settled once `|ẋ|` stays at most `tol` (m/s).
pub fn held_phase(hand: &Impedance, mt: f64, x0: f64, vp: f64, tol: f64) -> Held {
    let (m, d, k) = (hand.mass + mt, hand.damping, hand.stiffness);
    let stroke = oscillator_sup(m, d, k, x0, vp);
    // The acceleration and the velocity are solutions of the same oscillator: ẍ from
    // (ẍ(0), x⃛(0)), ẋ from (ẋ(0), ẍ(0)).
    let a0 = -(d * vp + k * x0) / m;
    let j0 = -(d * a0 + k * vp) / m;
    let peak_accel = oscillator_sup(m, d, k, a0, j0).unwrap_or(f64::INFINITY);
    Held {
        velocity: vp,
        stroke,
        settling_time: last_exceedance(m, d, k, vp, a0, tol),
        peak_load: mt * peak_accel,
    }
}

/// The last time `t ≥ 0` at which `|q(t)| > tol` for the solution `q` of the oscillator
/// `m·q̈ + d·q̇ + k·q = 0` with `q(0) = q0`, `q̇(0) = q1`: `Some(0)` when `|q| ≤ tol`
/// from the start, `None` when `|q|` never stays at most `tol` (undamped, or a limit
/// beyond it).
///
/// With `d > 0` and `k > 0` the extremes of `|q|` shrink (the oscillator's energy at an
/// extreme is `k·q²/2` and falls), and `q` is monotone between them, so the last
/// exceedance lies after the last extreme above `tol`, before the next: a monotone
/// bracket.
pub fn last_exceedance(m: f64, d: f64, k: f64, q0: f64, q1: f64, tol: f64) -> Option<f64> {
    let q = |t: f64| {
        let p = oscillator_propagator(m, d, k, t);
        p[0][0] * q0 + p[0][1] * q1
    };
    if k == 0.0 {
        if d == 0.0 {
            return (q1 == 0.0 && q0.abs() <= tol).then_some(0.0);
        }
        // q(t) = q∞ + (q0 − q∞)·e^{−d t/m}, monotone.
        let q_inf = q0 + q1 * m / d;
        if q_inf.abs() > tol {
            return None;
        }
        if q0.abs() <= tol {
            return Some(0.0);
        }
        let level = tol.copysign(q0);
        return Some(-(m / d) * ((level - q_inf) / (q0 - q_inf)).ln());
    }
    if d == 0.0 {
        let w2 = k / m;
        let amplitude = (q0 * q0 + q1 * q1 / w2).sqrt();
        return (amplitude <= tol).then_some(0.0);
    }
    // The bracket [a, b] on which q is monotone, with |q(a)| > tol ≥ |q(b)|.
    let first = oscillator_velocity_zero(m, d, k, q0, q1);
    let (a, b) = match first {
        Some(e1) if q(e1).abs() > tol => {
            let sigma = 0.5 * d / m;
            let wd2 = k / m - sigma * sigma;
            if wd2 > 0.0 {
                // Under-damped: extremes every π/ω_d, each e^{−σπ/ω_d} times the last.
                let half = std::f64::consts::PI / wd2.sqrt();
                let decay = sigma * half;
                let mut n = ((q(e1).abs() / tol).ln() / decay).floor().max(0.0);
                if !n.is_finite() {
                    // Damping too light to settle in any representable time.
                    return None;
                }
                if n >= 2f64.powi(50) {
                    // The crossing lies within one half-period of e1 + n·half, which is
                    // below 1e-15 of it: as exact as a time this long can be.
                    return Some(e1 + (n + 0.5) * half);
                }
                // Rounding may put the estimate one extreme off either way.
                for _ in 0..64 {
                    if n > 0.0 && q(e1 + n * half).abs() <= tol {
                        n -= 1.0;
                    } else {
                        break;
                    }
                }
                for _ in 0..64 {
                    if q(e1 + (n + 1.0) * half).abs() > tol {
                        n += 1.0;
                    } else {
                        break;
                    }
                }
                (e1 + n * half, e1 + (n + 1.0) * half)
            } else {
                // At most one extreme: q is monotone toward 0 after it.
                (e1, unbounded_end(&q, e1, tol)?)
            }
        }
        Some(e1) => {
            if q0.abs() <= tol {
                return Some(0.0);
            }
            (0.0, e1)
        }
        None => {
            if q0.abs() <= tol {
                return Some(0.0);
            }
            (0.0, unbounded_end(&q, 0.0, tol)?)
        }
    };
    let s = q(a).signum();
    let f = |t: f64| s * q(t) - tol;
    let (fa, fb) = (f(a), f(b));
    brent_root(f, a, b, fa, fb, 1e-15 * b.abs()).or(Some(b))
}

/// A time after `a` by which the monotone decay of `q` has brought `|q|` to `tol`.
fn unbounded_end(q: &impl Fn(f64) -> f64, a: f64, tol: f64) -> Option<f64> {
    let mut h = (a.abs()).max(1e-9);
    for _ in 0..2000 {
        let b = a + h;
        if q(b).abs() <= tol {
            return Some(b);
        }
        h *= 2.0;
        if !h.is_finite() {
            break;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn last_exceedance_is_where_the_envelope_of_samples_ends() {
        for (m, d, k) in [
            (60.0, 3.0, 50.0),
            (60.0, 300.0, 50.0),
            (60.0, 2.0 * 3000f64.sqrt(), 50.0),
            (60.0, 30.0, 0.0),
        ] {
            for (q0, q1) in [(0.1, 0.0), (0.05, 0.3), (-0.2, 0.01)] {
                // Without a spring, as the held phase's velocity: q̇ = −(d/m)·q.
                let q1 = if k == 0.0 { -d * q0 / m } else { q1 };
                let tol = 0.01;
                let t = last_exceedance(m, d, k, q0, q1, tol).unwrap();
                let q = |t: f64| {
                    let p = oscillator_propagator(m, d, k, t);
                    p[0][0] * q0 + p[0][1] * q1
                };
                assert!((q(t).abs() - tol).abs() < 1e-9, "{m} {d} {k}: {}", q(t));
                // Dense samples after it stay below.
                for i in 1..20_000 {
                    let s = t + i as f64 * 1e-3 * (1.0 + t);
                    assert!(q(s).abs() <= tol * (1.0 + 1e-9), "{m} {d} {k} at {s}");
                }
            }
        }
        // A spring-less limit beyond the tolerance is never reached.
        assert_eq!(last_exceedance(60.0, 30.0, 0.0, 0.05, 0.3, 0.01), None);
        assert_eq!(last_exceedance(60.0, 0.0, 50.0, 0.1, 0.0, 0.01), None);
        assert_eq!(last_exceedance(60.0, 0.0, 0.0, 0.1, 0.0, 0.01), None);
        assert_eq!(last_exceedance(60.0, 0.0, 0.0, 0.001, 0.0, 0.01), Some(0.0));
        // Damping so light that the count of extremes passes 2^53 (the attack of issue
        // 17's review): a settling time, at once, within a half period of the envelope's.
        for d in [1e-14, 1e-16, 1e-300] {
            let (m, k, q0, tol) = (60.0, 50.0, 0.08, 0.005);
            let t = last_exceedance(m, d, k, q0, 0.0, tol).expect("finite");
            let envelope = (2.0 * m / d) * (q0 / tol).ln();
            let half = std::f64::consts::PI / (k / m).sqrt();
            assert!(
                (t - envelope).abs() <= 2.0 * half + 1e-12 * envelope,
                "{d}: {t} vs {envelope}"
            );
        }
    }
}

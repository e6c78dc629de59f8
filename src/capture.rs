//! The capture sequence (docs/physics.md section 10): the gripper, the capture window
//! `W`, the inelastic catch and the held target.
//!
//! The run driver ([`crate::simulation`]) locates the window's end (the gap `g = −δ`
//! reaching the capture depth `D`, an event of the phases apart) and the state at the
//! gripper's closing `t_c = t_l + t_g` through the scenario's engine; this module turns
//! them into a [`Capture`]: whether the gripper catches the target, the catch impulse and
//! the held phase `(m_i + m_t)·ẍ + d_i·(ẋ − u) + k_i·(x − x_hd) = 0` in closed form.
//! With a controller (docs/physics.md section 11, "The realized capture sequence") the
//! catch is answered by the arm and the held pair is carried by the sampled loop
//! ([`realized_held`]), from the controller's state at the closing
//! ([`ControllerState`]).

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

/// The sampled controller's state at an instant (docs/physics.md section 11), for the
/// realized held phase.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerState {
    /// The held command relative to `u`, `v_c − u`, m/s.
    pub command: f64,
    /// The delay line's readings `T·q` not yet applied, oldest first, m/s.
    pub line: Vec<f64>,
    /// Run time of the next sample not yet taken, s.
    pub next_sample: f64,
}

/// What the run driver found of the capture sequence: the window's end and the motion
/// at the closing.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspRecord {
    /// The gripper.
    pub grasp: Grasp,
    /// `W`, s: the first time after the first contact at which the gap exceeds `D`;
    /// `Err` with the reason when that does not happen within the run.
    pub window: std::result::Result<f64, OpenWindow>,
    /// The state at `t_c` (equilibrium point's frame) and the stroke of the motion before
    /// it, m; `None` when the run stopped before `t_c` (its horizon or contact bound).
    pub at_closing: Option<(State, f64)>,
    /// The controller's state at `t_c⁻` (a realized hand's run, else `None`).
    pub controller: Option<ControllerState>,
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
    /// `sup m_t·|ẍ|` over the held phase, N; `None`: not a finite force (the realized
    /// ideal servo's impulses, or a held loop not followed to rest, [`HeldLoop`]).
    pub peak_load: Option<f64>,
}

/// How the realized held phase was followed (docs/physics.md section 11, "The realized
/// capture sequence").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HeldEnd {
    /// The pair came to rest (section 11's level).
    AtRest,
    /// A free impedance hand: the pair moves uniformly at its command for ever.
    Drifting,
    /// The held loop is unstable: not followed.
    Unstable,
    /// Not at rest within [`MAX_HELD_PERIODS`] periods.
    Budget,
    /// A stable loop whose state still passed 1e12 (m, m/s) on the way: not followed on.
    Diverged,
}

impl HeldEnd {
    /// Why the held stroke, settling time and peak load are `null`, when they are for
    /// this reason.
    pub fn reason(&self) -> &'static str {
        match self {
            HeldEnd::AtRest | HeldEnd::Drifting => "",
            HeldEnd::Unstable => {
                "the held loop is unstable (the spectral radius of its one-period map exceeds 1): the pair's motion grows without bound"
            }
            HeldEnd::Budget => {
                "the held pair was not at rest within 1e7 control periods: no bound on the rest of the held phase is claimed"
            }
            HeldEnd::Diverged => {
                "the held pair's state passed 1e12 (m, m/s) although its loop's spectral radius is at most 1: no bound on the held phase is claimed"
            }
        }
    }
}

/// The realized hand's held loop (docs/physics.md section 11).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HeldLoop {
    /// Spectral radius of the held loop's one-period map.
    pub spectral_radius: f64,
    /// `spectral_radius ≤ 1 + 1e-9`.
    pub stable: bool,
    /// Whether the servo is ideal (its peak load is impulsive: `null`).
    pub ideal_servo: bool,
    /// Control periods followed after `t_c`.
    pub periods: u64,
    /// How the following ended.
    pub end: HeldEnd,
    /// Velocity of the pair relative to `u` where the following ended, m/s.
    pub final_velocity: f64,
}

/// Largest number of control periods of a realized held phase followed.
pub const MAX_HELD_PERIODS: u64 = 10_000_000;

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
    /// The realized hand's held loop, when caught by one (docs/physics.md section 11).
    pub held_loop: Option<HeldLoop>,
}

impl Capture {
    /// The capture of a run from its [`GraspRecord`], with the hand `hand`, target mass
    /// `mt` (kg) and the settling tolerance `settle` (m/s; `STOP_TOLERANCE·v0`).
    pub fn new(record: &GraspRecord, hand: &Impedance, mt: f64, settle: f64) -> Self {
        Self::with_catch(record, mt, |x| {
            let mi = hand.mass;
            let vp = (mi * x[2] + mt * x[3]) / (mi + mt);
            (vp, held_phase(hand, mt, x[0], vp, settle), None)
        })
    }

    /// The capture of a realized hand's run (docs/physics.md section 11, "The realized
    /// capture sequence"): the catch answered by the arm (or the ideal servo), the held
    /// pair carried by the sampled loop from the controller's state at `t_c⁻`
    /// ([`realized_held`]); `v0` the approach speed (m/s).
    pub fn realized(
        record: &GraspRecord,
        hand: &Impedance,
        controller: &crate::controller::Controller,
        mt: f64,
        v0: f64,
        settle: f64,
    ) -> Self {
        let tc = record.grasp.closing_end();
        // Every engine of a realized run with a grasp gives its controller's state
        // (the sampled engine; through a law a grasp is refused before the run).
        let state = record
            .controller
            .clone()
            .expect("a realized run with a grasp records its controller's state");
        Self::with_catch(record, mt, |x| {
            let (vp, held, l) = realized_held(hand, controller, mt, v0, settle, x, &state, tc);
            (vp, held, Some(l))
        })
    }

    /// The capture of a run from its record, the catch and the held phase given by
    /// `catch(state at t_c⁻) = (v_p − u, held phase, held loop)`.
    fn with_catch(
        record: &GraspRecord,
        mt: f64,
        catch: impl FnOnce(&State) -> (f64, Held, Option<HeldLoop>),
    ) -> Self {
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
                held_loop: None,
            };
        };
        let (delta, rate) = (x[1] - x[0], x[3] - x[2]);
        let speed = rate.abs();
        let miss = match record.window {
            _ if escaped => Some(Miss::Escaped),
            _ if grasp.max_catch_speed.is_some_and(|v| speed > v) => Some(Miss::TooFast),
            _ => None,
        };
        let (catch_impulse, held, held_loop) = if miss.is_none() {
            let (vp, held, held_loop) = catch(&x);
            let impulse = (mt * (vp - x[3])).abs();
            (Some(impulse), Some(held), held_loop)
        } else {
            (None, None, None)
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
            held_loop,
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
        peak_load: Some(mt * peak_accel),
    }
}

/// The realized held phase (docs/physics.md section 11, "The realized capture
/// sequence") of hand `hand` under `controller`, target mass `mt` (kg), approach speed
/// `v0` and settling tolerance `tol` (m/s), from the state `x` at `t_c⁻` (equilibrium
/// point's frame) and the controller's `state` there, `t_c` (s) the closing: the pair's
/// velocity after the catch `v_p − u` (m/s), the held phase and its loop.
///
/// With a servo, between samples `ẋ − v_c` decays as `e^(−ω_p·τ)`,
/// `ω_p = m_a·ω_s/(m_a + m_t)`, and the sensor reads `F = m_t·ω_p·(ẋ − v_c)`; with the
/// ideal servo `ẋ = v_c` and `F = 0` between samples. Each period is in closed form
/// (its one turning point of `x`, its last crossing of `|ẋ| = tol`, `|F|` largest at its
/// start); the periods are followed until the pair is at rest or drifts (section 11's
/// level), at most [`MAX_HELD_PERIODS`].
#[allow(clippy::too_many_arguments)]
pub fn realized_held(
    hand: &Impedance,
    controller: &crate::controller::Controller,
    mt: f64,
    v0: f64,
    tol: f64,
    x: &State,
    state: &ControllerState,
    tc: f64,
) -> (f64, Held, HeldLoop) {
    use crate::engine::sampled::{REST_LEVEL, STABLE_RADIUS};
    let period = controller.period();
    // The servo's arm mass and the held pair's rate ω_p.
    let servo = controller.servo.map(|sv| (sv.arm_mass, pair_rate(&sv, mt)));
    let vp = match servo {
        Some((ma, _)) => (ma * x[2] + mt * x[3]) / (ma + mt),
        None => x[2],
    };
    let radius = held_radius(hand, controller, mt);
    let mut held_loop = HeldLoop {
        spectral_radius: radius,
        stable: radius <= STABLE_RADIUS,
        ideal_servo: servo.is_none(),
        periods: 0,
        end: HeldEnd::Unstable,
        final_velocity: vp,
    };
    let mut held = Held {
        velocity: vp,
        stroke: None,
        settling_time: None,
        peak_load: None,
    };
    if !held_loop.stable {
        return (vp, held, held_loop);
    }
    let (m, d, k) = (hand.mass, hand.damping, hand.stiffness);
    let level = REST_LEVEL * v0;
    let (mut pos, mut v, mut w) = (x[0], vp, state.command);
    let mut line: std::collections::VecDeque<f64> = state.line.iter().copied().collect();
    // The first sample at or after t_c (a sample at t_c comes after the catch).
    let mut first = state.next_sample - tc;
    if first < 0.0 {
        first += (-first / period).ceil() * period;
    }
    let first = first.max(0.0);
    let force = |v: f64, w: f64| servo.map_or(0.0, |(_, om)| mt * om * (v - w));
    let increment = |pos: f64, v: f64, w: f64| period * (force(v, w) - d * v - k * pos) / m;
    let (mut stroke, mut peak, mut last) = (pos.abs(), 0.0f64, 0.0f64);
    let whole = servo.map_or((1.0, 0.0), |(_, om)| decay_gain(om, period));
    loop {
        let quiet = increment(pos, v, w).abs() <= level && line.iter().all(|r| r.abs() <= level);
        let rest = quiet && v.abs() <= level && w.abs() <= level;
        let drift = quiet && k == 0.0 && d == 0.0 && (v - w).abs() <= level;
        if let Some((_, om)) = servo {
            peak = peak.max(mt * om * (v - w).abs());
        }
        if rest || drift {
            held_loop.end = if rest {
                HeldEnd::AtRest
            } else {
                HeldEnd::Drifting
            };
            held.stroke = (rest || w.abs() <= level).then_some(stroke.max(pos.abs()));
            held.settling_time = (v.abs() <= tol).then_some(last);
            held.peak_load = servo.map(|_| peak);
            break;
        }
        if held_loop.periods >= MAX_HELD_PERIODS {
            held_loop.end = HeldEnd::Budget;
            break;
        }
        // The period (the first one from t_c to the first sample), in closed form.
        let start = if held_loop.periods == 0 {
            0.0
        } else {
            first + (held_loop.periods - 1) as f64 * period
        };
        let h = if held_loop.periods == 0 {
            first
        } else {
            period
        };
        let (x_end, v_end) = match servo {
            Some((_, om)) => {
                let e0 = v - w;
                // e^(−ω_p·h) and (1 − e^(−ω_p·h))/ω_p: a whole period's computed once.
                let (decay, gain) = if held_loop.periods == 0 {
                    decay_gain(om, h)
                } else {
                    whole
                };
                let x_end = pos + w * h + e0 * gain;
                let v_end = w + e0 * decay;
                if v != 0.0 && v_end != 0.0 && (v > 0.0) != (v_end > 0.0) {
                    // ẋ = 0 at τ* = ln(e0/(−v_c))/ω_p, where x = x_0 + v_c·τ* + ẋ_0/ω_p.
                    let ts = (e0 / -w).ln() / om;
                    stroke = stroke.max((pos + w * ts + v / om).abs());
                }
                if v_end.abs() > tol {
                    last = start + h;
                } else if v.abs() > tol {
                    // ẋ monotone: its last crossing of ±tol, where |ẋ| falls to tol.
                    let cross = (e0 / (tol.copysign(v) - w)).ln() / om;
                    last = start + cross.clamp(0.0, h);
                }
                (x_end, v_end)
            }
            None => {
                if v.abs() > tol {
                    last = start + h;
                }
                (pos + v * h, v)
            }
        };
        stroke = stroke.max(x_end.abs());
        (pos, v) = (x_end, v_end);
        // The sample: the reading of the pair's state there, the command updated with the
        // reading n_d periods earlier.
        let r = increment(pos, v, w);
        let applied = match line.pop_front() {
            Some(old) => {
                line.push_back(r);
                old
            }
            None => r,
        };
        w += applied;
        if servo.is_none() {
            v += applied;
        }
        held_loop.periods += 1;
        if ![pos, v, w].iter().all(|q| q.is_finite() && q.abs() <= 1e12) {
            held_loop.end = HeldEnd::Diverged;
            break;
        }
    }
    held_loop.final_velocity = v;
    (vp, held, held_loop)
}

/// The held pair's rate `ω_p = m_a·ω_s/(m_a + m_t)` under servo `sv` with target mass
/// `mt` (kg), 1/s: the arm's servo carries the pair.
fn pair_rate(sv: &crate::controller::Servo, mt: f64) -> f64 {
    sv.arm_mass * sv.bandwidth / (sv.arm_mass + mt)
}

/// `(e^(−ω·h), (1 − e^(−ω·h))/ω)`: how `ẋ − v_c` decays over `h` s at rate `ω` (1/s),
/// and what the decaying part adds to `x` per unit of it.
fn decay_gain(om: f64, h: f64) -> (f64, f64) {
    ((-om * h).exp(), -(-om * h).exp_m1() / om)
}

/// The spectral radius of the realized held loop's one-period map (docs/physics.md
/// section 11), from just after a sample to just after the next: over `[x, ẋ, v_c]` and
/// the delay line (newest reading first) with a servo, over `[x, v_c]` and the line with
/// the ideal servo; the velocities scaled by `T` (a similarity: the same eigenvalues,
/// better conditioned), by the eigenvalues of the realized engine (their fallbacks where
/// the QR iteration stalls); 1 exactly for a free hand with the ideal servo. Infinite
/// (taken as unstable) only when no fallback converges either.
pub fn held_radius(hand: &Impedance, controller: &crate::controller::Controller, mt: f64) -> f64 {
    use nalgebra::DMatrix;
    let n = controller.delay as usize;
    let t = controller.period();
    let (m, d, k) = (hand.mass, hand.damping, hand.stiffness);
    // Φ, the reading's row c (the increment T·q) and where the increment goes, e.
    let (phi, c, e): (Vec<Vec<f64>>, Vec<f64>, Vec<f64>) = match controller.servo {
        Some(sv) => {
            let om = pair_rate(&sv, mt);
            let (a, g) = decay_gain(om, t);
            (
                vec![
                    vec![1.0, g, t - g],
                    vec![0.0, a, 1.0 - a],
                    vec![0.0, 0.0, 1.0],
                ],
                vec![-k * t / m, (mt * om - d) * t / m, -mt * om * t / m],
                vec![0.0, 0.0, 1.0],
            )
        }
        None => (
            vec![vec![1.0, t], vec![0.0, 1.0]],
            vec![-k * t / m, -d * t / m],
            vec![0.0, 1.0],
        ),
    };
    let p = phi.len();
    let dim = p + n;
    let cphi: Vec<f64> = (0..p)
        .map(|j| (0..p).map(|l| c[l] * phi[l][j]).sum())
        .collect();
    let mut map = DMatrix::<f64>::zeros(dim, dim);
    for r in 0..p {
        for j in 0..p {
            map[(r, j)] = phi[r][j];
            if n == 0 {
                map[(r, j)] += e[r] * cphi[j];
            }
        }
    }
    if n > 0 {
        for r in 0..p {
            map[(r, dim - 1)] += e[r];
        }
        for j in 0..p {
            map[(p, j)] = cphi[j];
        }
        for l in 1..n {
            map[(p + l, p + l - 1)] = 1.0;
        }
    }
    // Every index but x's (0) is a velocity.
    let scale = |i: usize| if i == 0 { 1.0 } else { t };
    for r in 0..dim {
        for j in 0..dim {
            map[(r, j)] *= scale(r) / scale(j);
        }
    }
    if controller.servo.is_none() && k == 0.0 && d == 0.0 {
        // A free hand with the ideal servo reads 0 (no load reaches the sensor, no spring,
        // no damper): `[x, v_c]` is a Jordan block of eigenvalue 1 exactly and the delay
        // line is nilpotent. The pair drifts; a computed defective 1 is only within √ε.
        return 1.0;
    }
    crate::engine::sampled::eigenvalues(&map).map_or(f64::INFINITY, |lambda| {
        lambda.iter().map(|l| l.norm()).fold(0.0, f64::max)
    })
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

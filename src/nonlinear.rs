//! Simulation of a scenario through a nonlinear contact law ([`crate::contact_law`]).
//!
//! The same scenario as the exact engine ([`crate::simulation`]): hand impedance, target,
//! equilibrium point velocity `u`, horizon and bound on the contacts; only the contact
//! force differs. The engine works in the equilibrium point's frame with the state
//! `y = [x_h, δ, ẋ_h, δ̇]` (penetration and its rate integrated directly, so that `δ`
//! near 0 carries no cancellation), and reports [`State`]s `[x_h, x_t, ẋ_h, ẋ_t]`.
//!
//! **Integrator.** Every phase (in contact, force clamped, apart) is integrated by the
//! embedded Runge–Kutta pair of Dormand & Prince (J. Comput. Appl. Math. 6:19, 1980),
//! order 5(4), local extrapolation, FSAL, with the 4th-order continuous extension of
//! Hairer, Nørsett & Wanner (Solving ODEs I, 2nd ed., §II.6, the `dopri5` code's
//! `contd5`) as dense output ([`Dopri5`]), to a relative tolerance
//! [`RELATIVE_TOLERANCE`] (absolute tolerances from the contact's length and speed
//! scales). The pair is written here (about a hundred lines) rather than taken from a
//! crate: the crates that provide it either lack dense output and event location, or
//! carry their own linear-algebra versions, and event location needs the interpolant.
//!
//! **Events.** Each accepted step's dense output is sampled at [`SAMPLES`] points; a
//! watched signal that leaves its side between two samples is located by Brent's method
//! on the interpolant to a few ulps of time, then nudged just onto the new side; the
//! earliest signal wins and the phase restarts there. Signals: contact start (`δ` rising
//! through 0; under the `force` rule `min(δ, F)`), contact end (`δ` falling; `min(δ, F)`
//! under the `force` rule), and for clamped laws under the `penetration` rule the raw
//! force falling through 0 (clamp, `F = 0` while `δ > 0`) and rising again (unclamp). The
//! right-hand side is smooth inside every phase, so the step-size control is not
//! defeated by kinks.
//!
//! **Result.** A [`NonlinearSimulation`] holds a [`Simulation`] built exactly as the exact
//! engine builds it (every [`ContactRecord`] field, [`Segment`]s with their start states,
//! [`StopReason`], final state, stroke), so [`Simulation::outcome`],
//! [`Simulation::classification`], the contact list and the final-state reports work
//! unchanged. What cannot be provided through [`Simulation`]: its methods that
//! re-propagate a segment with the *linear* phase matrices — [`Simulation::trace`],
//! [`Simulation::first_contact_state`] and [`crate::virtual_mass::simulated_averages`] —
//! are wrong for a nonlinear law; use [`NonlinearSimulation::trace`],
//! [`NonlinearSimulation::first_contact_state`] and
//! [`NonlinearSimulation::first_contact_averages`] instead. The scenario stored is the one
//! given: of its `contact`, only `separation` is used (stiffness and damping come from
//! the law).

use crate::contact_law::{ContactLaw, ForceLaw};
use crate::error::{Error, Result, check_range};
use crate::model::{
    Impedance, MAX_MASS, MAX_SPEED, MIN_APPROACH_SPEED, MIN_MASS, Scenario, SeparationRule,
};
use crate::numerics::{brent_min, brent_root, gauss_legendre};
use crate::restitution::{Boundary, RestitutionSource};
use crate::simulation::{
    AUTO_HORIZON_FACTOR, ContactRecord, Dynamics, MAX_HORIZON, MAX_TRACE_ROWS, Segment, Simulation,
    SimulationSettings, State, StopReason, TraceRow,
};
use crate::virtual_mass::{Averages, Undefined};
use serde::Serialize;

/// Relative tolerance of the integrator (per step, mixed with the absolute scales).
pub const RELATIVE_TOLERANCE: f64 = 1e-12;
/// Absolute tolerance of `δ`, `δ̇` and `ẋ_h` relative to their scales: far below
/// [`RELATIVE_TOLERANCE`], so that a penetration that decays slowly toward 0 (the sticky
/// regime) is followed relative to its own size and its end is not advanced by error,
/// and the hand velocity rising from rest (the denominator of the virtual-mass averages)
/// is accurate relative to itself.
pub const PENETRATION_ATOL: f64 = 1e-18;
/// Samples of each step's dense output checked for events and extremes.
pub const SAMPLES: usize = 8;
/// Gauss–Legendre nodes per integrator step in [`NonlinearSimulation::first_contact_averages`].
pub const AVERAGE_NODES: usize = 8;
/// Largest number of steps of one phase before the run is refused.
pub const MAX_STEPS_PER_PHASE: usize = 5_000_000;

// ---------------------------------------------------------------------------------------
// Dormand–Prince 5(4)

const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// One accepted step's dense output: the continuous extension on `[t0, t0 + h]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dense<const N: usize> {
    /// Step start.
    pub t0: f64,
    /// Step size.
    pub h: f64,
    /// The 5th-order solution at `t0 + h`.
    pub y1: [f64; N],
    rcont: [[f64; N]; 5],
}

impl<const N: usize> Dense<N> {
    /// Step end `t0 + h`.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// The solution at the step start.
    pub fn y0(&self) -> [f64; N] {
        self.rcont[0]
    }

    /// The interpolated solution at `t` (4th order; exact at both ends).
    pub fn eval(&self, t: f64) -> [f64; N] {
        if t == self.t1() {
            return self.y1;
        }
        let s = (t - self.t0) / self.h;
        let s1 = 1.0 - s;
        let r = &self.rcont;
        std::array::from_fn(|i| {
            r[0][i] + s * (r[1][i] + s1 * (r[2][i] + s * (r[3][i] + s1 * r[4][i])))
        })
    }
}

/// A proposed (accepted by the error test, not yet committed) step.
#[derive(Clone, Copy, Debug)]
pub struct Proposal<const N: usize> {
    /// Its dense output.
    pub dense: Dense<N>,
    k7: [f64; N],
    next_h: f64,
}

/// The Dormand–Prince 5(4) integrator of an autonomous system `ẏ = f(y)`, with step-size
/// control `h ← h·clamp(0.9·err^(−1/5), 0.2, 5)` on the RMS error norm
/// `sqrt(mean((err_i/(atol_i + rtol·max|y_i|))²))`.
pub struct Dopri5<const N: usize, F: Fn(&[f64; N]) -> [f64; N]> {
    f: F,
    /// Current time.
    pub t: f64,
    /// Current state.
    pub y: [f64; N],
    k1: [f64; N],
    /// Next step size tried.
    pub h: f64,
    rtol: f64,
    atol: [f64; N],
    /// Largest step.
    pub hmax: f64,
    /// Right-hand side evaluations so far.
    pub evaluations: usize,
}

fn axpy<const N: usize>(y: &[f64; N], terms: &[(f64, &[f64; N])]) -> [f64; N] {
    std::array::from_fn(|i| y[i] + terms.iter().map(|(c, k)| c * k[i]).sum::<f64>())
}

impl<const N: usize, F: Fn(&[f64; N]) -> [f64; N]> Dopri5<N, F> {
    /// An integrator at time `t` with state `y`, first step `h`, tolerances and step cap.
    pub fn new(f: F, t: f64, y: [f64; N], h: f64, rtol: f64, atol: [f64; N], hmax: f64) -> Self {
        let k1 = f(&y);
        Dopri5 {
            f,
            t,
            y,
            k1,
            h: h.min(hmax),
            rtol,
            atol,
            hmax,
            evaluations: 1,
        }
    }

    /// The right-hand side at a state.
    pub fn rhs(&self, y: &[f64; N]) -> [f64; N] {
        (self.f)(y)
    }

    /// The largest step not beyond `h_limit` that passes the error test, without moving.
    pub fn propose(&mut self, h_limit: f64) -> Result<Proposal<N>> {
        let f = &self.f;
        let y = &self.y;
        let k1 = &self.k1;
        let mut rejected = false;
        for _ in 0..200 {
            let limited = self.h >= h_limit;
            let h = self.h.min(h_limit);
            let k2 = f(&axpy(y, &[(h * A21, k1)]));
            let k3 = f(&axpy(y, &[(h * A31, k1), (h * A32, &k2)]));
            let k4 = f(&axpy(y, &[(h * A41, k1), (h * A42, &k2), (h * A43, &k3)]));
            let k5 = f(&axpy(
                y,
                &[
                    (h * A51, k1),
                    (h * A52, &k2),
                    (h * A53, &k3),
                    (h * A54, &k4),
                ],
            ));
            let k6 = f(&axpy(
                y,
                &[
                    (h * A61, k1),
                    (h * A62, &k2),
                    (h * A63, &k3),
                    (h * A64, &k4),
                    (h * A65, &k5),
                ],
            ));
            let y1 = axpy(
                y,
                &[
                    (h * A71, k1),
                    (h * A73, &k3),
                    (h * A74, &k4),
                    (h * A75, &k5),
                    (h * A76, &k6),
                ],
            );
            let k7 = f(&y1);
            self.evaluations += 6;
            let mut sum = 0.0;
            for i in 0..N {
                let err = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let sc = self.atol[i] + self.rtol * y[i].abs().max(y1[i].abs());
                sum += (err / sc) * (err / sc);
            }
            let err = (sum / N as f64).sqrt();
            let finite = err.is_finite() && y1.iter().all(|v| v.is_finite());
            if finite && err <= 1.0 {
                let fac = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                let fac = if rejected { fac.min(1.0) } else { fac };
                let mut next_h = (h * fac).min(self.hmax);
                if limited {
                    // A step cut short by the limit says nothing against the size tried.
                    next_h = next_h.max(self.h.min(self.hmax));
                }
                let ydiff: [f64; N] = std::array::from_fn(|i| y1[i] - y[i]);
                let bspl: [f64; N] = std::array::from_fn(|i| h * k1[i] - ydiff[i]);
                let rcont = [
                    *y,
                    ydiff,
                    bspl,
                    std::array::from_fn(|i| ydiff[i] - h * k7[i] - bspl[i]),
                    std::array::from_fn(|i| {
                        h * (D1 * k1[i]
                            + D3 * k3[i]
                            + D4 * k4[i]
                            + D5 * k5[i]
                            + D6 * k6[i]
                            + D7 * k7[i])
                    }),
                ];
                return Ok(Proposal {
                    dense: Dense {
                        t0: self.t,
                        h,
                        y1,
                        rcont,
                    },
                    k7,
                    next_h,
                });
            }
            rejected = true;
            let fac = if finite {
                (0.9 * err.powf(-0.2)).clamp(0.2, 1.0)
            } else {
                0.2
            };
            self.h = h * fac;
            if self.h <= 1e-15 * self.t.abs().max(1e-300) || self.h < 1e-300 {
                break;
            }
        }
        Err(Error::Numerical {
            what: "nonlinear contact integration",
            message: format!(
                "the step size fell to {:e} s at t = {:e} s without meeting the tolerance",
                self.h, self.t
            ),
        })
    }

    /// Moves to the end of a proposed step.
    pub fn accept(&mut self, p: &Proposal<N>) {
        self.t = p.dense.t1();
        self.y = p.dense.y1;
        self.k1 = p.k7;
        self.h = p.next_h;
    }
}

// ---------------------------------------------------------------------------------------
// Phase scanning

/// A scalar signal of the state watched for leaving its side.
struct Watched<'a, const N: usize> {
    g: &'a dyn Fn(&[f64; N]) -> f64,
    /// `true`: from `≤ 0` to `> 0`; `false`: from `> 0` to `≤ 0`.
    rising: bool,
}

impl<const N: usize> Watched<'_, N> {
    fn inside(&self, v: f64) -> bool {
        if self.rising { v <= 0.0 } else { v > 0.0 }
    }
}

enum ScanEnd<const N: usize> {
    /// Signal `which` left its side at phase time `tau`, state `y` (just on the new side).
    Event { tau: f64, y: [f64; N], which: usize },
    /// The window ended.
    Window { y: [f64; N] },
    /// The step observer asked to stop at `tau`.
    Stopped { tau: f64, y: [f64; N] },
}

struct ScanSetup<const N: usize> {
    y0: [f64; N],
    window: f64,
    h0: f64,
    hmax: f64,
    atol: [f64; N],
}

/// Integrates from `y0` (phase time 0) for at most `window`, returning at the first
/// signal that leaves its side. `observe(dense, t_end)` sees every step (truncated at an
/// event) and may stop the phase by returning `true`.
fn scan<const N: usize>(
    rhs: impl Fn(&[f64; N]) -> [f64; N],
    setup: &ScanSetup<N>,
    signals: &[Watched<'_, N>],
    observe: &mut dyn FnMut(&Dense<N>, f64) -> bool,
) -> Result<ScanEnd<N>> {
    let mut st = Dopri5::new(
        rhs,
        0.0,
        setup.y0,
        setup.h0,
        RELATIVE_TOLERANCE,
        setup.atol,
        setup.hmax,
    );
    let mut vals: Vec<f64> = signals.iter().map(|s| (s.g)(&setup.y0)).collect();
    let mut armed: Vec<bool> = signals
        .iter()
        .zip(&vals)
        .map(|(s, &v)| s.inside(v))
        .collect();
    let mut steps = 0usize;
    while st.t < setup.window {
        let p = st.propose(setup.window - st.t)?;
        let d = &p.dense;
        let mut t_prev = d.t0;
        let mut event: Option<(f64, usize)> = None;
        for i in 1..=SAMPLES {
            let t_i = if i == SAMPLES {
                d.t1()
            } else {
                d.t0 + d.h * (i as f64 / SAMPLES as f64)
            };
            let y_i = d.eval(t_i);
            let now: Vec<f64> = signals.iter().map(|s| (s.g)(&y_i)).collect();
            for (k, s) in signals.iter().enumerate() {
                if armed[k] && !s.inside(now[k]) {
                    let tau = locate(d, s, t_prev, t_i, vals[k], now[k]);
                    if event.is_none_or(|(te, _)| tau < te) {
                        event = Some((tau, k));
                    }
                }
            }
            if event.is_some() {
                break;
            }
            for (k, s) in signals.iter().enumerate() {
                armed[k] |= s.inside(now[k]);
            }
            vals = now;
            t_prev = t_i;
        }
        if let Some((tau, which)) = event {
            observe(d, tau);
            return Ok(ScanEnd::Event {
                tau,
                y: d.eval(tau),
                which,
            });
        }
        st.accept(&p);
        if observe(d, d.t1()) {
            return Ok(ScanEnd::Stopped { tau: st.t, y: st.y });
        }
        steps += 1;
        if steps > MAX_STEPS_PER_PHASE {
            return Err(Error::Numerical {
                what: "nonlinear contact integration",
                message: format!(
                    "one phase needs more than {MAX_STEPS_PER_PHASE} steps (the contact is too \
                     stiff or too long for the horizon); shorten --horizon"
                ),
            });
        }
    }
    Ok(ScanEnd::Window { y: st.y })
}

/// The first time in `(a, b]` at which `s` is on its new side, given `ga` inside and `gb`
/// outside: Brent's method on the interpolant, then doubling nudges onto the new side.
fn locate<const N: usize>(
    d: &Dense<N>,
    s: &Watched<'_, N>,
    a: f64,
    b: f64,
    ga: f64,
    gb: f64,
) -> f64 {
    let g = |t: f64| (s.g)(&d.eval(t));
    let xtol = 4.0 * f64::EPSILON * b.abs();
    let mut t = brent_root(g, a, b, ga, gb, xtol).unwrap_or(b);
    let mut nudge = xtol.max(f64::EPSILON * t.abs()).max(f64::MIN_POSITIVE);
    for _ in 0..80 {
        if t >= b || !s.inside(g(t)) {
            break;
        }
        t = (t + nudge).min(b);
        nudge *= 2.0;
    }
    t.min(b)
}

/// The maximum of `f` over the sampled interval from samples at `ts` (values `fs`),
/// refined by Brent's minimiser on the sample intervals beside the largest sample (a
/// maximum at an end sample may lie just inside, between it and its neighbour).
fn refine_max(f: impl Fn(f64) -> f64, ts: &[f64], fs: &[f64]) -> f64 {
    let (i, &m) = fs
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .expect("samples");
    let (lo, hi) = (ts[i.saturating_sub(1)], ts[(i + 1).min(ts.len() - 1)]);
    if hi <= lo {
        return m;
    }
    let (_, fm) = brent_min(|t| -f(t), lo, hi, 1e-12 * (hi - lo));
    m.max(-fm)
}

// ---------------------------------------------------------------------------------------
// The scenario

/// What acts between the bodies in a phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Apart: no force.
    Free,
    /// In contact, the law's force acting.
    Active,
    /// In contact (`δ > 0`, `penetration` rule) with the clamped force at 0.
    Clamped,
}

impl Mode {
    /// Whether the bodies are in contact.
    pub fn in_contact(&self) -> bool {
        !matches!(self, Mode::Free)
    }
}

/// The scenario's dynamics under a resolved law.
#[derive(Clone, Copy, Debug)]
struct Plant {
    law: ForceLaw,
    rule: SeparationRule,
    mi: f64,
    di: f64,
    ki: f64,
    mt: f64,
}

type Y = [f64; 4];

fn to_state(y: &Y) -> State {
    State::new(y[0], y[0] + y[1], y[2], y[2] + y[3])
}

impl Plant {
    fn rhs(&self, mode: Mode, y: &Y) -> Y {
        let f = match mode {
            Mode::Active => self.law.raw(y[1], y[3]),
            _ => 0.0,
        };
        let ah = (f - self.di * y[2] - self.ki * y[0]) / self.mi;
        let at = -f / self.mt;
        [y[2], y[3], ah, at - ah]
    }

    fn force(&self, mode: Mode, y: &Y) -> f64 {
        match mode {
            Mode::Active => self.law.raw(y[1], y[3]),
            _ => 0.0,
        }
    }

    fn energy(&self, y: &Y, in_contact: bool) -> f64 {
        let vt = y[2] + y[3];
        let mut e =
            0.5 * self.mi * y[2] * y[2] + 0.5 * self.mt * vt * vt + 0.5 * self.ki * y[0] * y[0];
        if in_contact {
            e += self.law.potential(y[1]);
        }
        e
    }

    /// Whether the `force` rule gates the contact on `min(δ, F)` (a damped law).
    fn force_gated(&self) -> bool {
        self.rule == SeparationRule::Force && self.law.is_damped()
    }

    /// Whether the `penetration` rule needs clamp events (a damped, non-adhesive law).
    fn clamps(&self) -> bool {
        self.rule == SeparationRule::Penetration && !self.law.adhesive && self.law.is_damped()
    }

    fn gate(&self, y: &Y) -> f64 {
        if self.force_gated() {
            y[1].min(self.law.raw(y[1], y[3]))
        } else {
            y[1]
        }
    }
}

/// Length, time and speed scales of a scenario's contacts.
#[derive(Clone, Copy, Debug)]
struct Scales {
    length: f64,
    time: f64,
    speed: f64,
}

/// Scales of a free collision of reduced mass `m` at speed `v` through `law`: the
/// undamped peak penetration `δ* = ((n+1)·m·v²/(2k))^(1/(n+1))`, the time `δ*/v`, shortened
/// by a dominant damping term to `m·v/(d·δ*^p·v^q)`.
fn scales(law: &ForceLaw, m: f64, v: f64) -> Scales {
    let n = law.exponent;
    let dmax = ((n + 1.0) * m * v * v / (2.0 * law.stiffness)).powf(1.0 / (n + 1.0));
    let mut time = 3.0 * dmax / v;
    if law.is_damped() {
        let fd = law.damping * dmax.powf(law.penetration_exponent) * v.powf(law.rate_exponent);
        time = time.min(m * v / fd);
    }
    Scales {
        length: dmax.min(v * time),
        time,
        speed: v,
    }
}

/// Real-axis stability bound `h·|λ| ≤ 3.3` of the Dormand–Prince pair: an explicit step
/// cannot be longer than 3.3 time constants of the fastest mode, however dead that mode.
const STABILITY_BOUND: f64 = 3.3;

/// The fewest steps the first contact of `scenario` through the over-damped `law`
/// (resolved at the approach speed) takes this engine, and about the largest damping
/// `d` that would keep them within [`MAX_STEPS_PER_PHASE`]; `None` for a contact that is
/// not over-damped.
///
/// At the contact's scales ([`scales`]: the penetration `δ` the approach reaches, the
/// rate `v0`) the law's damping and stiffness are, linearised, `c = ∂F/∂δ̇ =
/// q·d·δ^p·v0^(q−1)` and `κ = ∂F/∂δ = n·k·δ^(n−1) + p·d·δ^(p−1)·v0^q`, with reduced mass
/// `m̃`. Over-damped (`c² > 4·m̃·κ`) the contact has a fast mode at `−c/m̃`, which bounds
/// every explicit step by [`STABILITY_BOUND`]`·m̃/c` however dead the mode is, while the
/// contact can end no sooner than the shortest time scale on which something can bring
/// `δ` back to 0: the creep through the contact's spring, `ln 2·c/κ`, or the hand's
/// impedance turning the hand back, alone (`m_i/d_i`, `(π/2)·sqrt(m_i/k_i)`) or carrying
/// the target (`(m_i+m_t)/d_i`, `(π/2)·sqrt((m_i+m_t)/k_i)`). Their quotient is a lower
/// bound on the steps, fixed by the law and the scenario before any is taken.
pub(crate) fn overdamped_steps(law: &ForceLaw, scenario: &Scenario) -> Option<(f64, f64)> {
    if !law.is_damped() {
        return None;
    }
    let (m, v) = (scenario.reduced_mass(), scenario.target.approach_speed);
    let sc = scales(law, m, v);
    let (d, p, q, k, n) = (
        law.damping,
        law.penetration_exponent,
        law.rate_exponent,
        law.stiffness,
        law.exponent,
    );
    let x = sc.length;
    let c = q * d * x.powf(p) * v.powf(q - 1.0);
    let mut kappa = n * k * x.powf(n - 1.0);
    if p > 0.0 {
        kappa += p * d * x.powf(p - 1.0) * v.powf(q);
    }
    if !(c.is_finite() && kappa.is_finite() && kappa > 0.0) || c * c <= 4.0 * m * kappa {
        return None;
    }
    let creep = std::f64::consts::LN_2 * c / kappa;
    let h = &scenario.hand;
    let half_pi = std::f64::consts::FRAC_PI_2;
    let mut hand = f64::INFINITY;
    for mass in [h.mass, h.mass + scenario.target.mass] {
        if h.damping > 0.0 {
            hand = hand.min(mass / h.damping);
        }
        if h.stiffness > 0.0 {
            hand = hand.min(half_pi * (mass / h.stiffness).sqrt());
        }
    }
    let per_second = c / (STABILITY_BOUND * m);
    let steps = creep.min(hand) * per_second;
    let budget = MAX_STEPS_PER_PHASE as f64 / steps;
    // The steps grow as d (c/m̃, the hand's scale fixed) while the hand's scale is the
    // shorter, as d² (c/m̃ times the creep) once the creep is.
    let largest = if creep > hand && creep * budget >= hand {
        d * budget
    } else {
        d * (MAX_STEPS_PER_PHASE as f64 / (creep * per_second)).sqrt()
    };
    Some((steps, largest))
}

/// Refuses at once, naming the law's field, a first contact so over-damped that this
/// engine would run out of its [`MAX_STEPS_PER_PHASE`] steps on it
/// ([`overdamped_steps`]): what it cannot do is refused before the minutes it would take
/// to find out. `resolved` is the law resolved at the approach speed. (The free
/// collisions of the boundary need no such test: they stop after 10⁴ time scales of the
/// fast mode, [`free_collision`].)
pub(crate) fn check_reach(
    law: &ContactLaw,
    resolved: &ForceLaw,
    scenario: &Scenario,
) -> Result<()> {
    let Some((steps, largest)) = overdamped_steps(resolved, scenario) else {
        return Ok(());
    };
    if steps <= MAX_STEPS_PER_PHASE as f64 {
        return Ok(());
    }
    let name = law.name();
    let why = format!(
        "so over-damped a contact needs at least {steps:.1e} Runge–Kutta steps (its fast mode \
         against the quickest way it can end), more than the {MAX_STEPS_PER_PHASE} a phase may take"
    );
    Err(match *law {
        ContactLaw::HuntCrossley {
            reference_speed: Some(vr),
            ..
        }
        | ContactLaw::LankaraniNikravesh {
            reference_speed: Some(vr),
            ..
        } => Error::invalid(
            format!("contact.law.{name}.reference_speed"),
            crate::error::number(vr),
            format!("a larger reference speed: {why}"),
        ),
        ContactLaw::HuntCrossley { restitution, .. }
        | ContactLaw::LankaraniNikravesh { restitution, .. } => Error::invalid(
            format!("contact.law.{name}.restitution"),
            crate::error::number(restitution),
            format!("a larger restitution: {why}"),
        ),
        _ => Error::invalid(
            format!("contact.law.{name}.damping"),
            crate::error::number(resolved.damping),
            format!(
                "at most about {largest:.2e} {} for this scenario: {why}",
                law.damping_unit().unwrap_or_else(|| "N·s^q/m^(p+q)".into())
            ),
        ),
    })
}

/// A free collision of two bodies through a contact law.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FreeCollision {
    /// Restitution `e = −δ̇(t_e)/v` (0 when the contact does not end: stuck).
    pub restitution: f64,
    /// Contact duration `t_e`, s (`None` when it does not end).
    pub duration: Option<f64>,
    /// Largest force, N.
    pub peak_force: f64,
    /// Largest penetration, m.
    pub max_penetration: f64,
}

/// The free collision of reduced mass `m` (kg) at impact speed `v` (m/s) through a
/// resolved law, ended under `rule`: `m·δ̈ = −F(δ, δ̇)`, `δ(0) = 0`, `δ̇(0) = v`.
///
/// For a clamped law both rules give the same result. A contact that has not ended
/// after 10⁴ of its time scales (overdamped, the bodies stick) has `e = 0`.
pub fn free_collision(
    law: &ForceLaw,
    rule: SeparationRule,
    reduced_mass: f64,
    speed: f64,
) -> Result<FreeCollision> {
    // The reduced mass of two bodies of at least MIN_MASS each is at least MIN_MASS/2
    // (a hand of 1e-6 kg on a target of 1e8 kg gives 0.99999999999e-6 kg).
    check_range(
        "reduced_mass",
        reduced_mass,
        MIN_MASS / 2.0,
        false,
        MAX_MASS,
        "kg",
    )?;
    check_range(
        "impact_speed",
        speed,
        MIN_APPROACH_SPEED,
        false,
        MAX_SPEED,
        "m/s",
    )?;
    let sc = scales(law, reduced_mass, speed);
    let m = reduced_mass;
    let rhs = |y: &[f64; 2]| [y[1], -law.raw(y[0], y[1]) / m];
    let pen = |y: &[f64; 2]| y[0];
    let raw = |y: &[f64; 2]| law.raw(y[0], y[1]);
    let gated = |y: &[f64; 2]| y[0].min(law.raw(y[0], y[1]));
    let end: Watched<'_, 2> = if rule == SeparationRule::Force && law.is_damped() {
        Watched {
            g: &gated,
            rising: false,
        }
    } else {
        Watched {
            g: &pen,
            rising: false,
        }
    };
    // A clamped law separates where its raw force vanishes (the bodies then fly apart
    // uniformly, whatever the rule).
    let mut signals = vec![end];
    if !law.adhesive && law.is_damped() {
        signals.push(Watched {
            g: &raw,
            rising: false,
        });
    }
    let setup = ScanSetup {
        y0: [0.0, speed],
        window: 1e4 * sc.time,
        h0: 1e-3 * sc.time,
        hmax: sc.time / 16.0,
        atol: [
            RELATIVE_TOLERANCE * sc.length,
            RELATIVE_TOLERANCE * sc.speed,
        ],
    };
    let mut peak_force = 0.0f64;
    let mut max_pen = 0.0f64;
    let mut observe = |d: &Dense<2>, t_end: f64| {
        let ts: Vec<f64> = (0..=SAMPLES)
            .map(|i| d.t0 + (t_end - d.t0) * (i as f64 / SAMPLES as f64))
            .collect();
        let ys: Vec<[f64; 2]> = ts.iter().map(|&t| d.eval(t)).collect();
        let fs: Vec<f64> = ys.iter().map(|y| law.raw(y[0], y[1]).max(0.0)).collect();
        let ps: Vec<f64> = ys.iter().map(|y| y[0]).collect();
        if fs.iter().any(|&f| f >= peak_force) {
            peak_force = peak_force.max(refine_max(
                |t| law.raw(d.eval(t)[0], d.eval(t)[1]),
                &ts,
                &fs,
            ));
        }
        if ps.iter().any(|&p| p >= max_pen) {
            max_pen = max_pen.max(refine_max(|t| d.eval(t)[0], &ts, &ps));
        }
        false
    };
    match scan(rhs, &setup, &signals, &mut observe)? {
        ScanEnd::Event { tau, y, .. } => Ok(FreeCollision {
            restitution: (-y[1] / speed).max(0.0),
            duration: Some(tau),
            peak_force,
            max_penetration: max_pen,
        }),
        ScanEnd::Window { .. } | ScanEnd::Stopped { .. } => Ok(FreeCollision {
            restitution: 0.0,
            duration: None,
            peak_force,
            max_penetration: max_pen,
        }),
    }
}

/// Restitution `e` of the free two-body collision of reduced mass `m̃` (kg) at impact
/// speed `v_impact` (m/s) through `law`, by simulation ([`free_collision`]), under the
/// `penetration` rule (the paper's; for a clamped law the `force` rule gives the same).
/// A `HuntCrossley`/`LankaraniNikravesh` law without a reference speed is resolved at
/// `v_impact` (so its `e` is then independent of the speed).
pub fn restitution_at_speed(law: &ContactLaw, reduced_mass: f64, v_impact: f64) -> Result<f64> {
    restitution_at_speed_under(law, SeparationRule::Penetration, reduced_mass, v_impact)
}

/// [`restitution_at_speed`] under a given end-of-contact rule (which matters for the
/// adhesive `Linear` law only).
pub fn restitution_at_speed_under(
    law: &ContactLaw,
    rule: SeparationRule,
    reduced_mass: f64,
    v_impact: f64,
) -> Result<f64> {
    let resolved = law.resolve(v_impact)?;
    Ok(free_collision(&resolved, rule, reduced_mass, v_impact)?.restitution)
}

/// The linear stiffness `k_eq = m̃·(π/T)²` (N/m) whose undamped contact lasts as long as
/// the free collision through `law` at `(m̃, v)` does (`T` its duration): a stand-in for
/// `k_c` in the paper's half-sine prediction (Eqs. 18–27) and time scales.
pub fn equivalent_stiffness(law: &ContactLaw, reduced_mass: f64, speed: f64) -> Result<f64> {
    let resolved = law.resolve(speed)?;
    let c = free_collision(&resolved, SeparationRule::Penetration, reduced_mass, speed)?;
    let t = c.duration.ok_or_else(|| Error::Numerical {
        what: "equivalent stiffness",
        message: "the free collision through the contact law does not end (overdamped)".into(),
    })?;
    Ok(reduced_mass * (std::f64::consts::PI / t).powi(2))
}

/// The matching boundary of docs/physics.md section 4 for a nonlinear law at approach speed
/// `v0`: `e` solves `e = e_law(m̃ = m_t/(1 + e), v0)` (Brent on `[0, 1]`, each evaluation a
/// simulated free collision), `m_v* = m_t/e`. For the `Linear` law this is the closed form
/// of [`crate::restitution::matching_boundary`]. A measured `e` is not handled here: use
/// it directly. The returned [`Boundary`]'s `source` is the rule's (the enum has no
/// "simulated" variant yet); its `restitution` depends on `v0` for a nonlinear law.
pub fn matching_boundary(
    law: &ContactLaw,
    rule: SeparationRule,
    target_mass: f64,
    approach_speed: f64,
) -> Result<Boundary> {
    check_range("target_mass", target_mass, MIN_MASS, false, MAX_MASS, "kg")?;
    if let Some(c) = law.as_linear_contact(rule) {
        c.validate()?;
        return Ok(crate::restitution::matching_boundary(&c, target_mass));
    }
    let resolved = law.resolve(approach_speed)?;
    let rule_e = |e: f64| {
        free_collision(&resolved, rule, target_mass / (1.0 + e), approach_speed)
            .map(|c| c.restitution)
    };
    let e1 = rule_e(1.0)?;
    let e0 = rule_e(0.0)?;
    let e = if e0 == 0.0 {
        0.0
    } else {
        let mut failure = None;
        let g = |e: f64| match rule_e(e) {
            Ok(r) => e - r,
            Err(err) => {
                failure.get_or_insert(err);
                f64::NAN
            }
        };
        let root = brent_root(g, 0.0, 1.0, -e0, 1.0 - e1, 1e-14);
        if let Some(err) = failure {
            return Err(err);
        }
        root.unwrap_or(e1)
    };
    Ok(Boundary {
        restitution: e,
        source: match rule {
            SeparationRule::Penetration => RestitutionSource::Penetration,
            SeparationRule::Force => RestitutionSource::Force,
        },
        reduced_mass: target_mass / (1.0 + e),
        virtual_mass_limit: (e > 0.0).then(|| target_mass / e),
    })
}

/// One step of the first contact's dense output, kept for its averages.
#[derive(Clone, Copy, Debug)]
struct Kept {
    dense: Dense<4>,
    /// Absolute time of the phase start (the dense output's times are phase times).
    offset: f64,
    /// Absolute end of the valid part of the step.
    t_end: f64,
}

/// The result of [`simulate`]: a [`Simulation`] plus what its linear-only methods lack.
#[derive(Clone, Debug)]
pub struct NonlinearSimulation {
    /// The run, field for field as the exact engine reports it (see the module doc for
    /// the methods that must not be used on it).
    pub simulation: Simulation,
    /// The law as given.
    pub law: ContactLaw,
    /// The law resolved (Eq. 2 coefficients).
    pub force_law: ForceLaw,
    /// Steps of the first contact (phase time from its start).
    first: Vec<Kept>,
    settings: SimulationSettings,
}

/// Simulates every contact of a scenario through `law`, as [`crate::simulate`] does for
/// the linear model: until the target moves away for good, the run comes to rest, the
/// horizon ends or the contact bound is reached. The scenario's `contact.separation` is
/// the end-of-contact rule; its stiffness and damping are not used.
/// `HuntCrossley`/`LankaraniNikravesh` laws without a reference speed take the
/// scenario's `v0`. The automatic horizon uses the law's own contact time scale.
pub fn simulate(
    scenario: &Scenario,
    law: &ContactLaw,
    settings: &SimulationSettings,
) -> Result<NonlinearSimulation> {
    run(scenario, law, settings, false, None)
}

/// Simulates only the first contact (cheaper than [`simulate`]).
pub fn first_contact(
    scenario: &Scenario,
    law: &ContactLaw,
    settings: &SimulationSettings,
) -> Result<ContactRecord> {
    Ok(run(scenario, law, settings, true, None)?
        .simulation
        .contacts[0])
}

/// What [`run`] shows an observer.
enum Piece<'a> {
    /// A phase starts at absolute time `t` with state `y`.
    Start { t: f64, y: &'a Y, mode: Mode },
    /// A step of the phase that started at absolute `t_phase`, truncated at `t_end`.
    Step {
        t_phase: f64,
        dense: &'a Dense<4>,
        t_end: f64,
        mode: Mode,
    },
    /// The phase ends at absolute time `t` with state `y`.
    End { t: f64, y: &'a Y, mode: Mode },
}

#[derive(Default)]
struct Watch {
    peak_force: f64,
    max_penetration: f64,
    stroke: f64,
    hand_pushed: bool,
    sticky: bool,
}

fn auto_horizon(s: &Scenario, law: &ForceLaw) -> f64 {
    if law.is_linear() && law.adhesive {
        let mut lin = *s;
        lin.contact.stiffness = law.stiffness;
        lin.contact.damping = law.damping;
        return Dynamics::new(&lin).auto_horizon();
    }
    let (m, d, k) = (s.hand.mass, s.hand.damping, s.hand.stiffness);
    let mut scale = scales(law, s.reduced_mass(), s.target.approach_speed).time;
    if k > 0.0 {
        scale = scale.max(2.0 * std::f64::consts::PI * (m / k).sqrt());
        if d > 0.0 {
            scale = scale.max(d / k);
        }
    }
    if d > 0.0 {
        scale = scale.max(m / d);
    }
    (AUTO_HORIZON_FACTOR * scale).min(MAX_HORIZON)
}

fn run(
    scenario: &Scenario,
    law: &ContactLaw,
    settings: &SimulationSettings,
    first_only: bool,
    mut observer: Option<&mut dyn FnMut(Piece<'_>)>,
) -> Result<NonlinearSimulation> {
    scenario.hand.validate()?;
    scenario.target.validate()?;
    check_range(
        "equilibrium_velocity",
        scenario.equilibrium_velocity,
        -MAX_SPEED,
        false,
        MAX_SPEED,
        "m/s",
    )?;
    settings.validate()?;
    let v0 = scenario.target.approach_speed;
    let force_law = law.resolve(v0)?;
    check_reach(law, &force_law, scenario)?;
    let plant = Plant {
        law: force_law,
        rule: scenario.contact.separation,
        mi: scenario.hand.mass,
        di: scenario.hand.damping,
        ki: scenario.hand.stiffness,
        mt: scenario.target.mass,
    };
    let u = scenario.equilibrium_velocity;
    let horizon = settings
        .horizon
        .unwrap_or_else(|| auto_horizon(scenario, &force_law));
    let sc = scales(&force_law, scenario.reduced_mass(), v0);
    let hand_period = {
        let (m, d, k) = (plant.mi, plant.di, plant.ki);
        let wd2 = k / m - (d / (2.0 * m)).powi(2);
        if wd2 > 0.0 {
            2.0 * std::f64::consts::PI / wd2.sqrt()
        } else {
            f64::INFINITY
        }
    };
    let atol = [
        RELATIVE_TOLERANCE * sc.length,
        PENETRATION_ATOL * sc.length,
        PENETRATION_ATOL * sc.speed,
        PENETRATION_ATOL * sc.speed,
    ];
    let mut y: Y = [0.0, 0.0, 0.0, v0];
    let e0 = plant.energy(&y, true);
    let mut t = 0.0;
    let mut mode = Mode::Active;
    let mut contacts: Vec<ContactRecord> = Vec::new();
    let mut segments: Vec<Segment> = Vec::new();
    let mut first: Vec<Kept> = Vec::new();
    let mut stroke = 0.0f64;
    // The open contact: its start time and state, and its watch.
    let mut open: Option<(f64, Y)> = Some((0.0, y));
    let mut watch = Watch::default();
    let stop_reason;

    let pen = |y: &Y| y[1];
    let gate = |y: &Y| plant.gate(y);
    let raw = |y: &Y| plant.law.raw(y[1], y[3]);

    loop {
        let window = horizon - t;
        let search = if mode == Mode::Free {
            window.min(crate::simulation::reach_time(
                &Impedance::new(plant.mi, plant.di, plant.ki),
                &to_state(&y),
            ))
        } else {
            window
        };
        // Signals of this phase and what each leads to.
        let signals: Vec<Watched<'_, 4>> = match mode {
            Mode::Free => vec![Watched {
                g: &gate,
                rising: true,
            }],
            Mode::Active => {
                let mut v = vec![Watched {
                    g: &gate,
                    rising: false,
                }];
                if plant.clamps() {
                    v.push(Watched {
                        g: &raw,
                        rising: false,
                    });
                }
                v
            }
            Mode::Clamped => vec![
                Watched {
                    g: &pen,
                    rising: false,
                },
                Watched {
                    g: &raw,
                    rising: true,
                },
            ],
        };
        // The error control alone keeps steps to a small fraction of every oscillation;
        // apart, a quarter of the hand's period caps them as well.
        let hmax = if mode == Mode::Free {
            hand_period / 4.0
        } else {
            f64::INFINITY
        };
        let setup = ScanSetup {
            y0: y,
            window: search,
            h0: (1e-3 * sc.time).min(hmax),
            hmax,
            atol,
        };
        if let Some(obs) = observer.as_mut() {
            obs(Piece::Start { t, y: &y, mode });
        }
        let in_contact = mode.in_contact();
        let t_phase = t;
        let keep_first = contacts.is_empty() && in_contact;
        let mut observe = |d: &Dense<4>, t_end: f64| {
            let ts: Vec<f64> = (0..=SAMPLES)
                .map(|i| d.t0 + (t_end - d.t0) * (i as f64 / SAMPLES as f64))
                .collect();
            let ys: Vec<Y> = ts.iter().map(|&t| d.eval(t)).collect();
            let strokes: Vec<f64> = ys.iter().map(|y| y[0].abs()).collect();
            if strokes.iter().any(|&s| s >= watch.stroke) {
                watch.stroke = watch
                    .stroke
                    .max(refine_max(|t| d.eval(t)[0].abs(), &ts, &strokes));
            }
            if in_contact {
                let fs: Vec<f64> = ys.iter().map(|y| plant.force(mode, y)).collect();
                if fs.iter().any(|&f| f >= watch.peak_force) {
                    watch.peak_force = watch.peak_force.max(refine_max(
                        |t| plant.force(mode, &d.eval(t)),
                        &ts,
                        &fs,
                    ));
                }
                let ps: Vec<f64> = ys.iter().map(|y| y[1]).collect();
                if ps.iter().any(|&p| p >= watch.max_penetration) {
                    watch.max_penetration =
                        watch
                            .max_penetration
                            .max(refine_max(|t| d.eval(t)[1], &ts, &ps));
                }
                for y in &ys[1..] {
                    if y[2] > 0.0 {
                        watch.hand_pushed = true;
                    } else if y[2] < 0.0 && watch.hand_pushed {
                        watch.sticky = true;
                    }
                }
            }
            if keep_first {
                first.push(Kept {
                    dense: *d,
                    offset: t_phase,
                    t_end: t_phase + t_end,
                });
            }
            if let Some(obs) = observer.as_mut() {
                obs(Piece::Step {
                    t_phase,
                    dense: d,
                    t_end,
                    mode,
                });
            }
            if in_contact && t_end == d.t1() && plant.energy(&d.y1, true) <= 1e-24 * e0 {
                return true;
            }
            false
        };
        let end = scan(|y: &Y| plant.rhs(mode, y), &setup, &signals, &mut observe)?;
        let (tau, ye, which) = match end {
            ScanEnd::Event { tau, y, which } => (tau, y, Some(which)),
            ScanEnd::Window { y } => (search, y, None),
            ScanEnd::Stopped { tau, y } => (tau, y, None),
        };
        if let Some(obs) = observer.as_mut() {
            obs(Piece::End {
                t: t + tau,
                y: &ye,
                mode,
            });
        }
        // The next mode.
        let next = match (mode, which) {
            (_, None) => None,
            (Mode::Free, Some(_)) => Some(if plant.clamps() && raw(&ye) <= 0.0 {
                Mode::Clamped
            } else {
                Mode::Active
            }),
            (Mode::Active, Some(0)) => Some(Mode::Free),
            (Mode::Active, Some(_)) => Some(if ye[1] <= 0.0 {
                Mode::Free
            } else {
                Mode::Clamped
            }),
            (Mode::Clamped, Some(0)) => Some(Mode::Free),
            (Mode::Clamped, Some(_)) => Some(if ye[1] <= 0.0 {
                Mode::Free
            } else {
                Mode::Active
            }),
        };
        stroke = stroke.max(watch.stroke).max(y[0].abs());
        if mode == Mode::Free {
            segments.push(Segment {
                start: t,
                end: t + tau,
                state: to_state(&y),
                in_contact: false,
            });
        }
        let closes = in_contact && next.is_none_or(|m| m == Mode::Free);
        if closes {
            let (t0, y0) = open.take().expect("an open contact");
            let ended = next.is_some();
            let rel0 = y0[2] + y0[3];
            let vt_end = ye[2] + ye[3];
            let start_force = plant.law.force(y0[1], y0[3]);
            segments.push(Segment {
                start: t0,
                end: t + tau,
                state: to_state(&y0),
                in_contact: true,
            });
            contacts.push(ContactRecord {
                start: t0,
                end: ended.then_some(t + tau),
                duration: ended.then_some(t + tau - t0),
                e_r: ended.then(|| -vt_end / rel0),
                target_velocity_before: rel0 + u,
                target_velocity_after: ended.then_some(vt_end + u),
                hand_velocity_before: y0[2] + u,
                hand_velocity_after: ended.then_some(ye[2] + u),
                peak_force: watch.peak_force.max(start_force),
                max_penetration: watch.max_penetration.max(y0[1]),
                sticky: watch.sticky,
                relative: crate::simulation::RelativeVelocities {
                    hand_before: y0[2],
                    target_before: rel0,
                    target_after: ended.then_some(vt_end),
                    hand_after: ended.then_some(ye[2]),
                },
            });
            watch = Watch {
                stroke: watch.stroke,
                ..Watch::default()
            };
        }
        t += tau;
        y = ye;
        let Some(next) = next else {
            stop_reason = match end {
                ScanEnd::Stopped { .. } => StopReason::AtRest,
                _ if mode == Mode::Free && search < window => StopReason::Separated,
                _ => StopReason::Horizon,
            };
            break;
        };
        if first_only && !contacts.is_empty() {
            stop_reason = StopReason::Horizon;
            break;
        }
        if mode == Mode::Free {
            if contacts.len() >= settings.max_contacts {
                stop_reason = StopReason::MaxContacts;
                break;
            }
            open = Some((t, y));
        }
        mode = next;
    }
    let final_state = to_state(&y);
    let stroke = match stop_reason {
        StopReason::Separated => crate::simulation::free_hand_sup(
            &Impedance::new(plant.mi, plant.di, plant.ki),
            &final_state,
        )
        .map(|s| s.max(stroke)),
        _ => Some(stroke),
    };
    Ok(NonlinearSimulation {
        simulation: Simulation {
            scenario: *scenario,
            horizon,
            max_contacts: settings.max_contacts,
            contacts,
            segments,
            stop_reason,
            final_time: t,
            final_state,
            stroke,
        },
        law: *law,
        force_law,
        first,
        settings: *settings,
    })
}

impl NonlinearSimulation {
    /// The first contact, which every run has.
    pub fn first_contact(&self) -> &ContactRecord {
        self.simulation.first_contact()
    }

    /// The state (equilibrium point's frame) at time `t` (s, from the run's start) of the
    /// first contact, from its dense output; `None` outside it.
    pub fn first_contact_state(&self, t: f64) -> Option<State> {
        let c = self.first_contact();
        let end = c.end.unwrap_or(self.simulation.final_time);
        if !(c.start..=end).contains(&t) {
            return None;
        }
        let i = self
            .first
            .partition_point(|k| k.t_end < t)
            .min(self.first.len().checked_sub(1)?);
        let k = &self.first[i];
        Some(to_state(&k.dense.eval(t - k.offset)))
    }

    /// The impulse- (Eq. 14) and energy-based (Eq. 17) virtual masses over the first
    /// contact, from its simulated motion (what
    /// [`crate::virtual_mass::simulated_averages`] gives for the linear law).
    ///
    /// The first contact starts with the hand at rest at its equilibrium point, so the
    /// hand's equation `F = m_i·ẍ_h + d_i·ẋ_h + k_i·x_h` integrates to
    /// `∫F dt = m_i·ẋ_h + d_i·x_h + k_i·∫x_h dt` and
    /// `2∫ẋ_h·F dt = m_i·ẋ_h² + 2d_i·∫ẋ_h² dt + k_i·x_h²`: the integrands of Eqs. (14) and
    /// (17) are `m_i + (d_i·x_h + k_i·∫x_h)/ẋ_h` and `m_i + (2d_i·∫ẋ_h² + k_i·x_h²)/ẋ_h²`,
    /// which stay accurate where `ẋ_h` rises from 0 as a power `t^(n+1)` that no
    /// polynomial follows relative to its size (a nonlinear force is `∝ t^n` there). They
    /// are summed over the integrator's own steps: Gauss–Legendre with [`AVERAGE_NODES`]
    /// nodes on each step for the outer integral and on `[step start, node]` for the inner
    /// ones. A hand velocity that is not positive at a node makes both averages
    /// [`Undefined::HandReverses`].
    pub fn first_contact_averages(&self) -> Averages {
        let c = self.first_contact();
        let undefined = |u| Averages {
            impulse: Err(u),
            energy: Err(u),
        };
        let Some(duration) = c.duration else {
            return undefined(Undefined::ContactNotEnded);
        };
        if c.sticky || self.first.is_empty() {
            return undefined(Undefined::HandReverses);
        }
        let hand = &self.simulation.scenario.hand;
        let (mi, di, ki) = (hand.mass, hand.damping, hand.stiffness);
        let (x, w) = gauss_legendre(AVERAGE_NODES);
        let hand_at = |k: &Kept, t: f64| {
            let y = k.dense.eval(t - k.offset);
            (y[0], y[2])
        };
        // ∫_a^b of (x_h, ẋ_h²) on one step.
        let inner = |k: &Kept, a: f64, b: f64| {
            let h = 0.5 * (b - a);
            x.iter().zip(&w).fold((0.0, 0.0), |(p, q), (xi, wi)| {
                let (xh, vh) = hand_at(k, a + h * (1.0 + xi));
                (p + h * wi * xh, q + h * wi * vh * vh)
            })
        };
        let (mut int_x, mut int_v2) = (0.0, 0.0);
        let (mut out_imp, mut out_energy) = (0.0, 0.0);
        let mut a = 0.0;
        for k in &self.first {
            let b = k.t_end.min(duration);
            if b <= a {
                continue;
            }
            let h = 0.5 * (b - a);
            for (xi, wi) in x.iter().zip(&w) {
                let t = a + h * (1.0 + xi);
                let (xh, vh) = hand_at(k, t);
                if !(vh > 0.0 && vh.is_finite()) {
                    return undefined(Undefined::HandReverses);
                }
                let (dx, dv2) = inner(k, a, t);
                out_imp += h * wi * (mi + (di * xh + ki * (int_x + dx)) / vh);
                out_energy +=
                    h * wi * (mi + (2.0 * di * (int_v2 + dv2) + ki * xh * xh) / (vh * vh));
            }
            let (dx, dv2) = inner(k, a, b);
            int_x += dx;
            int_v2 += dv2;
            a = b;
        }
        let (m_imp, m_en) = (out_imp / duration, out_energy / duration);
        if m_imp.is_finite() && m_en.is_finite() {
            Averages {
                impulse: Ok(m_imp),
                energy: Ok(m_en),
            }
        } else {
            undefined(Undefined::NotConverged)
        }
    }

    /// The automatic step of [`NonlinearSimulation::trace`], which it always accepts
    /// ([`crate::simulation::auto_trace_step`]).
    pub fn auto_trace_step(&self) -> f64 {
        crate::simulation::auto_trace_step(
            self.first_contact().duration,
            self.simulation.final_time,
        )
    }

    /// A trace sampled every `step` seconds with the event times added (a contact end
    /// appears twice: in contact, then apart), as [`Simulation::trace`] gives for the
    /// linear law. Re-runs the (deterministic) integration.
    pub fn trace(&self, step: f64) -> Result<Vec<TraceRow>> {
        check_range("trace_step", step, 0.0, true, MAX_HORIZON, "s")?;
        let sim = &self.simulation;
        let rows = sim.final_time / step + 2.0 * sim.segments.len() as f64;
        if rows > MAX_TRACE_ROWS as f64 {
            return Err(Error::invalid(
                "trace_step",
                step,
                format!(
                    "at least {} s: the run lasts {} s and a trace is limited to {MAX_TRACE_ROWS} rows",
                    crate::error::number(
                        sim.final_time
                            / (MAX_TRACE_ROWS as f64 - 2.0 * sim.segments.len() as f64).max(1.0)
                    ),
                    crate::error::number(sim.final_time)
                ),
            ));
        }
        let u = sim.scenario.equilibrium_velocity;
        let law = self.force_law;
        let row = |t: f64, y: &Y, mode: Mode| TraceRow {
            t,
            x_h: y[0] + u * t,
            x_t: y[0] + y[1] + u * t,
            v_h: y[2] + u,
            v_t: y[2] + y[3] + u,
            force: match mode {
                Mode::Active => law.raw(y[1], y[3]),
                _ => 0.0,
            },
            in_contact: mode.in_contact(),
        };
        let mut out = Vec::new();
        let mut next_k: u64 = 0;
        let mut obs = |p: Piece<'_>| match p {
            Piece::Start { t, y, mode } => {
                out.push(row(t, y, mode));
                next_k = (t / step).floor() as u64 + 1;
                while (next_k as f64) * step <= t {
                    next_k += 1;
                }
            }
            Piece::Step {
                t_phase,
                dense,
                t_end,
                mode,
            } => loop {
                let tk = next_k as f64 * step;
                if tk >= t_phase + t_end {
                    break;
                }
                out.push(row(tk, &dense.eval(tk - t_phase), mode));
                next_k += 1;
            },
            Piece::End { t, y, mode } => out.push(row(t, y, mode)),
        };
        let settings = self
            .settings
            .horizon(Some(sim.horizon))
            .max_contacts(sim.max_contacts);
        run(&sim.scenario, &self.law, &settings, false, Some(&mut obs))?;
        Ok(out)
    }
}

impl From<NonlinearSimulation> for Simulation {
    fn from(n: NonlinearSimulation) -> Self {
        n.simulation
    }
}

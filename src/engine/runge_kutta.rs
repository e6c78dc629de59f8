//! The Runge–Kutta engine: a scenario through a non-linear contact law
//! ([`crate::contact_law`]).
//!
//! The same scenario as the exact engine ([`super::exact`]): hand impedance, target,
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
//! **Result.** The engine implements [`Engine`]: the run driver
//! ([`crate::simulation`]) builds the run's contact records, segments, stop reason and
//! stroke as for the exact engine (a contact's duration read on the run clock,
//! [`Engine::DURATION_FROM_CLOCK`]; its largest penetration including its start state),
//! and the [`crate::Simulation`] keeps the first
//! contact's steps, from which its first-contact state and averages are evaluated
//! (`first_contact_averages`); a trace re-runs the (deterministic) integration through
//! an observer (`TraceObserver`). Of the scenario's `contact`, the engine uses only
//! `separation` (stiffness and damping come from the law; the boundary takes a measured
//! `restitution`, [`crate::boundary_of`]).
//!
//! **Free collisions.** The boundary through a law ([`matching_boundary`]) needs the
//! restitution `e(v)` of the law's free collision at each impact speed
//! ([`free_collision`], [`restitution_at_speed`]), integrated by the same pair.

use super::exact::Dynamics;
use super::{
    AUTO_HORIZON_FACTOR, Engine, MAX_HORIZON, Mode, PhaseEnd, TraceRow, Watch, Y, to_state,
};
use crate::contact_law::{ContactLaw, ForceLaw};
use crate::error::{Error, Result, check_range};
use crate::model::{
    Impedance, MAX_MASS, MAX_SPEED, MIN_APPROACH_SPEED, MIN_MASS, Scenario, SeparationRule, State,
};
use crate::numerics::{brent_min, brent_root, gauss_legendre};
use crate::restitution::{Boundary, RestitutionSource};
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
/// Gauss–Legendre nodes per integrator step in [`crate::Simulation::first_contact_averages`].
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

/// The linear stiffness (N/m) that stands in for a non-linear law in the half-sine
/// prediction of Eqs. 18–27 and the linear fields of reports
/// ([`crate::simulation::linear_stand_in`]): [`equivalent_stiffness`] of the free collision of reduced
/// mass `reduced_mass` (kg) at `speed` (m/s), i.e. the undamped linear contact that lasts
/// as long; when that collision does not end (overdamped), the same of the law's spring
/// term alone (`k·δ^n`, which always ends). Refused, naming `contact.law`, when it falls
/// outside the linear stiffness range.
pub fn equivalent_contact_stiffness(
    law: &ContactLaw,
    reduced_mass: f64,
    speed: f64,
) -> Result<f64> {
    let k = match equivalent_stiffness(law, reduced_mass, speed) {
        Ok(k) => k,
        Err(Error::Numerical { .. }) => {
            let (stiffness, exponent) = law.spring();
            equivalent_stiffness(
                &ContactLaw::Hertz {
                    stiffness,
                    exponent,
                },
                reduced_mass,
                speed,
            )?
        }
        Err(e) => return Err(e),
    };
    if !(k.is_finite()
        && (crate::limits::MIN_CONTACT_STIFFNESS..=crate::limits::MAX_COEFFICIENT).contains(&k))
    {
        return Err(Error::invalid(
            "contact.law",
            law.name(),
            format!(
                "a law whose equivalent linear stiffness lies in {} N/m (it is {} N/m at \
                 m = {} kg, v0 = {} m/s)",
                crate::error::interval(
                    crate::limits::MIN_CONTACT_STIFFNESS,
                    false,
                    crate::limits::MAX_COEFFICIENT
                ),
                crate::error::number(k),
                crate::error::number(reduced_mass),
                crate::error::number(speed)
            ),
        ));
    }
    Ok(k)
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
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Kept {
    dense: Dense<4>,
    /// Absolute time of the phase start (the dense output's times are phase times).
    offset: f64,
    /// Absolute end of the valid part of the step.
    t_end: f64,
}

/// What the engine shows an observer ([`LawEngine::with_observer`]).
pub(crate) enum Piece<'a> {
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

/// The Runge–Kutta engine (module doc): a scenario through a contact law.
pub struct LawEngine<'o> {
    plant: Plant,
    force_law: ForceLaw,
    horizon: f64,
    sc: Scales,
    hand_period: f64,
    atol: [f64; 4],
    /// The run's energy at the start (the scale of "at rest").
    e0: f64,
    /// Steps of the first contact (phase time from its start).
    first: Vec<Kept>,
    observer: Option<&'o mut dyn FnMut(Piece<'_>)>,
}

impl<'o> LawEngine<'o> {
    /// Checks what this engine uses of a scenario: the hand, the target and `u` (the
    /// contact's stiffness and damping are the law's).
    pub fn check_scenario(scenario: &Scenario) -> Result<()> {
        scenario.hand.validate()?;
        scenario.target.validate()?;
        check_range(
            "equilibrium_velocity",
            scenario.equilibrium_velocity,
            -MAX_SPEED,
            false,
            MAX_SPEED,
            "m/s",
        )
    }

    /// The engine of a (checked) scenario through `law`, with the run's horizon (`None`:
    /// the automatic one, from the law's own contact time scale). Refuses a law that
    /// does not resolve at the scenario's `v0`, or a contact too over-damped to follow
    /// (`check_reach`).
    pub fn new(scenario: &Scenario, law: &ContactLaw, horizon: Option<f64>) -> Result<Self> {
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
        let horizon = horizon.unwrap_or_else(|| auto_horizon(scenario, &force_law));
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
        let e0 = plant.energy(&[0.0, 0.0, 0.0, v0], true);
        Ok(LawEngine {
            plant,
            force_law,
            horizon,
            sc,
            hand_period,
            atol,
            e0,
            first: Vec::new(),
            observer: None,
        })
    }

    /// The same engine showing every phase start, step and end to `observer`.
    pub(crate) fn with_observer(mut self, observer: &'o mut dyn FnMut(Piece<'_>)) -> Self {
        self.observer = Some(observer);
        self
    }

    /// The law resolved at the scenario's `v0`.
    pub fn force_law(&self) -> ForceLaw {
        self.force_law
    }

    /// The first contact's integrator steps, for the run's detail.
    pub(crate) fn into_first_contact_steps(self) -> Vec<Kept> {
        self.first
    }
}

impl Engine for LawEngine<'_> {
    const DURATION_FROM_CLOCK: bool = true;

    fn hand(&self) -> Impedance {
        Impedance::new(self.plant.mi, self.plant.di, self.plant.ki)
    }

    fn horizon(&self) -> f64 {
        self.horizon
    }

    fn phase(
        &mut self,
        mode: Mode,
        t: f64,
        y: &Y,
        window: f64,
        first_contact: bool,
        gap: Option<f64>,
        watch: &mut Watch,
    ) -> Result<PhaseEnd> {
        let LawEngine {
            plant,
            sc,
            hand_period,
            atol,
            e0,
            first,
            observer,
            ..
        } = self;
        let (plant, sc, e0) = (&*plant, &*sc, *e0);
        let y = *y;
        let pen = |y: &Y| y[1];
        let gate = |y: &Y| plant.gate(y);
        let raw = |y: &Y| plant.law.raw(y[1], y[3]);
        // Apart with a capture depth D: −(δ + D) rises through 0 where the gap reaches D.
        let depth = gap.unwrap_or(0.0);
        let beyond = |y: &Y| -(y[1] + depth);
        // Signals of this phase and what each leads to.
        let signals: Vec<Watched<'_, 4>> = match mode {
            Mode::Free if gap.is_some() => vec![
                Watched {
                    g: &gate,
                    rising: true,
                },
                Watched {
                    g: &beyond,
                    rising: true,
                },
            ],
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
            *hand_period / 4.0
        } else {
            f64::INFINITY
        };
        let setup = ScanSetup {
            y0: y,
            window,
            h0: (1e-3 * sc.time).min(hmax),
            hmax,
            atol: *atol,
        };
        if let Some(obs) = observer.as_mut() {
            obs(Piece::Start { t, y: &y, mode });
        }
        let in_contact = mode.in_contact();
        let t_phase = t;
        let keep_first = first_contact && in_contact;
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
            ScanEnd::Window { y } => (window, y, None),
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
        if mode == Mode::Free && which == Some(1) {
            return Ok(PhaseEnd::Gap { tau, y: ye });
        }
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
        Ok(match (end, next) {
            (_, Some(next)) => PhaseEnd::Event { tau, y: ye, next },
            (ScanEnd::Stopped { .. }, None) => PhaseEnd::AtRest { tau, y: ye },
            _ => PhaseEnd::Window { y: ye },
        })
    }

    fn contact_extremes(&self, y0: &Y, watch: &Watch) -> (f64, f64) {
        (
            watch.peak_force.max(self.plant.law.force(y0[1], y0[3])),
            watch.max_penetration.max(y0[1]),
        )
    }
}

/// The state (equilibrium point's frame) at run time `t` from the first contact's steps
/// (`t` within the contact).
pub(crate) fn state_in(first: &[Kept], t: f64) -> Option<State> {
    let i = first
        .partition_point(|k| k.t_end < t)
        .min(first.len().checked_sub(1)?);
    let k = &first[i];
    Some(to_state(&k.dense.eval(t - k.offset)))
}

/// The impulse- (Eq. 14) and energy-based (Eq. 17) virtual masses over the first contact
/// (`duration` s, ended and not sticky), from its simulated motion (what
/// [`crate::engine::exact`] gives in closed form for the linear law).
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
pub(crate) fn first_contact_averages(first: &[Kept], hand: &Impedance, duration: f64) -> Averages {
    if first.is_empty() {
        return Averages::undefined(Undefined::HandReverses);
    }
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
    for k in first {
        let b = k.t_end.min(duration);
        if b <= a {
            continue;
        }
        let h = 0.5 * (b - a);
        for (xi, wi) in x.iter().zip(&w) {
            let t = a + h * (1.0 + xi);
            let (xh, vh) = hand_at(k, t);
            if !(vh > 0.0 && vh.is_finite()) {
                return Averages::undefined(Undefined::HandReverses);
            }
            let (dx, dv2) = inner(k, a, t);
            out_imp += h * wi * (mi + (di * xh + ki * (int_x + dx)) / vh);
            out_energy += h * wi * (mi + (2.0 * di * (int_v2 + dv2) + ki * xh * xh) / (vh * vh));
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
        Averages::undefined(Undefined::NotConverged)
    }
}

/// Collects a trace from the pieces the engine shows ([`LawEngine::with_observer`]):
/// every `step` seconds and at each phase's start and end, in the approach frame.
pub(crate) struct TraceObserver<'a> {
    step: f64,
    u: f64,
    law: ForceLaw,
    next_k: u64,
    out: &'a mut Vec<TraceRow>,
}

impl<'a> TraceObserver<'a> {
    /// A collector into `out`, of a run with equilibrium velocity `u` through `law`.
    pub(crate) fn new(step: f64, u: f64, law: ForceLaw, out: &'a mut Vec<TraceRow>) -> Self {
        TraceObserver {
            step,
            u,
            law,
            next_k: 0,
            out,
        }
    }

    fn row(&self, t: f64, y: &Y, mode: Mode) -> TraceRow {
        let force = match mode {
            Mode::Active => self.law.raw(y[1], y[3]),
            _ => 0.0,
        };
        TraceRow::at(t, &to_state(y), self.u, force, mode.in_contact())
    }

    /// Takes one piece.
    pub(crate) fn see(&mut self, p: Piece<'_>) {
        let step = self.step;
        match p {
            Piece::Start { t, y, mode } => {
                let r = self.row(t, y, mode);
                self.out.push(r);
                self.next_k = (t / step).floor() as u64 + 1;
                while (self.next_k as f64) * step <= t {
                    self.next_k += 1;
                }
            }
            Piece::Step {
                t_phase,
                dense,
                t_end,
                mode,
            } => loop {
                let tk = self.next_k as f64 * step;
                if tk >= t_phase + t_end {
                    break;
                }
                let r = self.row(tk, &dense.eval(tk - t_phase), mode);
                self.out.push(r);
                self.next_k += 1;
            },
            Piece::End { t, y, mode } => {
                let r = self.row(t, y, mode);
                self.out.push(r);
            }
        }
    }
}

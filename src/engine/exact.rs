//! Exact simulation of the linear contact model (docs/physics.md sections 1 and 2).
//!
//! Each phase (in contact, apart) is linear and time-invariant, `Ẋ = A·X`, so its state
//! is known exactly at any time ([`crate::phase`]: the residues of its Laplace-domain
//! solution, or `exp(A·t)`, solved for the penetration `δ` itself); no step size affects
//! the solution. The engine works in the frame of the equilibrium point
//! (`x' = x − u·t`), in which the equations are those of `u = 0` (the force depends only
//! on relative motion), and reports positions and velocities in the approach frame.
//!
//! Events (contact start and end, stationary points) are located by sampling the exact
//! solution on a grid fine enough for the phase's fastest oscillation, with a derivative
//! test for dips between samples, and then by safeguarded Halley steps on the exact
//! solution (the signals' derivatives come from the phase matrix), started from the root
//! of the cubic Hermite interpolant of the bracketing samples, to about 1e-15 relative in
//! time. A long contact whose modes all decay (a locked pair swinging for minutes) is not
//! sampled swing by swing once the envelopes of its modes show that nothing can change
//! for a while (`Dynamics::quiet_stretch`): the scan jumps there on the closed form. So
//! does a last flight once bounds on the free hand prove that the rest of its window
//! holds no contact (`Dynamics::apart_for_good`, docs/physics.md section 2).

use super::{
    AUTO_HORIZON_FACTOR, Engine, MAX_HORIZON, Mode, PhaseEnd, Segment, TraceRow, Watch, Y,
};
use crate::error::Result;
use crate::model::{Scenario, SeparationRule, State};
use crate::numerics::{
    Oscillator, brent_root, cubic_hermite_root, error_after_step_within, halley_root,
};
use crate::phase::{ContactRoots, PhaseSolution, RelativeState, phase_matrices};
use crate::virtual_mass::PanelNodes;
use nalgebra::{Complex, Matrix4};

/// Largest number of sampling steps of one run (all phases) before it is refused: a few
/// seconds of work, so no valid input runs for minutes.
const MAX_STEPS_PER_RUN: usize = 5_000_000;

/// The contact and free-flight dynamics of a scenario, `Ẋ = A·X` in each phase.
#[derive(Clone, Copy, Debug)]
pub struct Dynamics {
    /// The scenario.
    pub scenario: Scenario,
    /// `A` in contact (docs/physics.md section 1, the corrected Eq. 7).
    pub contact: Matrix4<f64>,
    /// `A` apart: the hand relaxes under its impedance, the target flies free.
    pub free: Matrix4<f64>,
    /// The last two rows of the phase matrix in relative coordinates
    /// ([`crate::phase::relative_matrix`]), apart and in contact: `ẍ_h` and `δ̈` of a
    /// [`RelativeState`].
    rows: [[[f64; 4]; 2]; 2],
    /// The capture depth `D` (m) of [`Signal::Band`], while a phase apart watches it.
    band: f64,
    /// Whether a contact phase may jump over a settled stretch
    /// ([`Dynamics::settled_stretch`]); the tests compare with every step sampled.
    settle: bool,
    /// Whether a contact phase watches the stationary points of `δ` and `F` (its largest
    /// penetration and peak force) besides the hand's ([`Dynamics::watched`]): not in a
    /// run that only counts its later contacts ([`ExactEngine::counting_later_contacts`]).
    extremes: bool,
    /// Whether a phase apart watches the hand's stroke (`|x_h|`, the run's record, and
    /// the floor its jumps keep below): not in a run that only counts its contacts.
    stroke: bool,
}

impl Dynamics {
    /// The two phase matrices of a scenario.
    #[inline(always)]
    pub fn new(scenario: &Scenario) -> Self {
        let (di, ki) = (scenario.hand.damping, scenario.hand.stiffness);
        let (kc, dc) = (scenario.contact.stiffness, scenario.contact.damping);
        // Products by the inverse masses: two divisions, not twelve.
        let (inv_mi, inv_mt) = (1.0 / scenario.hand.mass, 1.0 / scenario.target.mass);
        let [contact, free] = phase_matrices(scenario, inv_mi, inv_mt);
        // `ẍ_h = (k_c·δ + d_c·δ̇ − k_i·x_h − d_i·ẋ_h)/m_i` and
        // `δ̈ = (k_i·x_h + d_i·ẋ_h)/m_i − (k_c·δ + d_c·δ̇)/m̃` (`relative_matrix`).
        let inv_red = inv_mi + inv_mt;
        let hand_row = [-ki * inv_mi, 0.0, -di * inv_mi, 0.0];
        let rel_row = [ki * inv_mi, 0.0, di * inv_mi, 0.0];
        let rows = [
            [hand_row, rel_row],
            [
                [hand_row[0], kc * inv_mi, hand_row[2], dc * inv_mi],
                [rel_row[0], -kc * inv_red, rel_row[2], -dc * inv_red],
            ],
        ];
        Dynamics {
            scenario: *scenario,
            contact,
            free,
            rows,
            band: 0.0,
            settle: true,
            extremes: true,
            stroke: true,
        }
    }

    /// The phase matrix.
    pub fn matrix(&self, in_contact: bool) -> &Matrix4<f64> {
        if in_contact {
            &self.contact
        } else {
            &self.free
        }
    }

    /// The exact state `exp(A·t)·x` after time `t` in a phase.
    pub fn propagate(&self, in_contact: bool, x: &State, t: f64) -> State {
        (self.matrix(in_contact) * t).exp() * x
    }

    /// Contact force `F = k_c·δ + d_c·δ̇` (Eq. 3) of a state in contact, N.
    pub fn contact_force(&self, x: &State) -> f64 {
        let c = &self.scenario.contact;
        c.stiffness * penetration(x) + c.damping * penetration_rate(x)
    }

    /// Sum of kinetic energy and the energy stored in `k_i` and (in contact) `k_c`, J.
    pub fn energy(&self, x: &State, in_contact: bool) -> f64 {
        let s = &self.scenario;
        let kinetic = 0.5 * s.hand.mass * x[2] * x[2] + 0.5 * s.target.mass * x[3] * x[3];
        let hand = 0.5 * s.hand.stiffness * x[0] * x[0];
        let d = penetration(x);
        let contact = if in_contact {
            0.5 * s.contact.stiffness * d * d
        } else {
            0.0
        };
        kinetic + hand + contact
    }

    /// The automatic horizon: [`AUTO_HORIZON_FACTOR`] times the slowest time scale.
    pub fn auto_horizon(&self) -> f64 {
        let s = &self.scenario;
        let (m, d, k) = (s.hand.mass, s.hand.damping, s.hand.stiffness);
        let mut scale = std::f64::consts::PI * (s.reduced_mass() / s.contact.stiffness).sqrt();
        if k > 0.0 {
            scale = scale.max(2.0 * std::f64::consts::PI * (m / k).sqrt());
            if d > 0.0 {
                scale = scale.max(d / k);
            }
        }
        if d > 0.0 {
            // The hand carrying the target: a damper moving both masses.
            scale = scale.max((m + s.target.mass) / d);
        }
        let (kc, dc) = (s.contact.stiffness, s.contact.damping);
        if dc > 0.0 {
            // A heavily damped contact creeps with time constant d_c/k_c.
            scale = scale.max(dc / kc).max(s.reduced_mass() / dc);
        }
        (AUTO_HORIZON_FACTOR * scale).min(MAX_HORIZON)
    }
}

/// The sampling steps' cap, `h_max = π/(3·ω)`, a sixth of the period of the fastest
/// oscillation `ω` (unbounded without one). It is the longest step at which an event's
/// cubic Hermite start stays well within the reach of the expansion that polishes it, so
/// that each event costs one exact state: the start is within about
/// `(ω·h)⁴/384 = (π/3)⁴/384 ≈ 3e-3` of a step of the root, the reach is
/// `sqrt(TAYLOR_REACH)/ρ ≤ 0.0074/ω ≈ 7e-3` of a step ([`TAYLOR_REACH`]). An eighth of
/// the period left a tenfold margin, and took 6 samples for the first contact of
/// Fig. 5 where a sixth takes 4; at a quarter the start's bound, `(π/2)⁴/384 ≈ 1.6e-2`,
/// exceeds the reach, `≈ 4.7e-3` of a step.
fn step_cap(omega: f64) -> f64 {
    if omega > 0.0 {
        std::f64::consts::PI / (3.0 * omega)
    } else {
        f64::INFINITY
    }
}

/// Sampling step scales of a phase: `(h0, h_max)`, the first step and the cap, from its
/// eigenvalues: `h0 = 0.02/ρ` (ρ the spectral radius) and `h_max` = [`step_cap`] of its
/// fastest oscillation.
fn step_scales(eig: &[nalgebra::Complex<f64>; 4]) -> (f64, f64) {
    let rho = eig.iter().map(|l| l.norm_sqr()).fold(0.0, f64::max).sqrt();
    let omega = eig.iter().map(|l| l.im.abs()).fold(0.0, f64::max);
    let h0 = if rho > 0.0 { 0.02 / rho } else { f64::INFINITY };
    let hmax = step_cap(omega);
    (h0.min(hmax), hmax)
}

/// Penetration `δ = x_t − x_h`, m.
pub fn penetration(x: &State) -> f64 {
    x[1] - x[0]
}

/// Penetration rate `δ̇ = ẋ_t − ẋ_h`, m/s.
pub fn penetration_rate(x: &State) -> f64 {
    x[3] - x[2]
}

/// A scalar function of the state watched for sign changes, with its time derivative.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Signal {
    /// `δ`.
    Penetration,
    /// `min(δ, k_c·δ + d_c·δ̇)`: positive exactly where the no-adhesion force acts.
    ForceGate,
    /// `ẋ_h` (stationary points of the stroke, hand reversal).
    HandVelocity,
    /// `δ̇` (stationary points of δ).
    PenetrationRate,
    /// `Ḟ` (stationary points of the contact force).
    ForceRate,
    /// `max(δ, −D − δ)` apart, `D` the capture depth ([`Dynamics::band`]): positive
    /// exactly where the bodies touch or the gap `−δ` exceeds `D` (docs/physics.md
    /// section 10), so that a phase apart ends at the first of a contact start and the
    /// capture window's end.
    Band,
}

impl Dynamics {
    /// Contact force `F = k_c·δ + d_c·δ̇` (Eq. 3) of a relative state, N.
    fn force_of(&self, y: &RelativeState) -> f64 {
        self.force_of_array(&[y[0], y[1], y[2], y[3]])
    }

    /// [`Dynamics::energy`] of a relative state, J.
    fn energy_of(&self, y: &RelativeState, in_contact: bool) -> f64 {
        let s = &self.scenario;
        let vt = y[2] + y[3];
        let kinetic = 0.5 * s.hand.mass * y[2] * y[2] + 0.5 * s.target.mass * vt * vt;
        let hand = 0.5 * s.hand.stiffness * y[0] * y[0];
        let contact = if in_contact {
            0.5 * s.contact.stiffness * y[1] * y[1]
        } else {
            0.0
        };
        kinetic + hand + contact
    }

    /// A signal and its first `N − 1` time derivatives at relative state `x` in a phase.
    /// Every signal is linear in the state (the force gate on whichever side of its
    /// minimum `x` is), so its derivatives are those of `Y`, `Y^{(k)} = A'ᵏ·Y`: products
    /// by the two non-trivial rows of `A'`, no division.
    fn jet<const N: usize>(&self, sig: Signal, in_contact: bool, x: &RelativeState) -> [f64; N] {
        // `Y` and its first `N` derivatives (one more than asked for: `Ḟ` is one order up);
        // all `N` orders whatever the signal: a loop of constant length unrolls.
        let mut ys = [[0.0; 4]; 5];
        self.derivatives(in_contact, x, &mut ys[..=N.min(4)]);
        let branch = self.branch(sig, &ys[0]);
        std::array::from_fn(|k| self.signal_of(sig, branch, &ys[k..], k))
    }

    /// `Y, Ẏ, Ÿ, …` at relative state `x` into `ys` (as many orders as it holds): each
    /// order from the last by the two non-trivial rows of `A'`.
    fn derivatives(&self, in_contact: bool, x: &RelativeState, ys: &mut [[f64; 4]]) {
        let [r0, r1] = &self.rows[usize::from(in_contact)];
        ys[0] = [x[0], x[1], x[2], x[3]];
        for k in 1..ys.len() {
            let y = ys[k - 1];
            ys[k] = [
                y[2],
                y[3],
                r0[0] * y[0] + r0[1] * y[1] + r0[2] * y[2] + r0[3] * y[3],
                r1[0] * y[0] + r1[1] * y[1] + r1[2] * y[2] + r1[3] * y[3],
            ];
        }
    }

    /// Which side of its minimum or maximum a piecewise signal reads at state `y`: the
    /// force gate the force (not `δ`), the band the gap (not `δ`). False for the other
    /// signals.
    fn branch(&self, sig: Signal, y: &[f64; 4]) -> bool {
        match sig {
            Signal::ForceGate => y[1] > self.force_of_array(y),
            Signal::Band => y[1] < -0.5 * self.band,
            _ => false,
        }
    }

    /// `F = k_c·δ + d_c·δ̇` of a relative state (or of one of its derivatives).
    fn force_of_array(&self, y: &[f64; 4]) -> f64 {
        let c = &self.scenario.contact;
        c.stiffness * y[1] + c.damping * y[3]
    }

    /// A signal from `Y` and its derivatives (`ys[0] = Y`, `ys[1] = Ẏ`, …): affine in
    /// them, so `ys[k..]` gives its `k`-th derivative (`order = k`, which drops the band's
    /// constant from every derivative). `ForceRate` reads `ys[1]`; the force gate and the
    /// band their side, `branch`.
    fn signal_of(&self, sig: Signal, branch: bool, ys: &[[f64; 4]], order: usize) -> f64 {
        match sig {
            Signal::Band if branch => -ys[0][1] - if order == 0 { self.band } else { 0.0 },
            Signal::Band => ys[0][1],
            Signal::Penetration => ys[0][1],
            Signal::HandVelocity => ys[0][2],
            Signal::PenetrationRate => ys[0][3],
            Signal::ForceRate => self.force_of_array(&ys[1]),
            Signal::ForceGate if branch => self.force_of_array(&ys[0]),
            Signal::ForceGate => ys[0][1],
        }
    }

    /// The value of a signal alone (cheaper than [`Dynamics::jet`]).
    fn signal_value(&self, sig: Signal, in_contact: bool, x: &RelativeState) -> f64 {
        if sig == Signal::ForceRate {
            // The one signal that reads `Ẏ`.
            return self.jet::<1>(sig, in_contact, x)[0];
        }
        let y = [x[0], x[1], x[2], x[3]];
        self.signal_of(sig, self.branch(sig, &y), &[y], 0)
    }

    /// The signal that ends a contact (falls to ≤ 0) or starts one (rises above 0); see
    /// [`on_new_side`].
    fn gate(&self) -> Signal {
        match self.scenario.contact.separation {
            SeparationRule::Penetration => Signal::Penetration,
            SeparationRule::Force if self.scenario.contact.damping > 0.0 => Signal::ForceGate,
            SeparationRule::Force => Signal::Penetration,
        }
    }

    /// The first time in the step `[a, b]` at which `sig` reaches 0, from its values of
    /// opposite signs at the ends, to `xtol`, with the exact state there. The search
    /// starts at the root of the cubic Hermite interpolant of the ends' values and slopes
    /// ([`cubic_hermite_root`]; a few 1e-3 of a step off, [`step_cap`]). In a modal phase
    /// or apart it then costs one exact state, there: the solution's Taylor expansion about it
    /// ([`Expansion`]), as exact within its reach, carries Halley's steps and gives the
    /// state at the root, and is returned for the caller's own evaluations near the root.
    /// Elsewhere, or where the iterates leave the expansion's reach, Halley's method runs
    /// on the exact solution ([`halley_root`], the signal's second derivative coming from
    /// the phase matrix): two or three exact evaluations. `None` if the values do not
    /// bracket a root.
    fn root_in_step(
        &self,
        sol: &PhaseSolution,
        sig: Signal,
        in_contact: bool,
        (a, ga, da): (f64, f64, f64),
        (b, gb, db): (f64, f64, f64),
        xtol: f64,
    ) -> Option<(f64, RelativeState, Option<Expansion>)> {
        let start = hermite_start((a, ga, da), (b, gb, db));
        let at_start = start.map(|t0| (t0, sol.state(t0)));
        self.root_from_start(sol, sig, in_contact, (a, ga), (b, gb), xtol, at_start)
    }

    /// [`Dynamics::root_in_step`] from its start and the exact state there, computed by
    /// the caller (which may compute several before searching from any: the exact
    /// states are long chains of dependent operations, and side by side they overlap).
    #[allow(clippy::too_many_arguments)]
    fn root_from_start(
        &self,
        sol: &PhaseSolution,
        sig: Signal,
        in_contact: bool,
        (a, ga): (f64, f64),
        (b, gb): (f64, f64),
        xtol: f64,
        at_start: Option<(f64, RelativeState)>,
    ) -> Option<(f64, RelativeState, Option<Expansion>)> {
        let mut start = at_start.map(|(t0, _)| t0);
        if let Some((t0, x0)) = at_start
            && let Some(e) = self.expansion(sol, in_contact, t0, &x0)
        {
            match e.root(self, sig, (a, b), xtol) {
                Ok((t, x)) => return Some((t, x, Some(e))),
                // Out of the expansion's reach: the exact solution takes over from there.
                Err(t) => start = t.or(start),
            }
        }
        // The last exact state evaluated, often at the point Halley returns.
        let mut last = None;
        let f = |t: f64| {
            let x = sol.state(t);
            last = Some((t, x));
            self.jet::<3>(sig, in_contact, &x)
        };
        let t = halley_root(f, a, b, ga, gb, xtol, start)?;
        let x = match last {
            Some((tl, x)) if tl == t => x,
            _ => sol.state(t),
        };
        Some((t, x, None))
    }

    /// The Taylor expansion of a modal phase's solution, or of one apart, about phase time
    /// `t0`, from the exact state `x0` there; `None` for a contact with (nearly) repeated
    /// roots (`PhaseSolution::Matrix`).
    fn expansion(
        &self,
        sol: &PhaseSolution,
        in_contact: bool,
        t0: f64,
        x0: &RelativeState,
    ) -> Option<Expansion> {
        let fastest = match sol {
            PhaseSolution::Modal { lambda, .. } => {
                lambda.iter().map(|l| l.norm_sqr()).fold(0.0, f64::max)
            }
            // Apart the target moves uniformly (its Taylor series ends at `s¹`) and the
            // hand's `(ω·x_h, ẋ_h)` evolves by `[[0, ω], [−ω, −d/m]]`, of norm at most
            // `ω + d/m` (`ω² = k/m`): that rate bounds `|A'ᵏ·Y|` as `|λ|ᵏ` bounds a mode,
            // whether the hand's roots are apart, close or repeated.
            PhaseSolution::Free { osc, .. } => {
                let rate = osc.k_over_m().sqrt() + 2.0 * osc.sigma().abs();
                rate * rate
            }
            PhaseSolution::Matrix { .. } => return None,
        };
        let mut ys = [[0.0; 4]; TAYLOR_ORDER + 2];
        self.derivatives(in_contact, x0, &mut ys);
        Some(Expansion {
            t0,
            ys,
            reach_sqr: TAYLOR_REACH / fastest,
        })
    }

    /// First time in `(a, b]` at which the gate `sig` leaves the side it is on at sample `sa`
    /// (`rising`: from ≤ 0 to > 0; else from > 0 to ≤ 0), the step ending at sample `sb`.
    /// Returns the phase time just on the new side and the state there. With `touch`
    /// (apart, the hand's position at the phase start), a state that only touches within
    /// rounding ([`touching`]) is not on the new side; a step that starts touching and
    /// goes beyond it (at its end, or at a dip's extreme inside) starts the contact at
    /// its start.
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn crossing_in_step(
        &self,
        sol: &PhaseSolution,
        sig: Signal,
        in_contact: bool,
        rising: bool,
        touch: Option<f64>,
        sa: &Sample,
        sb: &Sample,
    ) -> Option<(f64, RelativeState)> {
        let side = |v: f64| on_new_side(v, rising);
        let touches = |x: &RelativeState| touch.is_some_and(|h0| touching(x, h0));
        let (a, ga) = (sa.t, sa.gate);
        let (b, xb, gb) = (sb.t, &sb.x, sb.gate);
        let (mut hi, mut xhi, mut fhi) = (b, *xb, gb);
        // A step that starts touching (on the gate's new side within rounding): where
        // the touch became a contact is not resolved, and one that goes beyond in the
        // step starts at the step's start.
        let starts_touching = side(ga) && touches(&sa.x);
        if starts_touching && side(gb) && !touches(xb) {
            return Some((a, sa.x));
        }
        if !side(gb) || touches(xb) {
            // No sign change at the ends: look for a dip (or bump) between them, which the
            // derivatives announce by changing sign toward the crossing side.
            // The cubic Hermite interpolant of the ends is within h⁴·max|g⁗|/384 of the
            // signal — about 3e-3 of its scale, (π/3)⁴/384, at the step sizes used here —
            // so when its extreme stays well on the old side, the signal's does too.
            let h = b - a;
            let may_cross = |ga: f64, da: f64, gb: f64, db: f64| -> bool {
                if !dip_announced(da, db, rising) {
                    return false;
                }
                let scale = ga.abs().max(gb.abs()) + h * da.abs().max(db.abs());
                let extreme = (1..16)
                    .map(|i| {
                        let u = i as f64 / 16.0;
                        let (h00, h10) =
                            ((1.0 + 2.0 * u) * (1.0 - u).powi(2), u * (1.0 - u).powi(2));
                        let (h01, h11) = (u * u * (3.0 - 2.0 * u), u * u * (u - 1.0));
                        h00 * ga + h10 * h * da + h01 * gb + h11 * h * db
                    })
                    .fold(
                        if rising {
                            f64::NEG_INFINITY
                        } else {
                            f64::INFINITY
                        },
                        |m, v| {
                            if rising { m.max(v) } else { m.min(v) }
                        },
                    );
                let margin = 0.25 * scale;
                !((rising && extreme < -margin) || (!rising && extreme > margin))
            };
            let (tm, xm, vm) = if sig == Signal::ForceGate && in_contact {
                // The force gate `min(δ, F)` reads one part at each sample, and its rates
                // are that part's: a dip of `F` between samples that read `δ` shows only
                // in `F`'s own rates. `F` is searched on its own values and rates. `δ`
                // needs no search of its own: with `d_c > 0`, `F = d_c·δ̇ ≤ 0` where `δ`
                // falls through 0, so `F` has reached 0 first.
                let (fa, fb) = (self.force_of(&sa.x), self.force_of(&sb.x));
                if !may_cross(fa, sa.rates[2], fb, sb.rates[2]) {
                    return None;
                }
                let force = |t: f64| self.force_of(&sol.state(t));
                let (tm, fm) = crate::numerics::brent_min(force, a, b, 1e-15 * b.abs().max(1e-300));
                if fm > 0.0 {
                    return None;
                }
                // The gate's first zero is `F`'s, from `F(a) > 0` (the gate at `a` may be
                // exactly 0, at the contact's start, and bracket nothing).
                let xtol = 4.0 * f64::EPSILON * tm.abs();
                let mut t = crate::numerics::brent_root(force, a, tm, fa, fm, xtol)?;
                let mut nudge = xtol.max(f64::EPSILON * t.abs());
                while force(t) > 0.0 && t < tm {
                    t = (t + nudge).min(tm);
                    nudge *= 2.0;
                }
                return Some((t, sol.state(t)));
            } else {
                let (da, db) = (sa.gate_rate, sb.gate_rate);
                if !may_cross(ga, da, gb, db) {
                    return None;
                }
                let extreme = if sig == Signal::Penetration {
                    self.penetration_extreme(sol, in_contact, sa, sb)
                } else {
                    None
                };
                match extreme {
                    Some(e) => e,
                    None => {
                        let value = |t: f64| self.signal_value(sig, in_contact, &sol.state(t));
                        let obj = |t: f64| if rising { -value(t) } else { value(t) };
                        let (tm, fm) =
                            crate::numerics::brent_min(obj, a, b, 1e-15 * b.abs().max(1e-300));
                        (tm, sol.state(tm), if rising { -fm } else { fm })
                    }
                }
            };
            if !side(vm) || touches(&xm) {
                return None;
            }
            if starts_touching {
                return Some((a, sa.x));
            }
            (hi, xhi, fhi) = (tm, xm, vm);
        }
        let xtol = 4.0 * f64::EPSILON * hi.abs();
        // The gate's rate at the bracket's end: the sample's, or at a dip's extreme.
        let dhi = if hi == b {
            sb.gate_rate
        } else {
            self.jet::<2>(sig, in_contact, &xhi)[1]
        };
        let (mut t, mut x, expansion) = self
            .root_in_step(
                sol,
                sig,
                in_contact,
                (a, ga, sa.gate_rate),
                (hi, fhi, dhi),
                xtol,
            )
            .unwrap_or((hi, xhi, None));
        let state = |t: f64| {
            expansion
                .and_then(|e| e.state(t))
                .unwrap_or_else(|| sol.state(t))
        };
        // Step onto the new side: the root is within rounding of `t`, but the signal may
        // still be a hair on the old side there. Doubling nudges cross in a few steps and
        // overshoot by at most twice the distance that was needed.
        let mut nudge = xtol.max(f64::EPSILON * t.abs());
        for _ in 0..64 {
            if t >= hi || side(self.signal_value(sig, in_contact, &x)) {
                break;
            }
            t = (t + nudge).min(hi);
            x = if t == hi { xhi } else { state(t) };
            nudge *= 2.0;
        }
        Some((t, x))
    }
}

impl Dynamics {
    /// The extreme of the penetration `δ` inside the step from sample `sa` to `sb`, whose
    /// rates `δ̇` have opposite signs (a dip the gate's rates announce), as the root of
    /// `δ̇` there ([`Dynamics::root_from_start`], to the crossing's own tolerance), with
    /// the state and `δ` at it; `None` where that search fails (the caller minimizes
    /// instead).
    fn penetration_extreme(
        &self,
        sol: &PhaseSolution,
        in_contact: bool,
        sa: &Sample,
        sb: &Sample,
    ) -> Option<(f64, RelativeState, f64)> {
        let sig = Signal::PenetrationRate;
        let [da, dda] = self.jet::<2>(sig, in_contact, &sa.x);
        let [db, ddb] = self.jet::<2>(sig, in_contact, &sb.x);
        let start = hermite_start((sa.t, da, dda), (sb.t, db, ddb)).map(|t0| (t0, sol.state(t0)));
        let xtol = 4.0 * f64::EPSILON * sb.t.abs();
        let (t, x, _) =
            self.root_from_start(sol, sig, in_contact, (sa.t, da), (sb.t, db), xtol, start)?;
        Some((t, x, x[1]))
    }
}

/// The root of the cubic Hermite interpolant of a signal between the ends of a step,
/// from its values and time derivatives there (the samples carry both): the start of
/// [`Dynamics::root_in_step`].
fn hermite_start((a, ga, da): (f64, f64, f64), (b, gb, db): (f64, f64, f64)) -> Option<f64> {
    let h = b - a;
    cubic_hermite_root(ga, da * h, gb, db * h).map(|u| a + u * h)
}

/// The time after a contact phase's start `x0` (its `δ̈` there `accel`) before which its
/// penetration, growing like `δ0 + δ̇0·t`, is within the modal closed form's rounding,
/// `TOUCH_ROUNDINGS·ε·Σ_k |c_k|` (its modes' coefficients of `δ`, each `|Re| + |Im|`; the
/// multiple of a touch apart, [`touching`]): `max(0, floor − δ0)/δ̇0`. There the sign of
/// `δ` is rounding, and the contact cannot have ended (docs/physics.md section 2). 0
/// where that growth is not the penetration's over the time: where the phase does not
/// start approaching (`δ̇0 ≤ 0`), where `δ̈0` changes `δ̇` by more than 1e-3 of itself
/// before then, or where the phase is not in modal form.
fn rounding_time(sol: &PhaseSolution, x0: &RelativeState, accel: f64) -> f64 {
    let PhaseSolution::Modal { modes, .. } = sol else {
        return 0.0;
    };
    let rate = x0[3];
    if rate.is_nan() || rate <= 0.0 {
        return 0.0;
    }
    let [re, im] = &modes.coef;
    // `|re| + |im|`: at most √2 times each modulus, and no `hypot`.
    let size: f64 = (0..modes.count)
        .map(|k| re[k][1].abs() + im[k][1].abs())
        .sum();
    let t = (TOUCH_ROUNDINGS * f64::EPSILON * size - x0[1]).max(0.0) / rate;
    // `δ ≈ δ0 + δ̇0·t` over `[0, 2t]` only while `δ̈0` changes `δ̇` by little.
    if 2.0 * t * accel.abs() <= 1e-3 * rate {
        t
    } else {
        0.0
    }
}

/// Whether a gate value `v` is on the side a phase's event crosses to: above 0 when the
/// gate is `rising` (a contact starts), at or below 0 otherwise (it ends).
fn on_new_side(v: f64, rising: bool) -> bool {
    if rising { v > 0.0 } else { v <= 0.0 }
}

/// Rounding multiples of a phase apart's positions within which `δ > 0` is a touch, not
/// a contact start ([`touching`]).
const TOUCH_ROUNDINGS: f64 = 64.0;

/// Whether relative state `x` of a phase apart that started with the hand at `x_h0`
/// only touches within rounding: `0 < δ ≤ 64·ε·(|x_h0| + |x_h| + |δ|)`, the rounding of the
/// closed form's sum of the hand's and the target's terms (docs/physics.md section 2,
/// touching within rounding).
fn touching(x: &RelativeState, x_h0: f64) -> bool {
    x[1] > 0.0 && x[1] <= TOUCH_ROUNDINGS * f64::EPSILON * (x_h0.abs() + x[0].abs() + x[1].abs())
}

/// Whether a gate's rate `d` heads toward the new side ([`on_new_side`]).
fn toward_new_side(d: f64, rising: bool) -> bool {
    if rising { d > 0.0 } else { d < 0.0 }
}

/// Whether a gate's rates at the ends of a step, `da` and `db`, announce a dip (or bump)
/// toward the new side between them: heading toward it at the start, not at the end.
fn dip_announced(da: f64, db: f64, rising: bool) -> bool {
    toward_new_side(da, rising) && !toward_new_side(db, rising)
}

/// The zeros in `(0, end)` of `f(t) = Σ_k c_k·e^{λ_k t}` (`λ` real and distinct, at
/// most four terms), in increasing order, into `out` (their number returned). An
/// exponential sum of `n` terms has at most `n − 1` real zeros, and they are isolated
/// by Pólya–Szegő's proof of Descartes' rule for such sums: `e^{−λ_1 t}·f` has the
/// derivative `e^{−λ_1 t}·f_1`, `f_1 = Σ_{k≥2} c_k·(λ_k − λ_1)·e^{λ_k t}`, so `f` is
/// monotone-signed between consecutive zeros of `f_1` (Rolle), and each such interval
/// holds at most one zero of `f`, bracketed by the signs at its ends; `f_1` is isolated
/// the same way, down to one term, which has none. Each level is evaluated with its
/// slowest term factored out, `Σ_k c_k·e^{(λ_k − λ_max)·t}` (the same signs and zeros):
/// no term exceeds its coefficient and the slowest never underflows, however long the
/// window. Nearly repeated roots make the coefficients cancel, and their zeros are then
/// only as good as that cancellation leaves them.
fn exponential_sum_zeros(c: &[f64], lambda: &[f64], end: f64, out: &mut [f64; 3]) -> usize {
    let n = c.len().min(lambda.len()).min(4);
    // `levels[j][k]`: the coefficients of `f_j` (terms `k ≥ j`).
    let mut levels = [[0.0; 4]; 4];
    levels[0][..n].copy_from_slice(&c[..n]);
    for j in 1..n {
        for k in j..n {
            levels[j][k] = levels[j - 1][k] * (lambda[k] - lambda[j - 1]);
        }
    }
    let slowest: [f64; 4] =
        std::array::from_fn(|j| (j..n).map(|k| lambda[k]).fold(f64::NEG_INFINITY, f64::max));
    let value = |j: usize, t: f64| -> f64 {
        (j..n)
            .map(|k| levels[j][k] * ((lambda[k] - slowest[j]) * t).exp())
            .sum()
    };
    // The zeros of the level below, then this level's between them.
    let mut zeros = [0.0; 3];
    let mut count = 0;
    for j in (0..n.saturating_sub(1)).rev() {
        let mut ends = [0.0; 5];
        ends[1..=count].copy_from_slice(&zeros[..count]);
        ends[count + 1] = end;
        let mut found = [0.0; 3];
        let mut next = 0;
        for w in ends[..count + 2].windows(2) {
            let (a, b) = (w[0], w[1]);
            let (fa, fb) = (value(j, a), value(j, b));
            if fb == 0.0 && b < end {
                // A zero exactly at a zero of the level below (a double zero).
                found[next] = b;
                next += 1;
                continue;
            }
            if !((fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0)) {
                continue;
            }
            let xtol = 4.0 * f64::EPSILON * b.abs();
            if let Some(z) = crate::numerics::brent_root(|t| value(j, t), a, b, fa, fb, xtol) {
                found[next] = z;
                next += 1;
            }
        }
        zeros = found;
        count = next;
    }
    out[..count].copy_from_slice(&zeros[..count]);
    count
}

/// The times in `(0, window)` where a contact phase's gate may turn inside a step that
/// its samples' rates do not announce: where every mode is real (no oscillation caps the
/// step, [`step_cap`]), the zeros of `δ̇` (the extremes of `δ`) and, under the force
/// rule, of `Ḟ` (those of `F`), in increasing order (their number returned). Steps end
/// there, so that between samples the gate's parts are monotone and a dip shows at a
/// sample. None for phases with an oscillating mode or repeated roots.
fn gate_turns(
    sol: &PhaseSolution,
    gate: Signal,
    contact: &crate::model::Contact,
    window: f64,
    out: &mut [f64; 6],
) -> usize {
    let PhaseSolution::Modal { modes, .. } = sol else {
        return 0;
    };
    if modes.real != modes.count || !matches!(gate, Signal::Penetration | Signal::ForceGate) {
        return 0;
    }
    let n = modes.count;
    let lambda: [f64; 4] = std::array::from_fn(|k| modes.lambda[k].re);
    let rate: [f64; 4] = std::array::from_fn(|k| modes.coef[0][k][3]);
    let mut zeros = [0.0; 3];
    let mut count = exponential_sum_zeros(&rate[..n], &lambda[..n], window, &mut zeros);
    out[..count].copy_from_slice(&zeros[..count]);
    if gate == Signal::ForceGate {
        let force_rate: [f64; 4] =
            std::array::from_fn(|k| rate[k] * (contact.stiffness + contact.damping * lambda[k]));
        let more = exponential_sum_zeros(&force_rate[..n], &lambda[..n], window, &mut zeros);
        out[count..count + more].copy_from_slice(&zeros[..more]);
        count += more;
    }
    out[..count].sort_by(f64::total_cmp);
    count
}

/// Whether a watched rate changes sign between two samples, `ga` and `gb` both nonzero:
/// a stationary point of what it is the rate of lies between them.
fn sign_change(ga: f64, gb: f64) -> bool {
    (ga < 0.0 && gb > 0.0) || (ga > 0.0 && gb < 0.0)
}

/// The rates a phase scan watches, in [`Sample::rates`]'s order: `ẋ_h` (the stroke, the
/// hand's reversal), `δ̇` (the largest penetration) and `Ḟ` (the peak force); apart only
/// the first.
const WATCHED: [Signal; 3] = [
    Signal::HandVelocity,
    Signal::PenetrationRate,
    Signal::ForceRate,
];

impl Dynamics {
    /// [`WATCHED`] in a phase: in contact all three, unless the phase's extremes are not
    /// wanted ([`Dynamics::extremes`]); apart only the first, unless the stroke is not
    /// wanted either ([`Dynamics::stroke`]).
    fn watched(&self, in_contact: bool) -> &'static [Signal] {
        &WATCHED[..match (in_contact, self.extremes, self.stroke) {
            (true, true, _) => 3,
            (true, false, _) | (false, _, true) => 1,
            (false, _, false) => 0,
        }]
    }
}

/// Order of the Taylor expansions of [`Expansion`].
const TAYLOR_ORDER: usize = 5;

/// `1/k!` for `k = 0..=TAYLOR_ORDER`.
const INV_FACTORIAL: [f64; TAYLOR_ORDER + 1] = [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0];

/// `(|λ|·|s|)²` up to which a mode's Taylor remainder factor `(|λ|·|s|)⁶/6!·e^{|λ|·|s|}`
/// stays below `ε` (there `|λ|·|s| < 0.0074`).
const TAYLOR_REACH: f64 = 5.41e-5;

/// The exact solution of a modal phase near a phase time `t0` where its exact state is
/// known, as its Taylor polynomial
///
/// ```text
/// Y(t0 + s) = Σ_{k ≤ 5} Y⁽ᵏ⁾(t0)·sᵏ/k! + R(s),   Y⁽ᵏ⁾ = A'ᵏ·Y,
/// ```
///
/// whose coefficients cost products by the rows of `A'`, no transcendental function.
/// Component `j` is `Re Σ_k coef_kj·e^{λ_k t}`, so (Lagrange's form) its remainder is at
/// most `Σ_k |coef_kj·e^{λ_k t0}|·(|λ_k|·|s|)⁶/6!·e^{|λ_k|·|s|}`. The expansion answers
/// only within `(ρ·|s|)² ≤` [`TAYLOR_REACH`] of `t0` (`ρ` the fastest `|λ_k|`), where that
/// is below `ε·Σ_k |coef_kj·e^{λ_k t0}|`, one rounding of the closed form's own sum: there
/// it is as exact as the closed form. Apart, `ρ` is `ω + d_i/m_i` (`ω² = k_i/m_i`), which
/// bounds the hand's `|(ω·x_h, ẋ_h)⁽ᵏ⁾|/|(ω·x_h, ẋ_h)|` as `|λ|ᵏ` a mode's (the target's
/// position is linear in time): the remainder is then below one rounding of the hand's
/// state, as its closed form's.
#[derive(Clone, Copy, Debug)]
struct Expansion {
    /// Phase time of the expansion point, s.
    t0: f64,
    /// `Y⁽ᵏ⁾(t0)` for `k = 0..=TAYLOR_ORDER + 1` (one order more for `Ḟ`).
    ys: [[f64; 4]; TAYLOR_ORDER + 2],
    /// Largest `s²` within the expansion's reach, s².
    reach_sqr: f64,
}

impl Expansion {
    /// Whether offset `s` is within the expansion's reach.
    fn within(&self, s: f64) -> bool {
        s * s <= self.reach_sqr
    }

    /// The state at phase time `t`; `None` where the remainder may exceed one rounding.
    fn state(&self, t: f64) -> Option<RelativeState> {
        let s = t - self.t0;
        self.within(s).then(|| self.state_at_offset(s))
    }

    /// The state at offset `s` from `t0` (within the reach).
    fn state_at_offset(&self, s: f64) -> RelativeState {
        let (mut y, mut power) = ([0.0; 4], 1.0);
        for (yk, inv) in self.ys.iter().zip(INV_FACTORIAL) {
            for j in 0..4 {
                y[j] += yk[j] * (power * inv);
            }
            power *= s;
        }
        RelativeState::new(y[0], y[1], y[2], y[3])
    }

    /// The root of `sig` in `(a, b)` nearest `t0`, to `xtol`, by Halley's method on the
    /// signal's Taylor polynomial, with the state there. Within the expansion's reach the
    /// signal's remainder, too, is below one rounding of its modal sum (every signal is
    /// a linear function of the state and its derivatives): the root is as exact as the
    /// closed form's. `Err` with the last iterate (a start for the exact solution) where
    /// the iterates leave the bracket or the expansion's reach, or do not converge.
    fn root(
        &self,
        dyn_: &Dynamics,
        sig: Signal,
        (a, b): (f64, f64),
        xtol: f64,
    ) -> std::result::Result<(f64, RelativeState), Option<f64>> {
        let branch = dyn_.branch(sig, &self.ys[0]);
        // The signal's Taylor coefficients `g⁽ᵏ⁾(t0)/k!`.
        let g: [f64; TAYLOR_ORDER + 1] = std::array::from_fn(|k| {
            dyn_.signal_of(sig, branch, &self.ys[k..], k) * INV_FACTORIAL[k]
        });
        let (lo, hi) = (a - self.t0, b - self.t0);
        let mut s = 0.0_f64;
        let mut converged = false;
        for i in 0..8 {
            // The polynomial and its first three derivatives at `s`: at `s = 0` its
            // coefficients, else by Horner.
            let (mut v, mut d1, mut d2, mut d3) = (g[0], g[1], 2.0 * g[2], 6.0 * g[3]);
            if i > 0 {
                (v, d1, d2, d3) = (g[TAYLOR_ORDER], 0.0, 0.0, 0.0);
                for &c in g[..TAYLOR_ORDER].iter().rev() {
                    d3 = d3 * s + 3.0 * d2;
                    d2 = d2 * s + 2.0 * d1;
                    d1 = d1 * s + v;
                    v = v * s + c;
                }
            }
            let den = 2.0 * d1 * d1 - v * d2;
            let halley = den > 0.0;
            let step = if halley { 2.0 * v * d1 / den } else { v / d1 };
            if !step.is_finite() {
                return Err(None);
            }
            s -= step;
            if !(s > lo && s < hi) {
                return Err(None);
            }
            let tol = xtol + 2.0 * f64::EPSILON * (self.t0 + s).abs();
            // Converged when the step is below the tolerance, or — close in — when the
            // error it leaves is below a quarter of it: that saves the iteration that
            // would only confirm.
            let close_in = (d2 * step).abs() <= 1e-2 * d1.abs();
            if step.abs() <= tol
                || (close_in && error_after_step_within(halley, [d1, d2, d3], step, 0.25 * tol))
            {
                converged = true;
                break;
            }
        }
        let t = self.t0 + s;
        if !converged || !self.within(s) {
            return Err(Some(t));
        }
        let x = self.state_at_offset(s);
        // The force gate or the band must read the same side at the root as at `t0`.
        if dyn_.branch(sig, &[x[0], x[1], x[2], x[3]]) != branch {
            return Err(Some(t));
        }
        Ok((t, x))
    }
}

/// A sampled time of a phase scan, with the signals the scan watches there.
#[derive(Clone, Copy, Debug)]
struct Sample {
    /// Phase time, s.
    t: f64,
    /// The state.
    x: RelativeState,
    /// The gate's value and time derivative.
    gate: f64,
    gate_rate: f64,
    /// The [`WATCHED`] rates `ẋ_h`, `δ̇` and `Ḟ` (`Ḟ` 0 apart, and in a contact whose
    /// extremes are not watched, [`Dynamics::extremes`], unless its gate is the force
    /// gate, whose dips it shows): their sign changes mark the stationary points of the
    /// stroke, the penetration and the contact force.
    rates: [f64; 3],
}

impl Dynamics {
    /// The sample of a phase at time `t` with state `x`.
    fn sample(&self, gate: Signal, in_contact: bool, t: f64, x: RelativeState) -> Sample {
        let force_rate = if in_contact && (self.extremes || gate == Signal::ForceGate) {
            self.jet::<1>(Signal::ForceRate, true, &x)[0]
        } else {
            0.0
        };
        let [gate, gate_rate] = self.jet(gate, in_contact, &x);
        Sample {
            t,
            x,
            gate,
            gate_rate,
            rates: [x[2], x[3], force_rate],
        }
    }
}

impl Watch {
    /// Takes state `x` into the extremes. `sign`: whether its hand velocity counts for
    /// the sticky test; not at a stationary point of `x_h`, where it is zero up to
    /// rounding.
    #[inline]
    fn see(&mut self, dyn_: &Dynamics, in_contact: bool, x: &RelativeState, sign: bool) {
        self.stroke = self.stroke.max(x[0].abs());
        if in_contact {
            self.peak_force = self.peak_force.max(dyn_.force_of(x));
            self.max_penetration = self.max_penetration.max(x[1]);
            if sign && x[2] > 0.0 {
                self.hand_pushed = true;
            } else if sign && x[2] < 0.0 && self.hand_pushed {
                self.sticky = true;
            }
        }
    }
}

impl Sample {
    /// Whether nothing happens in the step from this sample to `next`: the gate ends on
    /// its side without its rates announcing a dip ([`Dynamics::crossing_in_step`]
    /// returns `None` at once), and none of the first `watched` rates changes sign
    /// ([`Dynamics::watch_step`] searches no stationary point). Such a step only takes
    /// its end sample into the extremes.
    #[inline]
    fn quiet_to(
        &self,
        next: &Sample,
        rising: bool,
        touch: Option<f64>,
        parts: bool,
        watched: usize,
    ) -> bool {
        // As `crossing_in_step` tests them: the end on the new side (beyond a touch), or
        // the rate turning toward it at the start and not at the end — with `parts` (the
        // force gate in contact), `Ḟ` too, whichever part the gate reads.
        let crossed =
            on_new_side(next.gate, rising) && !touch.is_some_and(|h0| touching(&next.x, h0));
        let dip = dip_announced(self.gate_rate, next.gate_rate, rising)
            || (parts && dip_announced(self.rates[2], next.rates[2], rising));
        !crossed && !dip && (0..watched).all(|i| !sign_change(self.rates[i], next.rates[i]))
    }
}

impl Dynamics {
    /// Updates the watched extremes over one sampled step, from sample `sa` to `sb`.
    #[inline(never)]
    fn watch_step(
        &self,
        sol: &PhaseSolution,
        in_contact: bool,
        sa: &Sample,
        sb: &Sample,
        w: &mut Watch,
    ) {
        let see = |x: &RelativeState, w: &mut Watch, sign: bool| w.see(self, in_contact, x, sign);
        // The value at a stationary point is second-order in the time error, so a 1e-8
        // bracket gives it to rounding.
        let xtol = 1e-8 * (sb.t - sa.t);
        let sigs = self.watched(in_contact);
        // The searches' starts and the exact states there first, all of them: the states
        // then overlap in the processor (in a step with two stationary points, typically
        // the largest penetration and the peak force, close together). `at_start[i]`:
        // whether rate `i` is searched, and if so its start and the state there, if any.
        let mut at_start = [None; 3];
        for (i, &sig) in sigs.iter().enumerate() {
            if sign_change(sa.rates[i], sb.rates[i]) {
                let [_, da] = self.jet::<2>(sig, in_contact, &sa.x);
                let [_, db] = self.jet::<2>(sig, in_contact, &sb.x);
                at_start[i] = Some(hermite_start(
                    (sa.t, sa.rates[i], da),
                    (sb.t, sb.rates[i], db),
                ));
            }
        }
        let at_start = at_start.map(|s| s.map(|t0| t0.map(|t0| (t0, sol.state(t0)))));
        // Stationary points inside the step first, then its end: in time order.
        for (i, &sig) in sigs.iter().enumerate() {
            let Some(start) = at_start[i] else {
                continue;
            };
            let (a, b) = ((sa.t, sa.rates[i]), (sb.t, sb.rates[i]));
            if let Some((_, x, _)) = self.root_from_start(sol, sig, in_contact, a, b, xtol, start) {
                see(&x, w, sig != Signal::HandVelocity);
            }
        }
        see(&sb.x, w, true);
    }
}

/// The sampling steps left to a run, and what to tell the user when they run out.
struct Budget {
    left: usize,
    /// The run's horizon, s.
    horizon: f64,
    /// Whether the horizon is the automatic one.
    automatic: bool,
}

impl Budget {
    fn refusal(&self) -> crate::Error {
        let horizon = if self.automatic {
            format!(
                "the automatic horizon of {:e} s ({AUTO_HORIZON_FACTOR}× the slowest time scale)",
                self.horizon
            )
        } else {
            format!("the horizon of {:e} s given", self.horizon)
        };
        crate::Error::Numerical {
            what: "simulation",
            message: format!(
                "the run needs more than {MAX_STEPS_PER_RUN} sampling steps within {horizon} \
                 (oscillations too fast for so long a run, or too many contacts); give a \
                 shorter --horizon or a lower --max-contacts"
            ),
        }
    }
}

/// Relative excess of a watched extreme (stroke, peak force, largest penetration) over
/// its running record that a skipped stretch may hide: the record then is the extreme to
/// this relative accuracy (the located stationary points themselves are exact to a few
/// roundings).
const SKIP_EXTREME_TOL: f64 = 1e-12;

/// Relative margin of the gate's lower bound over a skipped stretch, in units of the sum
/// of its modes' magnitudes: far above the rounding of the modal sum (a few `ε` of that
/// sum), so no computed value of the gate in the stretch can be on the new side.
const SKIP_GATE_MARGIN: f64 = 1e-12;

/// Sampling steps of a contact phase before [`Dynamics::quiet_stretch`] is tried (every
/// 64 steps from there): a phase this long follows a slowly decaying oscillation; a
/// shorter one (every shipped problem's) is scanned as before, step by step.
const SKIP_AFTER_STEPS: usize = 4095;

/// A quantity of a modal contact phase, as [`Dynamics::mode_terms`] sums it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Quantity {
    /// `x_h`.
    HandPosition,
    /// `δ`.
    Penetration,
    /// `F = k_c·δ + d_c·δ̇`.
    Force,
    /// `ẋ_h`.
    HandVelocity,
    /// `δ̇`.
    PenetrationRate,
    /// `Ḟ = k_c·δ̇ + d_c·δ̈`.
    ForceRate,
}

impl Dynamics {
    /// The terms `g_k` of `quantity` in a modal phase at the modes' phasors `p` (`e^{λ_k t}`
    /// at some time `t`): the quantity is `Re Σ_k g_k` at `t`, exactly
    /// `Re Σ_k g_k·e^{λ_k s}` at `t + s` (0 past the last mode).
    fn mode_terms(
        &self,
        modes: &crate::phase::Modes,
        p: &[Complex<f64>; 4],
        quantity: Quantity,
    ) -> [Complex<f64>; 4] {
        let (kc, dc) = (
            self.scenario.contact.stiffness,
            self.scenario.contact.damping,
        );
        let [re, im] = &modes.coef;
        let c = |k: usize, j: usize| Complex::new(re[k][j], im[k][j]);
        std::array::from_fn(|k| {
            if k >= modes.count {
                return Complex::new(0.0, 0.0);
            }
            let coefficient = match quantity {
                Quantity::HandPosition => c(k, 0),
                Quantity::Penetration => c(k, 1),
                Quantity::Force => c(k, 1) * kc + c(k, 3) * dc,
                Quantity::HandVelocity => c(k, 2),
                Quantity::PenetrationRate => c(k, 3),
                Quantity::ForceRate => c(k, 3) * (modes.lambda[k] * dc + kc),
            };
            coefficient * p[k]
        })
    }
}

impl Dynamics {
    /// How long after phase time `t` a contact phase can be skipped without sampling: a
    /// duration `S` (possibly infinite) over which the gate cannot cross, the watched
    /// extremes cannot grow past their records `w` by more than [`SKIP_EXTREME_TOL`]
    /// relative, and the sticky test cannot change; `None` when no such stretch worth a
    /// jump is known. Only for a modal phase whose modes all decay, once `w.sticky`.
    ///
    /// Proof. In a modal phase every signal `q` watched here (`x_h`, `δ`, `F = k_c·δ +
    /// d_c·δ̇`) is `q(t + s) = Re Σ_k g_k·e^{λ_k s}` with `g_k = c_k·e^{λ_k t}` (its mode
    /// coefficients `c_k` at the phase start, [`crate::phase::Modes`]), exactly, since
    /// `e^{λ_k (t+s)} = e^{λ_k t}·e^{λ_k s}`. Hence:
    ///
    /// * Extremes. With every `Re λ_k < 0`, `|q(t + s)| ≤ Σ_k |g_k|·e^{Re λ_k s} ≤
    ///   B_q = Σ_k |g_k|` for all `s ≥ 0`. When `B_q ≤ (1 + tol)·R_q` (`R_q` the record of
    ///   `max q` or `max |q|`), nothing later beats the record by more than `tol`. The
    ///   sticky flag only ever turns on, and is on.
    /// * The gate (`δ`, and `F` too under the force rule) cannot reach 0. Let `j` be the
    ///   slowest real mode (largest `λ_j`, a real `g_j > 0`), `b_k = |g_k|` the others,
    ///   `μ_k = Re λ_k − λ_j`. Then `q(t + s) ≥ g_j·e^{λ_j s} − Σ_{k≠j} b_k·e^{Re λ_k s}
    ///   = e^{λ_j s}·M(s)`, `M(s) = g_j − Σ_{k≠j} b_k·e^{μ_k s}`. `M` is concave (a
    ///   constant minus positive exponentials), so if `M(0) > 0` and `M(s1) > 0` then
    ///   `M > 0` on all of `[0, s1]`; if no `μ_k > 0`, `M` does not decrease and `M(0) > 0`
    ///   gives `M > 0` for all `s`. With `M` lowered by [`SKIP_GATE_MARGIN`]`·Σ_k |g_k|`
    ///   (above the modal sum's rounding, and `|computed e^{λ t}| = e^{Re λ t}` to
    ///   rounding whatever its phase), no computed gate value is on the new side either.
    ///   A decaying oscillation about 0 has no such `g_j` dominant, so the bound fails
    ///   and a crossing it could make is searched by the sampling as before: `S` ends
    ///   where `M` may first reach 0, and the sampling resumes there.
    ///
    /// The state at the stretch's end is the closed form's ([`PhaseSolution::state`]),
    /// so the jump loses nothing; the energy's fall to the rest level within it is found
    /// as after any step (the energy does not grow in contact).
    fn quiet_stretch(&self, sol: &PhaseSolution, gate: Signal, t: f64, w: &Watch) -> Option<f64> {
        let PhaseSolution::Modal { modes, .. } = sol else {
            return None;
        };
        let n = modes.count;
        if !w.sticky || !modes.lambda[..n].iter().all(|l| l.re < 0.0) {
            return None;
        }
        // `g_k` of x_h, δ and F.
        let p: [Complex<f64>; 4] = std::array::from_fn(|k| {
            if k < n {
                crate::phase::mode_exp(modes.lambda[k], t)
            } else {
                Complex::new(0.0, 0.0)
            }
        });
        let g = [
            Quantity::HandPosition,
            Quantity::Penetration,
            Quantity::Force,
        ]
        .map(|q| self.mode_terms(modes, &p, q));
        let bound = |q: &[Complex<f64>; 4]| q[..n].iter().map(|z| z.norm()).sum::<f64>();
        let within = |b: f64, record: f64| b <= (1.0 + SKIP_EXTREME_TOL) * record;
        if !(within(bound(&g[0]), w.stroke)
            && within(bound(&g[1]), w.max_penetration)
            && within(bound(&g[2]), w.peak_force))
        {
            return None;
        }
        let gates: &[usize] = match gate {
            Signal::ForceGate => &[1, 2],
            _ => &[1],
        };
        let mut stretch = f64::INFINITY;
        for &q in gates {
            stretch = stretch.min(self.positive_stretch(modes, &g[q])?);
        }
        Some(stretch)
    }

    /// The `S` of [`Dynamics::quiet_stretch`]'s gate bound for one signal with mode terms
    /// `g` (at the stretch's start): a duration over which `M > 0`, infinite if `M`
    /// cannot decrease; `None` if `M(0) ≤ 0`.
    fn positive_stretch(&self, modes: &crate::phase::Modes, g: &[Complex<f64>; 4]) -> Option<f64> {
        let n = modes.count;
        let j =
            (0..modes.real).max_by(|&a, &b| modes.lambda[a].re.total_cmp(&modes.lambda[b].re))?;
        let lj = modes.lambda[j].re;
        let total: f64 = g[..n].iter().map(|z| z.norm()).sum();
        let anchor = g[j].re - SKIP_GATE_MARGIN * total;
        let others: Vec<(f64, f64)> = (0..n)
            .filter(|&k| k != j)
            .map(|k| (g[k].norm(), modes.lambda[k].re - lj))
            .collect();
        let m = |s: f64| {
            anchor
                - others
                    .iter()
                    .map(|&(b, mu)| b * (mu * s).exp())
                    .sum::<f64>()
        };
        if m(0.0).is_nan() || m(0.0) <= 0.0 {
            return None;
        }
        let rise = others
            .iter()
            .filter(|o| o.0 > 0.0)
            .map(|o| o.1)
            .fold(0.0, f64::max);
        if rise <= 0.0 {
            return Some(f64::INFINITY);
        }
        // A point past M's root, by doubling from the fastest growing term's time scale,
        // then bisection keeping `lo` where `M > 0` (so `M > 0` on `[0, lo]`).
        let (mut lo, mut hi) = (0.0, 1.0 / rise);
        while m(hi) > 0.0 {
            lo = hi;
            hi *= 2.0;
            if !hi.is_finite() {
                return Some(f64::INFINITY);
            }
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if m(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-6 * hi {
                break;
            }
        }
        Some(lo)
    }
}

/// Relative margin of [`Dynamics::apart_for_good`]'s bounds, in units of the magnitudes
/// they are computed from: far above the rounding of the free motion's closed form and of
/// the bounds themselves (a few `ε` of those magnitudes), so that no computed value of the
/// gate or of `|x_h|` in the stretch it clears can reach the side or the record it rules
/// out.
const APART_MARGIN: f64 = 1e-12;

impl Dynamics {
    /// Whether a phase apart, at a sample with state `x` and `rest` seconds of its window
    /// left, cannot end in a contact in that time, and the hand's `|x_h|` cannot reach
    /// `floor` (the record its extremes are merged into) in it either: the scan may then
    /// jump to the window's end on the closed form (docs/physics.md section 2, "The last
    /// flight"). `scale` is the phase's rounding scale ([`Dynamics::apart_scale`]).
    ///
    /// Proof. Apart, the hand is the free oscillator `m_i·ẍ_h + d_i·ẋ_h + k_i·x_h = 0`
    /// and the target moves uniformly: `δ(u) = x_t + v_t·u − x_h(u)` after the sample
    /// (`x_t = x_h + δ`, `v_t = ẋ_h + δ̇` there). With distinct real roots `λ_1, λ_2 ≤ 0`
    /// of `m·λ² + d·λ + k`, `x_h(u) = g_1·e^{λ_1 u} + g_2·e^{λ_2 u}`, so
    /// `−x_h(u) ≤ Σ max(0, −g_j)·e^{λ_j u}`, `−ẋ_h(u) ≤ Σ max(0, −λ_j·g_j)` and
    /// `|x_h(u)| ≤ Σ |g_j|` for all `u ≥ 0`; with a complex pair `σ ± iω`,
    /// `x_h(u) = Re(z·e^{λu})`, `|z| = A = hypot(x_h, (ẋ_h − σ·x_h)/ω)`, so
    /// `−x_h(u) ≤ A·e^{σu}`, `−ẋ_h(u) ≤ sqrt(k/m)·A` and `|x_h(u)| ≤ A`. Either
    /// * `δ̇` stays negative (`v_t` plus the bound of `−ẋ_h` below 0) and `δ < 0` now:
    ///   `δ` decreases and stays below 0; or
    /// * `U(u) = x_t + v_t·u + Σ (bound of −x_h)` — linear plus positive exponentials,
    ///   hence convex — is below 0 at `u = 0` and at `u = rest`, hence on all of
    ///   `[0, rest]`, and `δ ≤ U`.
    ///
    /// Each test keeps a margin of [`APART_MARGIN`] times the magnitudes involved (and
    /// the roots' own rounding over `rest`), so that the values the sampling would have
    /// computed on the stretch stay on the gate's old side and below `floor`: the jump
    /// changes nothing the scan reports. `false` where no such bound is known (a double
    /// root). `osc` is the free hand's oscillator (the phase's, [`PhaseSolution::oscillator`]).
    fn apart_for_good(
        &self,
        osc: &Oscillator,
        x: &RelativeState,
        rest: f64,
        floor: f64,
        scale: f64,
    ) -> bool {
        let (xh, delta, vh) = (x[0], x[1], x[2]);
        let (xt, vt) = (xh + delta, vh + x[3]);
        let (sigma, disc, k_over_m) = (osc.sigma(), osc.delta2(), osc.k_over_m());
        // The bounds of `−x_h` (coefficient, rate) per mode, of `−ẋ_h`, of `|x_h|`, and
        // the fastest rate.
        let (neg, vel, sup, rho) = if disc > 0.0 {
            // `λ_2` without cancellation, `λ_1` from the product of the roots, `k/m`.
            let l2 = sigma - osc.rate();
            let l1 = k_over_m / l2;
            let g1 = (vh - l2 * xh) / (l1 - l2);
            let g2 = xh - g1;
            (
                [((-g1).max(0.0), l1), ((-g2).max(0.0), l2)],
                (-l1 * g1).max(0.0) + (-l2 * g2).max(0.0),
                g1.abs() + g2.abs(),
                l2.abs(),
            )
        } else if disc < 0.0 {
            let omega = osc.rate();
            let amp = xh.hypot((vh - sigma * xh) / omega);
            let rate = k_over_m.sqrt();
            ([(amp, sigma), (0.0, 0.0)], rate * amp, amp, rate)
        } else {
            return false;
        };
        if !(sup.is_finite() && vel.is_finite() && rest.is_finite()) {
            return false;
        }
        let margin =
            APART_MARGIN * (scale + sup + xt.abs()) + 8.0 * f64::EPSILON * rho * rest * sup;
        if !(delta < -margin && sup + margin <= floor) {
            return false;
        }
        if vt + vel + APART_MARGIN * (vt.abs() + vel + rho * sup) <= 0.0 {
            return true;
        }
        let at = |u: f64| xt + vt * u + neg.iter().map(|&(c, l)| c * (l * u).exp()).sum::<f64>();
        at(0.0) + margin < 0.0 && at(rest) + margin < 0.0
    }

    /// The rounding scale of a phase apart from `x0` over `window` s, m: the magnitudes
    /// its closed form sums into `δ` and `x_h` ([`PhaseSolution::state`]).
    fn apart_scale(x0: &RelativeState, window: f64) -> f64 {
        x0[1].abs() + 2.0 * x0[0].abs() + window * (x0[3].abs() + 2.0 * x0[2].abs())
    }
}

/// Sampling steps of a contact phase before [`Dynamics::settled_stretch`] is first tried
/// (then every as many): a contact's first steps follow its impact, whose oscillation
/// changes every sign a few times.
const SETTLE_EVERY: usize = 4;

impl Dynamics {
    /// How long after the sample with the modes' phasors `p` a modal contact phase
    /// certainly keeps the sign of its gate (`δ`, and `F` under the force rule) and of
    /// each watched rate (`ẋ_h`, `δ̇`, `Ḟ`): a stretch the scan may jump over, since
    /// nothing in it is an event or a stationary point, and its extremes and the sticky
    /// test are those of its ends (docs/physics.md section 2, "Settled stretches");
    /// `None` when no such stretch is known. A watched rate whose signal's value bound
    /// `Σ|g_k|` (every mode decaying), raised by [`SKIP_GATE_MARGIN`], is at most its
    /// record in `w` (the stroke's at least `floor`, and only once `w.sticky`) may change
    /// sign: no stationary point in the stretch can change that record.
    ///
    /// Proof. Each signal is `q(s) = Re Σ_k g_k·e^{λ_k s}` after the sample, `g_k` its
    /// mode coefficient times `p_k`. For a real mode `a` with `σ·g_a > 0` (`σ` the sign of
    /// `q` now), `σ·q(s) ≥ e^{λ_a s}·[σ·g_a − Σ_{k≠a} |g_k|·e^{μ_k s}]`, `μ_k = Re λ_k −
    /// λ_a`, and the bracket is at least `A − C − B·e^{μ* s}`: `A = σ·g_a` less a margin
    /// of [`SKIP_GATE_MARGIN`] of `Σ|g_k|` (above the modal sum's rounding), `C` the
    /// `|g_k|` with `μ_k ≤ 0`, `B` those with `μ_k > 0` and `μ*` the largest such `μ_k`.
    /// That is positive for `s < ln((A − C)/B)/μ*` (for all `s` without such modes). Each
    /// signal takes its best real mode; the stretch is the shortest over the signals.
    fn settled_stretch(
        &self,
        modes: &crate::phase::Modes,
        gate: Signal,
        p: &[Complex<f64>; 4],
        w: &Watch,
        floor: f64,
    ) -> Option<f64> {
        let n = modes.count;
        let size = |z: &Complex<f64>| z.re.abs() + z.im.abs();
        // `Σ|g_k|` of a quantity: a bound of its value from the sample on (every mode
        // decays), for the watched rates' alternative below.
        let decaying = modes.lambda[..n].iter().all(|l| l.re < 0.0);
        let bound = |q: Quantity| -> f64 {
            self.mode_terms(modes, p, q)[..n]
                .iter()
                .map(size)
                .sum::<f64>()
                * (1.0 + SKIP_GATE_MARGIN)
        };
        let gates: &[Quantity] = match gate {
            Signal::ForceGate => &[Quantity::Penetration, Quantity::Force],
            _ => &[Quantity::Penetration],
        };
        // The watched rates' ([`Dynamics::watched`]).
        let rates = &[
            Quantity::HandVelocity,
            Quantity::PenetrationRate,
            Quantity::ForceRate,
        ][..self.watched(true).len()];
        let mut stretch = f64::INFINITY;
        for &q in gates.iter().chain(rates) {
            // A watched rate may change sign where what it is the rate of stays below its
            // record (the stroke's once the sticky test is settled, on): no stationary
            // point in the stretch can then change the record.
            let below = decaying
                && match q {
                    Quantity::HandVelocity => {
                        w.sticky && bound(Quantity::HandPosition) <= w.stroke.max(floor)
                    }
                    Quantity::PenetrationRate => bound(Quantity::Penetration) <= w.max_penetration,
                    Quantity::ForceRate => bound(Quantity::Force) <= w.peak_force,
                    _ => false,
                };
            if below {
                continue;
            }
            let g = self.mode_terms(modes, p, q);
            let total: f64 = g[..n].iter().map(size).sum();
            let value: f64 = g[..n].iter().map(|z| z.re).sum();
            if !(value != 0.0 && total.is_finite()) {
                return None;
            }
            let sign = value.signum();
            let mut best = 0.0f64;
            for a in 0..modes.real {
                let la = modes.lambda[a].re;
                let big_a = sign * g[a].re - SKIP_GATE_MARGIN * total;
                let (mut small_c, mut big_b, mut rise) = (0.0, 0.0, 0.0f64);
                for k in (0..n).filter(|&k| k != a) {
                    let mu = modes.lambda[k].re - la;
                    if mu <= 0.0 {
                        small_c += size(&g[k]);
                    } else {
                        big_b += size(&g[k]);
                        rise = rise.max(mu);
                    }
                }
                let room = big_a - small_c;
                if room <= 0.0 {
                    continue;
                }
                if big_b == 0.0 {
                    best = f64::INFINITY;
                    break;
                }
                if room > big_b {
                    best = best.max((room / big_b).ln() / rise);
                }
            }
            if best <= 0.0 {
                return None;
            }
            stretch = stretch.min(best);
        }
        Some(stretch)
    }
}

/// How a phase scan ended.
enum ScanEnd {
    /// The gate crossed at this phase time.
    Event(f64, RelativeState),
    /// The window ended with this state (no crossing).
    Window(RelativeState),
    /// In contact with the energy decayed to nothing at this phase time.
    AtRest(f64, RelativeState),
}

impl Dynamics {
    /// In contact, where the energy (initially `e0`) has fallen to the rest level,
    /// `1e-24·e0`, by phase time `b` (state `xb`): the end at rest at the moment it did, in
    /// `[a, b]` (the energy never grows in contact: it lies in the last step, which may be
    /// long once the oscillations have died); `None` while it has not.
    fn rest_within(
        &self,
        sol: &PhaseSolution,
        e0: f64,
        a: f64,
        b: f64,
        xb: &RelativeState,
    ) -> Option<ScanEnd> {
        let rest = 1e-24 * e0;
        if self.energy_of(xb, true) > rest {
            return None;
        }
        let excess = |tau: f64| self.energy_of(&sol.state(tau), true) - rest;
        let (fa, fb) = (excess(a), excess(b));
        let tr = if fa > 0.0 {
            brent_root(excess, a, b, fa, fb, 1e-12 * b).unwrap_or(b)
        } else {
            b
        };
        Some(ScanEnd::AtRest(tr, sol.state(tr)))
    }
}

impl Dynamics {
    /// Scans a phase from `x0` for at most `window` seconds for the gate crossing (apart
    /// with `banded`, the [`Signal::Band`]'s); `floor` is the stroke record the phase's
    /// extremes `w` are merged into (a stretch apart whose `|x_h|` stays below it may be
    /// skipped, [`Dynamics::apart_for_good`]). A contact phase takes its solution's roots
    /// from `roots` where given (the scenario's, [`ContactRoots`]).
    ///
    /// A contact that ends sooner than twice [`rounding_time`] after its start ended on
    /// rounding: its penetration had not left the closed form's rounding, so its sign was
    /// noise. The phase is then scanned again with a first step of at least that time (the
    /// extremes and the step budget as before the first scan).
    #[allow(clippy::too_many_arguments)]
    fn scan_phase(
        &self,
        roots: Option<&ContactRoots>,
        in_contact: bool,
        banded: bool,
        x0: &RelativeState,
        window: f64,
        e0: f64,
        floor: f64,
        w: &mut Watch,
        budget: &mut Budget,
    ) -> Result<ScanEnd> {
        let (w0, left) = (*w, budget.left);
        // At most twice: a scan with a first step (`min_first > 0`) ends.
        let mut min_first = 0.0;
        loop {
            match self.scan_phase_from(
                roots, in_contact, banded, x0, window, e0, floor, w, budget, min_first,
            )? {
                Ok(end) => return Ok(end),
                Err(t) => {
                    (*w, budget.left) = (w0, left);
                    min_first = t;
                }
            }
        }
    }

    /// [`Dynamics::scan_phase`]'s scan, its first step at least `min_first` (0: as
    /// the scales give it). `Err(t)` where it is 0 and the contact ended on rounding: the
    /// scan to redo with a first step of at least `t`.
    #[allow(clippy::too_many_arguments)]
    fn scan_phase_from(
        &self,
        roots: Option<&ContactRoots>,
        in_contact: bool,
        banded: bool,
        x0: &RelativeState,
        window: f64,
        e0: f64,
        floor: f64,
        w: &mut Watch,
        budget: &mut Budget,
        min_first: f64,
    ) -> Result<std::result::Result<ScanEnd, f64>> {
        let gate = if banded && !in_contact {
            Signal::Band
        } else {
            self.gate()
        };
        let rising = !in_contact;
        // Apart, a `δ > 0` within the rounding of the positions is a touch, not a contact
        // (under the capture window's band too: its other side, the gap, is `δ < 0`).
        let touch = (!in_contact).then_some(x0[0]);
        // In contact, the force gate's parts are watched apart ([`Sample::quiet_to`]).
        let parts = in_contact && gate == Signal::ForceGate;
        let sol = match (in_contact, roots) {
            (true, Some(roots)) => PhaseSolution::in_contact(&self.scenario, roots, x0),
            _ => PhaseSolution::new(&self.scenario, in_contact, x0),
        };
        let eig = sol.eigenvalues();
        let (h0, hmax0) = step_scales(&eig);
        let mut hmax = hmax0;
        // In contact the gate starts at 0 and moves onto its side at once, so the first
        // step may be the oscillation cap (a sixth of the fastest period, as every
        // later step) — but no longer than a tenth of the decay time of the modes that
        // decay faster than they turn: a heavily damped contact's transient (real roots,
        // or a nearly critical pair whose oscillation is slow) holds the largest
        // penetration and force long before a slow oscillation's quarter period. Apart,
        // the hand may come straight back, so the steps ramp up from the fastest scale.
        let overdamped_decay = eig
            .iter()
            .filter(|l| l.re.abs() >= l.im.abs())
            .map(|l| l.re.abs())
            .fold(0.0, f64::max);
        let first = if in_contact && hmax0.is_finite() {
            h0.max(hmax0.min(0.1 / overdamped_decay))
        } else {
            h0
        };
        let mut h = first.min(window / 64.0).max(window * 1e-300);
        // A retry after an end within rounding ([`Dynamics::scan_phase`]): the first step
        // reaches past `min_first`, and a window that ends sooner ends the phase open.
        if min_first > 0.0 {
            if min_first >= window {
                let xe = sol.state(window);
                w.see(self, in_contact, &xe, true);
                return Ok(Ok(ScanEnd::Window(xe)));
            }
            h = h.max(min_first);
        }
        // Modal phases step their phasors: e^{λ(t+h)} = e^{λt}·e^{λh}, with e^{λh} computed
        // once per step size — or squared from the last one when the step doubles, at most
        // three times in a row — and the phasors recomputed exactly every 64 steps (the
        // products drift by about one rounding per step; the samples only bracket events,
        // which are then solved on the exact solution).
        let mut phasor = sol.phasors(0.0);
        let mut step_phasor: Option<(f64, [Complex<f64>; 4], u32)> = None;
        let state_after = |h: f64, step_phasor: &mut Option<(f64, [Complex<f64>; 4], u32)>| {
            match sol.phasors(h) {
                Some(q) => {
                    *step_phasor = Some((h, q, 0));
                    sol.state_of_phasors(&q)
                }
                None => sol.state(h),
            }
        };
        // The gate is ~0 at a phase start: make sure the first step lands on the phase's
        // own side, shrinking it for contacts much shorter than the step scale.
        let mut first_state = state_after(h, &mut step_phasor);
        for _ in 0..200 {
            let g = self.signal_value(gate, in_contact, &first_state);
            let inside =
                !on_new_side(g, rising) || touch.is_some_and(|h0| touching(&first_state, h0));
            if inside || h < window * 1e-15 || h < 1e-300 || 0.25 * h < min_first {
                break;
            }
            h *= 0.25;
            first_state = state_after(h, &mut step_phasor);
        }
        let mut cached = Some((h, first_state));
        let n_watched = self.watched(in_contact).len();
        let mut steps = 0usize;
        let mut cur = self.sample(gate, in_contact, 0.0, *x0);
        // A stretch that [`Dynamics::quiet_stretch`] found cannot change anything: the
        // next step jumps to its end.
        let mut jump: Option<f64> = None;
        // Apart (not watching the capture depth), the rounding scale of the proof that the
        // rest of the window holds no contact.
        let apart = match sol.oscillator() {
            Some(osc) if gate != Signal::Band => Some((Self::apart_scale(x0, window), *osc)),
            _ => None,
        };
        // Where the gate may turn unannounced inside a step: steps end there.
        let mut turns = [0.0; 6];
        let n_turns = if in_contact {
            gate_turns(&sol, gate, &self.scenario.contact, window, &mut turns)
        } else {
            0
        };
        let mut next_turn = 0;
        while cur.t < window {
            let t = cur.t;
            while next_turn < n_turns && turns[next_turn] <= t {
                next_turn += 1;
            }
            let jump_to = jump.take();
            let mut tn = jump_to.unwrap_or(t + h).min(window);
            // A plain step ends at the next turn; a jump, proven quiet, may pass it.
            if jump_to.is_none() && next_turn < n_turns && turns[next_turn] < tn {
                tn = turns[next_turn];
            }
            let xn = if jump_to.is_some() {
                if let Some(p) = phasor.as_mut() {
                    *p = sol.phasors(tn).expect("a modal phase has phasors");
                }
                sol.state(tn)
            } else {
                match cached.take() {
                    Some((tc, xc)) if tc == tn => {
                        if let (Some(p), Some((_, q, _))) = (phasor.as_mut(), step_phasor) {
                            *p = q;
                        }
                        xc
                    }
                    _ => match phasor.as_mut() {
                        Some(p) if tn == t + h && steps % 64 != 63 => {
                            let q = match step_phasor {
                                Some((hq, q, _)) if hq == h => q,
                                Some((hq, q, n)) if 2.0 * hq == h && n < 3 => {
                                    let q = q.map(|v| v * v);
                                    step_phasor = Some((h, q, n + 1));
                                    q
                                }
                                _ => {
                                    let q = sol
                                        .phasors(h)
                                        .expect("phasors exist only for modal phases");
                                    step_phasor = Some((h, q, 0));
                                    q
                                }
                            };
                            for k in 0..4 {
                                p[k] *= q[k];
                            }
                            sol.state_of_phasors(p)
                        }
                        Some(p) => {
                            *p = sol.phasors(tn).expect("a modal phase has phasors");
                            sol.state_of_phasors(p)
                        }
                        None => sol.state(tn),
                    },
                }
            };
            let next = self.sample(gate, in_contact, tn, xn);
            if jump_to.is_some() || cur.quiet_to(&next, rising, touch, parts, n_watched) {
                w.see(self, in_contact, &next.x, true);
            } else {
                if let Some((te, xe)) =
                    self.crossing_in_step(&sol, gate, in_contact, rising, touch, &cur, &next)
                {
                    let end = self.sample(gate, in_contact, te, xe);
                    self.watch_step(&sol, in_contact, &cur, &end, w);
                    // A contact whose energy fell to the rest level before it ends is at
                    // rest there, whichever the step that holds both (the energy never
                    // grows in contact): the sampling grid does not decide.
                    if in_contact && let Some(rest) = self.rest_within(&sol, e0, t, te, &xe) {
                        return Ok(Ok(rest));
                    }
                    // A contact cannot end before its penetration leaves rounding.
                    if in_contact && min_first == 0.0 {
                        let [_, accel] = self.jet::<2>(Signal::PenetrationRate, true, x0);
                        let rounding = 2.0 * rounding_time(&sol, x0, accel);
                        if te < rounding {
                            return Ok(Err(rounding));
                        }
                    }
                    return Ok(Ok(ScanEnd::Event(te, xe)));
                }
                self.watch_step(&sol, in_contact, &cur, &next, w);
            }
            let t_prev = t;
            cur = next;
            let (t, x) = (tn, xn);
            // Only while the bodies move apart (`δ̇ < 0`, which either bound needs at once
            // or soon) and the window's end is more than a step ahead.
            if let Some((scale, osc)) = &apart
                && x[3] < 0.0
                && window - t > 2.0 * h
                && self.apart_for_good(osc, &x, window - t, floor.max(w.stroke), *scale)
            {
                // Nothing can happen before the window's end: its state, as the last
                // step would have computed it.
                let xe = sol.state(window);
                w.see(self, false, &xe, true);
                return Ok(Ok(ScanEnd::Window(xe)));
            }
            if in_contact && let Some(rest) = self.rest_within(&sol, e0, t_prev, t, &x) {
                return Ok(Ok(rest));
            }
            // A settled contact (its impact's oscillation decayed below what decides its
            // signs) is jumped over as far as its modes' bound reaches.
            if in_contact
                && self.settle
                && steps % SETTLE_EVERY == SETTLE_EVERY - 1
                && let (PhaseSolution::Modal { modes, .. }, Some(p)) = (&sol, phasor.as_ref())
                && let Some(s) = self.settled_stretch(modes, gate, p, w, floor)
                && s > 2.0 * h
            {
                jump = Some(t + s);
            }
            // Once the fast oscillations have died out, the step may grow past their cap.
            if steps % 64 == 63 {
                hmax = step_cap(sol.live_frequency(t));
                if in_contact && jump.is_none() && steps >= SKIP_AFTER_STEPS {
                    jump = self
                        .quiet_stretch(&sol, gate, t, w)
                        .filter(|&s| s > 64.0 * hmax)
                        .map(|s| t + s);
                }
            }
            h = (2.0 * h).min(hmax);
            steps += 1;
            if budget.left == 0 {
                return Err(budget.refusal());
            }
            budget.left -= 1;
        }
        Ok(Ok(ScanEnd::Window(cur.x)))
    }
}

/// The exact engine (module doc): the linear contact of a scenario, each phase in closed
/// form.
pub struct ExactEngine {
    dynamics: Dynamics,
    /// The run's energy at the start (the scale of "at rest").
    e0: f64,
    budget: Budget,
    /// Whether the first contact phase keeps its roots for the next ones
    /// ([`ExactEngine::keeping_roots`]).
    keep_roots: bool,
    /// The contact phases' roots, once a phase in contact has kept them (every contact
    /// phase of a scenario has the same, [`ContactRoots`]).
    roots: Option<ContactRoots>,
    /// Whether contacts after the first find their extremes
    /// ([`ExactEngine::counting_later_contacts`]).
    later_extremes: bool,
}

impl ExactEngine {
    /// The engine of a (validated) scenario, with the run's horizon (`None`: the
    /// automatic one, [`Dynamics::auto_horizon`]).
    #[inline(always)]
    pub fn new(scenario: &Scenario, horizon: Option<f64>) -> Self {
        let dynamics = Dynamics::new(scenario);
        let automatic = horizon.is_none();
        let horizon = horizon.unwrap_or_else(|| dynamics.auto_horizon());
        Self::of(dynamics, scenario, horizon, automatic)
    }

    /// The engine of a (validated) scenario with a run's horizon of `horizon` s, which a
    /// refusal calls automatic or given as `automatic` says (the Runge–Kutta engine's
    /// phases apart, under its own horizon).
    pub(crate) fn with_horizon(scenario: &Scenario, horizon: f64, automatic: bool) -> Self {
        Self::of(Dynamics::new(scenario), scenario, horizon, automatic)
    }

    #[inline(always)]
    fn of(dynamics: Dynamics, scenario: &Scenario, horizon: f64, automatic: bool) -> Self {
        let v0 = scenario.target.approach_speed;
        let e0 = dynamics.energy_of(&RelativeState::new(0.0, 0.0, 0.0, v0), true);
        let budget = Budget {
            left: MAX_STEPS_PER_RUN,
            horizon,
            automatic,
        };
        ExactEngine {
            dynamics,
            e0,
            budget,
            keep_roots: false,
            roots: None,
            later_extremes: true,
        }
    }
}

impl ExactEngine {
    /// This engine, keeping the contact phases' roots from the first for the others and
    /// for [`ExactEngine::contact_roots`]: for a whole run, whose later contacts and first
    /// contact's averages reuse them. A first contact alone does not keep them (storing
    /// them costs it about 4 %).
    pub(crate) fn keeping_roots(self) -> Self {
        ExactEngine {
            keep_roots: true,
            ..self
        }
    }

    /// This engine, finding no extremes of the contacts after the first: their largest
    /// penetration and peak force are NaN, and their sticky test reads the samples alone;
    /// nor the hand's stroke after the first contact (the phases apart watch no rate,
    /// and the last flight ends as soon as no contact can follow).
    /// Each phase ends at the same event, to rounding, on a grid that may jump further
    /// where only the gate and the hand's velocity must keep their signs (rounding-level
    /// chatter may then end differently): for a run that reports only how many contacts
    /// there are (a sweep row).
    pub(crate) fn counting_later_contacts(self) -> Self {
        ExactEngine {
            later_extremes: false,
            ..self
        }
    }

    /// The contact phases' roots, once a phase in contact has been solved by an engine
    /// [`ExactEngine::keeping_roots`].
    pub(crate) fn contact_roots(&self) -> Option<ContactRoots> {
        self.roots
    }
}

impl Engine for ExactEngine {
    fn hand(&self) -> crate::model::Impedance {
        self.dynamics.scenario.hand
    }

    fn horizon(&self) -> f64 {
        self.budget.horizon
    }

    fn phase(
        &mut self,
        mode: Mode,
        _t: f64,
        y: &Y,
        window: f64,
        first_contact: bool,
        gap: Option<f64>,
        watch: &mut Watch,
    ) -> Result<PhaseEnd> {
        let in_contact = mode.in_contact();
        self.dynamics.extremes = !in_contact || first_contact || self.later_extremes;
        let banded = !in_contact && gap.is_some();
        // A run that counts its later contacts reports no stroke: after its first
        // contact, phases apart do not watch it, and no phase keeps below its record.
        self.dynamics.stroke = first_contact || self.later_extremes || banded;
        let floor = if self.dynamics.stroke {
            watch.stroke
        } else {
            f64::INFINITY
        };
        if in_contact && self.keep_roots && self.roots.is_none() {
            self.roots = Some(ContactRoots::new(&self.dynamics.scenario));
        }
        if let Some(depth) = gap {
            self.dynamics.band = depth;
        }
        let x = RelativeState::new(y[0], y[1], y[2], y[3]);
        // The scan watches the phase's own stroke (its skipped stretches are bounded
        // against the phase's records); the run's is the larger.
        let mut w = Watch {
            stroke: 0.0,
            ..*watch
        };
        let end = self.dynamics.scan_phase(
            self.roots.as_ref(),
            in_contact,
            banded,
            &x,
            window,
            self.e0,
            floor,
            &mut w,
            &mut self.budget,
        )?;
        *watch = Watch {
            stroke: watch.stroke.max(w.stroke),
            ..w
        };
        let y = |x: &RelativeState| [x[0], x[1], x[2], x[3]];
        Ok(match end {
            // The band crossed on the gap's side: the capture window's end.
            ScanEnd::Event(tau, xe) if banded && self.dynamics.branch(Signal::Band, &y(&xe)) => {
                PhaseEnd::Gap { tau, y: y(&xe) }
            }
            ScanEnd::Event(tau, xe) => PhaseEnd::Event {
                tau,
                y: y(&xe),
                next: if in_contact { Mode::Free } else { Mode::Active },
            },
            ScanEnd::Window(xe) => PhaseEnd::Window { y: y(&xe) },
            ScanEnd::AtRest(tau, xe) => PhaseEnd::AtRest { tau, y: y(&xe) },
        })
    }

    fn contact_extremes(&self, y0: &Y, watch: &Watch) -> (f64, f64) {
        // The contact just closed, by the phase that set `extremes`.
        if !self.dynamics.extremes {
            return (f64::NAN, f64::NAN);
        }
        (
            watch.peak_force.max(self.dynamics.force_of_array(y0)),
            watch.max_penetration,
        )
    }

    fn side_phase(
        &mut self,
        mode: Mode,
        t: f64,
        y: &Y,
        window: f64,
        gap: Option<f64>,
        watch: &mut Watch,
    ) -> Result<PhaseEnd> {
        // A budget of its own, and the extremes of the phase it repeats: the run's are
        // left as they were.
        let (run, extremes) = (self.budget.left, self.dynamics.extremes);
        self.budget.left = MAX_STEPS_PER_RUN;
        let end = self.phase(mode, t, y, window, false, gap, watch);
        (self.budget.left, self.dynamics.extremes) = (run, extremes);
        end
    }
}

/// The exact state (equilibrium point's frame) at run time `t` of the phase `segment` of
/// `scenario`, continued past its ends by the same closed form.
pub(crate) fn first_contact_state(scenario: &Scenario, segment: &Segment, t: f64) -> State {
    Dynamics::new(scenario).propagate(segment.in_contact, &segment.state, t - segment.start)
}

/// The averages of Eqs. (14) and (17) over the first contact (`duration` s from state
/// `x0`), from the exact state and force; the contact's solution from `roots` where given
/// (the scenario's own, [`ContactRoots::is_of`]).
pub(crate) fn first_contact_averages(
    scenario: &Scenario,
    roots: Option<&ContactRoots>,
    x0: &State,
    duration: f64,
) -> crate::virtual_mass::Averages {
    let nodes = FirstContactNodes::new(scenario, roots, x0);
    crate::virtual_mass::contact_averages_of_panels(duration, nodes)
}

/// The first contact's hand velocity and force at the nodes of the averages' panels
/// ([`first_contact_averages`]).
struct FirstContactNodes<'a> {
    contact: &'a crate::model::Contact,
    sol: PhaseSolution,
    /// `t_s`: up to it the Taylor polynomials `vel`, `force` in `t/t_s`.
    ts: f64,
    vel: [f64; ORIGIN_TERMS],
    force: [f64; ORIGIN_TERMS],
}

impl<'a> FirstContactNodes<'a> {
    fn new(scenario: &'a Scenario, roots: Option<&ContactRoots>, x0: &State) -> Self {
        // The first contact's closed form (docs/physics.md section 1) at each node, not
        // exp(A·t): the same exact solution, by its modes.
        let c = &scenario.contact;
        let start = RelativeState::new(x0[0], x0[1] - x0[0], x0[2], x0[3] - x0[2]);
        let sol = match roots {
            Some(roots) => PhaseSolution::in_contact(scenario, roots, &start),
            None => PhaseSolution::new(scenario, true, &start),
        };
        // Near the start the hand, from rest, moves like t² while its modes are each of the
        // size of v0: their sum keeps only an absolute accuracy, ε·v0, where the averages'
        // integrands (ratios of vanishing quantities) need each node's own relative one (an
        // undamped hand's averages did not converge). There, up to `t_s = 1/ρ` (`ρ` the
        // fastest |λ|), the state is the Taylor polynomial about t = 0 from the start state,
        // `Y(t) = Σ A'ⁿ·Y0·tⁿ/n!` (`ORIGIN_TERMS` terms, in `u = t/t_s`: nothing
        // overflows), whose terms carry no cancellation: its remainder is below
        // `(ρt)^N/N!·e^{ρt} ≤ e/N! < 1e-23` of the modes' size.
        let rho2 = sol
            .eigenvalues()
            .iter()
            .map(|l| l.norm_sqr())
            .fold(0.0, f64::max);
        let ts = 1.0 / rho2.sqrt();
        let mut z = [[0.0; 4]; ORIGIN_TERMS];
        if ts.is_finite() && ts > 0.0 {
            let [r0, r1] = &Dynamics::new(scenario).rows[1];
            z[0] = [start[0], start[1], start[2], start[3]];
            for n in 1..ORIGIN_TERMS {
                let (y, q) = (z[n - 1], ts / n as f64);
                z[n] = [
                    q * y[2],
                    q * y[3],
                    q * (r0[0] * y[0] + r0[1] * y[1] + r0[2] * y[2] + r0[3] * y[3]),
                    q * (r1[0] * y[0] + r1[1] * y[1] + r1[2] * y[2] + r1[3] * y[3]),
                ];
            }
        }
        let vel: [f64; ORIGIN_TERMS] = std::array::from_fn(|n| z[n][2]);
        let force: [f64; ORIGIN_TERMS] =
            std::array::from_fn(|n| c.stiffness * z[n][1] + c.damping * z[n][3]);
        FirstContactNodes {
            contact: c,
            sol,
            ts,
            vel,
            force,
        }
    }

    /// `v`, `f` at the panel's nodes `t`.
    #[inline(always)]
    fn sample_panel(&self, t: &PanelNodes, v: &mut PanelNodes, f: &mut PanelNodes) {
        let (c, sol, ts) = (self.contact, &self.sol, self.ts);
        // The nodes up to `t_s` (a prefix: the nodes increase) by the Taylor polynomials,
        // by Horner's rule for all of them at once (each node's own chain of products,
        // interleaved), the others from the modes.
        let near = t.iter().take_while(|&&tk| tk <= ts).count();
        let u: PanelNodes = std::array::from_fn(|k| t[k] / ts);
        let [pv, pf] = crate::virtual_mass::horner_at_nodes([&self.vel, &self.force], &u, near);
        v[..near].copy_from_slice(&pv[..near]);
        f[..near].copy_from_slice(&pf[..near]);
        for k in near..t.len() {
            let y = sol.state(t[k]);
            (v[k], f[k]) = (y[2], c.stiffness * y[1] + c.damping * y[3]);
        }
    }
}

impl crate::virtual_mass::PanelSampler for FirstContactNodes<'_> {
    #[inline(always)]
    fn sample(&mut self, t: &PanelNodes, v: &mut PanelNodes, f: &mut PanelNodes) {
        self.sample_panel(t, v, f)
    }
}

/// Terms of [`first_contact_averages`]'s Taylor polynomial about the contact's start.
const ORIGIN_TERMS: usize = 24;

/// A trace of the run `segments` of `scenario`, sampled every `step` seconds (checked by
/// the caller) with the segments' ends added.
pub(crate) fn trace(scenario: &Scenario, segments: &[Segment], step: f64) -> Vec<TraceRow> {
    let dyn_ = Dynamics::new(scenario);
    let u = scenario.equilibrium_velocity;
    let row = |t: f64, x: &State, in_contact: bool| {
        let force = if in_contact {
            dyn_.contact_force(x)
        } else {
            0.0
        };
        TraceRow::at(t, x, u, force, in_contact)
    };
    let mut out = Vec::new();
    for seg in segments {
        let phi = (dyn_.matrix(seg.in_contact) * step).exp();
        let mut k = (seg.start / step).ceil() as u64;
        out.push(row(seg.start, &seg.state, seg.in_contact));
        let mut tk = k as f64 * step;
        if tk <= seg.start {
            k += 1;
            tk = k as f64 * step;
        }
        let mut x = dyn_.propagate(seg.in_contact, &seg.state, tk - seg.start);
        while tk < seg.end {
            out.push(row(tk, &x, seg.in_contact));
            k += 1;
            tk = k as f64 * step;
            x = phi * x;
        }
        let xe = dyn_.propagate(seg.in_contact, &seg.state, seg.end - seg.start);
        out.push(row(seg.end, &xe, seg.in_contact));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`Dynamics::scan_phase`] of one phase (not banded) with fresh extremes and a whole
    /// run's budget: how it ended, the extremes and the sampling steps it took.
    fn scan(
        d: &Dynamics,
        in_contact: bool,
        x0: &RelativeState,
        window: f64,
        e0: f64,
        floor: f64,
    ) -> (Result<ScanEnd>, Watch, usize) {
        let mut w = Watch::default();
        let mut budget = Budget {
            left: MAX_STEPS_PER_RUN,
            horizon: 1e7,
            automatic: false,
        };
        let end = d.scan_phase(
            None,
            in_contact,
            false,
            x0,
            window,
            e0,
            floor,
            &mut w,
            &mut budget,
        );
        (end, w, MAX_STEPS_PER_RUN - budget.left)
    }

    #[test]
    fn a_slow_start_driven_in_by_the_hand_keeps_its_real_end() {
        // A contact that starts at δ̇0 = 1e-20 m/s with the hand displaced 1 mm (the Fig. 5
        // dynamics), so that the hand drives the penetration in (δ̈0 > 0): it is 1.19 µm
        // deep, far above rounding, long before δ̇0·t would be, and ends at 0.709 s. The
        // rounding-time retry (`rounding_time`) must not take that end for rounding.
        let d = Dynamics::new(&Scenario::paper_fig5());
        let x0 = RelativeState::new(1e-3, 0.0, 0.0, 1e-20);
        for window in [3.0, 10.0, 100.0] {
            let (end, w, _) = scan(&d, true, &x0, window, 1.0, 0.0);
            match end {
                Ok(ScanEnd::Event(te, _)) => {
                    assert!((te - 0.709).abs() < 1e-3, "{window}: ends at {te}");
                    assert!(w.max_penetration > 1e-6, "{window}: {w:?}");
                }
                Ok(_) => panic!("{window}: not an end"),
                Err(e) => panic!("{window}: {e}"),
            }
        }
    }

    /// Log-uniform draws in `[lo, hi)` from a seeded ChaCha8 stream.
    fn log_uniform_from(seed: u64) -> impl FnMut(f64, f64) -> f64 {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        move |lo, hi| rng.random_range(lo.ln()..hi.ln()).exp()
    }

    /// The Fig. 5 scenario with a log-uniform hand (`m_i` 0.1–1000 kg, `d_i` and `k_i`
    /// 0.01–10⁴), target mass (1–10⁴ kg), contact stiffness (100–10⁷ N/m) and contact
    /// damping (0.01 N·s/m to `max_damping`), drawn in that order.
    fn random_contact(log_uniform: &mut impl FnMut(f64, f64) -> f64, max_damping: f64) -> Scenario {
        let mut s = Scenario::paper_fig5().with_hand(crate::model::Impedance::new(
            log_uniform(1e-1, 1e3),
            log_uniform(1e-2, 1e4),
            log_uniform(1e-2, 1e4),
        ));
        s.target.mass = log_uniform(1e0, 1e4);
        s.contact.stiffness = log_uniform(1e2, 1e7);
        s.contact.damping = log_uniform(1e-2, max_damping);
        s
    }

    /// Uniform numbers in `[0, 1)` from a 64-bit linear congruential generator seeded with
    /// `seed`: the random cases of these tests, the same on every run.
    fn uniform_from(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn the_wide_vector_averages_are_the_same_bits() {
        // The averages' estimates compiled for AVX2 are the baseline build's, bit for bit,
        // with their error estimates, on 300 random first contacts and 1, 2 and 4 panels
        // (nothing to compare on a processor without AVX2): with the first contact's own
        // sampler, inlined into each build as in `first_contact_averages`.
        let mut log_uniform = log_uniform_from(3);
        // Comparisons of numbers (not of two equal reasons for `null`).
        let mut compared = 0;
        for case in 0..300 {
            let max_damping = if case % 3 == 0 { 0.011 } else { 1e4 };
            let s = random_contact(&mut log_uniform, max_damping);
            let c = crate::simulation::first_contact(&s, &Default::default()).unwrap();
            let Some(d) = c.duration else {
                continue;
            };
            let x0 = State::new(0.0, 0.0, 0.0, s.target.approach_speed);
            for panels in [1, 2, 4] {
                let nodes = FirstContactNodes::new(&s, None, &x0);
                let Some([built, wide]) =
                    crate::virtual_mass::averages_on_both_builds(d, panels, nodes)
                else {
                    eprintln!("no AVX2 and FMA here: no twin to compare");
                    return;
                };
                let bits = |r: &std::result::Result<
                    ((f64, f64), [f64; 2]),
                    crate::virtual_mass::Undefined,
                >| {
                    r.map(|((i, e), err)| [i, e, err[0], err[1]].map(f64::to_bits))
                };
                assert_eq!(bits(&built), bits(&wide), "{s:?} on {panels}");
                compared += usize::from(built.is_ok());
            }
        }
        assert!(compared > 500, "{compared}");
    }

    #[test]
    fn one_pass_averages_hold_a_tenth_of_the_tolerance() {
        // 1500 random first contacts (damped and nearly undamped contacts): where the
        // averages on two panels are taken on their own error estimates
        // ([`crate::virtual_mass::contact_averages_of_panels`]), they are within 1e-12 of
        // the averages on 512 panels (converged to 1e-14 against 256) — where the two-
        // estimate test alone, `P = 1` against `P = 2`, passed estimates up to 3e-11 off.
        // The same search with seeds 1–8 and 5000 contacts each: the worst accepted
        // 3.0e-13 off; with `INNER_SAFETY` 3, accepted 3e-11 off (nearly undamped).
        let mut log_uniform = log_uniform_from(1);
        let (mut accepted, mut worst) = (0, 0.0f64);
        for case in 0..1500 {
            let max_damping = if case % 3 == 0 { 0.011 } else { 1e4 };
            let s = random_contact(&mut log_uniform, max_damping);
            let c = crate::simulation::first_contact(&s, &Default::default()).unwrap();
            let (Some(d), false) = (c.duration, c.sticky) else {
                continue;
            };
            let x0 = State::new(0.0, 0.0, 0.0, s.target.approach_speed);
            let nodes = FirstContactNodes::new(&s, None, &x0);
            let on = |p| {
                crate::virtual_mass::averages_at(
                    d,
                    p,
                    |t: &PanelNodes, v: &mut PanelNodes, f: &mut PanelNodes| {
                        nodes.sample_panel(t, v, f)
                    },
                )
            };
            let Ok(((imp, energy), err)) = on(2) else {
                continue;
            };
            if err[0] > 1e-12 * imp.abs() || err[1] > 1e-12 * energy.abs() {
                continue;
            }
            let (Ok((fine, _)), Ok((finer, _))) = (on(256), on(512)) else {
                continue;
            };
            let off = |a: f64, b: f64| ((a - b) / b).abs();
            if off(fine.0, finer.0).max(off(fine.1, finer.1)) > 1e-14 {
                continue;
            }
            accepted += 1;
            worst = worst.max(off(imp, finer.0)).max(off(energy, finer.1));
            // The averages are these numbers.
            let avg = first_contact_averages(&s, None, &x0, d);
            assert_eq!((avg.impulse, avg.energy), (Ok(imp), Ok(energy)), "{s:?}");
        }
        assert!(accepted >= 200, "{accepted}");
        assert!(worst <= 1e-12, "{worst:e}");
    }

    #[test]
    fn first_contact_averages_match_the_matrix_exponential_at_every_node() {
        // The averages with the start's Taylor polynomial and the modal closed form
        // against the same quadrature on exp(A·t)·x0 at every node (the form before the
        // modal one): the same Ok/Err and the same numbers to the quadrature's 1e-11, for
        // the paper's hand, undamped (Fig. 9, d_c = 0: its averages did not converge on
        // the modal form alone), springless, free, heavily damped, stiff and a 1.5 t case.
        use crate::model::Impedance;
        let hands = [
            (10.0, 300.0, 50.0),
            (10.0, 0.0, 50.0),
            (10.0, 300.0, 0.0),
            (10.0, 0.0, 0.0),
            (15.0, 82799.3, 150000.0),
            (2.0, 5.0, 4e6),
            (774.0, 2902.0, 21224.0),
        ];
        let mut converged = 0;
        for (mi, di, ki) in hands {
            for (mt, kc, dc) in [(50.0, 5e4, 30.0), (50.0, 5e3, 0.0), (1500.0, 2e5, 300.0)] {
                let mut s = Scenario::paper_fig5().with_hand(Impedance::new(mi, di, ki));
                s.target.mass = mt;
                s.contact.stiffness = kc;
                s.contact.damping = dc;
                let c = crate::simulation::first_contact(&s, &Default::default()).unwrap();
                let (Some(d), false) = (c.duration, c.sticky) else {
                    continue;
                };
                let x0 = State::new(0.0, 0.0, 0.0, s.target.approach_speed);
                let new = first_contact_averages(&s, None, &x0, d);
                let dynamics = Dynamics::new(&s);
                let a = dynamics.contact;
                let old = crate::virtual_mass::contact_averages(d, |t| {
                    let x = (a * t).exp() * x0;
                    (x[2], dynamics.contact_force(&x))
                });
                let close = |a: crate::virtual_mass::Vmi, b: crate::virtual_mass::Vmi| match (a, b)
                {
                    (Ok(x), Ok(y)) => (x - y).abs() <= 1e-11 * y.abs(),
                    (x, y) => x == y,
                };
                assert!(close(new.impulse, old.impulse), "{s:?}: {new:?} vs {old:?}");
                assert!(close(new.energy, old.energy), "{s:?}: {new:?} vs {old:?}");
                converged += usize::from(new.energy.is_ok());
            }
        }
        assert!(converged >= 12, "{converged}");
    }

    #[test]
    fn an_expansion_apart_is_the_closed_form_to_rounding_within_its_reach() {
        // 600 log-uniform free hands — under-, over-, critically damped, springless and
        // undamped ones — from random states: across the expansion's reach about times
        // through the flight, its state is the closed form's to a few roundings of the
        // hand's state, and its roots of `ẋ_h` are the exact solution's.
        let mut log_uniform = log_uniform_from(17);
        let (mut roots, mut tried) = (0, 0);
        for case in 0..600 {
            let m = log_uniform(1e-1, 1e3);
            let (mut d, mut k) = (log_uniform(1e-2, 1e4), log_uniform(1e-2, 1e4));
            match case % 6 {
                0 => d = 2.0 * (k * m).sqrt(),
                1 => k = 0.0,
                2 => d = 0.0,
                3 => (d, k) = (0.0, 0.0),
                _ => {}
            }
            let s = Scenario::paper_fig5().with_hand(crate::model::Impedance::new(m, d, k));
            let dyn_ = Dynamics::new(&s);
            let x0 = RelativeState::new(
                log_uniform(1e-4, 1.0) - 0.5,
                -log_uniform(1e-5, 1e-1),
                log_uniform(1e-3, 1.0) - 0.5,
                log_uniform(1e-3, 1.0) - 0.5,
            );
            let sol = PhaseSolution::new(&s, false, &x0);
            let omega = (k / m).sqrt();
            let rho = omega + d / m;
            // A free mass (`ρ = 0`) moves uniformly: its expansion reaches everywhere, and
            // is tried over a second.
            let time = if rho > 0.0 { 1.0 / rho } else { 1.0 };
            for t0 in [0.0, 0.3, 1.0, 2.5].map(|u| u * time) {
                let y0 = sol.state(t0);
                let e = dyn_.expansion(&sol, false, t0, &y0).unwrap();
                let reach = e.reach_sqr.sqrt();
                let vel = y0[2].abs() + y0[3].abs() + omega * y0[0].abs();
                let pos = y0[0].abs() + y0[1].abs() + vel * time;
                for u in [-0.999, -0.5, -0.01, 0.01, 0.5, 0.999] {
                    let t = t0 + u * reach.min(time);
                    let (got, want) = (e.state(t).unwrap(), sol.state(t));
                    for j in 0..4 {
                        let scale = if j < 2 { pos } else { vel };
                        assert!(
                            (got[j] - want[j]).abs() <= 8.0 * f64::EPSILON * scale,
                            "{s:?} {x0:?} t={t:e} component {j}: {:e} vs {:e}",
                            got[j],
                            want[j]
                        );
                    }
                }
                assert!(reach.is_infinite() == (rho == 0.0), "{s:?}");
                if reach.is_finite() {
                    assert!(e.state(t0 + 1.01 * reach).is_none());
                }
            }
            if rho == 0.0 {
                continue;
            }
            // The first zero of ẋ_h, as exact as the rounding of the closed form lets a
            // root be: that of its modes, each of `(|ẋ_h(0)| + ρ·|x_h(0)|)·e^{Re λ·t}` times
            // `(|λ₁| + |λ₂|)/|λ₁ − λ₂|` (how much close roots make them cancel).
            let [l1, l2, ..] = sol.eigenvalues();
            let close = ((l1.norm() + l2.norm()) / (l1 - l2).norm().max(1e-300)).max(1.0);
            let noise =
                |t: f64| (x0[2].abs() + rho * x0[0].abs()) * (l1.re.max(l2.re) * t).exp() * close;
            let (n, found) = expansion_roots(&dyn_, &sol, false, Signal::HandVelocity, rho, noise);
            (tried, roots) = (tried + n, roots + found);
        }
        assert!(
            tried >= 300 && roots * 10 >= tried * 9,
            "{roots} of {tried} roots found"
        );
    }

    /// A Fig. 5 scenario under the force rule with hand `(m_i, d_i, k_i)`, target mass
    /// `mt` and contact `(k_c, d_c)`: the random searches' finds.
    fn force_rule_case(hand: [f64; 3], mt: f64, kc: f64, dc: f64) -> Scenario {
        let [mi, di, ki] = hand;
        let mut s = Scenario::paper_fig5().with_hand(crate::model::Impedance::new(mi, di, ki));
        s.target.mass = mt;
        s.contact.stiffness = kc;
        s.contact.damping = dc;
        s.contact.separation = crate::model::SeparationRule::Force;
        s
    }

    /// The first zero of `f` after `step`, found on a grid of `step` up to `limit` and
    /// refined by bisection: the closed form's own answer, without the scan.
    fn first_zero_on_grid(f: impl Fn(f64) -> f64, step: f64, limit: f64) -> f64 {
        let mut a = step;
        while f(a + step) > 0.0 {
            a += step;
            assert!(a < limit, "no zero on the grid");
        }
        let mut b = a + step;
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if f(m) > 0.0 { a = m } else { b = m }
        }
        b
    }

    /// A time in `(0, hi]` at which the apart phase `sol` (hand at `x_h0` at its start)
    /// only touches ([`touching`]), by bisection on the sign of `δ` from `hi`.
    fn touching_time(sol: &PhaseSolution, x_h0: f64, mut hi: f64) -> f64 {
        let mut lo = 0.0;
        while !(sol.state(hi)[1] > 0.0 && touching(&sol.state(hi), x_h0)) {
            let mid = 0.5 * (lo + hi);
            if sol.state(mid)[1] > 0.0 {
                hi = mid
            } else {
                lo = mid
            }
            assert!(hi - lo > 0.0, "no touching state");
        }
        hi
    }

    #[test]
    fn an_overdamped_contacts_force_dip_between_samples_ends_it() {
        // Found by a random search over over-damped contacts (every mode real, so no
        // oscillation caps the step): the force falls through 0 at about 1 s and
        // recovers to 6e-5 N by 1.4 s, inside one step whose ends both have `F > 0` and
        // `Ḟ` of one sign. The scan missed the dip and kept the contact for the whole
        // window; the contact ends at the force's first zero, which a dense grid of the
        // closed form finds independently.
        let s = force_rule_case(
            [95.02751822329523, 9345.46225258515, 13.781935503852354],
            618.7499688894718,
            5443996.740363513,
            528903.5105653837,
        );
        let x0 = RelativeState::new(
            -0.047437402616237447,
            0.0,
            -0.00788528277632664,
            0.01819856685836412,
        );
        let d = Dynamics::new(&s);
        let sol = PhaseSolution::new(&s, true, &x0);
        assert!(sol.eigenvalues().iter().all(|l| l.im == 0.0));
        // The first sign change of F on a grid of 1e-4 s, refined by bisection.
        let b = first_zero_on_grid(|t| d.force_of(&sol.state(t)), 1e-4, 5.0);
        assert!((0.5..2.0).contains(&b), "{b}");
        let e0 = d.energy_of(&x0, true);
        // Within a window of 100 s, and of the longest horizon (where every mode's
        // exponential underflows at the window's end).
        for window in [100.0, crate::limits::MAX_HORIZON] {
            let (end, _, _) = scan(&d, true, &x0, window, e0, 0.0);
            let Ok(ScanEnd::Event(te, xe)) = end else {
                panic!("window {window}: the contact did not end at the dip");
            };
            assert!((te - b).abs() <= 1e-9 * b, "window {window}: {te} vs {b}");
            assert!(d.force_of(&xe).abs() <= 1e-9, "{}", d.force_of(&xe));
        }
    }

    #[test]
    fn a_touch_within_rounding_is_not_a_contact_start() {
        // Apart, the Fig. 5 hand at 1 cm and the target approaching at 1 mm/s from 1 µm:
        // `δ` rises through 0 near 1 ms. A step ending where `δ` is within the positions'
        // rounding is a touch, not a crossing; one that starts touching and ends beyond
        // starts the contact at its start; one from below to beyond finds the zero of `δ`
        // as without the band.
        let s = Scenario::paper_fig5();
        let d = Dynamics::new(&s);
        let x0 = RelativeState::new(0.01, -1e-6, 0.0, 1e-3);
        let sol = PhaseSolution::new(&s, false, &x0);
        let hi = touching_time(&sol, x0[0], 0.01);
        let gate = Signal::Penetration;
        let at = |t: f64| d.sample(gate, false, t, sol.state(t));
        let (before, touch, beyond) = (at(0.5 * hi), at(hi), at(2.0 * hi));
        assert!(before.gate < 0.0 && touch.gate > 0.0 && beyond.gate > 1e-7);
        let h0 = Some(x0[0]);
        // Ending in a touch: nothing, where without the band it is a crossing.
        assert!(
            d.crossing_in_step(&sol, gate, false, true, h0, &before, &touch)
                .is_none()
        );
        assert!(
            d.crossing_in_step(&sol, gate, false, true, None, &before, &touch)
                .is_some()
        );
        // Starting in it: the contact starts at the step's start.
        let (t, x) = d
            .crossing_in_step(&sol, gate, false, true, h0, &touch, &beyond)
            .unwrap();
        assert_eq!((t, x[1]), (hi, touch.x[1]));
        // From below to beyond: the zero of `δ`, the same with or without the band.
        let with = d.crossing_in_step(&sol, gate, false, true, h0, &before, &beyond);
        let without = d.crossing_in_step(&sol, gate, false, true, None, &before, &beyond);
        assert_eq!(with.map(|c| c.0), without.map(|c| c.0));
        let (t, x) = with.unwrap();
        assert!(x[1] > 0.0 && (t - hi).abs() <= 1e-12, "{t} vs {hi}: {x:?}");
        // A step that starts touching and whose `δ` rises 1e-12 m beyond the band inside
        // it (the hand at −1 cm, at rest, pulled back at 0.05 m/s²) and ends below: the
        // contact starts at the step's start, not at the peak.
        let x0 = RelativeState::new(-0.01, -1e-20, 0.0, 10f64.sqrt() * 1e-7);
        let sol = PhaseSolution::new(&s, false, &x0);
        let delta = |t: f64| sol.state(t)[1];
        let hi = touching_time(&sol, x0[0], 1e-6);
        let at = |t: f64| d.sample(gate, false, t, sol.state(t));
        let h0 = Some(x0[0]);
        let (start, end) = (at(hi), at(2e-5));
        assert!(
            touching(&start.x, x0[0]) && end.gate < 0.0,
            "{start:?} {end:?}"
        );
        let peak = (0..100).map(|i| delta(2e-7 * i as f64)).fold(0.0, f64::max);
        assert!(peak > 5e-13, "{peak:e}");
        let (t, _) = d
            .crossing_in_step(&sol, gate, false, true, h0, &start, &end)
            .unwrap();
        assert_eq!(t, hi);
        // Without the band the same step's contact starts at the zero of `δ` in it: none
        // (it starts above 0), so at the dip's extreme.
        let (t, _) = d
            .crossing_in_step(&sol, gate, false, true, None, &start, &end)
            .unwrap();
        assert!(t > hi, "{t} vs {hi}");
    }

    #[test]
    fn a_force_dip_under_the_penetration_part_of_the_gate_ends_the_contact() {
        // Found by a random search over phases from random states: under the force
        // rule the gate is `min(δ, F)`, and here it reads `δ` (about 0.02 m) at every
        // sample while `F` (about 0.04 N at the samples) dips to −0.048 N between two of
        // them, 0.43 to 0.47 s, with both samples' `δ̇` negative: the scan saw no dip and
        // the contact ran on to `F`'s second zero at 0.85 s. The contact ends at the
        // force's first zero, which a grid of the closed form finds independently.
        let s = force_rule_case(
            [139.49642595316053, 1333.1951700436562, 18631.603163525786],
            1495.1876699400073,
            155.57707075638592,
            44.819743190377984,
        );
        let x0 = RelativeState::new(
            0.028786237271362453,
            0.0,
            -0.02495854869386803,
            0.0001379020691577478,
        );
        let d = Dynamics::new(&s);
        let sol = PhaseSolution::new(&s, true, &x0);
        let b = first_zero_on_grid(|t| d.force_of(&sol.state(t)), 1e-3, 2.0);
        assert!((0.4..0.5).contains(&b) && sol.state(b)[1] > 0.01, "{b}");
        let e0 = d.energy_of(&x0, true);
        // Both with and without the later contacts' extremes (the sweep's counting run):
        // with them the watched `Ḟ` already sends the step to the crossing search; only
        // without them do the samples' `Ḟ` and `quiet_to` decide.
        for extremes in [true, false] {
            let mut d = Dynamics::new(&s);
            d.extremes = extremes;
            let (end, _, _) = scan(&d, true, &x0, 10.0, e0, 0.0);
            let Ok(ScanEnd::Event(te, _)) = end else {
                panic!("extremes {extremes}: the contact did not end");
            };
            assert!(
                (te - b).abs() <= 1e-9 * b,
                "extremes {extremes}: {te} vs {b}"
            );
        }
    }

    #[test]
    fn exponential_sums_zeros_are_all_found() {
        // Sums with the most zeros their terms allow, built from their zeros: with
        // `λ = 0, −1, −2, −3` and `u = e^{−t}`, `f = Π (u − u_i)` has the zeros
        // `t_i = −ln u_i`; and sums with fewer terms or none in the window.
        let mut out = [0.0; 3];
        for zs in [[0.3, 1.1, 2.9], [0.01, 0.02, 0.03], [0.5, 5.0, 30.0]] {
            let u: Vec<f64> = zs.iter().map(|z: &f64| (-z).exp()).collect();
            // (u − u0)(u − u1)(u − u2) = u³ − e1·u² + e2·u − e3.
            let e1 = u[0] + u[1] + u[2];
            let e2 = u[0] * u[1] + u[0] * u[2] + u[1] * u[2];
            let e3 = u[0] * u[1] * u[2];
            let c = [-e3, e2, -e1, 1.0];
            let lambda = [0.0, -1.0, -2.0, -3.0];
            let n = exponential_sum_zeros(&c, &lambda, 100.0, &mut out);
            assert_eq!(n, 3, "{zs:?}: {out:?}");
            for (got, want) in out.iter().zip(&zs) {
                assert!((got - want).abs() <= 1e-9 * want, "{zs:?}: {out:?}");
            }
            // Only those inside the window.
            assert_eq!(
                exponential_sum_zeros(&c, &lambda, 0.5 * (zs[1] + zs[2]), &mut out),
                2
            );
        }
        // A window so long that every term underflows at its end.
        let n = exponential_sum_zeros(&[1.0, -2.0], &[-1.0, -2.0], 1e4, &mut out);
        assert!(n == 1 && (out[0] - 2f64.ln()).abs() <= 1e-12, "{out:?}");
        let zs = [0.3, 1.1, 2.9];
        let u: Vec<f64> = zs.iter().map(|z: &f64| (-z).exp()).collect();
        let c = [
            -u[0] * u[1] * u[2],
            u[0] * u[1] + u[0] * u[2] + u[1] * u[2],
            -(u[0] + u[1] + u[2]),
            1.0,
        ];
        assert_eq!(
            exponential_sum_zeros(&c, &[0.0, -1.0, -2.0, -3.0], 1e7, &mut out),
            3
        );
        assert_eq!(
            exponential_sum_zeros(&c, &[-1.0, -2.0, -3.0, -4.0], 1e7, &mut out),
            3
        );
        // Two terms of one sign: no zero; one term: none.
        assert_eq!(
            exponential_sum_zeros(&[1.0, 2.0], &[-1.0, -5.0], 10.0, &mut out),
            0
        );
        assert_eq!(exponential_sum_zeros(&[1.0], &[-1.0], 10.0, &mut out), 0);
        // e^{−t} − 2·e^{−2t}: one zero, at ln 2.
        assert_eq!(
            exponential_sum_zeros(&[1.0, -2.0], &[-1.0, -2.0], 10.0, &mut out),
            1
        );
        assert!((out[0] - 2f64.ln()).abs() <= 1e-12, "{out:?}");
    }

    #[test]
    fn a_dip_of_the_penetration_inside_a_step_is_found_as_brent_finds_it() {
        // Contacts from random states whose penetration oscillates about a slow mean: at
        // every step (a sixth of the fastest period) whose rates announce a dip toward 0,
        // the crossing (or none) from the root of δ̇ is the one a Brent minimization of δ
        // on the closed form brackets, the same step onto the new side.
        let mut log_uniform = log_uniform_from(23);
        let (mut dips, mut crossed) = (0, 0);
        for _ in 0..400 {
            let s = random_contact(&mut log_uniform, 1e2);
            let dyn_ = Dynamics::new(&s);
            let v = s.target.approach_speed;
            let x0 =
                RelativeState::new(0.0, log_uniform(1e-6, 1e-2), v, -v * log_uniform(1e-2, 1e1));
            let sol = PhaseSolution::new(&s, true, &x0);
            let eig = sol.eigenvalues();
            let (_, h) = step_scales(&eig);
            if !h.is_finite() {
                continue;
            }
            let gate = Signal::Penetration;
            let sample = |t: f64| dyn_.sample(gate, true, t, sol.state(t));
            for i in 0..60 {
                let (sa, sb) = (sample(i as f64 * h), sample((i + 1) as f64 * h));
                if sa.gate <= 0.0 {
                    break;
                }
                if sb.gate <= 0.0 || !dip_announced(sa.gate_rate, sb.gate_rate, false) {
                    continue;
                }
                // Brent's minimum of δ in the step, as the search before the root of δ̇.
                let (tm, fm) =
                    crate::numerics::brent_min(|t| sol.state(t)[1], sa.t, sb.t, 1e-15 * sb.t.abs());
                // Grazing dips (within rounding of 0) may go either way.
                if fm.abs() <= 1e-9 * sa.gate.abs().max(sb.gate.abs()) {
                    continue;
                }
                dips += 1;
                // The extreme itself: where Brent's minimum is, to the resolution a
                // minimum's time has (its value is second-order in the time's error).
                let (te, xe, de) = dyn_
                    .penetration_extreme(&sol, true, &sa, &sb)
                    .unwrap_or_else(|| panic!("{s:?} {x0:?} step {i}: no extreme"));
                assert!(
                    sa.t < te && te < sb.t && de == xe[1],
                    "{s:?} step {i}: {te}"
                );
                let PhaseSolution::Modal { modes, .. } = &sol else {
                    continue;
                };
                // The rounding of δ's modal sum at `t`.
                let rounding = |t: f64| -> f64 {
                    16.0 * f64::EPSILON
                        * (0..4)
                            .map(|k| {
                                modes.coef[0][k][1].hypot(modes.coef[1][k][1])
                                    * (modes.lambda[k].re * t).exp()
                            })
                            .sum::<f64>()
                };
                let curvature = dyn_.jet::<3>(gate, true, &xe)[2].abs();
                let noise = rounding(te);
                assert!(
                    (de - fm).abs() <= noise + 0.5 * curvature * (te - tm).powi(2),
                    "{s:?} step {i}: δ {de:e} at {te} vs {fm:e} at {tm}"
                );
                assert!(
                    (te - tm).abs() <= 1e-6 * (sb.t - sa.t),
                    "{s:?} step {i}: {te} vs {tm}"
                );
                let got = dyn_.crossing_in_step(&sol, gate, true, false, None, &sa, &sb);
                if fm > 0.0 {
                    assert!(
                        got.is_none(),
                        "{s:?} {x0:?} step {i}: {got:?}, minimum {fm:e}"
                    );
                    continue;
                }
                crossed += 1;
                let (t, x) = got.unwrap_or_else(|| panic!("{s:?} {x0:?} step {i}: none"));
                assert!(
                    x[1] <= 0.0 && t > sa.t && t <= tm,
                    "{s:?} step {i}: {t} {x:?}"
                );
                // The first zero in [a, tm], bracketed on the closed form.
                let want = halley_root(
                    |t| dyn_.jet::<3>(gate, true, &sol.state(t)),
                    sa.t,
                    tm,
                    sa.gate,
                    fm,
                    4.0 * f64::EPSILON * tm,
                    None,
                )
                .unwrap();
                // As exact as the rounding of δ's modal sum lets a root be (both nudged
                // onto the new side by at most a few of those roundings).
                let slope = dyn_.jet::<2>(gate, true, &sol.state(want))[1];
                let tol = 16.0 * f64::EPSILON * want + rounding(want) / slope.abs();
                assert!((t - want).abs() <= tol, "{s:?} step {i}: {t:e} vs {want:e}");
            }
        }
        assert!(
            dips >= 100 && crossed >= 20,
            "{dips} dips, {crossed} crossing"
        );
    }

    #[test]
    fn taylor_reach_keeps_the_remainder_factor_below_one_rounding() {
        let z: f64 = TAYLOR_REACH;
        assert!(z * z * z / 720.0 * z.sqrt().exp() <= f64::EPSILON);
        // Not needlessly short: 0.2 % further would break it.
        let z = 1.002 * z;
        assert!(z * z * z / 720.0 * z.sqrt().exp() > f64::EPSILON);
    }

    /// The first zero of `sig` (after it starts nonzero), bracketed on steps of `0.05/ρ`
    /// and solved by Halley on the exact solution, against the roots of expansions about
    /// three points around it within their reach, which must agree to the rounding
    /// `noise(t)` of the signal's closed form there: (tried, found by the expansion).
    fn expansion_roots(
        dyn_: &Dynamics,
        sol: &PhaseSolution,
        in_contact: bool,
        sig: Signal,
        rho: f64,
        noise: impl Fn(f64) -> f64,
    ) -> (usize, usize) {
        let value = |t: f64| dyn_.signal_value(sig, in_contact, &sol.state(t));
        let at = |i: usize| i as f64 * 0.05 / rho;
        let Some(i) = (1..400).find(|&i| value(at(i)) * value(0.0) <= 0.0) else {
            return (0, 0);
        };
        let (a, b) = (at(i - 1), at(i));
        let jet = |t: f64| dyn_.jet::<3>(sig, in_contact, &sol.state(t));
        let xtol = 4.0 * f64::EPSILON * b;
        let want = halley_root(jet, a, b, value(a), value(b), xtol, None).unwrap();
        let slope = dyn_.jet::<2>(sig, in_contact, &sol.state(want))[1];
        let tol = 4.0 * xtol + 16.0 * f64::EPSILON * noise(want) / slope.abs();
        let reach = (TAYLOR_REACH / rho.powi(2)).sqrt();
        let mut found = 0;
        for u in [-0.6, 0.3, 0.9] {
            let t0 = want + u * reach;
            let e = dyn_.expansion(sol, in_contact, t0, &sol.state(t0)).unwrap();
            if let Ok((got, _)) = e.root(dyn_, sig, (e.t0 - reach, e.t0 + reach), xtol) {
                assert!((got - want).abs() <= tol, "{sig:?}: {got:e} vs {want:e}");
                found += 1;
            }
        }
        (3, found)
    }

    #[test]
    fn an_expansion_is_the_closed_form_to_rounding_within_its_reach() {
        // 500 log-uniform contacts (as in phase.rs's root tests): at offsets across the
        // expansion's reach about times through the contact, its state is the closed
        // form's to a few roundings of the modal sum, and its roots are the exact
        // solution's (Halley on closed-form states).
        let mut log_uniform = log_uniform_from(11);
        let (mut modal, mut roots, mut tried) = (0, 0, 0);
        for _ in 0..500 {
            let s = random_contact(&mut log_uniform, 1e4);
            let dyn_ = Dynamics::new(&s);
            let x0 = RelativeState::new(0.0, 0.0, 0.0, s.target.approach_speed);
            let sol = PhaseSolution::new(&s, true, &x0);
            let PhaseSolution::Modal { modes, .. } = &sol else {
                continue;
            };
            let (lambda, coef) = (&modes.lambda, &modes.coef);
            modal += 1;
            // Mode k's part of component j at time t, |coef_kj·e^{λ_k t}|.
            let part = |k: usize, j: usize, t: f64| {
                coef[0][k][j].hypot(coef[1][k][j]) * (lambda[k].re * t).exp()
            };
            let omega = lambda.iter().map(|l| l.norm()).fold(0.0, f64::max);
            for t0 in [0.3, 1.0, 2.5].map(|u| u / omega) {
                let e = dyn_.expansion(&sol, true, t0, &sol.state(t0)).unwrap();
                let reach = e.reach_sqr.sqrt();
                for u in [-0.999, -0.5, -0.01, 0.01, 0.5, 0.999] {
                    let t = t0 + u * reach;
                    let (got, want) = (e.state(t).unwrap(), sol.state(t));
                    for j in 0..4 {
                        let rounding: f64 =
                            f64::EPSILON * (0..4).map(|k| part(k, j, t0)).sum::<f64>();
                        assert!(
                            (got[j] - want[j]).abs() <= 8.0 * rounding,
                            "{s:?} t={t:e} component {j}: {:e} vs {:e}",
                            got[j],
                            want[j]
                        );
                    }
                }
                assert!(e.state(t0 + 1.01 * reach).is_none());
            }
            // The first zero of δ̇ (the largest penetration), as exact as the rounding of
            // the modal sum lets a root be.
            let noise = |t: f64| (0..4).map(|k| part(k, 3, t)).sum::<f64>();
            let (n, found) =
                expansion_roots(&dyn_, &sol, true, Signal::PenetrationRate, omega, noise);
            (tried, roots) = (tried + n, roots + found);
        }
        assert!(modal >= 400, "{modal} modal contacts");
        assert!(roots * 10 >= tried * 9, "{roots} of {tried} roots found");
    }

    #[test]
    fn a_refusal_quotes_the_horizon_and_whether_it_was_automatic() {
        let auto = Budget {
            left: 0,
            horizon: 1.5e6,
            automatic: true,
        }
        .refusal()
        .to_string();
        assert!(
            auto.contains("automatic horizon of 1.5e6 s") && auto.contains("200× the slowest"),
            "{auto}"
        );
        let given = Budget {
            left: 0,
            horizon: 30.0,
            automatic: false,
        }
        .refusal()
        .to_string();
        assert!(given.contains("the horizon of 3e1 s given"), "{given}");
        assert!(!given.contains('\n'));
    }

    /// A locked pair whose contact ends after about 2100 swings (tests/hard_scenarios.rs,
    /// `locked_pair_whose_creep_ends_the_contact_matches_the_reference`): the scan skips
    /// most of them — fewer than half the 12 600 steps of a step-by-step scan — and ends
    /// where the gate reaches 0, with every skipped stretch's gate bound positive.
    #[test]
    fn a_locked_pair_skips_its_swings_and_still_finds_the_end() {
        use crate::model::{Contact, Impedance, Target};
        let s = Scenario::new(
            Impedance::new(2.0, 0.0, 3e4),
            Target::new(1.0, 0.1),
            Contact::new(2.5e3, 1e5, SeparationRule::Penetration),
        );
        let dyn_ = Dynamics::new(&s);
        let x0 = RelativeState::new(0.0, 0.0, 0.0, 0.1);
        let e0 = dyn_.energy_of(&x0, true);
        let (end, w, used) = scan(&dyn_, true, &x0, 1e7, e0, 0.0);
        let Ok(ScanEnd::Event(te, xe)) = end else {
            panic!("the contact must end");
        };
        assert!(used < 6300, "{used} steps");
        assert!((100.0..150.0).contains(&te), "end at {te} s");
        assert!(xe[1] <= 0.0 && xe[1] > -1e-12, "δ = {:e}", xe[1]);
        assert!(w.sticky);
        // Where a stretch is skipped the gate stays positive: dense samples of one.
        let sol = PhaseSolution::new(&s, true, &x0);
        let t = 10.0;
        let mut seen = w;
        seen.stroke = f64::INFINITY;
        seen.max_penetration = f64::INFINITY;
        seen.peak_force = f64::INFINITY;
        let stretch = dyn_
            .quiet_stretch(&sol, Signal::Penetration, t, &seen)
            .expect("the creep dominates 10 s in");
        assert!(stretch.is_finite() && t + stretch < te, "{stretch}");
        for i in 0..=200_000 {
            let tau = t + stretch * f64::from(i) / 200_000.0;
            assert!(sol.state(tau)[1] > 0.0, "δ ≤ 0 at {tau} s");
        }
    }

    /// A last flight: the hand relaxing from a push, the target moving away. With the
    /// stroke record above the hand's reach, the proof of separation clears the window
    /// after a few samples; with a record of 0 (nothing may be skipped) every step is
    /// sampled. The window's end state is the same to the bit.
    #[test]
    fn a_last_flight_is_cleared_early_and_ends_as_fully_sampled() {
        use crate::model::{Contact, Impedance, Target};
        for hand in [
            Impedance::new(10.0, 300.0, 50.0),
            Impedance::new(10.0, 20.0, 500.0),
        ] {
            let s = Scenario::new(
                hand,
                Target::new(50.0, 0.1),
                Contact::new(5e4, 30.0, SeparationRule::Penetration),
            );
            let dyn_ = Dynamics::new(&s);
            let x0 = RelativeState::new(3e-3, 0.0, -1e-2, -5e-2);
            let y = State::new(x0[0], x0[0] + x0[1], x0[2], x0[2] + x0[3]);
            let window = super::super::reach_time(&hand, &y);
            assert!(window.is_finite() && window > 0.0);
            let run = |floor: f64| {
                let (end, w, steps) = scan(&dyn_, false, &x0, window, 1.0, floor);
                let Ok(ScanEnd::Window(xe)) = end else {
                    panic!("the bodies stay apart");
                };
                (xe, steps, w.stroke.max(floor))
            };
            let (sampled, all, _) = run(0.0);
            let (cleared, few, stroke) = run(1.0);
            assert_eq!(
                sampled.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                cleared.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            );
            assert!(few <= all / 2, "{few} of {all} steps");
            assert_eq!(stroke, 1.0);
        }
    }

    /// Wherever [`Dynamics::apart_for_good`] clears a stretch, dense samples of the free
    /// motion over it keep `δ < 0` and `|x_h|` below the record: random hands (over- and
    /// underdamped, `k_i = 0`), states and windows.
    #[test]
    fn a_cleared_stretch_apart_holds_no_contact_on_dense_samples() {
        use crate::model::{Contact, Impedance, Target};
        let mut uniform = uniform_from(0x9e37_79b9_7f4a_7c15);
        let mut cleared = 0;
        for case in 0..3000 {
            let m = 0.5 + 20.0 * uniform();
            let d = [0.0, 2.0, 30.0, 500.0][case % 4] * uniform();
            let k = if case % 5 == 0 { 0.0 } else { 1e3 * uniform() };
            let hand = Impedance::new(m, d, k);
            let s = Scenario::new(
                hand,
                Target::new(5.0, 0.1),
                Contact::new(1e4, 10.0, SeparationRule::Penetration),
            );
            let dyn_ = Dynamics::new(&s);
            let x = RelativeState::new(
                0.02 * (uniform() - 0.5),
                -0.01 * uniform(),
                0.4 * (uniform() - 0.5),
                0.4 * (uniform() - 0.7),
            );
            let rest = 10.0 * uniform();
            let floor = 0.03 * uniform();
            let sol = PhaseSolution::new(&s, false, &x);
            let osc = sol.oscillator().expect("a phase apart");
            if !dyn_.apart_for_good(osc, &x, rest, floor, Dynamics::apart_scale(&x, rest)) {
                continue;
            }
            cleared += 1;
            for i in 0..=4000 {
                let y = sol.state(rest * f64::from(i) / 4000.0);
                assert!(y[1] < 0.0, "case {case}: δ = {:e}", y[1]);
                assert!(y[0].abs() < floor, "case {case}: x_h = {:e}", y[0]);
            }
        }
        assert!(cleared > 300, "{cleared} cleared");
    }

    /// A settled stretch keeps every sign it claims: dense samples of the gate and the
    /// watched rates over each stretch the Fig. 5 hands' long contacts jump (A from 0.25
    /// to 2), and of the values bounded instead, against their records. The contacts end
    /// where every step sampled ends them, within 4e-15 relative, with their extremes
    /// within 1e-14, in fewer steps (a third, at most, of a contact over 80).
    #[test]
    fn a_settled_stretch_keeps_its_signs_and_the_contact_ends_as_fully_sampled() {
        use crate::model::{Contact, Impedance, Target};
        let base = Scenario::paper_fig5();
        let mut scenarios: Vec<Scenario> = (1..=8)
            .map(|i| base.with_hand(base.hand.scaled(0.25 * f64::from(i))))
            .collect();
        for f in [0.1, 0.25, 0.5] {
            let mut h = base.hand;
            h.mass *= f;
            scenarios.push(base.with_hand(h));
        }
        let mut uniform = uniform_from(0x5851_f42d_4c95_7f2d);
        for _ in 0..60 {
            let lg = |lo: f64, hi: f64, u: f64| 10f64.powf(lo + (hi - lo) * u);
            scenarios.push(Scenario::new(
                Impedance::new(
                    lg(-0.5, 1.5, uniform()),
                    lg(0.0, 3.0, uniform()),
                    lg(0.0, 3.0, uniform()),
                ),
                Target::new(lg(0.0, 2.0, uniform()), 0.1),
                Contact::new(
                    lg(3.0, 5.0, uniform()),
                    lg(0.0, 3.0, uniform()),
                    SeparationRule::Penetration,
                ),
            ));
        }
        let mut long = 0;
        for (case, s) in scenarios.into_iter().enumerate() {
            let mut reference = Dynamics::new(&s);
            reference.settle = false;
            let dyn_ = Dynamics::new(&s);
            // The phases of the run, each from the fully sampled run's state.
            let mut x = RelativeState::new(0.0, 0.0, 0.0, s.target.approach_speed);
            let mut in_contact = true;
            let e0 = dyn_.energy_of(&x, true);
            for _ in 0..8 {
                let (Ok(ScanEnd::Event(t_ref, x_ref)), w_ref, all) =
                    scan(&reference, in_contact, &x, 50.0, e0, 0.0)
                else {
                    break;
                };
                let (Ok(ScanEnd::Event(t_new, _)), w_new, few) =
                    scan(&dyn_, in_contact, &x, 50.0, e0, 0.0)
                else {
                    panic!("{s:?}: the phase must end in an event too");
                };
                let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
                assert!(rel(t_new, t_ref) < 4e-15, "{s:?}: {t_new} vs {t_ref}");
                assert!(rel(w_new.stroke, w_ref.stroke) < 1e-14);
                assert!(rel(w_new.max_penetration, w_ref.max_penetration) < 1e-14);
                assert!(rel(w_new.peak_force, w_ref.peak_force) < 1e-14);
                assert_eq!(w_new.sticky, w_ref.sticky);
                if in_contact && all > 40 {
                    long += 1;
                    // The paper's family creeps; a random contact may oscillate throughout.
                    assert!(
                        case >= 11 || (few < all && (all < 80 || 3 * few <= all)),
                        "{few} of {all} steps"
                    );
                    // Every stretch a sample of the reference's grid would have jumped.
                    let sol = PhaseSolution::new(&s, true, &x);
                    let PhaseSolution::Modal { modes, .. } = &sol else {
                        panic!("a modal contact");
                    };
                    let mut seen = Watch::default();
                    for j in 1..400 {
                        let t = t_ref * f64::from(j) / 400.0;
                        let y = sol.state(t);
                        seen.see(&dyn_, true, &y, true);
                        let p = sol.phasors(t).unwrap();
                        let Some(stretch) =
                            dyn_.settled_stretch(modes, Signal::Penetration, &p, &seen, 0.0)
                        else {
                            continue;
                        };
                        let signs = |y: &RelativeState| {
                            let f_rate = dyn_.jet::<1>(Signal::ForceRate, true, y)[0];
                            [y[1] > 0.0, y[2] > 0.0, y[3] > 0.0, f_rate > 0.0]
                        };
                        let at = signs(&y);
                        let end = (t + stretch).min(t_ref);
                        for m in 1..=200 {
                            let z = sol.state(t + (end - t) * f64::from(m) / 200.0);
                            let now = signs(&z);
                            assert!(now[0], "δ ≤ 0 in a stretch");
                            for (q, bound) in [(1, 0), (2, 1), (3, 2)] {
                                if now[q] != at[q] {
                                    let (value, record) = match bound {
                                        0 => (z[0].abs(), seen.stroke),
                                        1 => (z[1], seen.max_penetration),
                                        _ => (dyn_.force_of(&z), seen.peak_force),
                                    };
                                    assert!(value <= record, "a rate changed sign past its record");
                                }
                            }
                        }
                    }
                }
                x = x_ref;
                in_contact = !in_contact;
            }
        }
        assert!(long >= 10, "{long} long contacts");
    }
}

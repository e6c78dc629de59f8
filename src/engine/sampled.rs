//! The realized hand (docs/physics.md section 11): a sampled forward-Euler impedance
//! controller with a delay line, commanding the velocity of an arm of mass `m_a` through
//! a servo of bandwidth `ω_s` (or an ideal servo), against the linear contact of Eq. (3).
//!
//! Between samples the phase is linear with a constant input: with the scaled state
//! `ẑ = [x_h, δ, s·ẋ_h, s·δ̇, s·w]` (`w = v_c − u`, `s` a power of two near the contact's
//! time scale, so that positions and velocities keep their precision), `dẑ/dt = B̂·ẑ`
//! and `ẑ(τ) = exp(B̂·τ)·ẑ(0)` exactly (nalgebra's scaling-and-squaring Padé
//! exponential). The driver ([`crate::simulation`]) ends each phase at the next sample
//! ([`Engine::next_sample`]) and calls [`Engine::sample`]; inside a phase the events and
//! extremes are looked for at grid points and found by root finding on the exact
//! solution.

use super::{Engine, Mode, PhaseEnd, Watch, Y};
use crate::controller::Controller;
use crate::error::{Error, Result};
use crate::model::{Impedance, Scenario, SeparationRule};
use nalgebra::{DMatrix, SMatrix, SVector};
use std::collections::VecDeque;

type M5 = SMatrix<f64, 5, 5>;
type V5 = SVector<f64, 5>;

/// The level of "at rest" of a realized run, relative to `v0` (docs/physics.md
/// section 11).
pub const REST_LEVEL: f64 = 1e-12;
/// Largest spectral radius counted as stable: an exact 1 (a hand without stiffness)
/// comes out of the eigenvalue computation within a few roundings of it.
pub const STABLE_RADIUS: f64 = 1.0 + 1e-9;
/// Largest state (m; scaled velocities, m) a realized run takes as not diverged.
const DIVERGED: f64 = 1e12;
/// Largest number of grid steps of one realized run before it is refused.
const MAX_STEPS_PER_RUN: usize = 5_000_000;
/// Largest one-period map apart whose modes bound the hand's reach: every map of an
/// allowed delay line (at most 100 periods, so at most 105 states) is within it. (It was
/// 16, which left a run with a delay line of more than 11 periods without the bound,
/// followed to rest, and refused at the step budget at a high control rate.)
const GAIN_DIMENSION: usize = 128;

/// The eigenvalues of a square matrix `m` by the real Schur form; where the QR
/// iteration stalls on it (a map with a pure delay line and a free hand can be such a
/// matrix: a few of its eigenvalues on one circle, symmetric enough to stall the shifts),
/// the same for `H·m·H`, `H` a fixed Householder reflection (an orthogonal similarity:
/// the same eigenvalues, to rounding). `None` if that stalls too.
pub(crate) fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<nalgebra::Complex<f64>>> {
    let of = |m: DMatrix<f64>| {
        nalgebra::Schur::try_new(m, f64::EPSILON, 100_000)
            .map(|s| s.complex_eigenvalues().iter().copied().collect())
    };
    of(m.clone())
        .or_else(|| of(reversed(m)))
        .or_else(|| of(reflected(m)))
}

/// `m` with its states in reverse order: a permutation similarity, so exactly the same
/// entries (an exact eigenvalue, a free hand's 1, stays exact).
fn reversed(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    DMatrix::from_fn(n, n, |i, j| m[(n - 1 - i, n - 1 - j)])
}

/// `H·m·H` for the Householder reflection `H = I − 2·v·vᵀ`, `v = (1, 2, …, n)/|·|`: an
/// orthogonal similarity under which no symmetry of the map's index structure survives.
fn reflected(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let v = nalgebra::DVector::from_fn(n, |i, _| (i + 1) as f64).normalize();
    let h = DMatrix::identity(n, n) - &v * v.transpose() * 2.0;
    &h * m * &h
}

/// The modes of the one-period map apart ([`SampledEngine::apart_modes`]).
struct Modes {
    /// Indices of `[ẑ, line]` the map keeps.
    keep: Vec<usize>,
    /// The row of `x_h` among them.
    position: usize,
    /// The rows of the velocities among them.
    velocities: Vec<usize>,
    /// `V`, the eigenvectors by column.
    vectors: DMatrix<nalgebra::Complex<f64>>,
    /// `V⁻¹`.
    inverse: DMatrix<nalgebra::Complex<f64>>,
    /// The eigenvalues `λ_i`.
    lambda: Vec<nalgebra::Complex<f64>>,
}

/// Bounds on the hand's motion apart ([`SampledEngine::apart_bounds`]), m and m/s.
struct ApartBounds {
    /// `x_h ≥ lower − j·creep` at the `j`-th sample on.
    lower: f64,
    /// The creep per period of that lower bound.
    creep: f64,
    /// `|x_h| ≤ upper` at every sample on.
    upper: f64,
    /// `max(|ẋ_h|, |v_c|) ≤ speed` from now on.
    speed: f64,
}
/// Grid points per half period of the fastest oscillation.
const POINTS_PER_HALF_PERIOD: f64 = 8.0;
/// Relative excess over the running record below which a stationary point between two
/// grid points is not refined: the cubic Hermite estimate of the extreme is within
/// `(π/8)⁴/384 ≈ 6e-5` of the oscillation's amplitude at the grid's spacing.
const REFINE_MARGIN: f64 = 1e-3;

/// The realized hand's engine of one scenario (with a controller, a linear contact).
pub struct SampledEngine {
    hand: Impedance,
    controller: Controller,
    target_mass: f64,
    stiffness: f64,
    damping: f64,
    separation: SeparationRule,
    v0: f64,
    period: f64,
    horizon: f64,
    /// The velocity scale `s`, s.
    s: f64,
    /// `B̂` apart and in contact.
    b: [M5; 2],
    /// Longest spacing of grid points, s.
    spacing: f64,
    /// Grid steps of a whole period, apart and in contact: `(step, exp(B̂·step), count)`,
    /// after the geometric steps from the sample ([`SampledEngine::start`]).
    full: [(f64, M5, usize); 2],
    /// The geometric steps after a sample, apart and in contact: `(end, exp(B̂·step))`.
    start: [Vec<(f64, M5)>; 2],
    /// `w = v_c − u`, m/s.
    w: f64,
    /// The delay line: the last `n_d` increments `T·q`, oldest first, m/s.
    line: VecDeque<f64>,
    /// Index of the next sample.
    k: u64,
    /// Whether the phase about to start begins at a sample.
    at_sample: bool,
    /// [`SampledEngine::apart_modes`], computed once, when a run apart first asks for
    /// its bound (a loop's radii alone, [`SampledEngine::realization`], need none).
    modes: std::cell::OnceCell<Option<Modes>>,
    /// Whether a run apart may end by the modal reach bound (else only at rest).
    reach_bound: bool,
    /// Whether the run separated by that bound (its stroke is then the run's so far).
    bounded: std::cell::Cell<bool>,
    /// The largest `|x_h|` seen so far in the run, m.
    stroke: f64,
    steps_left: usize,
    /// The step budget of the driver's side propagations (the capture sequence's).
    side_steps_left: usize,
}

impl SampledEngine {
    /// The engine of a validated scenario with a controller, and the run's horizon
    /// (`None`: automatic, docs/physics.md section 11).
    pub fn new(scenario: &Scenario, horizon: Option<f64>) -> Result<Self> {
        let controller = scenario.controller.ok_or_else(|| Error::Missing {
            field: "controller".into(),
            hint: "the realized hand needs a controller section or --control-rate".into(),
        })?;
        if let Some(law) = scenario.nonlinear_law() {
            return Err(Error::invalid(
                "contact.law",
                law.name(),
                "the linear contact in this engine: the realized hand through a non-linear \
                 law is the engine of engine/sampled_law.rs (docs/physics.md section 11)",
            ));
        }
        let c = &scenario.contact;
        let (mt, kc, dc) = (scenario.target.mass, c.stiffness, c.damping);
        let period = controller.period();
        let contact_time = (mt / kc).sqrt();
        let s = 2f64.powi(contact_time.log2().round() as i32);
        let b = [0.0, 1.0].map(|c| Self::matrix(&controller, mt, kc * c, dc * c, s));
        // The fastest oscillation of either phase sets the grid's spacing.
        let mut omega = (kc / mt).sqrt();
        for m in &b {
            match eigenvalues(&DMatrix::from_column_slice(5, 5, m.as_slice())) {
                Some(lambda) => {
                    for l in &lambda {
                        omega = omega.max(l.im.abs());
                    }
                }
                // Every |λ| is at most the largest absolute row sum: a finer grid than
                // needed, never a coarser one.
                None => {
                    let rows = (0..5).map(|r| (0..5).map(|j| m[(r, j)].abs()).sum::<f64>());
                    omega = omega.max(rows.fold(0.0, f64::max));
                }
            }
        }
        let spacing = (std::f64::consts::PI / (POINTS_PER_HALF_PERIOD * omega)).min(period);
        let servo_time = controller.servo.map_or(0.0, |sv| 1.0 / sv.bandwidth);
        let full = [0, 1].map(|i| {
            let n = (period / spacing).ceil().max(1.0);
            let step = period / n;
            (step, (b[i] * step).exp(), n as usize)
        });
        let start = [0, 1].map(|i| geometric_start(&b[i], full[i].0, servo_time));
        let ideal = crate::engine::exact::Dynamics::new(scenario).auto_horizon();
        let horizon = horizon.unwrap_or(automatic_horizon(ideal, &controller));
        let engine = SampledEngine {
            hand: scenario.hand,
            controller,
            target_mass: mt,
            stiffness: kc,
            damping: dc,
            separation: c.separation,
            v0: scenario.target.approach_speed,
            period,
            horizon,
            s,
            b,
            spacing,
            full,
            start,
            w: 0.0,
            line: std::iter::repeat_n(0.0, controller.delay as usize).collect(),
            k: 0,
            at_sample: false,
            modes: std::cell::OnceCell::new(),
            reach_bound: true,
            bounded: std::cell::Cell::new(false),
            stroke: 0.0,
            steps_left: MAX_STEPS_PER_RUN,
            side_steps_left: MAX_STEPS_PER_RUN,
        };
        Ok(engine)
    }

    /// `B̂` with contact stiffness `kc` and damping `dc` (0 apart), velocities scaled by `s`.
    fn matrix(c: &Controller, mt: f64, kc: f64, dc: f64, s: f64) -> M5 {
        // Unscaled rows of ẍ_h and δ̈ over [x_h, δ, ẋ_h, δ̇, w].
        let (acc_h, acc_d) = match c.servo {
            Some(sv) => {
                let (ws, ma) = (sv.bandwidth, sv.arm_mass);
                (
                    [0.0, kc / ma, -ws, dc / ma, ws],
                    [
                        0.0,
                        -kc * (1.0 / mt + 1.0 / ma),
                        ws,
                        -dc * (1.0 / mt + 1.0 / ma),
                        -ws,
                    ],
                )
            }
            None => ([0.0; 5], [0.0, -kc / mt, 0.0, -dc / mt, 0.0]),
        };
        let scale = [1.0, 1.0, s, s, s];
        let mut b = M5::zeros();
        b[(0, 2)] = 1.0 / s;
        b[(1, 3)] = 1.0 / s;
        for j in 0..5 {
            b[(2, j)] = s * acc_h[j] / scale[j];
            b[(3, j)] = s * acc_d[j] / scale[j];
        }
        b
    }

    fn scaled(&self, y: &Y) -> V5 {
        V5::new(y[0], y[1], self.s * y[2], self.s * y[3], self.s * self.w)
    }

    fn unscaled(&self, z: &V5) -> Y {
        [z[0], z[1], z[2] / self.s, z[3] / self.s]
    }

    /// The contact force of a scaled state in contact, N.
    fn force_of(&self, z: &V5) -> f64 {
        self.stiffness * z[1] + self.damping * z[3] / self.s
    }

    /// The contact force of an unscaled state in contact, N.
    fn force(&self, y: &Y) -> f64 {
        self.stiffness * y[1] + self.damping * y[3]
    }

    /// The controller's reading `q` (docs/physics.md section 11) in state `y` with contact
    /// force `f` (N; 0 apart), m/s².
    fn reading(&self, y: &Y, f: f64) -> f64 {
        (f - self.hand.damping * y[2] - self.hand.stiffness * y[0]) / self.hand.mass
    }

    /// Whether the hand is at rest in state `y` (docs/physics.md section 11): the hand
    /// and its command at rest, the controller's readings, the current one and those in
    /// the delay line, no longer moving it; in contact also the target at rest and the
    /// force not moving it.
    fn at_rest(&self, y: &Y, in_contact: bool) -> bool {
        self.at_rest_under(y, in_contact.then(|| self.force(y)))
    }

    /// [`SampledEngine::at_rest`] with the contact force `force` (N) in contact, `None`
    /// apart.
    pub(super) fn at_rest_under(&self, y: &Y, force: Option<f64>) -> bool {
        let level = REST_LEVEL * self.v0;
        let t = self.period;
        let hand = y[2].abs() <= level
            && self.w.abs() <= level
            && (t * self.reading(y, force.unwrap_or(0.0))).abs() <= level
            && self.line.iter().all(|r| r.abs() <= level);
        hand && force
            .is_none_or(|f| y[3].abs() <= level && (t * f / self.target_mass).abs() <= level)
    }

    /// Whether a free impedance hand (`k_i = d_i = 0`) apart in state `y` moves uniformly
    /// from now on: its servo has caught up with the command, and the readings still in
    /// the delay line (apart every new one is 0) no longer move it.
    fn drifting(&self, y: &Y) -> bool {
        let level = REST_LEVEL * self.v0;
        self.hand.damping == 0.0
            && self.hand.stiffness == 0.0
            && (y[2] - self.w).abs() <= level
            && self.line.iter().all(|r| r.abs() <= level)
    }

    /// The gate of a scaled state: positive exactly where the contact force acts
    /// (docs/physics.md section 2's rule).
    fn gate(&self, z: &V5) -> f64 {
        let d = z[1];
        match self.separation {
            SeparationRule::Force if self.damping > 0.0 => d.min(self.force_of(z)),
            _ => d,
        }
    }

    /// The rates watched in a phase: `[ẋ_h, δ̇, Ḟ]` of a scaled state, unscaled.
    fn rates(&self, i: usize, z: &V5) -> [f64; 3] {
        let dz = self.b[i] * z;
        let dd = z[3] / self.s;
        [
            z[2] / self.s,
            dd,
            self.stiffness * dd + self.damping * dz[3] / self.s,
        ]
    }

    /// The exact state `σ` after scaled state `z` in phase `i`.
    fn flow(&self, i: usize, z: &V5, sigma: f64) -> V5 {
        (self.b[i] * sigma).exp() * z
    }

    /// The first zero of `g` in `(0, span]` after scaled state `za` (phase `i`), from
    /// `g(za) = ga` and `g(end) = gb` of opposite signs (or `gb = 0`): Illinois' regula
    /// falsi on the exact solution, to rounding of the run time.
    fn root(
        &self,
        i: usize,
        za: &V5,
        span: f64,
        (ga, gb): (f64, f64),
        g: impl Fn(&Self, &V5) -> f64,
        t: f64,
    ) -> (f64, V5) {
        let (mut a, mut b, mut fa, mut fb) = (0.0, span, ga, gb);
        let mut zb = self.flow(i, za, span);
        let mut side = 0i8;
        let tol = 4.0 * f64::EPSILON * (t + span).abs().max(span);
        for _ in 0..100 {
            if fb == 0.0 || b - a <= tol {
                break;
            }
            let m = if fa != fb {
                (a - fa * (b - a) / (fb - fa)).clamp(a, b)
            } else {
                0.5 * (a + b)
            };
            let m = if m <= a || m >= b { 0.5 * (a + b) } else { m };
            let zm = self.flow(i, za, m);
            let fm = g(self, &zm);
            if (fm > 0.0) == (fb > 0.0) {
                (b, fb, zb) = (m, fm, zm);
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            } else {
                (a, fa) = (m, fm);
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            }
        }
        (b, zb)
    }

    /// Takes the extremes between grid points `(a, za)` and `(b, zb)` of phase `i` into
    /// `watch`: the stroke at a stationary point of `x_h`, in contact the peak force and
    /// the largest penetration at theirs, located where the cubic Hermite estimate could
    /// set a record.
    fn extremes(&self, i: usize, (a, za): (f64, &V5), (b, zb): (f64, &V5), watch: &mut Watch) {
        let (ra, rb) = (self.rates(i, za), self.rates(i, zb));
        let h = b - a;
        let contact = i == 1;
        // (value, its rate) at both ends of each watched quantity, and the record.
        let x = [(za[0], ra[0], zb[0], rb[0]), (za[1], ra[1], zb[1], rb[1])];
        let stroke_turns = ra[0] != 0.0 && rb[0] != 0.0 && (ra[0] > 0.0) != (rb[0] > 0.0);
        if stroke_turns {
            let (xa, va, xb, vb) = x[0];
            if hermite_extreme(xa, va, xb, vb, h).abs() >= watch.stroke * (1.0 - REFINE_MARGIN) {
                let (_, z) = self.root(i, za, h, (ra[0], rb[0]), |e, z| z[2] / e.s, a);
                watch.stroke = watch.stroke.max(z[0].abs());
            }
        }
        if contact {
            if ra[1] > 0.0 && rb[1] <= 0.0 {
                let (da, dda, db, ddb) = x[1];
                if hermite_extreme(da, dda, db, ddb, h)
                    >= watch.max_penetration * (1.0 - REFINE_MARGIN)
                {
                    let (_, z) = self.root(i, za, h, (ra[1], rb[1]), |e, z| z[3] / e.s, a);
                    watch.max_penetration = watch.max_penetration.max(z[1]);
                }
            }
            if ra[2] > 0.0 && rb[2] <= 0.0 {
                let (fa, fb) = (self.force_of(za), self.force_of(zb));
                if hermite_extreme(fa, ra[2], fb, rb[2], h)
                    >= watch.peak_force * (1.0 - REFINE_MARGIN)
                {
                    let (_, z) = self.root(i, za, h, (ra[2], rb[2]), |e, z| e.rates(1, z)[2], a);
                    watch.peak_force = watch.peak_force.max(self.force_of(&z));
                }
            }
        }
    }

    /// Takes grid point `z` into `watch`.
    fn see(&self, i: usize, z: &V5, watch: &mut Watch) {
        watch.stroke = watch.stroke.max(z[0].abs());
        if i == 1 {
            let f = self.force_of(z);
            watch.peak_force = watch.peak_force.max(f);
            watch.max_penetration = watch.max_penetration.max(z[1]);
            let v = z[2];
            if v > 0.0 {
                watch.hand_pushed = true;
            } else if v < 0.0 && watch.hand_pushed {
                watch.sticky = true;
            }
        }
    }

    /// The one-period map of the sampled loop in phase `i` (0 apart, 1 in contact),
    /// from just after one sample to just after the next, over the scaled state and the
    /// delay line (oldest reading last): in contact all of it, apart the hand, its
    /// command and the delay line (the target's free flight left out); with the ideal
    /// servo on the subspace `ẋ_h = v_c`, which the loop keeps (the velocity's column
    /// added into the command's, its row and column dropped: the 5-state form's neutral
    /// mode `ẋ_h − v_c` left out). Returns the map and the kept indices of
    /// `[ẑ, line]`.
    fn period_map(&self, i: usize) -> (DMatrix<f64>, Vec<usize>) {
        let n = self.controller.delay as usize;
        let t = self.period;
        let phi = (self.b[i] * t).exp();
        // The reading's row over ẑ (scaled: s·T·q, the command's increment scaled).
        let (kc, dc) = if i == 1 {
            (self.stiffness, self.damping)
        } else {
            (0.0, 0.0)
        };
        let h = &self.hand;
        let q = [
            -h.stiffness / h.mass,
            kc / h.mass,
            -h.damping / h.mass / self.s,
            dc / h.mass / self.s,
            0.0,
        ];
        let c: Vec<f64> = q.iter().map(|v| self.s * t * v).collect();
        // Where the applied increment goes: the command, and with the ideal servo the
        // hand's velocity (up) and the penetration rate (down).
        let ideal = self.controller.servo.is_none();
        let mut e = [0.0, 0.0, 0.0, 0.0, 1.0];
        if ideal {
            e[2] = 1.0;
            e[3] = -1.0;
        }
        let dim = 5 + n;
        let mut m = DMatrix::<f64>::zeros(dim, dim);
        // c·Φ, the reading at the next sample.
        let cphi: Vec<f64> = (0..5)
            .map(|j| (0..5).map(|l| c[l] * phi[(l, j)]).sum())
            .collect();
        for r in 0..5 {
            for j in 0..5 {
                m[(r, j)] = phi[(r, j)];
            }
        }
        if n == 0 {
            for r in 0..5 {
                for j in 0..5 {
                    m[(r, j)] += e[r] * cphi[j];
                }
            }
        } else {
            for r in 0..5 {
                m[(r, 5 + n - 1)] += e[r];
            }
            for j in 0..5 {
                m[(5, j)] = cphi[j];
            }
            for l in 1..n {
                m[(5 + l, 5 + l - 1)] = 1.0;
            }
        }
        if ideal {
            for r in 0..dim {
                m[(r, 4)] += m[(r, 2)];
            }
        }
        let keep: Vec<usize> = (0..dim)
            .filter(|&j| !(ideal && j == 2) && (i == 1 || (j != 1 && j != 3)))
            .collect();
        (m.select_rows(&keep).select_columns(&keep), keep)
    }

    /// The spectral radii of the one-period maps in contact and apart
    /// (docs/physics.md section 11).
    pub fn realization(&self) -> Result<(f64, f64)> {
        let mut radius = [0.0; 2];
        let hand = self.hand();
        for (i, r) in radius.iter_mut().enumerate() {
            if i == 0 && hand.damping == 0.0 && hand.stiffness == 0.0 {
                // A free hand apart reads 0 at every sample: its position and command
                // are a Jordan block of eigenvalue 1 exactly (docs/physics.md section
                // 11), the delay line is nilpotent and the servo's lag decays. A
                // computed defective 1 is only within √ε of it.
                *r = 1.0;
                continue;
            }
            let (sub, _) = self.period_map(i);
            let lambda = eigenvalues(&sub).ok_or_else(|| Error::Numerical {
                what: "realization",
                message: "the one-period map's eigenvalues did not converge".into(),
            })?;
            *r = lambda.iter().map(|l| l.norm()).fold(0.0, f64::max);
        }
        Ok((radius[1], radius[0]))
    }

    /// The modes of the one-period map apart ([`SampledEngine::period_map`]), for the
    /// hand's reach bound: `M = V·Λ·V⁻¹`, each eigenvector from the null space of
    /// `M − λ·I` (its smallest singular vector). `None` when an eigenvalue lies outside
    /// the unit circle, the map is larger than [`GAIN_DIMENSION`], or
    /// `V` is too ill-conditioned for the bound to mean anything (a defective map:
    /// a repeated mode).
    fn apart_modes(&self) -> Option<Modes> {
        use nalgebra::Complex;
        let (m, keep) = self.period_map(0);
        let n = m.nrows();
        if n > GAIN_DIMENSION {
            return None;
        }
        let lambda = eigenvalues(&m)?;
        // The bounds below need every |λ| ≤ 1 exactly (a mode of 1 + 1e-16 could grow
        // over enough periods): a loop with a neutral mode is left to the rest tests.
        if lambda.iter().any(|l| l.norm() > 1.0) {
            return None;
        }
        let mc: DMatrix<Complex<f64>> = m.map(|v| Complex::new(v, 0.0));
        let mut v = DMatrix::<Complex<f64>>::zeros(n, n);
        for (i, l) in lambda.iter().enumerate() {
            let a = &mc - DMatrix::<Complex<f64>>::identity(n, n) * *l;
            let svd = a.svd(false, true);
            let vt = svd.v_t?;
            let (k, _) = svd
                .singular_values
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))?;
            for r in 0..n {
                v[(r, i)] = vt[(k, r)].conj();
            }
        }
        let sv = v.clone().svd(false, false).singular_values;
        let (hi, lo) = (sv.max(), sv.min());
        if lo.is_nan() || lo <= 1e-8 * hi {
            return None;
        }
        let inverse = v.clone().try_inverse()?;
        // Rows of x_h and of the velocities (ẋ_h with a servo, v_c) among the kept.
        let pos = |j: usize| keep.iter().position(|&k| k == j);
        Some(Modes {
            position: pos(0)?,
            velocities: [pos(2), pos(4)].into_iter().flatten().collect(),
            keep,
            vectors: v,
            inverse,
            lambda,
        })
    }

    /// Bounds on the hand's motion from state `y` apart on, from the modal coordinates
    /// `c = V⁻¹·s` of the kept scaled state `s` ([`SampledEngine::apart_modes`]): at the
    /// `j`-th sample on, `x_h = Σ p_i·λ_i^j` with `p_i = c_i·V_(x,i)` and every
    /// `|λ_i| ≤ 1`. A real mode `λ ∈ (0, 1]` with a real `p > 0` keeps
    /// `p·λ^j ≥ p·(1 − j·(1 − λ))` (Bernoulli), one with `p < 0` keeps `p·λ^j ≥ p`; any
    /// other `|p·λ^j| ≤ |p|`. So `x_h ≥ lower − j·creep` and `|x_h| ≤ upper` at the
    /// samples, and between them the hand moves at most `T·speed`, `speed` bounding
    /// `max(|ẋ_h|, |v_c|)` the same way. A relative slack of 1e-9 covers the rounding
    /// of `c`.
    fn apart_bounds(&self, y: &Y) -> Option<ApartBounds> {
        let modes = self.modes.get_or_init(|| self.apart_modes()).as_ref()?;
        let z = self.scaled(y);
        let full: Vec<f64> = z
            .iter()
            .copied()
            // The newest reading first, as in the map.
            .chain(self.line.iter().rev().map(|r| self.s * r))
            .collect();
        let state = nalgebra::DVector::from_iterator(
            modes.keep.len(),
            modes
                .keep
                .iter()
                .map(|&j| nalgebra::Complex::new(full[j], 0.0)),
        );
        let c = &modes.inverse * state;
        let scale = full.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let slack = |v: f64| v * (1.0 + 1e-9) + 1e-15 * scale;
        let magnitude = |row: usize| -> f64 {
            (0..c.len())
                .map(|i| c[i].norm() * modes.vectors[(row, i)].norm())
                .sum()
        };
        let speed = slack(
            modes
                .velocities
                .iter()
                .map(|&r| magnitude(r))
                .fold(0.0, f64::max)
                / self.s,
        );
        let (mut lower, mut creep) = (0.0, 0.0);
        for i in 0..c.len() {
            let p = c[i] * modes.vectors[(modes.position, i)];
            let l = modes.lambda[i];
            let real = l.im.abs() <= 1e-12 * l.norm() && l.re > 0.0;
            if real && p.im.abs() <= 1e-12 * p.norm() {
                if p.re > 0.0 {
                    lower += p.re;
                    creep += p.re * (1.0 - l.re);
                } else {
                    lower += p.re;
                }
            } else {
                lower -= p.norm();
            }
        }
        let err = slack(magnitude(modes.position)) - magnitude(modes.position);
        Some(ApartBounds {
            lower: lower - err,
            creep: slack(creep),
            upper: slack(magnitude(modes.position)),
            speed,
        })
    }

    /// The same engine without the modal reach bound apart: the run then separates only
    /// at rest (for the tests that hold the bound to the run it shortens).
    #[cfg(test)]
    pub(crate) fn without_reach_bound(mut self) -> Self {
        self.reach_bound = false;
        self
    }

    /// The period `T`, s.
    pub fn period(&self) -> f64 {
        self.period
    }
}

/// The geometric steps after a sample in a phase of matrix `b` whose first grid step is
/// `step`: points at `step·2^-j` down to about a quarter of the servo's time, so that
/// its transient's turning points are seen; `(end, exp(b·(end − previous end)))`.
fn geometric_start(b: &M5, step: f64, servo_time: f64) -> Vec<(f64, M5)> {
    if servo_time <= 0.0 || step <= 0.25 * servo_time {
        return Vec::new();
    }
    let levels = ((4.0 * step / servo_time).log2().ceil() as i32).clamp(1, 60);
    let mut ends: Vec<f64> = (1..=levels).rev().map(|j| step * 2f64.powi(-j)).collect();
    ends.push(step);
    let mut out = Vec::with_capacity(ends.len());
    let mut prev = 0.0;
    for e in ends {
        out.push((e, (b * (e - prev)).exp()));
        prev = e;
    }
    out
}

/// The extreme value of the cubic Hermite interpolant of `(f_a, f'_a)`, `(f_b, f'_b)`
/// over a step of `h` at its stationary point inside (the larger end value if none).
fn hermite_extreme(fa: f64, da: f64, fb: f64, db: f64, h: f64) -> f64 {
    // p(s) = fa + da·h·s + c2·s² + c3·s³ on s ∈ [0, 1].
    let (ma, mb) = (da * h, db * h);
    let c2 = 3.0 * (fb - fa) - 2.0 * ma - mb;
    let c3 = 2.0 * (fa - fb) + ma + mb;
    let p = |s: f64| fa + s * (ma + s * (c2 + s * c3));
    // p'(s) = ma + 2·c2·s + 3·c3·s².
    let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, ma);
    let mut best = if fa.abs() > fb.abs() { fa } else { fb };
    let mut take = |s: f64| {
        if (0.0..=1.0).contains(&s) {
            let v = p(s);
            if v.abs() > best.abs() {
                best = v;
            }
        }
    };
    if qa.abs() < 1e-300 {
        if qb != 0.0 {
            take(-qc / qb);
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let r = disc.sqrt();
            take((-qb + r) / (2.0 * qa));
            take((-qb - r) / (2.0 * qa));
        }
    }
    best
}

impl Engine for SampledEngine {
    const DURATION_FROM_CLOCK: bool = true;
    // A phase per control period: no closed form per segment to keep (no trace).
    const SEGMENTS: bool = false;

    fn hand(&self) -> Impedance {
        self.hand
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
        _first_contact: bool,
        gap: Option<f64>,
        watch: &mut Watch,
    ) -> Result<PhaseEnd> {
        if let Some(depth) = gap.filter(|_| mode == Mode::Free) {
            return self.phase_to_gap(t, y, window, depth, watch);
        }
        let i = usize::from(mode.in_contact());
        let starts_at_sample = std::mem::take(&mut self.at_sample);
        if i == 1 && self.at_rest(y, true) {
            return Ok(PhaseEnd::AtRest { tau: 0.0, y: *y });
        }
        if i == 1 {
            let z = self.scaled(y);
            // The ideal servo's jump at a sample can raise the force (by −d_c·Δv_c): the
            // start of a phase in contact is one of its points.
            self.see(i, &z, watch);
            // Under the force rule the jump can also take the force below 0 with δ > 0:
            // the contact ends there.
            if self.gate(&z) < 0.0 {
                return Ok(PhaseEnd::Event {
                    tau: 0.0,
                    y: *y,
                    next: Mode::Free,
                });
            }
        }
        // The grid: after a sample the geometric steps, then whole steps; a phase of
        // another length (after an event) its own whole steps.
        let whole_period = (window - self.period).abs() <= 4.0 * f64::EPSILON * (t + window);
        let own;
        let (steps, step, phi, count): (&[(f64, M5)], f64, &M5, usize) =
            if whole_period && starts_at_sample {
                let (step, ref phi, count) = self.full[i];
                let start = &self.start[i][..];
                (start, step, phi, count)
            } else {
                let n = (window / self.spacing).ceil().max(1.0);
                let step = window / n;
                own = (self.b[i] * step).exp();
                (&[][..], step, &own, n as usize)
            };
        let mut za = self.scaled(y);
        let mut a = 0.0;
        let mut ga = self.gate(&za);
        let rising = i == 0;
        let total = steps.len() + if steps.is_empty() { count } else { count - 1 };
        if total > self.steps_left {
            return Err(Error::Numerical {
                what: "simulation",
                message: format!(
                    "the realized run needs more than {MAX_STEPS_PER_RUN} grid steps within \
                     its horizon of {} s (one or more per control period, the run followed \
                     until the hand rests or provably cannot reach the target again); give a \
                     shorter --horizon",
                    crate::error::number(self.horizon)
                ),
            });
        }
        self.steps_left -= total;
        for j in 0..total {
            let (b, zb) = if j < steps.len() {
                (steps[j].0, steps[j].1 * za)
            } else if j + 1 == total {
                (window, phi * za)
            } else {
                let b = if steps.is_empty() {
                    (j + 1) as f64 * step
                } else {
                    (j - steps.len() + 2) as f64 * step
                };
                (b, phi * za)
            };
            if !zb.iter().all(|v| v.is_finite() && v.abs() <= DIVERGED) {
                return Err(Error::Numerical {
                    what: "realized run",
                    message: format!(
                        "the sampled loop diverged at t = {} s (a state beyond {DIVERGED:e} \
                         in m or m/s); its one-period map is unstable",
                        crate::error::number(t + b)
                    ),
                });
            }
            let h = b - a;
            let gb = self.gate(&zb);
            // A contact's start or end at the gate's crossing; apart also a graze between
            // the grid points, where δ turns above 0.
            let mut crossing = if rising { gb > 0.0 } else { gb <= 0.0 };
            let (mut span, mut g_end) = (h, gb);
            if rising && !crossing {
                let (ra, rb) = (za[3], zb[3]);
                if ra > 0.0 && rb <= 0.0 {
                    let (sm, zm) = self.root(i, &za, h, (ra, rb), |_, z| z[3], t + a);
                    let gm = self.gate(&zm);
                    if gm > 0.0 {
                        (crossing, span, g_end) = (true, sm, gm);
                    }
                }
            }
            if crossing {
                let (tau, ze) = self.root(i, &za, span, (ga, g_end), |e, z| e.gate(z), t + a);
                self.extremes(i, (a, &za), (a + tau, &ze), watch);
                self.see(i, &ze, watch);
                let next = if rising { Mode::Active } else { Mode::Free };
                self.stroke = self.stroke.max(watch.stroke);
                return Ok(PhaseEnd::Event {
                    tau: a + tau,
                    y: self.unscaled(&ze),
                    next,
                });
            }
            self.extremes(i, (a, &za), (b, &zb), watch);
            self.see(i, &zb, watch);
            (a, za, ga) = (b, zb, gb);
        }
        self.stroke = self.stroke.max(watch.stroke);
        Ok(PhaseEnd::Window {
            y: self.unscaled(&za),
        })
    }

    fn contact_extremes(&self, y0: &Y, watch: &Watch) -> (f64, f64) {
        (watch.peak_force.max(self.force(y0)), watch.max_penetration)
    }

    fn next_sample(&self) -> Option<f64> {
        Some((self.k as f64 + self.controller.phase) * self.period)
    }

    fn sample(&mut self, y: &Y, in_contact: bool) -> Y {
        let f = if in_contact { self.force(y) } else { 0.0 };
        self.sample_under(y, f)
    }

    fn reach_time(&self, y: &Y) -> f64 {
        // At rest, or a free hand drifting uniformly at its command: a target no faster
        // never comes back.
        if (self.at_rest(y, false) || self.drifting(y)) && y[3] <= 0.0 {
            self.bounded.set(false);
            return 0.0;
        }
        // A target moving away faster than the hand can creep after it, below the
        // hand's lower bound, with the hand's excursions within the stroke so far: no
        // contact can come, nor a longer stroke ([`SampledEngine::apart_bounds`]).
        // The map runs from just after one sample to just after the next: only then.
        let target_velocity = y[2] + y[3];
        if let Some(b) = self
            .apart_bounds(y)
            .filter(|_| self.at_sample && self.reach_bound)
            && target_velocity <= 0.0
            && y[0] + y[1] < b.lower - self.period * b.speed
            && b.creep <= -target_velocity * self.period
            && b.upper + self.period * b.speed <= self.stroke
        {
            self.bounded.set(true);
            return 0.0;
        }
        f64::INFINITY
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
        self.side(|e| e.phase(mode, t, y, window, false, gap, watch))
    }

    fn controller_state(&self) -> Option<crate::capture::ControllerState> {
        Some(crate::capture::ControllerState {
            command: self.w,
            line: self.line.iter().copied().collect(),
            next_sample: (self.k as f64 + self.controller.phase) * self.period,
        })
    }

    fn gap_time(&self, y: &Y, depth: f64) -> Option<f64> {
        self.realized_gap_time(y, depth)
    }

    fn free_sup(&self, y: &Y) -> Option<f64> {
        // Called once the run has separated: a hand at rest stays where it is (or within
        // the reach bound, itself within the stroke so far), a free hand still commanded
        // to move drifts for ever.
        // The bound was checked at the sample where the run separated (`reach_time`).
        if self.w.abs() <= REST_LEVEL * self.v0 || self.bounded.get() {
            Some(y[0].abs().max(self.stroke))
        } else {
            None
        }
    }
}

/// One phase of a realized run as a trace needs it (docs/physics.md section 11, the
/// realized trace): the exact solution from state `y` and command `w` (m/s, relative to
/// `u`) at run time `start` to `end`.
#[derive(Clone, Copy, Debug)]
struct Piece {
    start: f64,
    end: f64,
    contact: bool,
    y: Y,
    w: f64,
}

/// A [`SampledEngine`] that keeps its run's phases for a trace: the same engine, the same
/// run (every [`Engine`] method passed through), its phases recorded on the way.
pub(crate) struct Traced {
    engine: SampledEngine,
    pieces: Vec<Piece>,
    /// The state after the last phase or sample.
    last: Y,
}

impl Traced {
    pub(crate) fn new(engine: SampledEngine) -> Self {
        Traced {
            engine,
            pieces: Vec::new(),
            last: [0.0; 4],
        }
    }

    /// Continues a run that separated for good at run time `t` (its end) in its free
    /// motion to run time `until` (s), samples and all, keeping its phases as the run's
    /// (docs/physics.md section 11, the realized trace).
    pub(crate) fn coast(&mut self, mut t: f64, until: f64) -> Result<()> {
        // A budget of its own: the run's was the run's.
        self.engine.steps_left = MAX_STEPS_PER_RUN;
        let mut y = self.last;
        let mut watch = Watch::default();
        while t < until {
            let ts = self.next_sample().unwrap_or(f64::INFINITY);
            if ts <= t {
                y = self.sample(&y, false);
                continue;
            }
            let window = ts.min(until) - t;
            let end = self
                .phase(Mode::Free, t, &y, window, false, None, &mut watch)
                .map_err(|e| match e {
                    Error::Numerical { .. } => Error::invalid(
                        "until",
                        crate::error::number(until),
                        format!(
                            "a time the free motion after the realized run reaches within \
                             {MAX_STEPS_PER_RUN} grid steps: it needed more by t = {} s",
                            crate::error::number(t)
                        ),
                    ),
                    other => other,
                })?;
            match end {
                PhaseEnd::Window { y: ye } => (t, y) = (ts.min(until), ye),
                _ => {
                    return Err(Error::Numerical {
                        what: "trace",
                        message: format!(
                            "the free motion after the realized run met the target again near \
                             t = {} s, which the run's end ruled out",
                            crate::error::number(t)
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// The trace rows of the kept phases to run time `until`: every `step` seconds and at
    /// each phase's start and end (the last one ending at `until`), each with the
    /// commanded velocity `v_c`, in the approach frame of equilibrium velocity `u`
    /// (docs/physics.md section 11, the realized trace).
    pub(crate) fn rows(&self, step: f64, u: f64, until: f64) -> Vec<super::TraceRow> {
        let e = &self.engine;
        let row = |t: f64, z: &V5, contact: bool| {
            let force = if contact { e.force_of(z) } else { 0.0 };
            let y = [z[0], z[1], z[2] / e.s, z[3] / e.s];
            let mut r = super::TraceRow::at(t, &super::to_state(&y), u, force, contact);
            r.v_c = Some(z[4] / e.s + u);
            r
        };
        let mut out = Vec::new();
        for p in self
            .pieces
            .iter()
            .filter(|p| p.end > p.start && p.start <= until)
        {
            let i = usize::from(p.contact);
            let end = p.end.min(until);
            let z = V5::new(p.y[0], p.y[1], e.s * p.y[2], e.s * p.y[3], e.s * p.w);
            out.push(row(p.start, &z, p.contact));
            let mut k = (p.start / step).floor() + 1.0;
            while k * step < end {
                out.push(row(k * step, &e.flow(i, &z, k * step - p.start), p.contact));
                k += 1.0;
            }
            out.push(row(end, &e.flow(i, &z, end - p.start), p.contact));
        }
        out
    }
}

impl Engine for Traced {
    const DURATION_FROM_CLOCK: bool = SampledEngine::DURATION_FROM_CLOCK;
    const SEGMENTS: bool = SampledEngine::SEGMENTS;

    fn hand(&self) -> Impedance {
        self.engine.hand()
    }

    fn horizon(&self) -> f64 {
        self.engine.horizon()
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
        let w = self.engine.w;
        let end = self
            .engine
            .phase(mode, t, y, window, first_contact, gap, watch)?;
        let (tau, last) = match end {
            PhaseEnd::Event { tau, y, .. }
            | PhaseEnd::Gap { tau, y }
            | PhaseEnd::AtRest { tau, y } => (tau, y),
            PhaseEnd::Window { y } => (window, y),
        };
        self.last = last;
        self.pieces.push(Piece {
            start: t,
            end: t + tau,
            contact: mode.in_contact(),
            y: *y,
            w,
        });
        Ok(end)
    }

    fn contact_extremes(&self, y0: &Y, watch: &Watch) -> (f64, f64) {
        self.engine.contact_extremes(y0, watch)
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
        // A side propagation is not the run's motion: not kept.
        self.engine.side_phase(mode, t, y, window, gap, watch)
    }

    fn next_sample(&self) -> Option<f64> {
        self.engine.next_sample()
    }

    fn sample(&mut self, y: &Y, in_contact: bool) -> Y {
        self.last = self.engine.sample(y, in_contact);
        self.last
    }

    fn reach_time(&self, y: &Y) -> f64 {
        self.engine.reach_time(y)
    }

    fn free_sup(&self, y: &Y) -> Option<f64> {
        self.engine.free_sup(y)
    }

    fn gap_time(&self, y: &Y, depth: f64) -> Option<f64> {
        self.engine.gap_time(y, depth)
    }

    fn controller_state(&self) -> Option<crate::capture::ControllerState> {
        self.engine.controller_state()
    }
}

/// The automatic horizon of a realized run whose ideal run's is `ideal` (s): that, or
/// [`crate::engine::AUTO_HORIZON_FACTOR`] times the delay line's length `(n_d + 1)·T`,
/// whichever is longer, at most [`crate::engine::MAX_HORIZON`] (docs/physics.md
/// section 11).
pub(super) fn automatic_horizon(ideal: f64, controller: &Controller) -> f64 {
    let own =
        crate::engine::AUTO_HORIZON_FACTOR * (controller.delay as f64 + 1.0) * controller.period();
    ideal.max(own).min(crate::engine::MAX_HORIZON)
}

// ---------------------------------------------------------------------------------------
// The controller's side for the realized hand through a non-linear law
// (`super::sampled_law`, docs/physics.md section 11): it propagates the phases in contact
// itself and leaves the samples, the phases apart and the bounds apart to this engine.

impl SampledEngine {
    /// The controller's sample with contact force `f` (N; 0 apart): reads, updates the
    /// command, and returns the state after it ([`Engine::sample`]).
    pub(super) fn sample_under(&mut self, y: &Y, f: f64) -> Y {
        let r = self.period * self.reading(y, f);
        let applied = match self.line.pop_front() {
            Some(old) => {
                self.line.push_back(r);
                old
            }
            None => r,
        };
        self.w += applied;
        self.k += 1;
        self.at_sample = true;
        let mut y = *y;
        if self.controller.servo.is_none() {
            // The ideal servo: the hand's velocity is the command; the target's is
            // continuous.
            y[2] += applied;
            y[3] -= applied;
        }
        y
    }

    /// Starts a phase propagated elsewhere: whether it begins at a sample (the flag
    /// [`Engine::phase`] takes for its grid, cleared).
    pub(super) fn leave_sample(&mut self) -> bool {
        std::mem::take(&mut self.at_sample)
    }

    /// Takes a stroke (m) reached in a phase propagated elsewhere into the run's.
    pub(super) fn note_stroke(&mut self, stroke: f64) {
        self.stroke = self.stroke.max(stroke);
    }

    /// The held command `w = v_c − u`, m/s.
    pub(super) fn command(&self) -> f64 {
        self.w
    }
}

/// The realized capture sequence (docs/physics.md section 11, "The realized capture
/// sequence"): the driver's side propagations and the gap's event apart.
impl SampledEngine {
    /// Runs `f` as a side propagation of the driver: on its own step budget, leaving the
    /// run's stroke, step budget and whether the next phase starts at a sample as they
    /// were (the controller's state, which a phase does not change, stays too), so that
    /// the run stays the run without fingers.
    fn side<T>(&mut self, f: impl FnOnce(&mut Self) -> T) -> T {
        let (stroke, steps, at_sample) = (self.stroke, self.steps_left, self.at_sample);
        self.steps_left = self.side_steps_left;
        let out = f(self);
        self.side_steps_left = self.steps_left;
        (self.stroke, self.steps_left, self.at_sample) = (stroke, steps, at_sample);
        out
    }

    /// A phase apart from state `y` at run time `t` for at most `window` s that also ends
    /// where the gap `−δ` first exceeds `depth` ([`PhaseEnd::Gap`]). Between two samples
    /// apart `ẋ_h` moves monotonically toward the held command (the servo's first-order
    /// relaxation; the ideal servo's constant) and the target flies uniformly, so `δ̇` is
    /// monotone and `δ + D` has at most one turning point: its first zero lies in the
    /// phase's end or before that turning point, found by root finding on the exact
    /// solution. The driver ends every phase at the next sample.
    fn phase_to_gap(
        &mut self,
        t: f64,
        y: &Y,
        window: f64,
        depth: f64,
        watch: &mut Watch,
    ) -> Result<PhaseEnd> {
        let end = self.phase(Mode::Free, t, y, window, false, None, watch)?;
        // The phase's end state, as the phase propagated it (the command is held).
        let (tau, ye) = match end {
            PhaseEnd::Event { tau, y, .. }
            | PhaseEnd::Gap { tau, y }
            | PhaseEnd::AtRest { tau, y } => (tau, y),
            PhaseEnd::Window { y } => (window, y),
        };
        let z0 = self.scaled(y);
        let g = |z: &V5| z[1] + depth;
        let g0 = g(&z0);
        if g0 < 0.0 {
            return Ok(PhaseEnd::Gap { tau: 0.0, y: *y });
        }
        let ze = self.scaled(&ye);
        // Where δ + D falls through 0: by the phase's end, or at its turning point.
        let span = if g(&ze) < 0.0 {
            Some((tau, g(&ze)))
        } else if z0[3] < 0.0 && ze[3] > 0.0 {
            let (tm, zm) = self.root(0, &z0, tau, (z0[3], ze[3]), |_, z| z[3], t);
            (g(&zm) < 0.0).then_some((tm, g(&zm)))
        } else {
            None
        };
        Ok(match span {
            Some((b, gb)) => {
                let (tg, zg) = self.root(0, &z0, b, (g0, gb), |_, z| z[1] + depth, t);
                PhaseEnd::Gap {
                    tau: tg,
                    y: self.unscaled(&zg),
                }
            }
            None => end,
        })
    }

    /// A time after state `y` (apart, the run over: at rest, drifting, or within the
    /// modal bounds apart at a sample) by which the gap `−δ` has certainly exceeded
    /// `depth` (m), s; `None` when no bound is known. A hand at rest or drifting moves
    /// uniformly (to section 11's level, covered by a relative slack); one within the
    /// bounds keeps `x_h ≥ L − (j + 1)·C − T·S` in the `j`-th period on
    /// ([`SampledEngine::apart_bounds`]), so the gap exceeds `D` once the target is below
    /// that by `D`.
    fn realized_gap_time(&self, y: &Y, depth: f64) -> Option<f64> {
        let slack = |s: f64| Some(s.max(0.0) * (1.0 + 1e-6) + f64::MIN_POSITIVE);
        let (xt, vt) = (y[0] + y[1], y[2] + y[3]);
        if self.at_rest(y, false) || self.drifting(y) {
            // The gap grows at −δ̇, the hand's speed known to 2·REST_LEVEL·v0.
            let rate = -y[3] - 2.0 * REST_LEVEL * self.v0;
            return if rate > 0.0 {
                slack((depth + y[1]) / rate)
            } else {
                None
            };
        }
        let b = self.apart_bounds(y)?;
        let t = self.period;
        let rate = -vt - b.creep / t;
        if rate <= 0.0 {
            return None;
        }
        slack((depth + xt - b.lower + b.creep + t * b.speed) / rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both fallbacks are similarities: on a generic non-singular matrix they give its
    /// eigenvalues, each matched to rounding.
    #[test]
    fn the_reversed_and_the_reflected_map_have_the_same_eigenvalues() {
        // Entries of a linear congruential sequence in [−1, 1), 2 on the diagonal.
        let mut x: u64 = 12345;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let mut m = DMatrix::from_fn(7, 7, |_, _| 0.0);
        for i in 0..7 {
            for j in 0..7 {
                m[(i, j)] = next() + if i == j { 2.0 } else { 0.0 };
            }
        }
        let of = |m: DMatrix<f64>| {
            let schur = nalgebra::Schur::try_new(m, f64::EPSILON, 100_000).unwrap();
            let mut l: Vec<nalgebra::Complex<f64>> =
                schur.complex_eigenvalues().iter().copied().collect();
            l.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
            l
        };
        let plain = of(m.clone());
        assert!(m.determinant().abs() > 1e-3);
        for other in [of(reversed(&m)), of(reflected(&m))] {
            for (a, b) in plain.iter().zip(&other) {
                assert!((a - b).norm() <= 1e-12 * m.norm(), "{a} {b}");
            }
        }
    }

    /// The one-period map apart of a free hand with a three-period delay line stalls the plain
    /// QR iteration; the reflected matrix gives its eigenvalues: their sum is the map's
    /// trace and their product its determinant.
    #[test]
    fn a_map_that_stalls_the_qr_iteration_has_its_eigenvalues_after_a_reflection() {
        let s = Scenario::new(
            Impedance::new(10.0, 0.0, 0.0),
            crate::Target::new(50.0, 0.1),
            crate::Contact::new(5e4, 0.0, SeparationRule::Penetration),
        )
        .with_controller(Some(Controller::new(120.0).delay(3)));
        let engine = SampledEngine::new(&s, None).unwrap();
        let (m, _) = engine.period_map(0);
        assert!(
            nalgebra::Schur::try_new(m.clone(), f64::EPSILON, 100_000).is_none(),
            "the plain iteration converges on this map now: pick another for this test"
        );
        let lambda = eigenvalues(&m).expect("the eigenvalues after the reflection");
        assert_eq!(lambda.len(), m.nrows());
        // Its largest is the Jordan block's 1 (position and command), within the √ε a
        // defective eigenvalue keeps.
        let largest = lambda.iter().map(|l| l.norm()).fold(0.0, f64::max);
        assert!((largest - 1.0).abs() <= 1e-7, "{largest}");
        let sum: nalgebra::Complex<f64> = lambda.iter().sum();
        let product: nalgebra::Complex<f64> = lambda.iter().product();
        let scale = m.norm();
        assert!((sum.re - m.trace()).abs() <= 1e-12 * scale && sum.im.abs() <= 1e-12 * scale);
        let det = m.determinant();
        assert!(
            (product - det).norm() <= 1e-10 * scale.powi(m.nrows() as i32),
            "{product} {det}"
        );
        let (radius_contact, radius_apart) = engine.realization().unwrap();
        assert!(
            radius_contact > 1.0 && radius_apart <= 1.0 + 1e-9,
            "{radius_contact} {radius_apart}"
        );
    }

    #[test]
    fn the_hermite_extreme_of_a_parabola_is_its_vertex() {
        // f(s) = 1 − (2s − 1)² on [0, 1]: f(0) = f(1) = 0, f' = ±4, peak 1 at s = 1/2.
        assert!((hermite_extreme(0.0, 4.0, 0.0, -4.0, 1.0) - 1.0).abs() < 1e-15);
        // Monotone: the larger end.
        assert_eq!(hermite_extreme(0.0, 1.0, 1.0, 1.0, 1.0), 1.0);
    }
}

//! The Runge–Kutta engine: a scenario through a non-linear contact law
//! ([`crate::contact_law`]).
//!
//! The same scenario as the exact engine ([`super::exact`]): hand impedance, target,
//! equilibrium point velocity `u`, horizon and bound on the contacts; only the contact
//! force differs. The engine works in the equilibrium point's frame with the state
//! `y = [x_h, δ, ẋ_h, δ̇]` (penetration and its rate integrated directly, so that `δ`
//! near 0 carries no cancellation), and reports [`State`]s `[x_h, x_t, ẋ_h, ẋ_t]`.
//!
//! **Integrator.** Every phase in contact (force acting or clamped) is integrated by the
//! embedded Runge–Kutta pair of Dormand & Prince of order 8(5,3) (Hairer, Nørsett &
//! Wanner, Solving ODEs I, 2nd ed., §II.10; their `dop853` code), local extrapolation,
//! FSAL, with its 7th-order continuous extension as dense output ([`Dop853`]), to a
//! relative tolerance [`RELATIVE_TOLERANCE`] (absolute tolerances from the contact's
//! length and speed scales). The pair is written here rather than taken from a crate:
//! the crates that provide it either lack dense output and event location, or carry
//! their own linear-algebra versions, and event location needs the interpolant. At the
//! same tolerance it takes a fifth of the 5(4) pair's steps on the shipped Hertz contact
//! (76 against 422).
//!
//! **Apart** the motion does not depend on the contact law (the hand relaxes under its
//! impedance, the target flies uniformly), so the exact engine ([`super::exact`]) solves
//! those phases in closed form and locates the next contact start, or the gap's reaching
//! the capture depth, on the exact solution — except under the `force` rule with a
//! damped non-linear law, whose gate apart (`min(δ, F)`, a contact ended by the force
//! leaving `δ > 0`) is the law's own: there the phase apart is integrated like the
//! others.
//!
//! **Events.** Each accepted step's dense output is sampled at [`SAMPLES`] points after
//! its start (some 300 over the shipped Hertz contact; a signal that left its side and
//! came back between two samples, a graze shorter than a quarter step, would be missed); a
//! watched signal that leaves its side between two samples is located by Brent's method
//! on the interpolant to a few ulps of time, then nudged just onto the new side; the
//! earliest signal wins and the phase restarts there. Signals: contact start (`δ` rising
//! through 0; under the `force` rule `min(δ, F)`), contact end (`δ` falling; `min(δ, F)`
//! under the `force` rule), and for clamped laws under the `penetration` rule the raw
//! force falling through 0 (clamp, `F = 0` while `δ > 0`) and rising again (unclamp). The
//! right-hand side is smooth inside every phase, so the step-size control is not
//! defeated by kinks. The same samples give the phase's extremes (stroke, peak force,
//! largest penetration), refined by Brent's method on the interpolant only in the step
//! where one turns.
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

use super::exact::{Dynamics, ExactEngine};
use super::{
    AUTO_HORIZON_FACTOR, Engine, MAX_HORIZON, Mode, PhaseEnd, TraceRow, Watch, Y, to_state,
};
use crate::contact_law::{ContactLaw, ForceLaw};
use crate::error::{Error, Result, check_range};
use crate::model::{
    Contact, Impedance, MAX_MASS, MAX_SPEED, MIN_APPROACH_SPEED, MIN_MASS, Scenario,
    SeparationRule, State,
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
pub const SAMPLES: usize = 4;
/// Gauss–Legendre nodes per integrator step in [`crate::Simulation::first_contact_averages`].
pub const AVERAGE_NODES: usize = 8;
/// Largest number of steps of one phase before the run is refused.
pub const MAX_STEPS_PER_PHASE: usize = 5_000_000;

// ---------------------------------------------------------------------------------------
// Dormand–Prince 8(5,3). The coefficients are quoted to the 30 digits of the published
// tables (the compiler rounds them to the nearest double).

/// Stages of a step (12) plus the FSAL stage at its end.
const STAGES: usize = 13;
/// Stages with the three more of the dense output.
const STAGES_DENSE: usize = 16;

/// The coefficients `a_sj` (row `s`, `j < s`) of the pair (Hairer, Nørsett & Wanner,
/// Solving ODEs I, 2nd ed., §II.10; their `dop853` code); row 12 is the 8th-order
/// weights `b_j`, rows 13–15 the continuous extension's stages. (The system is
/// autonomous: the nodes `c_s` are not needed.)
#[allow(clippy::excessive_precision)]
const A: [[f64; STAGES_DENSE - 1]; STAGES_DENSE] = {
    let mut a = [[0.0; STAGES_DENSE - 1]; STAGES_DENSE];
    a[1][0] = 5.26001519587677318785587544488e-2;
    a[2][0] = 1.97250569845378994544595329183e-2;
    a[2][1] = 5.91751709536136983633785987549e-2;
    a[3][0] = 2.95875854768068491816892993775e-2;
    a[3][2] = 8.87627564304205475450678981324e-2;
    a[4][0] = 2.41365134159266685502369798665e-1;
    a[4][2] = -8.84549479328286085344864962717e-1;
    a[4][3] = 9.24834003261792003115737966543e-1;
    a[5][0] = 3.7037037037037037037037037037e-2;
    a[5][3] = 1.70828608729473871279604482173e-1;
    a[5][4] = 1.25467687566822425016691814123e-1;
    a[6][0] = 3.7109375e-2;
    a[6][3] = 1.70252211019544039314978060272e-1;
    a[6][4] = 6.02165389804559606850219397283e-2;
    a[6][5] = -1.7578125e-2;
    a[7][0] = 3.70920001185047927108779319836e-2;
    a[7][3] = 1.70383925712239993810214054705e-1;
    a[7][4] = 1.07262030446373284651809199168e-1;
    a[7][5] = -1.53194377486244017527936158236e-2;
    a[7][6] = 8.27378916381402288758473766002e-3;
    a[8][0] = 6.24110958716075717114429577812e-1;
    a[8][3] = -3.36089262944694129406857109825;
    a[8][4] = -8.68219346841726006818189891453e-1;
    a[8][5] = 2.75920996994467083049415600797e1;
    a[8][6] = 2.01540675504778934086186788979e1;
    a[8][7] = -4.34898841810699588477366255144e1;
    a[9][0] = 4.77662536438264365890433908527e-1;
    a[9][3] = -2.48811461997166764192642586468;
    a[9][4] = -5.90290826836842996371446475743e-1;
    a[9][5] = 2.12300514481811942347288949897e1;
    a[9][6] = 1.52792336328824235832596922938e1;
    a[9][7] = -3.32882109689848629194453265587e1;
    a[9][8] = -2.03312017085086261358222928593e-2;
    a[10][0] = -9.3714243008598732571704021658e-1;
    a[10][3] = 5.18637242884406370830023853209;
    a[10][4] = 1.09143734899672957818500254654;
    a[10][5] = -8.14978701074692612513997267357;
    a[10][6] = -1.85200656599969598641566180701e1;
    a[10][7] = 2.27394870993505042818970056734e1;
    a[10][8] = 2.49360555267965238987089396762;
    a[10][9] = -3.0467644718982195003823669022;
    a[11][0] = 2.27331014751653820792359768449;
    a[11][3] = -1.05344954667372501984066689879e1;
    a[11][4] = -2.00087205822486249909675718444;
    a[11][5] = -1.79589318631187989172765950534e1;
    a[11][6] = 2.79488845294199600508499808837e1;
    a[11][7] = -2.85899827713502369474065508674;
    a[11][8] = -8.87285693353062954433549289258;
    a[11][9] = 1.23605671757943030647266201528e1;
    a[11][10] = 6.43392746015763530355970484046e-1;
    a[12][0] = 5.42937341165687622380535766363e-2;
    a[12][5] = 4.45031289275240888144113950566;
    a[12][6] = 1.89151789931450038304281599044;
    a[12][7] = -5.8012039600105847814672114227;
    a[12][8] = 3.1116436695781989440891606237e-1;
    a[12][9] = -1.52160949662516078556178806805e-1;
    a[12][10] = 2.01365400804030348374776537501e-1;
    a[12][11] = 4.47106157277725905176885569043e-2;
    a[13][0] = 5.61675022830479523392909219681e-2;
    a[13][6] = 2.53500210216624811088794765333e-1;
    a[13][7] = -2.46239037470802489917441475441e-1;
    a[13][8] = -1.24191423263816360469010140626e-1;
    a[13][9] = 1.5329179827876569731206322685e-1;
    a[13][10] = 8.20105229563468988491666602057e-3;
    a[13][11] = 7.56789766054569976138603589584e-3;
    a[13][12] = -8.298e-3;
    a[14][0] = 3.18346481635021405060768473261e-2;
    a[14][5] = 2.83009096723667755288322961402e-2;
    a[14][6] = 5.35419883074385676223797384372e-2;
    a[14][7] = -5.49237485713909884646569340306e-2;
    a[14][10] = -1.08347328697249322858509316994e-4;
    a[14][11] = 3.82571090835658412954920192323e-4;
    a[14][12] = -3.40465008687404560802977114492e-4;
    a[14][13] = 1.41312443674632500278074618366e-1;
    a[15][0] = -4.28896301583791923408573538692e-1;
    a[15][5] = -4.69762141536116384314449447206;
    a[15][6] = 7.68342119606259904184240953878;
    a[15][7] = 4.06898981839711007970213554331;
    a[15][8] = 3.56727187455281109270669543021e-1;
    a[15][12] = -1.39902416515901462129418009734e-3;
    a[15][13] = 2.9475147891527723389556272149;
    a[15][14] = -9.15095847217987001081870187138;
    a
};

/// The nodes `c_s = Σ_j a_sj` of the stages (the pair's row-sum condition), where a
/// non-autonomous right-hand side is evaluated: the variable of [`Dop853::in_sqrt_time`].
const C: [f64; STAGES_DENSE] = {
    let mut c = [0.0; STAGES_DENSE];
    let mut s = 1;
    while s < STAGES_DENSE {
        let mut j = 0;
        while j < s {
            c[s] += A[s][j];
            j += 1;
        }
        s += 1;
    }
    c
};

/// The 5th-order error estimator `E5` (on stages 0–12).
#[allow(clippy::excessive_precision)]
const E5: [f64; STAGES] = [
    0.1312004499419488073250102996e-1,
    0.0,
    0.0,
    0.0,
    0.0,
    -0.1225156446376204440720569753e1,
    -0.4957589496572501915214079952,
    0.1664377182454986536961530415e1,
    -0.3503288487499736816886487290,
    0.3341791187130174790297318841,
    0.8192320648511571246570742613e-1,
    -0.2235530786388629525884427845e-1,
    0.0,
];

/// The 3rd-order error estimator `E3 = b − b̂₃` (on stages 0–12).
#[allow(clippy::excessive_precision)]
const E3: [f64; STAGES] = {
    let mut e = [0.0; STAGES];
    let mut j = 0;
    while j < 12 {
        e[j] = A[12][j];
        j += 1;
    }
    e[0] -= 0.244094488188976377952755905512;
    e[8] -= 0.733846688281611857341361741547;
    e[11] -= 0.220588235294117647058823529412e-1;
    e
};

/// The continuous extension's last four coefficient rows (on stages 0–15).
#[allow(clippy::excessive_precision)]
const D: [[f64; STAGES_DENSE]; 4] = [
    [
        -0.84289382761090128651353491142e1,
        0.0,
        0.0,
        0.0,
        0.0,
        0.56671495351937776962531783590,
        -0.30689499459498916912797304727e1,
        0.23846676565120698287728149680e1,
        0.21170345824450282767155149946e1,
        -0.87139158377797299206789907490,
        0.22404374302607882758541771650e1,
        0.63157877876946881815570249290,
        -0.88990336451333310820698117400e-1,
        0.18148505520854727256656404962e2,
        -0.91946323924783554000451984436e1,
        -0.44360363875948939664310572000e1,
    ],
    [
        0.10427508642579134603413151009e2,
        0.0,
        0.0,
        0.0,
        0.0,
        0.24228349177525818288430175319e3,
        0.16520045171727028198505394887e3,
        -0.37454675472269020279518312152e3,
        -0.22113666853125306036270938578e2,
        0.77334326684722638389603898808e1,
        -0.30674084731089398182061213626e2,
        -0.93321305264302278729567221706e1,
        0.15697238121770843886131091075e2,
        -0.31139403219565177677282850411e2,
        -0.93529243588444783865713862664e1,
        0.35816841486394083752465898540e2,
    ],
    [
        0.19985053242002433820987653617e2,
        0.0,
        0.0,
        0.0,
        0.0,
        -0.38703730874935176555105901742e3,
        -0.18917813819516756882830838328e3,
        0.52780815920542364900561016686e3,
        -0.11573902539959630126141871134e2,
        0.68812326946963000169666922661e1,
        -0.10006050966910838403183860980e1,
        0.77771377980534432092869265740,
        -0.27782057523535084065932004339e1,
        -0.60196695231264120758267380846e2,
        0.84320405506677161018159903784e2,
        0.11992291136182789328035130030e2,
    ],
    [
        -0.25693933462703749003312586129e2,
        0.0,
        0.0,
        0.0,
        0.0,
        -0.15418974869023643374053993627e3,
        -0.23152937917604549567536039109e3,
        0.35763911791061412378285349910e3,
        0.93405324183624310003907691704e2,
        -0.37458323136451633156875139351e2,
        0.10409964950896230045147246184e3,
        0.29840293426660503123344363579e2,
        -0.43533456590011143754432175058e2,
        0.96324553959188282948394950600e2,
        -0.39177261675615439165231486172e2,
        -0.14972683625798562581422125276e3,
    ],
];

/// `x^(1/8)` by three square roots (a tenth of `powf`'s cost, once per step).
#[inline(always)]
fn eighth_root(x: f64) -> f64 {
    x.sqrt().sqrt().sqrt()
}

/// Step-size control: safety factor and the bounds of one change.
const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;
/// The smallest change after two rejections in a row, from their observed order.
const MIN_ORDER_FACTOR: f64 = 1e-3;

/// One accepted step's dense output: the 7th-order continuous extension on `[t0, t0 + h]`
/// of the integration variable — the time, or `σ = sqrt(τ)` of a contact's start
/// (docs/physics.md section 8; `sqrt_time`), whose times are `σ²`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dense<const N: usize> {
    /// Step start, in the integration variable.
    pub t0: f64,
    /// Step size, in the integration variable.
    pub h: f64,
    /// Whether the variable is `σ = sqrt(τ)` rather than the time `τ`.
    pub sqrt_time: bool,
    /// The solution at `t0`.
    y0: [f64; N],
    /// The 8th-order solution at `t0 + h`.
    pub y1: [f64; N],
    /// The extension's coefficients: `y(t0 + s·h) = y0 + s·(F0 + s'·(F1 + s·(F2 + …)))`
    /// with `s' = 1 − s`, alternating.
    f: [[f64; N]; 7],
}

impl<const N: usize> Dense<N> {
    /// The time of the integration variable's value `u`.
    fn time_of(&self, u: f64) -> f64 {
        if self.sqrt_time { u * u } else { u }
    }

    /// Step start, s (phase time).
    pub fn t_start(&self) -> f64 {
        self.time_of(self.t0)
    }

    /// Step end `t0 + h`, s (phase time).
    pub fn t1(&self) -> f64 {
        self.time_of(self.t0 + self.h)
    }

    /// The step's fraction `s = (u − t0)/h` of time `t`, in the integration variable
    /// (`u = sqrt(t)` in `σ`).
    fn fraction(&self, t: f64) -> f64 {
        let u = if self.sqrt_time { t.sqrt() } else { t };
        (u - self.t0) / self.h
    }

    /// The interpolated solution at `t` (7th order; exact at both ends).
    pub fn eval(&self, t: f64) -> [f64; N] {
        if t == self.t1() {
            return self.y1;
        }
        self.eval_fraction(self.fraction(t))
    }

    /// The interpolated solution at the step's fraction `s` ([`Dense::fraction`]).
    fn eval_fraction(&self, s: f64) -> [f64; N] {
        let s1 = 1.0 - s;
        let f = &self.f;
        std::array::from_fn(|i| {
            let mut y = f[6][i] * s;
            y = (y + f[5][i]) * s1;
            y = (y + f[4][i]) * s;
            y = (y + f[3][i]) * s1;
            y = (y + f[2][i]) * s;
            y = (y + f[1][i]) * s1;
            y = (y + f[0][i]) * s;
            self.y0[i] + y
        })
    }
}

impl<const N: usize> Dense<N> {
    /// Component `i` of the extension as a polynomial in `s = (t − t0)/h`, its monomial
    /// coefficients from `s⁰` up (degree 7; one coefficient to spare): the nested form of
    /// [`Dense::eval`] expanded.
    pub fn polynomial(&self, i: usize) -> [f64; 9] {
        let mut p = [0.0; 9];
        let times_s = |p: &mut [f64; 9]| {
            for j in (1..9).rev() {
                p[j] = p[j - 1];
            }
            p[0] = 0.0;
        };
        let times_one_minus_s = |p: &mut [f64; 9]| {
            for j in (1..9).rev() {
                p[j] -= p[j - 1];
            }
        };
        p[0] = self.f[6][i];
        for r in (0..6).rev() {
            if r % 2 == 1 {
                times_s(&mut p);
            } else {
                times_one_minus_s(&mut p);
            }
            p[0] += self.f[r][i];
        }
        times_s(&mut p);
        p[0] += self.y0[i];
        p
    }
}

/// The value at `s` of the antiderivative, vanishing at 0, of the polynomial with
/// monomial coefficients `c`.
fn antiderivative_at(c: &[f64], s: f64) -> f64 {
    c.iter()
        .enumerate()
        .rev()
        .fold(0.0, |acc, (j, cj)| acc * s + cj / (j + 1) as f64)
        * s
}

/// The monomial coefficients (up to 18) of `c(s)·dτ/ds` on a step `d` in `σ = sqrt(τ)`:
/// `dτ/ds = 2h·(t0 + h·s)` with `σ = t0 + h·s` (`c` up to 17 coefficients).
fn times_dtau<const N: usize>(c: &[f64], d: &Dense<N>) -> [f64; 18] {
    let mut q = [0.0; 18];
    for (j, cj) in c.iter().enumerate() {
        q[j] += 2.0 * d.h * d.t0 * cj;
        q[j + 1] += 2.0 * d.h * d.h * cj;
    }
    q
}

/// The monomial coefficients of the square of a polynomial of degree at most 8.
fn square(c: &[f64; 9]) -> [f64; 17] {
    let mut q = [0.0; 17];
    for (i, ci) in c.iter().enumerate() {
        for (j, cj) in c.iter().enumerate() {
            q[i + j] += ci * cj;
        }
    }
    q
}

/// A proposed (accepted by the error test, not yet committed) step.
#[derive(Clone, Copy, Debug)]
pub struct Proposal<const N: usize> {
    /// Its dense output.
    pub dense: Dense<N>,
    /// `f` at the step's end (the next step's first stage).
    f1: [f64; N],
    next_h: f64,
    /// Its error estimate.
    err: f64,
}

/// The Dormand–Prince 8(5,3) integrator of an autonomous system `ẏ = f(y)` (Hairer,
/// Nørsett & Wanner, Solving ODEs I, 2nd ed., §II.10, as in their `dop853` code): 12
/// stages, the 8th-order solution propagated, the error estimated by the 5th-order
/// estimator corrected by the 3rd-order one, `err = h·‖E5‖²/sqrt(‖E5‖² + 0.01·‖E3‖²)`
/// in the RMS norm with weights `atol_i + rtol·max(|y_i|, |y1_i|)`, the step changed by
/// `clamp(0.9·err^(−1/8), 0.2, 10)` (never grown after a rejection), beside Gustafsson's
/// predictive step (the more cautious of the two after a rejection, the bolder after a
/// first try that passed) and, after two rejections in a row, by the error's order in `h`
/// as they show it; three more stages give the 7th-order dense output.
pub struct Dop853<const N: usize, F: Fn(&[f64; N]) -> [f64; N]> {
    f: F,
    /// Current time.
    pub t: f64,
    /// Current state.
    pub y: [f64; N],
    f0: [f64; N],
    /// Next step size tried.
    pub h: f64,
    rtol: f64,
    atol: [f64; N],
    /// Largest step.
    pub hmax: f64,
    /// The variable is `σ = sqrt(τ)`: `f` is the time derivative, each stage's `2σ·f`
    /// ([`Dop853::in_sqrt_time`]).
    sqrt_time: bool,
    /// The size and error estimate of the last accepted step.
    last: Option<(f64, f64)>,
    /// Tries rejected by the error test so far.
    pub rejections: usize,
}

/// `y + h·Σ_j a_j·k_j` over the stages `a` gives (zero coefficients skipped).
#[inline(always)]
fn combine<const N: usize>(y: &[f64; N], h: f64, a: &[f64], k: &[[f64; N]]) -> [f64; N] {
    let mut acc = [0.0; N];
    for (&aj, kj) in a.iter().zip(k) {
        if aj != 0.0 {
            for i in 0..N {
                acc[i] += aj * kj[i];
            }
        }
    }
    std::array::from_fn(|i| y[i] + h * acc[i])
}

/// [`combine`] for a stage's argument, summed from `y` on (zero coefficients skipped):
/// after the last stage is known only its term and one addition remain, where
/// [`combine`] has three more operations (the sum's last addition, `h·`, `y +`) on the
/// path from one stage to the next. The argument only feeds `f`; the step's solution
/// keeps [`combine`]'s order, which rounds once against `y` rather than once per term.
#[inline(always)]
fn stage_argument<const N: usize>(y: &[f64; N], h: f64, a: &[f64], k: &[[f64; N]]) -> [f64; N] {
    let mut acc = *y;
    for (&aj, kj) in a.iter().zip(k) {
        if aj != 0.0 {
            let c = h * aj;
            for i in 0..N {
                acc[i] += c * kj[i];
            }
        }
    }
    acc
}

/// `Σ_j c_j·k_j` (zero coefficients skipped).
#[inline(always)]
fn weigh<const N: usize>(c: &[f64], k: &[[f64; N]]) -> [f64; N] {
    combine(&[0.0; N], 1.0, c, k)
}

impl<const N: usize, F: Fn(&[f64; N]) -> [f64; N]> Dop853<N, F> {
    /// An integrator at time `t` with state `y`, first step `h`, tolerances and step cap.
    pub fn new(f: F, t: f64, y: [f64; N], h: f64, rtol: f64, atol: [f64; N], hmax: f64) -> Self {
        let f0 = f(&y);
        Dop853 {
            f,
            t,
            y,
            f0,
            h: h.min(hmax),
            rtol,
            atol,
            hmax,
            sqrt_time: false,
            last: None,
            rejections: 0,
        }
    }

    /// The same integrator in the variable `σ = sqrt(τ)` (docs/physics.md section 8, a
    /// contact's start): `t`, `h` and `hmax` are in `σ`, and the system integrated is
    /// `dy/dσ = 2σ·f(y)` (`f` still the time derivative), every stage's factor `2σ` taken
    /// at its node `σ + c_s·h`.
    pub fn in_sqrt_time(mut self) -> Self {
        self.sqrt_time = true;
        self
    }

    /// Whether it integrates in `σ` ([`Dop853::in_sqrt_time`]).
    pub fn is_in_sqrt_time(&self) -> bool {
        self.sqrt_time
    }

    /// From `σ` back to the time, at the same state: the next step tried spans the same
    /// time as the one `σ` would have tried.
    pub fn switch_to_time(&mut self) {
        let s = self.t;
        self.h = (s + self.h) * (s + self.h) - s * s;
        self.t = s * s;
        self.sqrt_time = false;
        self.last = None;
    }

    /// The largest step not beyond `h_limit` that passes the error test, without moving.
    pub fn propose(&mut self, h_limit: f64) -> Result<Proposal<N>> {
        let f = &self.f;
        let y = &self.y;
        let mut rejected = false;
        let mut last_rejection: Option<(f64, f64)> = None;
        let (t0, sqrt_time) = (self.t, self.sqrt_time);
        // The derivative in the integration variable at stage `s` from the time
        // derivative `k`: `k` itself, or `2σ_s·k` in `σ` (a predictable branch).
        let scaled = |s: usize, h: f64, k: [f64; N]| -> [f64; N] {
            if sqrt_time {
                let c = 2.0 * (t0 + C[s] * h);
                k.map(|v| c * v)
            } else {
                k
            }
        };
        let mut k = [[0.0; N]; STAGES_DENSE];
        for _ in 0..200 {
            let limited = self.h >= h_limit;
            let h = self.h.min(h_limit);
            k[0] = scaled(0, h, self.f0);
            // The stages one by one, each row of `A` a constant: its zero coefficients
            // are skipped at compile time, not tested per term.
            macro_rules! stages {
                ($($s:literal)*) => { $( k[$s] = scaled($s, h, f(&stage_argument(y, h, &A[$s][..$s], &k[..$s]))); )* };
            }
            stages!(1 2 3 4 5 6 7 8 9 10 11);
            let y1 = combine(y, h, &A[12][..12], &k[..12]);
            let f1 = f(&y1);
            k[12] = scaled(12, h, f1);
            let (a5, a3) = (weigh(&E5, &k[..STAGES]), weigh(&E3, &k[..STAGES]));
            let (mut e5, mut e3) = (0.0, 0.0);
            for i in 0..N {
                let sc = self.atol[i] + self.rtol * y[i].abs().max(y1[i].abs());
                e5 += (a5[i] / sc) * (a5[i] / sc);
                e3 += (a3[i] / sc) * (a3[i] / sc);
            }
            let denom = e5 + 0.01 * e3;
            let err = if denom > 0.0 {
                h * e5 / (denom * N as f64).sqrt()
            } else {
                0.0
            };
            let finite = err.is_finite() && y1.iter().all(|v| v.is_finite());
            if finite && err <= 1.0 {
                let fac = if err == 0.0 {
                    MAX_FACTOR
                } else {
                    (SAFETY / eighth_root(err)).clamp(MIN_FACTOR, MAX_FACTOR)
                };
                let fac = if rejected { fac.min(1.0) } else { fac };
                // Gustafsson's predictive controller beside the standard one (Hairer &
                // Wanner, Solving ODEs II, §IV.8, as `radau5` uses it): it extrapolates the
                // trend of the last two steps' sizes and errors. Where the steps shrink
                // toward a non-smooth point (a contact's end under `F ∝ δ^n`), the more
                // cautious of the two, so that the next step shrinks ahead of the error
                // instead of being rejected; where a step passed at its first try, the
                // bolder, so that steps graded away from a non-smooth point (the contact's
                // start) grow as fast as their errors allow, not at the standard
                // controller's fixed rate. The error test alone accepts a step.
                let fac = match self.last {
                    Some((h0, err0)) if !limited && err > 0.0 && err0 > 0.0 => {
                        let gus = (h / h0) * SAFETY / eighth_root(err * err / err0);
                        if rejected {
                            fac.min(gus.max(MIN_FACTOR))
                        } else {
                            fac.max(gus.min(MAX_FACTOR))
                        }
                    }
                    _ => fac,
                };
                let mut next_h = (h * fac).min(self.hmax);
                if limited {
                    // A step cut short by the limit says nothing against the size tried.
                    next_h = next_h.max(self.h.min(self.hmax));
                }
                stages!(13 14 15);
                let dy: [f64; N] = std::array::from_fn(|i| y1[i] - y[i]);
                let mut c = [[0.0; N]; 7];
                c[0] = dy;
                c[1] = std::array::from_fn(|i| h * k[0][i] - dy[i]);
                c[2] = std::array::from_fn(|i| 2.0 * dy[i] - h * (k[12][i] + k[0][i]));
                for (r, d) in D.iter().enumerate() {
                    c[3 + r] = combine(&[0.0; N], h, d, &k);
                }
                return Ok(Proposal {
                    dense: Dense {
                        t0: self.t,
                        h,
                        sqrt_time,
                        y0: *y,
                        y1,
                        f: c,
                    },
                    f1,
                    next_h,
                    err,
                });
            }
            let fac = match last_rejection {
                // Two rejections in a row: the error's order in `h` as observed (a step
                // from a non-smooth point, `F ∝ δ^n` at a contact's start, has an error of
                // order `n + 1` rather than 8), the next size from it.
                Some((h0, err0)) if finite && err0.is_finite() && h0 > h && err0 > err => {
                    let q = ((err0 / err).ln() / (h0 / h).ln()).clamp(1.0, 8.0);
                    (SAFETY / err.powf(1.0 / q)).clamp(MIN_ORDER_FACTOR, 1.0)
                }
                _ if finite => (SAFETY / eighth_root(err)).clamp(MIN_FACTOR, 1.0),
                _ => MIN_FACTOR,
            };
            rejected = true;
            self.rejections += 1;
            last_rejection = finite.then_some((h, err));
            self.h = h * fac;
            if self.h <= 1e-15 * self.t.abs().max(1e-300) || self.h < 1e-300 {
                break;
            }
        }
        Err(Error::Numerical {
            what: "nonlinear contact integration",
            message: if self.sqrt_time {
                format!(
                    "the step size fell to {:e} s^(1/2) at sqrt(t) = {:e} s^(1/2) (a contact's \
                     start, integrated in sqrt(t)) without meeting the tolerance",
                    self.h, self.t
                )
            } else {
                format!(
                    "the step size fell to {:e} s at t = {:e} s without meeting the tolerance",
                    self.h, self.t
                )
            },
        })
    }

    /// Moves to the end of a proposed step.
    pub fn accept(&mut self, p: &Proposal<N>) {
        self.t = p.dense.t0 + p.dense.h;
        self.y = p.dense.y1;
        self.f0 = p.f1;
        self.h = p.next_h;
        self.last = Some((p.dense.h, p.err));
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

/// Where and how a phase's integration starts ([`scan`]).
pub(super) struct ScanSetup<const N: usize> {
    /// The state at phase time 0.
    pub(super) y0: [f64; N],
    /// The phase's longest duration, s.
    pub(super) window: f64,
    /// The first step tried, s.
    pub(super) h0: f64,
    /// The largest step, s.
    pub(super) hmax: f64,
    /// The absolute tolerances.
    pub(super) atol: [f64; N],
    /// Integrate in `σ = sqrt(τ)` (docs/physics.md section 8: a contact's start under a
    /// law not smooth at `δ = 0`); `h0` is still a time, and `hmax` must be infinite.
    pub(super) sqrt_time: bool,
}

/// The dense output of one step (truncated at `t_end`) sampled at [`SAMPLES`]` + 1`
/// evenly spaced times from its start to `t_end`: what an observer reads.
pub(crate) struct Samples<const N: usize> {
    /// The times.
    pub ts: [f64; SAMPLES + 1],
    /// The states there.
    pub ys: [[f64; N]; SAMPLES + 1],
}

impl<const N: usize> Samples<N> {
    fn of(d: &Dense<N>, t_end: f64) -> Self {
        let ts: [f64; SAMPLES + 1] = std::array::from_fn(|i| {
            if i == SAMPLES {
                t_end
            } else {
                d.t_start() + (t_end - d.t_start()) * (i as f64 / SAMPLES as f64)
            }
        });
        let ys = std::array::from_fn(|i| if i == 0 { d.y0 } else { d.eval(ts[i]) });
        Samples { ts, ys }
    }
}

/// A contact's start is integrated in `σ` until the next step would grow the time by less
/// than this fraction of itself (docs/physics.md section 8), then in time: measured on the
/// shipped first contact, 0.2, 0.3 and 0.5 took 17.3, 16.7 and 17.6 µs, and `σ` to the
/// contact's end 19.0 µs (`benches/profile_nonlinear.rs`).
const SQRT_TIME_UNTIL: f64 = 0.3;

/// The raw force as an event signal (the clamp's): the law's raw force in contact, and
/// below 0 apart (`δ ≤ 0`), where the raw force of a clamped law is exactly 0. Were it 0
/// there, a step's sample past the contact's end would be a root of the signal, and the
/// search for the raw force's fall through 0 just before `δ` reaches 0 would return that
/// sample: the contact then ended at `δ = 0` instead of at the clamp, and the two rules,
/// which must agree for a clamped law, did not (a general law with `q = 0.5`: durations
/// 0.398775 and 0.398445 s under `penetration` and `force`).
fn raw_signal(law: &ForceLaw, delta: f64, rate: f64) -> f64 {
    if delta > 0.0 || law.adhesive {
        law.raw(delta, rate)
    } else {
        -f64::MIN_POSITIVE
    }
}

/// Most signals a phase watches.
const MAX_SIGNALS: usize = 3;

/// Integrates from `y0` (phase time 0) for at most `window`, returning at the first
/// signal that leaves its side. `observe(dense, t_end, samples)` sees every step
/// (truncated at an event) with its samples, and may stop the phase by returning `true`.
fn scan<const N: usize>(
    rhs: impl Fn(&[f64; N]) -> [f64; N],
    setup: &ScanSetup<N>,
    signals: &[Watched<'_, N>],
    observe: &mut dyn FnMut(&Dense<N>, f64, &Samples<N>) -> bool,
) -> Result<ScanEnd<N>> {
    assert!(
        signals.len() <= MAX_SIGNALS,
        "at most {MAX_SIGNALS} signals"
    );
    // The integration variable's end and first step: the time's, or their square roots.
    let sqrt_time = setup.sqrt_time && setup.hmax == f64::INFINITY;
    let var = |t: f64| if sqrt_time { t.sqrt() } else { t };
    let mut end = var(setup.window);
    let mut st = Dop853::new(
        rhs,
        0.0,
        setup.y0,
        var(setup.h0),
        RELATIVE_TOLERANCE,
        setup.atol,
        setup.hmax,
    );
    if sqrt_time {
        st = st.in_sqrt_time();
    }
    let n = signals.len();
    let mut start = [0.0; MAX_SIGNALS];
    let mut armed = [false; MAX_SIGNALS];
    for (k, s) in signals.iter().enumerate() {
        start[k] = (s.g)(&setup.y0);
        armed[k] = s.inside(start[k]);
    }
    let mut steps = 0usize;
    while st.t < end {
        let p = st.propose(end - st.t)?;
        let d = &p.dense;
        let samples = Samples::of(d, d.t1());
        let mut vals = start;
        let mut event: Option<(f64, usize)> = None;
        for i in 1..=SAMPLES {
            let mut now = [0.0; MAX_SIGNALS];
            for (k, s) in signals.iter().enumerate() {
                now[k] = (s.g)(&samples.ys[i]);
                if armed[k] && !s.inside(now[k]) {
                    let tau = locate(d, s, samples.ts[i - 1], samples.ts[i], vals[k], now[k]);
                    if event.is_none_or(|(te, _)| tau < te) {
                        event = Some((tau, k));
                    }
                }
            }
            if event.is_some() {
                break;
            }
            for k in 0..n {
                armed[k] |= signals[k].inside(now[k]);
            }
            vals = now;
        }
        if let Some((tau, which)) = event {
            observe(d, tau, &Samples::of(d, tau));
            return Ok(ScanEnd::Event {
                tau,
                y: d.eval(tau),
                which,
            });
        }
        start = vals;
        st.accept(&p);
        if observe(d, d.t1(), &samples) {
            return Ok(ScanEnd::Stopped {
                tau: d.t1(),
                y: st.y,
            });
        }
        // Past the start, σ's steps must shrink as σ grows to keep the same resolution
        // in time: once the next one would grow the time by less than
        // [`SQRT_TIME_UNTIL`] of itself, the time is the better variable
        // (docs/physics.md section 8).
        if st.is_in_sqrt_time() {
            let (s, h) = (st.t, st.h);
            let growth = ((s + h) * (s + h) - s * s) / (s * s);
            if growth < SQRT_TIME_UNTIL {
                st.switch_to_time();
                end = setup.window;
            }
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

/// The maximum of `f` over a step from its values `fs` at the sample times `ts`: the
/// largest sample, refined by Brent's minimiser on the sample intervals beside it where
/// the maximum may lie between samples — the largest sample inside the step, or at an
/// end of it where `f` rises into the step (the start) or falls toward its end (the end),
/// read from `f` a thousandth of a sample interval inside. At an end where `f` rises
/// out of the step the maximum is that end's value (the next step holds what follows).
fn refine_max(f: impl Fn(f64) -> f64, ts: &[f64], fs: &[f64]) -> f64 {
    let (i, &m) = fs
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .expect("samples");
    let last = ts.len() - 1;
    let interior = if i == 0 {
        f(ts[0] + 1e-3 * (ts[1] - ts[0])) > m
    } else if i == last {
        f(ts[last] - 1e-3 * (ts[last] - ts[last - 1])) > m
    } else {
        true
    };
    if !interior {
        return m;
    }
    let (lo, hi) = (ts[i.saturating_sub(1)], ts[(i + 1).min(last)]);
    if hi <= lo {
        return m;
    }
    let (_, fm) = brent_min(|t| -f(t), lo, hi, 1e-12 * (hi - lo));
    m.max(-fm)
}

/// How a phase of [`law_phase`] ended.
pub(super) struct LawPhase<const N: usize> {
    /// Phase time of its end, s.
    pub tau: f64,
    /// The state there.
    pub y: [f64; N],
    /// Apart with a capture depth: the gap reached it there.
    pub gap: bool,
    /// The mode that follows an event there (`None`: no event).
    pub next: Option<Mode>,
    /// The step observer stopped it (the motion at rest).
    pub stopped: bool,
}

impl<const N: usize> LawPhase<N> {
    /// The engine's [`PhaseEnd`], with the state's `[x_h, δ, ẋ_h, δ̇]` from `y4`.
    pub(super) fn phase_end(&self, y4: impl Fn(&[f64; N]) -> Y) -> PhaseEnd {
        let (tau, y) = (self.tau, y4(&self.y));
        match self.next {
            _ if self.gap => PhaseEnd::Gap { tau, y },
            Some(next) => PhaseEnd::Event { tau, y, next },
            None if self.stopped => PhaseEnd::AtRest { tau, y },
            None => PhaseEnd::Window { y },
        }
    }
}

/// One phase in `mode` through `plant`'s law and rule (module doc: Events) of a system
/// whose state begins with `[x_h, δ, ẋ_h, δ̇]`, `N ≥ 4`: integrated by [`scan`] from
/// `setup` with the right-hand side `rhs`, the mode's signals watched, the phase's
/// extremes taken into `watch` from each step's samples; `step(dense, t_end)` then sees
/// the step and may stop the phase (`true`). `gap`: apart, a capture depth watched as
/// well. Shared by the ideal hand ([`LawEngine`], `N = 4`) and the realized hand
/// (`super::sampled_law`, `N = 5`, docs/physics.md section 11).
pub(super) fn law_phase<const N: usize>(
    plant: &Plant,
    mode: Mode,
    rhs: impl Fn(&[f64; N]) -> [f64; N],
    setup: &ScanSetup<N>,
    gap: Option<f64>,
    watch: &mut Watch,
    step: &mut dyn FnMut(&Dense<N>, f64) -> bool,
) -> Result<LawPhase<N>> {
    let pen = |y: &[f64; N]| y[1];
    let gate = |y: &[f64; N]| plant.gate_at(y[1], y[3]);
    let raw = |y: &[f64; N]| raw_signal(&plant.law, y[1], y[3]);
    // Apart with a capture depth D: −(δ + D) rises through 0 where the gap reaches D.
    let depth = gap.unwrap_or(0.0);
    let beyond = |y: &[f64; N]| -(y[1] + depth);
    // Signals of this phase and what each leads to.
    let signals: Vec<Watched<'_, N>> = match mode {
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
    let in_contact = mode.in_contact();
    let mut observe = |d: &Dense<N>, t_end: f64, smp: &Samples<N>| {
        let (ts, ys) = (&smp.ts, &smp.ys);
        let strokes: [f64; SAMPLES + 1] = std::array::from_fn(|i| ys[i][0].abs());
        if strokes.iter().any(|&s| s >= watch.stroke) {
            watch.stroke = watch
                .stroke
                .max(refine_max(|t| d.eval(t)[0].abs(), ts, &strokes));
        }
        if in_contact {
            let fs: [f64; SAMPLES + 1] =
                std::array::from_fn(|i| plant.force_at(mode, ys[i][1], ys[i][3]));
            if fs.iter().any(|&f| f >= watch.peak_force) {
                watch.peak_force = watch.peak_force.max(refine_max(
                    |t| {
                        let y = d.eval(t);
                        plant.force_at(mode, y[1], y[3])
                    },
                    ts,
                    &fs,
                ));
            }
            let ps: [f64; SAMPLES + 1] = std::array::from_fn(|i| ys[i][1]);
            if ps.iter().any(|&p| p >= watch.max_penetration) {
                watch.max_penetration =
                    watch
                        .max_penetration
                        .max(refine_max(|t| d.eval(t)[1], ts, &ps));
            }
            for y in &ys[1..] {
                if y[2] > 0.0 {
                    watch.hand_pushed = true;
                } else if y[2] < 0.0 && watch.hand_pushed {
                    watch.sticky = true;
                }
            }
        }
        step(d, t_end)
    };
    let end = scan(rhs, setup, &signals, &mut observe)?;
    let (tau, ye, which, stopped) = match end {
        ScanEnd::Event { tau, y, which } => (tau, y, Some(which), false),
        ScanEnd::Window { y } => (setup.window, y, None, false),
        ScanEnd::Stopped { tau, y } => (tau, y, None, true),
    };
    // The next mode.
    let gap = mode == Mode::Free && which == Some(1);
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
    Ok(LawPhase {
        tau,
        y: ye,
        gap,
        next,
        stopped,
    })
}

// ---------------------------------------------------------------------------------------
// The scenario

/// The scenario's dynamics under a resolved law.
#[derive(Clone, Copy, Debug)]
pub(super) struct Plant {
    pub(super) law: ForceLaw,
    pub(super) rule: SeparationRule,
    pub(super) mi: f64,
    pub(super) di: f64,
    pub(super) ki: f64,
    pub(super) mt: f64,
}

impl Plant {
    /// The dynamics of (validated) `scenario` through the resolved `law`.
    pub(super) fn new(scenario: &Scenario, law: ForceLaw) -> Self {
        Plant {
            law,
            rule: scenario.contact.separation,
            mi: scenario.hand.mass,
            di: scenario.hand.damping,
            ki: scenario.hand.stiffness,
            mt: scenario.target.mass,
        }
    }

    fn rhs(&self, mode: Mode, y: &Y) -> Y {
        let f = match mode {
            Mode::Active => self.law.raw(y[1], y[3]),
            _ => 0.0,
        };
        // What does not wait for the force (the hand's own terms, the reciprocal masses)
        // is computed beside it: the integrator's stages follow one another through here.
        let c = self.di * y[2] + self.ki * y[0];
        let ah = (f - c) * (1.0 / self.mi);
        let at = -f * (1.0 / self.mt);
        [y[2], y[3], ah, at - ah]
    }

    /// The force acting in `mode` at penetration `delta` and rate `rate`, N: the raw law
    /// while it acts, 0 clamped or apart.
    pub(super) fn force_at(&self, mode: Mode, delta: f64, rate: f64) -> f64 {
        match mode {
            Mode::Active => self.law.raw(delta, rate),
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

    /// Whether the energy in contact is at most `level`: `energy(y, true) <= level`, the
    /// law's potential (a power, ≥ 0) added only when the rest is not already above it —
    /// the same answer, since adding a non-negative number never lowers a float sum.
    fn at_rest(&self, y: &Y, level: f64) -> bool {
        let apart = self.energy(y, false);
        apart <= level && apart + self.law.potential(y[1]) <= level
    }

    /// Whether the `force` rule gates the contact on `min(δ, F)` (a damped law).
    pub(super) fn force_gated(&self) -> bool {
        self.rule == SeparationRule::Force && self.law.is_damped()
    }

    /// Whether the `penetration` rule needs clamp events (a damped, non-adhesive law).
    pub(super) fn clamps(&self) -> bool {
        self.rule == SeparationRule::Penetration && !self.law.adhesive && self.law.is_damped()
    }

    /// The gate at penetration `delta` and rate `rate`: positive exactly where the
    /// contact force acts (docs/physics.md section 2's rule).
    pub(super) fn gate_at(&self, delta: f64, rate: f64) -> f64 {
        if self.force_gated() {
            delta.min(self.law.raw(delta, rate))
        } else {
            delta
        }
    }
}

/// Length, time and speed scales of a scenario's contacts.
#[derive(Clone, Copy, Debug)]
pub(super) struct Scales {
    pub(super) length: f64,
    pub(super) time: f64,
    pub(super) speed: f64,
}

/// Scales of a free collision of reduced mass `m` at speed `v` through `law`: the
/// undamped peak penetration `δ* = ((n+1)·m·v²/(2k))^(1/(n+1))`, the time `δ*/v`, shortened
/// by a dominant damping term to `m·v/(d·δ*^p·v^q)`.
pub(super) fn scales(law: &ForceLaw, m: f64, v: f64) -> Scales {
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
    let raw = |y: &[f64; 2]| raw_signal(law, y[0], y[1]);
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
        sqrt_time: false,
    };
    let mut peak_force = 0.0f64;
    let mut max_pen = 0.0f64;
    let mut observe = |d: &Dense<2>, _t_end: f64, smp: &Samples<2>| {
        let fs: [f64; SAMPLES + 1] =
            std::array::from_fn(|i| law.raw(smp.ys[i][0], smp.ys[i][1]).max(0.0));
        let ps: [f64; SAMPLES + 1] = std::array::from_fn(|i| smp.ys[i][0]);
        if fs.iter().any(|&f| f >= peak_force) {
            peak_force = peak_force.max(refine_max(
                |t| {
                    let y = d.eval(t);
                    law.raw(y[0], y[1])
                },
                &smp.ts,
                &fs,
            ));
        }
        if ps.iter().any(|&p| p >= max_pen) {
            max_pen = max_pen.max(refine_max(|t| d.eval(t)[0], &smp.ts, &ps));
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
/// simulated free collision; for a law with `p = n` or undamped, whose `e` does not depend
/// on `m̃`, the one collision at `m̃ = m_t/2`), `m_v* = m_t/e`. For the `Linear` law this is the closed form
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
    let e = if resolved.penetration_exponent == resolved.exponent || !resolved.is_damped() {
        // With p = n (or no damping) the collision scales: `m̃·δ̈ = −δ^n·(k + d·δ̇^q)`
        // with δ = δ*·x, t = (δ*/v)·τ and δ*^(n+1) = m̃·v²/k is
        // x'' = −x^n·(1 + (d/k)·v^q·x'^q), x(0) = 0, x'(0) = 1, free of m̃: e does not
        // depend on the masses: the collision at m_t/2 is the fixed point's own (to the
        // integration's accuracy), without a search.
        e1
    } else {
        let e0 = rule_e(0.0)?;
        if e0 == 0.0 {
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
        }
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
    /// A phase apart, solved in closed form ([`free_state`]): from state `y` at absolute
    /// time `t_phase` to absolute `t_end`.
    Free { t_phase: f64, y: &'a Y, t_end: f64 },
    /// The phase ends at absolute time `t` with state `y`.
    End { t: f64, y: &'a Y, mode: Mode },
}

/// The scenario apart for the exact engine ([`super::exact`]), which solves the free
/// motion in closed form, or `None` where its gate apart would not be the law's. The free
/// motion does not depend on the contact, only the gate that ends it does: `δ` rising
/// through 0 for every law but a damped one under the `force` rule (`min(δ, F)`, where a
/// contact ended by the force leaves `δ > 0` behind). With `δ` as the gate, any contact
/// stands in (a unit spring under the `penetration` rule); for the adhesive linear law,
/// its own contact, whose gate is the same `min(δ, k·δ + d·δ̇)` in both engines.
fn apart(scenario: &Scenario, plant: &Plant) -> Option<Scenario> {
    let law = &plant.law;
    let contact = if law.is_linear() && law.adhesive {
        Contact::new(law.stiffness, law.damping, plant.rule)
    } else if !plant.force_gated() {
        Contact::new(1.0, 0.0, SeparationRule::Penetration)
    } else {
        return None;
    };
    Some(Scenario {
        contact,
        ..*scenario
    })
}

/// The state `tau` seconds after `y` apart, in closed form from the scenario's
/// `dynamics` (the hand's free response, the target's uniform motion).
fn free_state(dynamics: &Dynamics, y: &Y, tau: f64) -> Y {
    let x = dynamics.propagate(false, &super::to_state(y), tau);
    [x[0], x[1] - x[0], x[2], x[3] - x[2]]
}

/// The automatic horizon of a scenario through `law` (docs/physics.md sections 2 and 8).
pub(super) fn auto_horizon(s: &Scenario, law: &ForceLaw) -> f64 {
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
    /// The phases apart in closed form, where the exact engine's gate is the law's
    /// ([`apart`]).
    free: Option<ExactEngine>,
    observer: Option<&'o mut dyn FnMut(Piece<'_>)>,
    /// Whether a contact's start may be integrated in `σ = sqrt(τ)` (docs/physics.md
    /// section 8; [`LawEngine::in_time_only`]).
    sqrt_start: bool,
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
        let plant = Plant::new(scenario, force_law);
        let automatic = horizon.is_none();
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
            free: apart(scenario, &plant)
                .map(|s| ExactEngine::with_horizon(&s, horizon, automatic)),
            observer: None,
            sqrt_start: true,
        })
    }

    /// The same engine integrating every phase in time, a contact's start too (the
    /// first contact's averages where the steps in `σ` show the hand reversing,
    /// docs/physics.md section 8).
    pub(crate) fn in_time_only(mut self) -> Self {
        self.sqrt_start = false;
        self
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

    /// A phase apart, by the exact engine ([`apart`]); `side`: a side propagation
    /// ([`Engine::side_phase`]). The contact it ends in starts clamped when the raw force
    /// is not positive there (a clamped law under the `penetration` rule).
    fn free_phase(
        &mut self,
        t: f64,
        y: &Y,
        window: f64,
        gap: Option<f64>,
        watch: &mut Watch,
        side: bool,
    ) -> Result<PhaseEnd> {
        if let Some(obs) = self.observer.as_mut() {
            obs(Piece::Start {
                t,
                y,
                mode: Mode::Free,
            });
        }
        let free = self.free.as_mut().expect("a closed form apart");
        let end = if side {
            free.side_phase(Mode::Free, t, y, window, gap, watch)?
        } else {
            free.phase(Mode::Free, t, y, window, false, gap, watch)?
        };
        let (tau, ye) = match end {
            PhaseEnd::Event { tau, y, .. }
            | PhaseEnd::Gap { tau, y }
            | PhaseEnd::AtRest { tau, y } => (tau, y),
            PhaseEnd::Window { y } => (window, y),
        };
        if let Some(obs) = self.observer.as_mut() {
            obs(Piece::Free {
                t_phase: t,
                y,
                t_end: t + tau,
            });
            obs(Piece::End {
                t: t + tau,
                y: &ye,
                mode: Mode::Free,
            });
        }
        Ok(match end {
            PhaseEnd::Event { tau, y, .. } => PhaseEnd::Event {
                tau,
                y,
                next: if self.plant.clamps() && self.plant.law.raw(y[1], y[3]) <= 0.0 {
                    Mode::Clamped
                } else {
                    Mode::Active
                },
            },
            other => other,
        })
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
        if mode == Mode::Free && self.free.is_some() {
            return self.free_phase(t, y, window, gap, watch, false);
        }
        let LawEngine {
            plant,
            sc,
            hand_period,
            atol,
            e0,
            first,
            observer,
            sqrt_start,
            ..
        } = self;
        let (plant, sc, e0) = (&*plant, &*sc, *e0);
        let y = *y;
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
            // A contact's start under a law not smooth at δ = 0 (docs/physics.md
            // section 8): in σ = sqrt(τ).
            sqrt_time: *sqrt_start
                && mode == Mode::Active
                && y[1] <= 1e-6 * sc.length
                && plant.law.rough_at_contact(),
        };
        if let Some(obs) = observer.as_mut() {
            obs(Piece::Start { t, y: &y, mode });
        }
        let in_contact = mode.in_contact();
        let t_phase = t;
        let keep_first = first_contact && in_contact;
        let mut step = |d: &Dense<4>, t_end: f64| {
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
            in_contact && t_end == d.t1() && plant.at_rest(&d.y1, 1e-24 * e0)
        };
        let end = law_phase(
            plant,
            mode,
            |y: &Y| plant.rhs(mode, y),
            &setup,
            gap,
            watch,
            &mut step,
        )?;
        if let Some(obs) = observer.as_mut() {
            obs(Piece::End {
                t: t + end.tau,
                y: &end.y,
                mode,
            });
        }
        Ok(end.phase_end(|y| *y))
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
        if mode == Mode::Free && self.free.is_some() {
            return self.free_phase(t, y, window, gap, watch, true);
        }
        self.phase(mode, t, y, window, false, gap, watch)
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
/// nodes on each step for the outer integral; the inner ones in closed form, from the
/// step's dense output as a polynomial ([`Dense::polynomial`]). A step in `σ = sqrt(τ)`
/// (a contact's start, docs/physics.md section 8) is summed in `σ`: its nodes placed in
/// `σ`, weighted by `dτ = 2σ·dσ`, its polynomials times `dτ/dσ` for the inner integrals.
/// A hand velocity that is not positive at a node makes both averages
/// [`Undefined::HandReverses`]; the flag returned beside them says whether that node lay
/// in the first step and the step is in `σ`, where the interpolant of a velocity rising
/// from rest as a power of `σ` can dip below 0 (docs/physics.md section 8), not where a
/// hand reverses after pushing.
pub(crate) fn first_contact_averages(
    first: &[Kept],
    hand: &Impedance,
    duration: f64,
) -> (Averages, bool) {
    let reverses = (Averages::undefined(Undefined::HandReverses), false);
    if first.is_empty() {
        return reverses;
    }
    let (mi, di, ki) = (hand.mass, hand.damping, hand.stiffness);
    let (x, w) = gauss_legendre(AVERAGE_NODES);
    let (mut int_x, mut int_v2) = (0.0, 0.0);
    let (mut out_imp, mut out_energy) = (0.0, 0.0);
    let mut a = 0.0;
    for (i, k) in first.iter().enumerate() {
        let b = k.t_end.min(duration);
        if b <= a {
            continue;
        }
        // The step's x_h and ẋ_h² as polynomials in its own s: the inner integrals
        // ∫_a^t in closed form.
        let d = &k.dense;
        let (px, pv) = (d.polynomial(0), d.polynomial(2));
        let pv2 = square(&pv);
        // The integrands of Eqs. (14) and (17) at a node with state `y` and inner
        // integrals (since `a`) `dx`, `dv2`; `None` where the hand does not move forward.
        let integrands = |y: &[f64; 4], (dx, dv2): (f64, f64)| {
            let (xh, vh) = (y[0], y[2]);
            (vh > 0.0 && vh.is_finite()).then(|| {
                (
                    mi + (di * xh + ki * (int_x + dx)) / vh,
                    mi + (2.0 * di * (int_v2 + dv2) + ki * xh * xh) / (vh * vh),
                )
            })
        };
        if d.sqrt_time {
            // A step in σ = sqrt(τ) (docs/physics.md section 8): dτ = 2σ·dσ with
            // σ = t0 + h·s, both the outer nodes and the inner integrals in s.
            let (sa, sb) = (d.fraction(a - k.offset), d.fraction(b - k.offset));
            let (qx, qv2) = (times_dtau(&px, d), times_dtau(&pv2, d));
            let (xa, v2a) = (antiderivative_at(&qx, sa), antiderivative_at(&qv2, sa));
            let inner = |s: f64| {
                (
                    antiderivative_at(&qx, s) - xa,
                    antiderivative_at(&qv2, s) - v2a,
                )
            };
            let half = 0.5 * (sb - sa);
            for (xi, wi) in x.iter().zip(&w) {
                let s = sa + half * (1.0 + xi);
                let Some((imp, en)) = integrands(&d.eval_fraction(s), inner(s)) else {
                    return (reverses.0, i == 0);
                };
                let weight = half * wi * 2.0 * d.h * (d.t0 + d.h * s);
                out_imp += weight * imp;
                out_energy += weight * en;
            }
            let (dx, dv2) = inner(sb);
            int_x += dx;
            int_v2 += dv2;
            a = b;
            continue;
        }
        let s_of = |t: f64| (t - k.offset - d.t0) / d.h;
        let sa = s_of(a);
        let (xa, v2a) = (antiderivative_at(&px, sa), antiderivative_at(&pv2, sa));
        let inner = |t: f64| {
            let st = s_of(t);
            (
                d.h * (antiderivative_at(&px, st) - xa),
                d.h * (antiderivative_at(&pv2, st) - v2a),
            )
        };
        let h = 0.5 * (b - a);
        for (xi, wi) in x.iter().zip(&w) {
            let t = a + h * (1.0 + xi);
            let Some((imp, en)) = integrands(&d.eval(t - k.offset), inner(t)) else {
                return reverses;
            };
            out_imp += h * wi * imp;
            out_energy += h * wi * en;
        }
        let (dx, dv2) = inner(b);
        int_x += dx;
        int_v2 += dv2;
        a = b;
    }
    let (m_imp, m_en) = (out_imp / duration, out_energy / duration);
    let averages = if m_imp.is_finite() && m_en.is_finite() {
        Averages {
            impulse: Ok(m_imp),
            energy: Ok(m_en),
        }
    } else {
        Averages::undefined(Undefined::NotConverged)
    };
    (averages, false)
}

/// Collects a trace from the pieces the engine shows ([`LawEngine::with_observer`]):
/// every `step` seconds and at each phase's start and end, in the approach frame.
pub(crate) struct TraceObserver<'a> {
    step: f64,
    u: f64,
    /// The scenario's phase matrices, for the rows apart ([`free_state`]), built once.
    dynamics: Dynamics,
    law: ForceLaw,
    next_k: u64,
    out: &'a mut Vec<TraceRow>,
}

impl<'a> TraceObserver<'a> {
    /// A collector into `out`, of a run with equilibrium velocity `u` through `law`.
    pub(crate) fn new(
        step: f64,
        scenario: &Scenario,
        law: ForceLaw,
        out: &'a mut Vec<TraceRow>,
    ) -> Self {
        TraceObserver {
            step,
            u: scenario.equilibrium_velocity,
            dynamics: Dynamics::new(scenario),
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
            Piece::Free { t_phase, y, t_end } => loop {
                let tk = self.next_k as f64 * step;
                if tk >= t_end {
                    break;
                }
                let r = self.row(tk, &free_state(&self.dynamics, y, tk - t_phase), Mode::Free);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// One step of `ẏ = [y1, −y0]` (a unit oscillator) from `[0, 1]`.
    fn oscillator_step(h: f64) -> Dense<2> {
        let mut st = Dop853::new(
            |y: &[f64; 2]| [y[1], -y[0]],
            0.0,
            [0.0, 1.0],
            h,
            1e-12,
            [1e-15; 2],
            h,
        );
        st.propose(h).unwrap().dense
    }

    #[test]
    fn a_step_of_the_pair_is_the_exact_solution_to_its_order() {
        // sin and cos after 0.1 s: the local error of an 8th-order step is O(h⁹) ≈ 1e-9·C.
        let d = oscillator_step(0.1);
        assert_eq!(d.h, 0.1, "the error test passes the step");
        assert!((d.y1[0] - 0.1f64.sin()).abs() < 1e-14, "{:?}", d.y1);
        assert!((d.y1[1] - 0.1f64.cos()).abs() < 1e-14, "{:?}", d.y1);
        // The dense output is 7th order inside the step.
        for s in [0.1, 0.37, 0.5, 0.81] {
            let t = 0.1 * s;
            let y = d.eval(t);
            assert!((y[0] - t.sin()).abs() < 1e-13, "{t}: {y:?}");
            assert!((y[1] - t.cos()).abs() < 1e-13, "{t}: {y:?}");
        }
    }

    #[test]
    fn the_dense_output_as_a_polynomial_is_the_dense_output() {
        let d = oscillator_step(0.7);
        assert!(d.h > 0.1, "{}", d.h);
        for i in 0..2 {
            let c = d.polynomial(i);
            for s in [0.0, 0.2, 0.5, 0.9, 1.0] {
                let p = c.iter().rev().fold(0.0, |acc, cj| acc * s + cj);
                let e = d.eval(d.t0 + s * d.h)[i];
                assert!((p - e).abs() < 1e-15, "component {i} at {s}: {p} vs {e}");
            }
            // Its antiderivative against the closed form ∫sin = 1 − cos, ∫cos = sin.
            let exact = if i == 0 { 1.0 - d.h.cos() } else { d.h.sin() };
            let got = d.h * antiderivative_at(&c, 1.0);
            assert!(
                (got - exact).abs() < 1e-11,
                "component {i}: {got} vs {exact}"
            );
            let sq = square(&c);
            let p2 = |s: f64| sq.iter().rev().fold(0.0, |acc, cj| acc * s + cj);
            let e = d.eval(d.t0 + 0.3 * d.h)[i];
            assert!((p2(0.3) - e * e).abs() < 1e-15);
        }
    }

    /// The contact from `y0` (`δ = y[1] = 0`, rising) of `ẏ = f(y)` integrated in time
    /// (first step `h0`, at most `hmax`) or (`sqrt`) in `σ = sqrt(τ)` (first step
    /// `sqrt(h0)`, unbounded) until `δ` falls through 0: its steps, rejected tries, end
    /// time and end state.
    fn contact<const N: usize>(
        f: impl Fn(&[f64; N]) -> [f64; N],
        y0: [f64; N],
        atol: [f64; N],
        (h0, hmax): (f64, f64),
        sqrt: bool,
    ) -> (usize, usize, f64, [f64; N]) {
        let (h0, hmax) = if sqrt {
            (h0.sqrt(), f64::INFINITY)
        } else {
            (h0, hmax)
        };
        let mut st = Dop853::new(f, 0.0, y0, h0, RELATIVE_TOLERANCE, atol, hmax);
        if sqrt {
            st = st.in_sqrt_time();
        }
        let mut steps = 0;
        loop {
            let p = st.propose(f64::INFINITY).unwrap();
            steps += 1;
            let d = p.dense;
            assert_eq!(d.sqrt_time, sqrt);
            if d.y1[1] < 0.0 {
                let (mut a, mut b) = (d.t_start(), d.t1());
                for _ in 0..200 {
                    let m = 0.5 * (a + b);
                    if d.eval(m)[1] > 0.0 { a = m } else { b = m }
                }
                return (steps, st.rejections, b, d.eval(b));
            }
            st.accept(&p);
            assert!(steps < 1000);
        }
    }

    /// A unit Hertz collision `δ̈ = −δ₊^1.5` from `δ = 0`, `δ̇ = 1`, by the pair alone
    /// ([`contact`]): `(accepted steps, rejected tries, contact time)`, the time where
    /// the dense output's `δ` falls through 0.
    fn hertz_collision(sqrt: bool) -> (usize, usize, f64) {
        // y = [ẋ, x]: the penetration second, as [`contact`] reads it.
        let f = |y: &[f64; 2]| [-(y[1].max(0.0) * y[1].max(0.0).sqrt()), y[0]];
        let atol = [PENETRATION_ATOL, PENETRATION_ATOL];
        let (steps, rejections, t, _) = contact(f, [1.0, 0.0], atol, (1e-3, 1.0), sqrt);
        (steps, rejections, t)
    }

    /// A clamped law's free collision ends where its raw force falls through 0 under
    /// both rules (`free_collision`'s doc): here just before `δ` returns to 0, 3e-4 s
    /// earlier (a general law with `q = 0.5`, whose damping term outweighs the spring as
    /// `δ` vanishes). The duration agrees with scipy's DOP853 at rtol 1e-13 (the contact
    /// split at `δ̇ = 0`, ended at the raw force's zero): 0.3984450968516508 s.
    #[test]
    fn a_clamped_law_separates_where_its_raw_force_vanishes_under_both_rules() {
        let law = ForceLaw {
            stiffness: 16_705_070.105_458_666,
            exponent: 3.0,
            damping: 303_582.941_708_788,
            penetration_exponent: 2.5,
            rate_exponent: 0.5,
            adhesive: false,
        };
        let (m, v) = (0.773_317_933_145_604_6, 0.013_450_037_752_694_02);
        let pen = free_collision(&law, SeparationRule::Penetration, m, v).unwrap();
        let force = free_collision(&law, SeparationRule::Force, m, v).unwrap();
        let (tp, tf) = (pen.duration.unwrap(), force.duration.unwrap());
        assert!(((tp - tf) / tf).abs() < 1e-12, "{tp} vs {tf}");
        assert!((pen.restitution - force.restitution).abs() < 1e-12);
        let scipy = 0.398_445_096_851_650_8;
        assert!(((tf - scipy) / scipy).abs() < 1e-9, "{tf} vs {scipy}");
    }

    #[test]
    fn a_hertz_collision_takes_few_tries_and_keeps_its_closed_form_time() {
        // T = 3.218065459719043·(m/k)^(2/5)·v^(−1/5) (tests/nonlinear.rs derives the
        // constant).
        let exact = 3.218_065_459_719_043;
        let (steps, rejections, t) = hertz_collision(false);
        assert!(((t - exact) / exact).abs() < 1e-10, "{t} vs {exact}");
        // The standard controller alone: 47 steps and 21 rejected tries (the order
        // estimate after two rejections and the predictive controller: 45 and 18).
        assert!(
            steps <= 45 && rejections <= 18,
            "{steps} steps, {rejections} rejections"
        );
        // In σ = sqrt(τ) (docs/physics.md section 8): the same time. (Here, with
        // absolute tolerances, the steps graded away from the start in time are few.)
        let (steps_s, rejections_s, t) = hertz_collision(true);
        assert!(((t - exact) / exact).abs() < 1e-10, "{t} vs {exact}");
        assert!(
            steps_s + rejections_s <= steps + rejections,
            "{steps_s} steps, {rejections_s} rejections in σ"
        );
    }

    /// The shipped first contact (`problems/hertz-geometry.json`: Hunt–Crossley, the
    /// hand at rest) integrated in time and in `σ = sqrt(τ)`, with the engine's
    /// tolerances: the same contact to the tolerance, in far fewer tries — in time the
    /// hand's deflection and velocity, rising from 0 as powers of `τ`, are held to their
    /// own relative accuracy and the steps grow by a fixed ratio from 5.5e-8 s.
    #[test]
    fn a_first_contact_from_rest_takes_far_fewer_tries_in_sqrt_time() {
        let (mi, di, ki, mt) = (120.0, 300.0, 10.0, 144.818_001_241_800_72);
        let (k, d) = (2.0e7, 1.2e8);
        let law = ForceLaw {
            stiffness: k,
            exponent: 1.5,
            damping: d,
            penetration_exponent: 1.5,
            rate_exponent: 1.0,
            adhesive: false,
        };
        assert!(law.rough_at_contact());
        let v0 = 0.05;
        let scenario = Scenario::new(
            Impedance::new(mi, di, ki),
            crate::model::Target::new(mt, v0),
            crate::model::Contact::new(1.0, 0.0, SeparationRule::Penetration),
        );
        let plant = Plant::new(&scenario, law);
        let sc = scales(&law, mi * mt / (mi + mt), v0);
        let atol = [
            RELATIVE_TOLERANCE * sc.length,
            PENETRATION_ATOL * sc.length,
            PENETRATION_ATOL * sc.speed,
            PENETRATION_ATOL * sc.speed,
        ];
        let f = |y: &Y| plant.rhs(Mode::Active, y);
        let y0 = [0.0, 0.0, 0.0, v0];
        let h = (1e-3 * sc.time, f64::INFINITY);
        let (steps, rejections, t, y) = contact(f, y0, atol, h, false);
        let (steps_s, rejections_s, t_s, y_s) = contact(f, y0, atol, h, true);
        assert!(((t_s - t) / t).abs() < 1e-11, "{t_s} vs {t}");
        for i in [0, 2, 3] {
            assert!(
                ((y_s[i] - y[i]) / y[i]).abs() < 1e-10,
                "{i}: {y_s:?} vs {y:?}"
            );
        }
        // 69 steps and 15 rejections in time, 47 and 11 in σ.
        assert!(
            steps_s + rejections_s <= (steps + rejections) * 3 / 4,
            "{steps_s} + {rejections_s} tries in σ, {steps} + {rejections} in time"
        );
    }
}

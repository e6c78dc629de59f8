//! The exact solution of one phase (in contact or apart) from its start state, in closed
//! form where it is well conditioned.
//!
//! **In contact** the Laplace transform of Eq. (6) with initial state
//! `(x_h, x_t, ẋ_h, ẋ_t) = (a, c, b, d)` gives, with
//! `P_h = m_i s² + (d_i+d_c) s + (k_i+k_c)`, `P_t = m_t s² + d_c s + k_c`,
//! `Q = d_c s + k_c`, `D = P_h·P_t − Q²` (the characteristic polynomial of `A`),
//! `R_h = m_i a s + m_i b + (d_i+d_c) a − d_c c` and `R_t = m_t c s + m_t d + d_c c − d_c a`:
//!
//! ```text
//! X_h(s) = (R_h·P_t + Q·R_t)/D,   X_t(s) = (P_h·R_t + Q·R_h)/D.
//! ```
//!
//! With the four roots `λ_k` of `D` distinct, `x(t) = Σ_k r_k·e^{λ_k t}` with residues
//! `r_k = N(λ_k)/D'(λ_k)`, and `ẋ(t) = Σ_k λ_k·r_k·e^{λ_k t}`: the state at any time costs
//! one exponential per real root and one complex exponential per conjugate pair. The roots
//! come from `D`'s two quadratic factors, found by Newton in real arithmetic from the
//! contact's relative oscillation or, where the hand's modes are slow, from the hand
//! carrying the target (Aberth–Ehrlich, then Schur, as fallbacks). When two
//! roots (nearly) coincide — critical damping, a free hand's double root at 0 — the
//! residues lose accuracy, and the phase uses the state-transition matrix `exp(A·t)`
//! instead.
//!
//! **Apart** the hand is a damped oscillator, propagated exactly by
//! [`crate::numerics::oscillator_propagator`], and the target moves uniformly.
//!
//! **Relative coordinates.** A phase is solved for the [`RelativeState`]
//! `Y = (x_h, δ, ẋ_h, δ̇)` with `δ = x_t − x_h`, not for `(x_h, x_t, ẋ_h, ẋ_t)`: a hand
//! without stiffness drifts with the target for kilometres while `δ` shrinks to
//! femtometres, and `x_t − x_h` would be rounding noise long before the contact ends.
//! In these coordinates `δ` has its own residues, from `N_t − N_h` with the terms in
//! `a = x_h(0)` and `b = ẋ_h(0)` cancelled by hand:
//!
//! ```text
//! N_δ = m_t·(k_i·a·s + d_i·b·s + k_i·b)
//!     + (m_i s² + d_i s + k_i)·(m_t·δ₀·s + m_t·δ̇₀ + d_c·δ₀) + m_t·d_c·δ₀·s²,
//! ```
//!
//! which carries `a` only through `k_i`: with `k_i = 0` the solution for `δ` is
//! independent of where the pair has drifted to.

use crate::model::Scenario;
#[cfg(test)]
use crate::model::State;
use crate::numerics::Oscillator;
use nalgebra::{Complex, Matrix4};

type C64 = Complex<f64>;

/// A state in relative coordinates, `Y = (x_h, δ, ẋ_h, δ̇)` with `δ = x_t − x_h` the
/// penetration (docs/physics.md section 1), in the equilibrium point's frame.
pub type RelativeState = nalgebra::Vector4<f64>;

/// `(x_h, x_t, ẋ_h, ẋ_t)` to relative coordinates (exact up to one rounding of `δ`).
#[cfg(test)]
pub fn to_relative(x: &State) -> RelativeState {
    RelativeState::new(x[0], x[1] - x[0], x[2], x[3] - x[2])
}

/// Relative coordinates back to `(x_h, x_t, ẋ_h, ẋ_t)`.
#[cfg(test)]
pub fn from_relative(y: &RelativeState) -> State {
    State::new(y[0], y[0] + y[1], y[2], y[2] + y[3])
}

/// The phase matrix `A` of `Ẋ = A·X` (docs/physics.md section 1, the corrected Eq. 7)
/// in the equilibrium point's frame: in contact, or apart (the hand relaxes under its
/// impedance, the target flies free).
pub fn phase_matrix(scenario: &Scenario, in_contact: bool) -> Matrix4<f64> {
    let [contact, free] = phase_matrices(
        scenario,
        1.0 / scenario.hand.mass,
        1.0 / scenario.target.mass,
    );
    if in_contact { contact } else { free }
}

/// Both phase matrices `[A in contact, A apart]` of [`phase_matrix`], from the inverse
/// masses `1/m_i`, `1/m_t` (products by them: two divisions for the caller, not twelve).
pub(crate) fn phase_matrices(scenario: &Scenario, inv_mi: f64, inv_mt: f64) -> [Matrix4<f64>; 2] {
    let (di, ki) = (scenario.hand.damping, scenario.hand.stiffness);
    let (kc, dc) = (scenario.contact.stiffness, scenario.contact.damping);
    #[rustfmt::skip]
    let contact = Matrix4::new(
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        -(ki + kc) * inv_mi, kc * inv_mi, -(di + dc) * inv_mi, dc * inv_mi,
        kc * inv_mt, -kc * inv_mt, dc * inv_mt, -dc * inv_mt,
    );
    #[rustfmt::skip]
    let free = Matrix4::new(
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        -ki * inv_mi, 0.0, -di * inv_mi, 0.0,
        0.0, 0.0, 0.0, 0.0,
    );
    [contact, free]
}

/// The phase matrix `A'` of `Ẏ = A'·Y` in relative coordinates: in contact
/// `δ̈ = (k_i·x_h + d_i·ẋ_h)/m_i − (k_c·δ + d_c·δ̇)/m̃` (`1/m̃ = 1/m_i + 1/m_t`), apart the
/// same with `k_c = d_c = 0`.
pub fn relative_matrix(scenario: &crate::model::Scenario, in_contact: bool) -> Matrix4<f64> {
    let (mi, di, ki) = (
        scenario.hand.mass,
        scenario.hand.damping,
        scenario.hand.stiffness,
    );
    let (kc, dc) = if in_contact {
        (scenario.contact.stiffness, scenario.contact.damping)
    } else {
        (0.0, 0.0)
    };
    let inv_red = 1.0 / mi + 1.0 / scenario.target.mass;
    #[rustfmt::skip]
    let a = Matrix4::new(
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        -ki / mi, kc / mi, -di / mi, dc / mi,
        ki / mi, -kc * inv_red, di / mi, -dc * inv_red,
    );
    a
}

/// Roots closer than this (relative to the spectral radius) count as repeated, unless
/// [`resolved_apart`] shows them accurate and apart relative to their own size.
const REPEATED: f64 = 1e-5;

/// Largest relative error of a residue [`resolved_apart`] accepts: the bound on two roots'
/// errors over their gap.
const RESIDUE_TOLERANCE: f64 = 1e-7;

/// Whether roots within [`REPEATED`] of the spectral radius of each other are still
/// resolved apart, their residues accurate: an over-damped contact (a mode at
/// `−d_c/m̃ ≈ −1e10` beside the hand's oscillation near 10 rad/s and the creep at
/// `−k_c/d_c`) has three slow roots that look like a cluster beside the fast one, and
/// `exp(A'·t)` over 1e15 fast time constants would be neither exact nor fast.
///
/// Each root must be one of `D` to rounding, `|D(λ)| ≤ 8ε·S(|λ|)` with
/// `S(x) = Σ_i |d_i|·x^{4−i}` (the rounding of `D`'s own coefficients, sums of
/// non-negative terms, and of Horner's sum), which is then off by at most `err = 8ε·S(|λ|)/|D'(λ)|`; and every two
/// roots must be further apart than [`REPEATED`] of the larger and than the sum of their
/// errors over [`RESIDUE_TOLERANCE`] (a residue loses `err/gap` to its neighbour). Roots
/// from the Schur decomposition of a free hand's double root at 0, split by about
/// `sqrt(ε)·ρ`, fail the second test; inaccurate ones, the first.
fn resolved_apart(lambda: &mut [C64; 4], d: &[f64; 5]) -> bool {
    // Every coefficient of `D` is a sum of non-negative terms: its own size bounds them.
    let scale = d;
    let dd: [f64; 4] = std::array::from_fn(|i| d[i] * (4 - i) as f64);
    // The roots of a spread spectrum come from factors or iterations tuned to the
    // spectral radius: polish each on `D` itself first (a root of −5e3 beside one of
    // −2e18 came 4e-11 off).
    let polished = lambda.map(|mut l| {
        for _ in 0..4 {
            let step = horner(d, l) / horner(&dd, l);
            if !step.is_finite() {
                break;
            }
            l -= step;
            if abs(step) <= f64::EPSILON * abs(l) {
                break;
            }
        }
        l
    });
    let mut err = [0.0; 4];
    for (k, l) in polished.iter().enumerate() {
        let bound = 8.0 * f64::EPSILON * horner_real(scale, abs(*l));
        let slope = abs(horner(&dd, *l));
        if !(abs(horner(d, *l)) <= bound && slope > 0.0) {
            return false;
        }
        err[k] = bound / slope;
    }
    let apart = (0..4).all(|i| {
        ((i + 1)..4).all(|j| {
            let gap = abs(polished[i] - polished[j]);
            gap > REPEATED * abs(polished[i]).max(abs(polished[j]))
                && RESIDUE_TOLERANCE * gap > err[i] + err[j]
        })
    });
    if apart {
        *lambda = polished;
        sort_roots(lambda);
    }
    apart
}

/// The independent modes of a [`PhaseSolution::Modal`] phase: its real roots first, then
/// the upper root of each conjugate pair, which stands for both (complex roots of a real
/// polynomial come in conjugate pairs with conjugate residues). A real mode's terms are
/// real, so it costs one product per component; a pair's, two.
#[derive(Clone, Copy, Debug)]
pub struct Modes {
    /// Number of real modes (the first ones).
    pub real: usize,
    /// Number of modes, real and paired.
    pub count: usize,
    /// Root of each mode (the first `count`).
    pub lambda: [C64; 4],
    /// The state's coefficients of each mode, `coef_k = w_k·(r_h, r_δ, λ_k·r_h, λ_k·r_δ)`
    /// with `w_k` 1 for a real root and 2 for a pair, real and imaginary parts apart:
    /// `Y(t) = Re Σ_k coef_k·e^{λ_k t}`.
    pub coef: [[[f64; 4]; 4]; 2],
}

impl Modes {
    /// `Re Σ_k coef_k·p_k` for the modes' phasors `p` (`e^{λ_k t}` at some time).
    #[inline]
    fn sum(&self, p: &[C64; 4]) -> RelativeState {
        self.sum_of(|k| p[k])
    }

    /// `Re Σ_k coef_k·e^{λ_k t}`: [`Modes::sum`] of the phasors at `t`, each mode's
    /// exponential taken where its terms are summed (one real exponential for a real
    /// mode, one complex for a pair).
    fn at(&self, t: f64) -> RelativeState {
        self.sum_of(|k| mode_exp(self.lambda[k], t))
    }

    /// `Re Σ_k coef_k·p(k)` for phasors `p(k)`, taken as each mode's terms are summed;
    /// a real mode reads only the real part of its phasor.
    #[inline(always)]
    fn sum_of(&self, p: impl Fn(usize) -> C64) -> RelativeState {
        let [re, im] = &self.coef;
        let mut x = [0.0; 4];
        for (k, rk) in re.iter().enumerate().take(self.real) {
            let e = p(k).re;
            for j in 0..4 {
                x[j] += rk[j] * e;
            }
        }
        for k in self.real..self.count {
            let pk = p(k);
            for j in 0..4 {
                x[j] += re[k][j] * pk.re - im[k][j] * pk.im;
            }
        }
        RelativeState::new(x[0], x[1], x[2], x[3])
    }
}

/// The exact solution of one phase.
// A modal phase is the common, hot case: boxing it would allocate once per phase.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum PhaseSolution {
    /// In contact, distinct roots: `x(t) = Σ_k r_k·e^{λ_k t}` per position component.
    Modal {
        /// Roots of `D`.
        lambda: [C64; 4],
        /// Residues of `x_h` and `δ` at each root.
        res: [[C64; 2]; 4],
        /// The independent modes, `Modes`.
        modes: Modes,
    },
    /// In contact with (nearly) repeated roots: `exp(A'·t)·Y0`.
    Matrix {
        /// The phase matrix in relative coordinates, `relative_matrix`.
        a: Matrix4<f64>,
        /// The start state.
        x0: RelativeState,
        /// Its eigenvalues.
        lambda: [C64; 4],
        /// Amplitude scale `(|r_h|+|r_δ|)·(|λ|+1)` of each isolated root's mode at the phase
        /// start (its residues are accurate: `D'(λ)` is far from 0); `None` for a root in a
        /// cluster, whose residues cancel and are not computed.
        isolated: [Option<f64>; 4],
    },
    /// Apart.
    Free {
        /// The hand's oscillator (`m_i, d_i, k_i`).
        osc: Oscillator,
        /// The start state.
        x0: RelativeState,
    },
}

/// `exp(A'·t)·y0` with the velocities scaled by a power of two `σ` (exact): the matrix
/// exponential's error is normwise, about `ε·‖exp(A'·t)‖·‖y0‖`, and in SI units a stiff
/// contact's velocity rows (up to `k/m ≈ 1e18 s⁻²`) dwarf its position rows (1), so that
/// femtometre positions beside m/s velocities come out as 1e-13 m of noise — which made
/// `δ` cross 0 spuriously and a stiff contact chatter. With `w = ẋ/σ`, `σ` near the
/// largest of `sqrt|k/m|` and `|d/m|`, the scaled matrix `[[0, σI], [K/σ, C]]` is
/// balanced, and each component's error is relative to its own scale.
fn balanced_exp(a: &Matrix4<f64>, t: f64, y0: &RelativeState) -> RelativeState {
    let mut rate: f64 = 0.0;
    for i in 2..4 {
        for j in 0..2 {
            rate = rate.max(a[(i, j)].abs().sqrt()).max(a[(i, j + 2)].abs());
        }
    }
    let sigma = if rate > 0.0 && rate.is_finite() {
        2f64.powi(rate.log2().round() as i32)
    } else {
        1.0
    };
    let mut b = *a;
    for i in 0..2 {
        for j in 2..4 {
            b[(i, j)] *= sigma;
            b[(j, i)] /= sigma;
        }
    }
    let w0 = RelativeState::new(y0[0], y0[1], y0[2] / sigma, y0[3] / sigma);
    let w = (b * t).exp() * w0;
    RelativeState::new(w[0], w[1], w[2] * sigma, w[3] * sigma)
}

/// `|z|` without `hypot`'s overflow care (the values here are far from overflow).
fn abs(z: C64) -> f64 {
    (z.re * z.re + z.im * z.im).sqrt()
}

/// The polynomial `c` (highest power first) at complex `z`.
fn horner(c: &[f64], z: C64) -> C64 {
    c.iter().fold(C64::new(0.0, 0.0), |acc, &k| acc * z + k)
}

/// The polynomial `c` (highest power first) at real `x`, in real arithmetic.
fn horner_real(c: &[f64], x: f64) -> f64 {
    c.iter().fold(0.0, |acc, &k| acc * x + k)
}

/// Product of two polynomials (highest power first) of degrees `N−1` and `M−1`, written
/// into the last `N+M−1` entries of a degree-4 coefficient array.
fn mul<const N: usize, const M: usize>(a: &[f64; N], b: &[f64; M]) -> [f64; 5] {
    let mut out = [0.0; 5];
    let off = 5 - (N + M - 1);
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[off + i + j] += x * y;
        }
    }
    out
}

/// `e^{λt}`, with a real exponential alone for a real root.
#[inline]
pub(crate) fn mode_exp(l: C64, t: f64) -> C64 {
    if l.im == 0.0 {
        C64::new((l.re * t).exp(), 0.0)
    } else {
        let m = (l.re * t).exp();
        let (sin, cos) = libm::sincos(l.im * t);
        C64::new(m * cos, m * sin)
    }
}

/// The two roots of `a s² + b s + c` (`a > 0`), the real ones by the cancellation-free
/// formula, a complex pair upper root first. Inlined: the factors' calls are monic, and
/// their divisions by `a = 1` fold away.
#[inline(always)]
fn quadratic_roots(a: f64, b: f64, c: f64) -> [C64; 2] {
    let disc = b * b - 4.0 * a * c;
    if disc >= 0.0 {
        let q = -0.5 * (b + b.signum() * disc.sqrt());
        let r1 = if q != 0.0 { q / a } else { 0.0 };
        let r2 = if q != 0.0 { c / q } else { 0.0 };
        [C64::new(r1, 0.0), C64::new(r2, 0.0)]
    } else {
        let (re, im) = (-0.5 * b / a, 0.5 * (-disc).sqrt() / a);
        [C64::new(re, im), C64::new(re, -im)]
    }
}

/// The roots of the characteristic quartic `d` (derivative `dd`) from its two quadratic
/// factors, in real arithmetic (Bairstow's idea): the monic quartic
/// `s⁴ + c₁s³ + c₂s² + c₃s + c₄ = (s² + p s + q)(s² + r s + u)` is solved by Newton on
/// `(p, q)`, with `u = c₄/q` and `r = c₁ − p`, from the contact's relative oscillation
/// with the hand's impedance as a perturbation, `m̃ s² + (d_c + μ²d_i) s + k_c + μ²k_i`
/// (`μ = m_t/(m_i+m_t)`), or — closer, where the hand's modes are slow beside the
/// contact's — from the second factor taken as the hand carrying the target, swept once
/// through the coefficients. A root close to another, and the second factor's roots when
/// `r` came from a cancelling subtraction, are then polished by Newton on `D` itself.
/// `None` if the factors or the polish do not converge (the caller then uses the
/// Aberth–Ehrlich iteration).
fn factor_roots(d: &[f64; 5], dd: &[f64; 4], s: &crate::model::Scenario) -> Option<[C64; 4]> {
    let inv_d0 = 1.0 / d[0];
    let [c1, c2, c3, c4] = [d[1] * inv_d0, d[2] * inv_d0, d[3] * inv_d0, d[4] * inv_d0];
    if c4 <= 0.0 || !(c1.is_finite() && c2.is_finite() && c3.is_finite() && c4.is_finite()) {
        return None;
    }
    // The relative oscillation with the hand's impedance as a perturbation: the centre of
    // mass stays put, so the hand moves by −μ·δ (μ = m_t/(m_i+m_t)) and adds μ²·d_i and
    // μ²·k_i to the contact's damping and stiffness.
    // With M = m_i + m_t, (d_c + μ²d_i)/m̃ = (d_c·M² + m_t²·d_i)/(m_i·m_t·M), and the
    // same for k: one division.
    let (mi, mt) = (s.hand.mass, s.target.mass);
    let sum = mi + mt;
    let inv = 1.0 / (mi * mt * sum);
    let (sum2, mt2) = (sum * sum, mt * mt);
    let (p0, q0) = (
        (s.contact.damping * sum2 + mt2 * s.hand.damping) * inv,
        (s.contact.stiffness * sum2 + mt2 * s.hand.stiffness) * inv,
    );
    // A closer start where the hand's modes are slow: the second factor taken as the
    // hand carrying the target, `s² + (d_i s + k_i)/M`, the first solved from c₁ and c₂
    // given it, then one sweep of u = c₄/q, r = (c₃ − p·u)/q, p = c₁ − r,
    // q = c₂ − u − p·r. Where that moves q by more than a tenth from the perturbation's,
    // the hand's modes are not slow, and the perturbation's start is kept.
    let inv_sum = 1.0 / sum;
    let (r0, u0) = (s.hand.damping * inv_sum, s.hand.stiffness * inv_sum);
    let p1 = c1 - r0;
    let q1 = c2 - u0 - p1 * r0;
    let inv_q1 = 1.0 / q1;
    let u1 = c4 * inv_q1;
    let r1 = (c3 - p1 * u1) * inv_q1;
    let p2 = c1 - r1;
    let q2 = c2 - u1 - p2 * r1;
    let swept = q1 > 0.0 && q2 > 0.0 && p2.is_finite() && (q2 - q0).abs() <= 0.1 * q0;
    let (mut p, mut q) = if swept { (p2, q2) } else { (p0, q0) };
    let mut converged = false;
    for _ in 0..40 {
        let r = c1 - p;
        // Residuals of the s² and s¹ coefficients, g₁ = q + u + p·r − c₂ and
        // g₂ = p·u + q·r − c₃, and their Jacobian in (p, q) (u_q = −u/q, r_p = −1),
        // J = [[r − p, 1 − c₄/q²], [c₄/q − q, r − p·c₄/q²]]. Newton's step J⁻¹·g is
        // taken with the quotients by q multiplied over, so that it costs one division,
        // not two in a row: with G = q·g, J₁₂' = q²·J₁₂ = −q·J₂₁ and J₂₂' = q²·J₂₂,
        // q³·det J = J₁₁·J₂₂'·q + J₁₂'², dp = (G₁·J₂₂' − G₂·J₁₂')/(q³·det J) and
        // dq = q·(J₁₁·G₂·q + J₁₂'·G₁)/(q³·det J). The same step, rounded otherwise.
        let (g1, g2) = (q * q + c4 + (p * r - c2) * q, p * c4 + (q * r - c3) * q);
        let (j11, j12, j22) = (r - p, q * q - c4, r * q * q - p * c4);
        let inv_det = 1.0 / (j11 * j22 * q + j12 * j12);
        let (dp, dq) = (
            (g1 * j22 - g2 * j12) * inv_det,
            q * (j11 * g2 * q + j12 * g1) * inv_det,
        );
        if !(dp.is_finite() && dq.is_finite()) {
            return None;
        }
        // A full step from a poor start may throw q (a product of two roots of a stable
        // system, hence positive) below 0: shorten it until q stays positive.
        let mut fraction = 1.0;
        while q - fraction * dq <= 0.0 {
            fraction *= 0.5;
            if fraction < 1e-6 {
                return None;
            }
        }
        p -= fraction * dp;
        q -= fraction * dq;
        // Quadratic convergence: a correction below 1e-8 leaves an error near 1e-16.
        if fraction == 1.0 && dp * dp <= 1e-16 * (p * p + q) && dq.abs() <= 1e-8 * q {
            converged = true;
            break;
        }
    }
    if !converged {
        return None;
    }
    let u = c4 / q;
    // r from whichever of c₁ = p + r and c₃ = p·u + q·r loses less to cancellation, with
    // the rounding that subtraction leaves in it.
    let (r, r_err) = if p.abs() <= (c3.abs() + (p * u).abs()) / q {
        (c1 - p, f64::EPSILON * (c1.abs() + p.abs()))
    } else {
        (
            (c3 - p * u) / q,
            f64::EPSILON * (c3.abs() + (p * u).abs()) / q,
        )
    };
    let [a, b] = quadratic_roots(1.0, p, q);
    let [c, e] = quadratic_roots(1.0, r, u);
    // An error δr moves the second factor's roots by about δr·|z|/|z₁ − z₂| — relative
    // to themselves, δr/|z₁ − z₂|: r from a cancelling subtraction (a very fast first
    // factor) can leave them far less accurate than rounding.
    let loose = r_err * r_err > 1e-28 * (c - e).norm_sqr();
    let mut z = [a, b, c, e];
    // Two roots of different factors are at least the difference of their moduli apart:
    // where every modulus of one factor is more than 1 % below every modulus of the
    // other, no root is within 1e-2 of its size of the other factor's, and only the
    // roots of one factor need comparing.
    let m2 = z.map(|v| v.norm_sqr());
    let apart =
        m2[2].max(m2[3]) < 0.98 * m2[0].min(m2[1]) || m2[0].max(m2[1]) < 0.98 * m2[2].min(m2[3]);
    // A root well apart from the others is as accurate as the factors' coefficients,
    // a few roundings. One within 1e-2 of its size of another is sensitive to them, and
    // is polished by Newton on D itself, as are the second factor's roots when r is
    // loose (a conjugate pair's lower root is its upper one's conjugate).
    for k in 0..4 {
        if z[k].im < 0.0 && k % 2 == 1 && z[k - 1].im > 0.0 {
            z[k] = z[k - 1].conj();
            continue;
        }
        let size = z[k].norm_sqr();
        let near = |j: usize| j != k && (z[k] - z[j]).norm_sqr() < 1e-4 * size;
        let crowded = if apart { near(k ^ 1) } else { (0..4).any(near) };
        let polish = crowded || (loose && k >= 2);
        if !polish {
            continue;
        }
        let real = z[k].im == 0.0;
        let mut done = false;
        for _ in 0..4 {
            let step = if real {
                let x = z[k].re;
                C64::new(horner_real(d, x) / horner_real(dd, x), 0.0)
            } else {
                horner(d, z[k]) / horner(dd, z[k])
            };
            if !step.is_finite() {
                return None;
            }
            z[k] -= step;
            if abs(step) <= 1e-15 * abs(z[k]) {
                done = true;
                break;
            }
        }
        if !done {
            return None;
        }
    }
    Some(z)
}

/// Sorts four roots by real part, then imaginary part (`total_cmp`): a deterministic
/// order whichever path found them. A sorting network of five compare-exchanges, without
/// the general sort's branches and calls.
fn sort_roots(z: &mut [C64; 4]) {
    let before = |x: &C64, y: &C64| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)).is_gt();
    for (i, j) in [(0, 1), (2, 3), (0, 2), (1, 3), (1, 2)] {
        if before(&z[i], &z[j]) {
            z.swap(i, j);
        }
    }
}

/// The uncoupled modes of a contact, approximations of its four roots: the contact's
/// relative oscillation `m̃ s² + d_c s + k_c` and the hand carrying the target,
/// `(m_i+m_t) s² + d_i s + k_i`.
fn uncoupled_modes(s: &crate::model::Scenario) -> [C64; 4] {
    let (mi, mt) = (s.hand.mass, s.target.mass);
    let m_red = mi * mt / (mi + mt);
    let c = quadratic_roots(m_red, s.contact.damping, s.contact.stiffness);
    let h = quadratic_roots(mi + mt, s.hand.damping, s.hand.stiffness);
    [c[0], c[1], h[0], h[1]]
}

/// Most QR iterations [`schur_eigenvalues`] allows (a 4×4 matrix takes a few tens).
const SCHUR_ITERATIONS: usize = 10_000;

/// The eigenvalues of `a` from its Schur decomposition, `None` if the QR iteration has not
/// converged within [`SCHUR_ITERATIONS`]. (nalgebra's `complex_eigenvalues` iterates
/// without a bound, and for some matrices with a double root at 0 never returns.)
fn schur_eigenvalues(a: Matrix4<f64>) -> Option<[C64; 4]> {
    let schur = nalgebra::linalg::Schur::try_new(a, f64::EPSILON, SCHUR_ITERATIONS)?;
    let e = schur.complex_eigenvalues();
    Some([e[0], e[1], e[2], e[3]])
}

/// The roots of the characteristic quartic `d` (derivative `dd`) by the Aberth–Ehrlich
/// iteration, started from the [`uncoupled_modes`]. `None` if it does not converge to
/// 1e-15 relative in 80 iterations (the caller then uses the Schur decomposition of `A`).
fn aberth_roots(d: &[f64; 5], dd: &[f64; 4], s: &crate::model::Scenario) -> Option<[C64; 4]> {
    let [c0, c1, h0, h1] = uncoupled_modes(s);
    let scale = abs(c0).max(abs(h0)).max(1e-300);
    // Distinct, slightly rotated starts: Aberth needs no two starts equal.
    let jitter = [
        C64::new(1.0, 1e-3),
        C64::new(1.0, -2e-3),
        C64::new(1.0, 3e-3),
        C64::new(1.0, -4e-3),
    ];
    let mut z = [c0, c1, h0, h1];
    for (k, zk) in z.iter_mut().enumerate() {
        *zk = *zk * jitter[k] + C64::new(1e-3 * scale * (k as f64 + 1.0), 0.0) * 1e-3;
    }
    for _ in 0..80 {
        let mut biggest: f64 = 0.0;
        for k in 0..4 {
            let w = horner(d, z[k]) / horner(dd, z[k]);
            let mut sum = C64::new(0.0, 0.0);
            for j in 0..4 {
                if j != k {
                    sum += (z[k] - z[j]).inv();
                }
            }
            let step = w / (C64::new(1.0, 0.0) - w * sum);
            if !step.is_finite() {
                return None;
            }
            z[k] -= step;
            biggest = biggest.max(abs(step) / abs(z[k]).max(1e-300 * scale));
        }
        if biggest <= 1e-15 {
            return z.iter().all(|v| v.is_finite()).then_some(z);
        }
    }
    None
}

/// What a contact phase's solution takes from its scenario alone, whatever its start
/// state: the derivative `D'` of the characteristic polynomial, its roots (ordered,
/// polished), and how they pair. Every contact phase of a run has the same; the exact
/// engine computes them once ([`PhaseSolution::in_contact`]).
#[derive(Clone, Copy, Debug)]
pub struct ContactRoots {
    /// `m_i, d_i, k_i, m_t, k_c, d_c` of the scenario they are of ([`ContactRoots::is_of`]).
    of: [f64; 6],
    dd: [f64; 4],
    lambda: [C64; 4],
    rho2: f64,
    paired: bool,
    weight: [f64; 4],
    partner: [usize; 4],
}

/// Equal where every number has the same bits (so that a value equals its copy, NaN
/// included).
impl PartialEq for ContactRoots {
    fn eq(&self, o: &Self) -> bool {
        let bits = |r: &Self| {
            (
                r.of.map(f64::to_bits),
                r.dd.map(f64::to_bits),
                r.lambda.map(|l| (l.re.to_bits(), l.im.to_bits())),
                r.rho2.to_bits(),
                r.paired,
                r.weight.map(f64::to_bits),
                r.partner,
            )
        };
        bits(self) == bits(o)
    }
}

impl ContactRoots {
    /// The parameters the roots depend on.
    fn key(s: &Scenario) -> [f64; 6] {
        [
            s.hand.mass,
            s.hand.damping,
            s.hand.stiffness,
            s.target.mass,
            s.contact.stiffness,
            s.contact.damping,
        ]
    }

    /// Whether these are the roots of scenario `s` (the same parameters, bit for bit).
    pub fn is_of(&self, s: &Scenario) -> bool {
        self.of.map(f64::to_bits) == Self::key(s).map(f64::to_bits)
    }

    /// The contact roots of scenario `s`.
    pub fn new(s: &Scenario) -> Self {
        let (mi, di, ki) = (s.hand.mass, s.hand.damping, s.hand.stiffness);
        let mt = s.target.mass;
        let (kc, dc) = (s.contact.stiffness, s.contact.damping);
        // `D = P_h·P_t − Q²` with the cancelling terms (`d_c²`, `2·d_c·k_c`, `k_c²`)
        // removed by hand: every coefficient a sum of non-negative products, accurate to
        // a few roundings. Subtracted in floating point they left nothing of the hand's
        // terms where `d_c² ≫ m·k_i` (a contact damper of 1e12 N·s/m on milligram bodies
        // gave the pair's oscillation a growing root).
        let d: [f64; 5] = [
            mi * mt,
            mi * dc + (di + dc) * mt,
            mi * kc + di * dc + (ki + kc) * mt,
            di * kc + ki * dc,
            ki * kc,
        ];
        let dd: [f64; 4] = std::array::from_fn(|i| d[i] * (4 - i) as f64);
        let roots = factor_roots(&d, &dd, s).or_else(|| aberth_roots(&d, &dd, s));
        // Then Schur's QR iteration on `A`, or on `A'` (the same eigenvalues, other
        // roundings), and as a last resort the uncoupled modes: whichever is taken, a
        // cluster of roots is solved by `exp(A'·t)`, for which the eigenvalues only set
        // the sampling steps.
        let (mut lambda, polish) = match roots {
            Some(r) => (r, 0),
            None => {
                let eig = schur_eigenvalues(phase_matrix(s, true))
                    .or_else(|| schur_eigenvalues(relative_matrix(s, true)))
                    .unwrap_or_else(|| uncoupled_modes(s));
                (eig, 2)
            }
        };
        // Polish those roots by Newton on D (Aberth's have converged already), snap
        // numerically real roots onto the real axis, then order them deterministically.
        for l in lambda.iter_mut() {
            for _ in 0..polish {
                let step = horner(&d, *l) / horner(&dd, *l);
                if step.is_finite() {
                    *l -= step;
                }
            }
            if l.im != 0.0 && l.im * l.im <= 1e-26 * l.norm_sqr() {
                l.im = 0.0;
            }
        }
        sort_roots(&mut lambda);
        // Squared magnitudes and distances: no square roots on the common path. Two roots
        // are repeated when their gap is small beside the larger of the two (see
        // [`REPEATED`]): a pair of slow modes beside a very fast one is not a cluster.
        let rho2 = lambda.iter().map(|l| l.norm_sqr()).fold(0.0, f64::max);
        let mut gap2 = f64::INFINITY;
        for i in 0..4 {
            for j in (i + 1)..4 {
                gap2 = gap2.min((lambda[i] - lambda[j]).norm_sqr());
            }
        }
        let finite = lambda.iter().all(|l| l.is_finite());
        let distinct =
            finite && (gap2 > REPEATED * REPEATED * rho2 || resolved_apart(&mut lambda, &d));
        // Complex roots of a real polynomial come in conjugate pairs with conjugate
        // residues: sum the upper one twice (its real part) and skip its partner.
        let mut weight = [1.0; 4];
        // Each complex root's partner: the root nearest its conjugate.
        let mut partner = [0; 4];
        let mut paired = distinct;
        for k in 0..4 {
            if !paired || lambda[k].im == 0.0 {
                continue;
            }
            let target = lambda[k].conj();
            // In root order an exact conjugate (the factors' pairs) is a neighbour: the
            // full search only where it is not.
            let exact = [k.wrapping_sub(1), k + 1]
                .into_iter()
                .find(|&j| j < 4 && lambda[j] == target);
            let nearest = match exact {
                Some(j) => {
                    partner[k] = j;
                    0.0
                }
                None => {
                    let mut nearest = f64::INFINITY;
                    for (j, l) in lambda.iter().enumerate() {
                        let gap = (l - target).norm_sqr();
                        if j != k && gap < nearest {
                            (nearest, partner[k]) = (gap, j);
                        }
                    }
                    nearest
                }
            };
            paired = nearest <= 1e-24 * rho2;
            weight[k] = if lambda[k].im > 0.0 { 2.0 } else { 0.0 };
        }
        ContactRoots {
            of: Self::key(s),
            dd,
            lambda,
            rho2,
            paired,
            weight,
            partner,
        }
    }
}

impl PhaseSolution {
    /// The solution of a phase of scenario `s` from state `x0` (relative coordinates).
    pub fn new(s: &Scenario, in_contact: bool, x0: &RelativeState) -> Self {
        if !in_contact {
            let (mi, di, ki) = (s.hand.mass, s.hand.damping, s.hand.stiffness);
            return PhaseSolution::Free {
                osc: Oscillator::new(mi, di, ki),
                x0: *x0,
            };
        }
        // The numerators first: independent of the roots, they overlap with their search.
        let (nh, nd) = Self::numerators(s, x0);
        Self::from_roots(s, &ContactRoots::new(s), &nh, &nd, x0)
    }

    /// The solution of a contact phase of scenario `s` from state `x0`, given the
    /// scenario's [`ContactRoots`] `roots` (the same as [`PhaseSolution::new`]).
    pub fn in_contact(s: &Scenario, roots: &ContactRoots, x0: &RelativeState) -> Self {
        let (nh, nd) = Self::numerators(s, x0);
        Self::from_roots(s, roots, &nh, &nd, x0)
    }

    /// The numerators `N_h`, `N_δ` of a contact phase's Laplace transforms from state
    /// `x0` (module doc), whose residues at the roots give the modes.
    #[inline(always)]
    fn numerators(s: &Scenario, x0: &RelativeState) -> ([f64; 5], [f64; 5]) {
        let (mi, di, ki) = (s.hand.mass, s.hand.damping, s.hand.stiffness);
        let mt = s.target.mass;
        let (kc, dc) = (s.contact.stiffness, s.contact.damping);
        let pt = [mt, dc, kc];
        let q = [dc, kc];
        let (a, delta, b, rate) = (x0[0], x0[1], x0[2], x0[3]);
        let rh = [mi * a, mi * b + di * a - dc * delta];
        let rt = [mt * (a + delta), mt * (b + rate) + dc * delta];
        let (a1, a2) = (mul(&rh, &pt), mul(&q, &rt));
        let nh: [f64; 5] = std::array::from_fn(|i| a1[i] + a2[i]);
        // N_δ = N_t − N_h with the cancelling terms in a and b removed (module doc).
        let w = mt * rate + dc * delta;
        let nd: [f64; 5] = [
            0.0,
            mi * mt * delta,
            mi * w + (di + dc) * mt * delta,
            di * w + ki * mt * delta + mt * (ki * a + di * b),
            ki * w + mt * ki * b,
        ];
        (nh, nd)
    }

    /// The contact phase's solution from the roots and the numerators.
    #[inline(never)]
    fn from_roots(
        s: &Scenario,
        roots: &ContactRoots,
        nh: &[f64; 5],
        nd: &[f64; 5],
        x0: &RelativeState,
    ) -> Self {
        let (nh, nd) = (*nh, *nd);
        let ContactRoots {
            dd,
            lambda,
            rho2,
            paired,
            weight,
            partner,
            ..
        } = *roots;
        // Residues N(λ)/D'(λ), the lower root of a pair taking its partner's conjugate
        // (read only for its mode's amplitude, by `live_frequency`).
        let residues = |l: C64| {
            if l.im == 0.0 {
                let inv = 1.0 / horner_real(&dd, l.re);
                return [
                    C64::new(horner_real(&nh, l.re) * inv, 0.0),
                    C64::new(horner_real(&nd, l.re) * inv, 0.0),
                ];
            }
            let den = horner(&dd, l);
            let inv = den.conj() * (1.0 / den.norm_sqr());
            [horner(&nh, l) * inv, horner(&nd, l) * inv]
        };
        let mut res: [[C64; 2]; 4] = std::array::from_fn(|k| {
            if !paired || weight[k] != 0.0 {
                residues(lambda[k])
            } else {
                [C64::new(0.0, 0.0); 2]
            }
        });
        if paired {
            for k in 0..4 {
                if weight[k] == 0.0 {
                    let [h, d] = res[partner[k]];
                    res[k] = [h.conj(), d.conj()];
                }
            }
        } else {
            let rho = rho2.sqrt();
            // A root far from every other has an accurate residue: its mode's amplitude
            // tells when a fast oscillation has died out (`live_frequency`).
            let isolated = std::array::from_fn(|k| {
                let alone = (0..4)
                    .filter(|&j| j != k)
                    .all(|j| abs(lambda[k] - lambda[j]) > REPEATED * rho);
                let amp = (abs(res[k][0]) + abs(res[k][1])) * (abs(lambda[k]) + 1.0);
                (alone && amp.is_finite()).then_some(amp)
            });
            return PhaseSolution::Matrix {
                a: relative_matrix(s, true),
                x0: *x0,
                lambda,
                isolated,
            };
        }
        // Real modes first, then the pairs, each in root order: the roots' order first,
        // then each mode's slot filled once, in turn (a running count kept in memory
        // would put a store and a load between every two slots).
        let mut order = [0; 4];
        let (mut count, mut real) = (0, 0);
        for real_pass in [true, false] {
            for k in 0..4 {
                if weight[k] != 0.0 && (lambda[k].im == 0.0) == real_pass {
                    order[count] = k;
                    count += 1;
                }
            }
            if real_pass {
                real = count;
            }
        }
        let zero = C64::new(0.0, 0.0);
        let terms: [[C64; 4]; 4] = std::array::from_fn(|m| {
            let k = order[m];
            let (w, l, [rh, rd]) = (weight[k], lambda[k], res[k]);
            if m < count {
                [rh * w, rd * w, l * rh * w, l * rd * w]
            } else {
                [zero; 4]
            }
        });
        let modes = Modes {
            real,
            count,
            lambda: std::array::from_fn(|m| if m < count { lambda[order[m]] } else { zero }),
            coef: [
                terms.map(|c| c.map(|v| v.re)),
                terms.map(|c| c.map(|v| v.im)),
            ],
        };
        PhaseSolution::Modal { lambda, res, modes }
    }

    /// The exact state `t` seconds after the phase start, in relative coordinates.
    pub fn state(&self, t: f64) -> RelativeState {
        match self {
            PhaseSolution::Modal { modes, .. } => modes.at(t),
            PhaseSolution::Matrix { a, x0, .. } => balanced_exp(a, t, x0),
            PhaseSolution::Free { osc, x0, .. } => {
                // The target moves uniformly: δ(t) = δ0 + δ̇0·t + (1 − p00)·x_h0 +
                // (t − p01)·ẋ_h0, and δ̇(t) = δ̇0 + ẋ_h0 − ẋ_h(t).
                let p = osc.propagator(t);
                let (a, delta, b, rate) = (x0[0], x0[1], x0[2], x0[3]);
                let vh = p[1][0] * a + p[1][1] * b;
                RelativeState::new(
                    p[0][0] * a + p[0][1] * b,
                    delta + rate * t + (1.0 - p[0][0]) * a + (t - p[0][1]) * b,
                    vh,
                    rate + (b - vh),
                )
            }
        }
    }

    /// The free hand's oscillator of a [`PhaseSolution::Free`] phase (`None` for the
    /// others).
    pub fn oscillator(&self) -> Option<&Oscillator> {
        match self {
            PhaseSolution::Free { osc, .. } => Some(osc),
            _ => None,
        }
    }

    /// The phasors `e^{λ_k t}` of a [`PhaseSolution::Modal`] phase's `Modes` (0 past
    /// the last; `None` for the other phases). The same function of a step `h` gives the
    /// factors that step them: the state at `t + h` is [`PhaseSolution::state_of_phasors`]
    /// of the products of the phasors of `t` and of `h`, without a transcendental
    /// function.
    pub fn phasors(&self, t: f64) -> Option<[C64; 4]> {
        match self {
            PhaseSolution::Modal { modes, .. } => Some(std::array::from_fn(|k| {
                if k >= modes.count {
                    C64::new(0.0, 0.0)
                } else if t == 0.0 {
                    C64::new(1.0, 0.0)
                } else {
                    mode_exp(modes.lambda[k], t)
                }
            })),
            _ => None,
        }
    }

    /// The state of a [`PhaseSolution::Modal`] phase from its phasors at some time (see
    /// [`PhaseSolution::phasors`]).
    pub fn state_of_phasors(&self, p: &[C64; 4]) -> RelativeState {
        let PhaseSolution::Modal { modes, .. } = self else {
            unreachable!("phasors exist only for modal phases")
        };
        modes.sum(p)
    }

    /// The phase's eigenvalues (apart: the hand's two and the target's double zero).
    pub fn eigenvalues(&self) -> [C64; 4] {
        match self {
            PhaseSolution::Modal { lambda, .. } | PhaseSolution::Matrix { lambda, .. } => *lambda,
            PhaseSolution::Free { osc, .. } => {
                let (sigma, disc) = (osc.sigma(), osc.delta2());
                let r = if disc >= 0.0 {
                    [
                        C64::new(sigma + disc.sqrt(), 0.0),
                        C64::new(sigma - disc.sqrt(), 0.0),
                    ]
                } else {
                    [
                        C64::new(sigma, (-disc).sqrt()),
                        C64::new(sigma, -(-disc).sqrt()),
                    ]
                };
                [r[0], r[1], C64::new(0.0, 0.0), C64::new(0.0, 0.0)]
            }
        }
    }

    /// The fastest angular frequency among the modes still present `t` seconds in: modes
    /// whose amplitude has decayed below 1e-12 of the largest are ignored (rad/s).
    pub fn live_frequency(&self, t: f64) -> f64 {
        match self {
            PhaseSolution::Modal { lambda, res, .. } => {
                let amp: Vec<f64> = (0..4)
                    .map(|k| {
                        (res[k][0].norm() + res[k][1].norm())
                            * (lambda[k].norm() + 1.0)
                            * (lambda[k].re * t).exp()
                    })
                    .collect();
                let top = amp.iter().copied().fold(0.0, f64::max);
                (0..4)
                    .filter(|&k| amp[k] >= 1e-12 * top)
                    .map(|k| lambda[k].im.abs())
                    .fold(0.0, f64::max)
            }
            PhaseSolution::Matrix {
                lambda, isolated, ..
            } => {
                // The clustered modes' amplitudes are unknown: the state itself stands in
                // for them (the modes sum to it), and a clustered oscillation stays live.
                let x = self.state(t);
                let state_scale = x[0].abs() + x[1].abs() + x[2].abs() + x[3].abs();
                let amp: [Option<f64>; 4] =
                    std::array::from_fn(|k| isolated[k].map(|a| a * (lambda[k].re * t).exp()));
                let top = amp.iter().flatten().copied().fold(state_scale, f64::max);
                (0..4)
                    .filter(|&k| amp[k].is_none_or(|a| a >= 1e-12 * top))
                    .map(|k| lambda[k].im.abs())
                    .fold(0.0, f64::max)
            }
            PhaseSolution::Free { .. } => self
                .eigenvalues()
                .iter()
                .map(|l| l.im.abs())
                .fold(0.0, f64::max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::exact::Dynamics;

    #[test]
    fn modal_solution_matches_the_matrix_exponential() {
        let s = Scenario::paper_fig5();
        let dynamics = Dynamics::new(&s);
        let x0 = State::new(0.001, 0.0015, 0.02, 0.05);
        let sol = PhaseSolution::new(&dynamics.scenario, true, &to_relative(&x0));
        assert!(matches!(sol, PhaseSolution::Modal { .. }));
        for t in [0.0, 1e-4, 0.01, 0.05, 0.3, 2.0] {
            let a = from_relative(&sol.state(t));
            let b = dynamics.propagate(true, &x0, t);
            for i in 0..4 {
                assert!(
                    (a[i] - b[i]).abs() <= 1e-13 * (1.0 + b.abs().max()),
                    "t={t} i={i}: {a} vs {b}"
                );
            }
        }
        let free = PhaseSolution::new(&dynamics.scenario, false, &to_relative(&x0));
        let (a, b) = (
            from_relative(&free.state(0.7)),
            dynamics.propagate(false, &x0, 0.7),
        );
        assert!((a - b).abs().max() < 1e-14);
    }

    #[test]
    fn penetration_does_not_depend_on_where_a_springless_pair_has_drifted() {
        // k_i = 0: the equations depend on x_h only through δ, so a phase started a
        // kilometre away gives the same δ(t) to rounding of δ itself — which x_t − x_h of
        // kilometre-scale positions (rounding ~1e-13 m) could not.
        for (di, dc) in [(300.0, 30.0), (0.025, 1916.0)] {
            let mut s =
                Scenario::paper_fig5().with_hand(crate::model::Impedance::new(10.0, di, 0.0));
            s.contact.damping = dc;
            let d = Dynamics::new(&s);
            let near = RelativeState::new(0.0, 1e-12, 0.02, -3e-11);
            let far = RelativeState::new(1e3, 1e-12, 0.02, -3e-11);
            for in_contact in [true, false] {
                let (a, b) = (
                    PhaseSolution::new(&d.scenario, in_contact, &near),
                    PhaseSolution::new(&d.scenario, in_contact, &far),
                );
                for t in [1e-3, 0.1, 10.0, 1e3] {
                    let (ya, yb) = (a.state(t), b.state(t));
                    let scale = ya[1].abs() + 1e-3 * ya[3].abs();
                    assert!(
                        (ya[1] - yb[1]).abs() <= 1e-9 * scale.max(1e-300),
                        "{di} {dc} {in_contact} t={t}: δ {} vs {}",
                        ya[1],
                        yb[1]
                    );
                    assert!((ya[0] + 1e3 - yb[0]).abs() <= 1e-12 * 1e3);
                }
            }
        }
    }

    #[test]
    fn quadratic_factors_give_the_roots_aberth_gives() {
        // 4000 log-uniform hands, targets and contacts over wide ranges: the factors
        // converge on 95 % of them at least (97 % with this seed), their roots are
        // Aberth's to 1e-10 of the spectral radius (the roots of a nearly repeated pair
        // are only that well determined), and each is a root of D to the rounding of
        // its terms.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut log_uniform = |lo: f64, hi: f64| (rng.random_range(lo.ln()..hi.ln())).exp();
        let (mut factored, mut total) = (0, 0);
        for _ in 0..4000 {
            let mut s = Scenario::paper_fig5().with_hand(crate::model::Impedance::new(
                log_uniform(1e-2, 1e4),
                log_uniform(1e-3, 1e5),
                log_uniform(1e-3, 1e5),
            ));
            s.target.mass = log_uniform(1e-1, 1e5);
            s.contact.stiffness = log_uniform(1e1, 1e8);
            s.contact.damping = log_uniform(1e-3, 1e5);
            let (mi, di, ki) = (s.hand.mass, s.hand.damping, s.hand.stiffness);
            let (mt, kc, dc) = (s.target.mass, s.contact.stiffness, s.contact.damping);
            let (p1, p2) = (
                mul(&[mi, di + dc, ki + kc], &[mt, dc, kc]),
                mul(&[dc, kc], &[dc, kc]),
            );
            let d: [f64; 5] = std::array::from_fn(|i| p1[i] - p2[i]);
            let dd: [f64; 4] = std::array::from_fn(|i| d[i] * (4 - i) as f64);
            total += 1;
            // A few cases (strongly overdamped modes paired differently from the start,
            // near-repeated roots) defeat the factors, and Aberth's iteration, or Schur,
            // takes over.
            let Some(f) = factor_roots(&d, &dd, &s) else {
                continue;
            };
            factored += 1;
            let Some(a) = aberth_roots(&d, &dd, &s) else {
                continue;
            };
            let rho = a.iter().map(|l| abs(*l)).fold(0.0, f64::max);
            for z in f {
                let nearest = a.iter().map(|l| abs(*l - z)).fold(f64::INFINITY, f64::min);
                assert!(nearest <= 1e-10 * rho, "{s:?}: {z} vs {a:?}");
                // |D(z)| against the size of its terms at |z|.
                let terms = d.iter().fold(0.0, |acc, &k| acc * abs(z) + k.abs());
                assert!(abs(horner(&d, z)) <= 1e-11 * terms, "{s:?}: D({z})");
            }
        }
        // The factors are the common path, not an exception.
        assert!(
            factored * 100 >= total * 95,
            "{factored} of {total} factored"
        );
    }

    /// `exp(A·t)·y` by Taylor series over steps of at most `0.25/‖A‖∞`, each term from the
    /// last (`y_{n+1} = A·y_n·h/(n+1)`): componentwise, no normwise mixing of scales.
    fn taylor_reference(a: &Matrix4<f64>, t: f64, y: &RelativeState) -> RelativeState {
        let norm = (0..4)
            .map(|i| (0..4).map(|j| a[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let n = (t * norm / 0.25).ceil().max(1.0) as usize;
        let h = t / n as f64;
        let mut y = *y;
        for _ in 0..n {
            let (mut term, mut sum) = (y, y);
            for k in 1..40 {
                term = a * term * (h / k as f64);
                sum += term;
            }
            y = sum;
        }
        y
    }

    #[test]
    fn the_matrix_path_keeps_femtometres_beside_kilometres_per_second() {
        // The stiff corners (k/m ≈ 1e18 s⁻²), with the repeated slow root at −1 that takes
        // the matrix path (d_c = 1e12) and distinct ones: over the contact's transient the
        // balanced exponential agrees with a componentwise Taylor reference to 1e-13 of
        // each component's own size (and 1e-15 of its group's start scale). Unbalanced, positions of 1e-17 m beside 1e3 m/s came
        // out as ±1e-13 m of noise, δ crossed 0 spuriously and the contact chattered.
        for (mt, dc) in [(1e8, 1e12), (1e-6, 1e12), (1e8, 5e11), (1e-6, 2e12)] {
            let s = Scenario::new(
                crate::model::Impedance::new(1e-6, 1e12, 1e12),
                crate::model::Target::new(mt, 1e3),
                crate::model::Contact::new(1e12, dc, crate::model::SeparationRule::Penetration),
            );
            let d = Dynamics::new(&s);
            let a = relative_matrix(&s, true);
            for y0 in [
                RelativeState::new(0.0, 0.0, 0.0, -1e3),
                RelativeState::new(1e-15, 2e-15, 500.0, 300.0),
            ] {
                let sol = PhaseSolution::new(&d.scenario, true, &y0);
                assert_eq!(
                    matches!(sol, PhaseSolution::Matrix { .. }),
                    dc == 1e12,
                    "{mt} {dc}"
                );
                for t in [1e-20, 1e-19, 3e-18, 2e-17, 1e-16] {
                    let (want, got) = (taylor_reference(&a, t, &y0), balanced_exp(&a, t, &y0));
                    // A velocity decayed by 1e17 is known to rounding of its start.
                    let speed = y0[2].abs() + y0[3].abs();
                    let reach = y0[0].abs() + y0[1].abs() + speed * t;
                    for i in 0..4 {
                        let floor = 1e-15 * if i < 2 { reach } else { speed };
                        assert!(
                            (got[i] - want[i]).abs() <= 1e-13 * want[i].abs() + floor,
                            "{mt} {dc} t={t} i={i}: {got:?} vs {want:?}"
                        );
                    }
                    if dc == 1e12 {
                        assert_eq!(sol.state(t), got);
                    }
                }
            }
        }
    }

    #[test]
    fn repeated_roots_fall_back_to_the_matrix_exponential() {
        // A pure-mass hand: D has a double root at 0.
        let s = Scenario::paper_fig5().with_hand(crate::model::Impedance::new(10.0, 0.0, 0.0));
        let y0 = RelativeState::new(0.0, 0.0, 0.0, 0.1);
        let sol = PhaseSolution::new(&s, true, &y0);
        assert!(matches!(sol, PhaseSolution::Matrix { .. }));
    }
}

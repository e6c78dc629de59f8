//! Virtual mass of the impedance system, VMI (docs/physics.md section 5; paper section IV).
//!
//! Three definitions of the hand's equivalent mass `m_v`:
//! - **simulated**, Eq. (11) inverted with the boundary's restitution `e`:
//!   `m_v = m_t·(v_t − v_t')/(v_t' − v_h + e·(v_t − v_h))`;
//! - **impulse-based**, Eq. (14): `m_v = (1/T)∫ [∫F dt / ẋ_h] dt`;
//! - **energy-based**, Eq. (17) with the inner integral to `t`:
//!   `m_v = (1/T)∫ [2∫ẋ_h·F dt / ẋ_h²] dt`.
//!
//! The two averages are evaluated from the simulated first contact and as the paper's
//! **prediction**: a half-sine force `sin(ωt)`, `0 ≤ t ≤ π/ω`, with `ω` the higher
//! undamped natural frequency of Eq. (24), drives the hand from rest (Eq. 18); the hand's
//! response is in closed form for every damping regime
//! (`numerics::oscillator_propagator`). Both averages are independent of the
//! force's amplitude.

use crate::model::{Impedance, Scenario};
use crate::numerics::{Oscillator, gauss_legendre};
use serde::Serialize;
use std::sync::OnceLock;

/// Why a virtual mass is not defined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Undefined {
    /// The hand velocity changes sign (or vanishes) inside the contact: `1/ẋ_h` is not
    /// integrable.
    HandReverses,
    /// The first contact did not end within the run.
    ContactNotEnded,
    /// `e_R ≥ e`: no rigid mass rebounds the target this much through this contact.
    BeyondRigid,
    /// The averages did not converge (the hand velocity nearly vanishes in the contact).
    NotConverged,
    /// The realized hand's run (docs/physics.md section 11) keeps no closed form of its
    /// motion to average over.
    NotKept,
}

impl Undefined {
    /// A sentence for reports.
    pub fn reason(&self) -> &'static str {
        match self {
            Undefined::HandReverses => {
                "the hand velocity changes sign inside the contact, so the average of 1/ẋ_h is not defined"
            }
            Undefined::ContactNotEnded => "the first contact did not end within the run",
            Undefined::BeyondRigid => {
                "e_R ≥ e: no rigid virtual mass rebounds the target this much through this contact"
            }
            Undefined::NotConverged => {
                "the average did not converge: the hand velocity nearly vanishes inside the contact"
            }
            Undefined::NotKept => {
                "the realized hand's run keeps no closed form of its motion to average over"
            }
        }
    }
}

impl std::fmt::Display for Undefined {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.reason())
    }
}

/// A virtual mass, kg, or why it is not defined.
pub type Vmi = Result<f64, Undefined>;

/// Eq. (11) inverted: the virtual mass that gives post-contact target velocity `vt_after`
/// from pre-contact velocities `vh` (hand) and `vt` (target), through a contact of
/// restitution `e`, for a target of mass `m_t`. All velocities in one frame, m/s.
///
/// With `vh = 0`, `vt = v0`, `vt_after = −e_R·v0` this is `m_t·(1 + e_R)/(e − e_R)`,
/// which increases with `e_R` and equals `m_t/e` at `e_R = 0`.
pub fn simulated_virtual_mass(target_mass: f64, e: f64, vh: f64, vt: f64, vt_after: f64) -> Vmi {
    let den = vt_after - vh + e * (vt - vh);
    if den > 0.0 {
        Ok(target_mass * (vt - vt_after) / den)
    } else {
        Err(Undefined::BeyondRigid)
    }
}

/// The impulse- (Eq. 14) and energy-based (Eq. 17) averages over one contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Averages {
    /// Impulse-based virtual mass, kg.
    pub impulse: Vmi,
    /// Energy-based virtual mass, kg.
    pub energy: Vmi,
}

impl Averages {
    /// Both averages defined: `(impulse, energy)`, kg.
    fn converged((impulse, energy): (f64, f64)) -> Self {
        Averages {
            impulse: Ok(impulse),
            energy: Ok(energy),
        }
    }

    /// Both averages undefined, for reason `u`.
    pub fn undefined(u: Undefined) -> Self {
        Averages {
            impulse: Err(u),
            energy: Err(u),
        }
    }
}

/// Whether a node's hand velocity `v` and force `f` keep the averages defined: `v`
/// positive and finite, `f` finite. Without branches, so that a panel's nodes are tested
/// side by side.
#[inline(always)]
fn usable(v: f64, f: f64) -> bool {
    (v > 0.0) & (v < f64::INFINITY) & (f.abs() < f64::INFINITY)
}

const NODES: usize = 12;
// The panel sums go four nodes at a time ([`horner_at_nodes`], the spectral sums).
const _: () = assert!(NODES.is_multiple_of(4));
const MAX_PANELS: usize = 512;
const GRADING: usize = 3;
const REL_TOL: f64 = 1e-11;

/// Gauss–Legendre nodes `x`, weights `w` on `[-1, 1]`, and the integration matrix
/// `S[k][j] = ∫_{-1}^{x_k} ℓ_j(y) dy` of the Lagrange basis on those nodes: `Σ_j S[k][j]·f(x_j)`
/// is `∫_{-1}^{x_k} f` for every polynomial of degree below [`NODES`].
struct Rule {
    x: Vec<f64>,
    w: Vec<f64>,
    s: Vec<[f64; NODES]>,
    /// `S` transposed: `st[m][k] = S[k][m]`.
    st: [[f64; NODES]; NODES],
    /// `L[i][k] = (2j+1)/2·w_k·P_j(x_k)` for `j = NODES − 1 − i`: `Σ_k L[i][k]·f(x_k)` is
    /// the coefficient of `P_j` in the Legendre series of the polynomial interpolating `f`
    /// on the nodes (the rule integrates `P_j` times it exactly), for the four highest
    /// degrees, which [`Rule::error`] reads.
    tail: [[f64; NODES]; 4],
}

/// What the one-pass averages' error estimates ([`Rule::error`], [`Rule::panel_errors`])
/// are compared with, relative to the average: a tenth of the tolerance the two-estimate
/// tests hold, since a panel accepted on its own estimate is not refined.
const ONE_PASS_TOL: f64 = 0.1 * REL_TOL;

/// How many times its leading term [`averages_on_panels`] takes an inner integral's
/// error to be, for the terms after it.
const INNER_SAFETY: f64 = 10.0;

impl Rule {
    /// The rule's error estimate for `∫_{-1}^{1} f` from the values `f` at the nodes: the
    /// terms of `f`'s Legendre series of degree `2n` and up, which the rule does not
    /// integrate, extrapolated from the last four coefficients `c_j` of the polynomial
    /// interpolating the values, `τ·r^{n+1}` with `τ = |c_{n−1}| + |c_{n−2}|` and the
    /// decay rate per degree `r = min(1, sqrt(τ/(|c_{n−3}| + |c_{n−4}|)))` (pairs of
    /// degrees, so that one coefficient passing near 0 does not fake a decay). Rounding
    /// noise in `f` stops the decay (`r = 1`): the estimate is then the noise itself.
    /// On the paper's hands (Fig. 5's sweep) the predictions it accepts, with estimates
    /// from 1e-17 to 1e-13 of them, agree with the adaptive meshes' to 2.4e-15 (rounding).
    fn error(&self, f: &[f64; NODES]) -> f64 {
        let c =
            std::array::from_fn(|i| self.tail[i].iter().zip(f).map(|(l, v)| l * v).sum::<f64>());
        Self::extrapolated(Self::decay(&c))
    }

    /// `(τ, r)` of [`Rule::error`] from the four highest coefficients `c` (`(0, 0)` when
    /// `τ = 0`).
    #[inline(always)]
    fn decay(c: &[f64; 4]) -> (f64, f64) {
        let tau = c[0].abs() + c[1].abs();
        if tau == 0.0 {
            return (0.0, 0.0);
        }
        // 1 for a zero `|c_{n−3}| + |c_{n−4}|` below a non-zero `τ`.
        (tau, (tau / (c[2].abs() + c[3].abs())).sqrt().min(1.0))
    }

    /// [`Rule::error`]'s `τ·r^{n+1}`.
    #[inline(always)]
    fn extrapolated((tau, r): (f64, f64)) -> f64 {
        tau * r.powi(NODES as i32 + 1)
    }

    /// The error estimates of one panel of [`averages_on_panels`] (half-width `hh`), for
    /// its impulse and energy sums, from its samples `v`, `f` and the inner integrals
    /// `imp`, `work` at its nodes, given the inner integrals' errors `carried` from the
    /// panels before; and what this panel adds to those.
    ///
    /// With `g` the outer integrand (`I/ẋ_h`, `2W/ẋ_h²`) and `u` the weight of an error
    /// of the inner integral in it (`1/ẋ_h`, `2/ẋ_h²`): the outer rule's error,
    /// `(h/2)·`[`Rule::error`]`(g)`; the carried errors, `carried·(h/2)·Σ w_k·u_k`; and the
    /// panel's own inner error. That one is, to leading order, the inner integrand's first
    /// left-out coefficient `c_n` (≈ `τ·r` of [`Rule::error`]) times `∫_{-1}^{x_k}
    /// P_n = −P_{n−1}(x_k)/(n+1)` at each node `x_k` (a root of `P_n`), whose sum with
    /// the weights `w_k·u_k` is `2/(2n−1)` times `u`'s coefficient of `P_{n−1}`:
    /// `INNER_SAFETY·(h/2)²·2/((n+1)(2n−1))·(|c_n|·|ĉ_{n−1}(u)| + |c_{n+1}|·|ĉ_{n−2}(u)|)`,
    /// the second the next term's, whose weight is `u`'s coefficient of `P_{n−2}`
    /// (`c_{n+1} ≈ τ·r²`). What the panel carries on is the rule's error on its whole
    /// inner integrals, `(h/2)·`[`Rule::error`].
    #[inline(always)]
    fn panel_errors(
        &self,
        hh: f64,
        v: &[f64; NODES],
        f: &[f64; NODES],
        imp: &[f64; NODES],
        work: &[f64; NODES],
        carried: [f64; 2],
    ) -> ([f64; 2], [f64; 2]) {
        // Rows: the outer integrands, the inner integrands, the weights `u`.
        let mut rows = [[0.0; NODES]; 6];
        for k in 0..NODES {
            let inv = 1.0 / v[k];
            let inv2 = 2.0 * inv * inv;
            rows[0][k] = imp[k] * inv;
            rows[1][k] = work[k] * inv2;
            rows[2][k] = f[k];
            rows[3][k] = v[k] * f[k];
            rows[4][k] = inv;
            rows[5][k] = inv2;
        }
        // The four highest Legendre coefficients of each row (of the weights', the two
        // highest are read), and the weights' panel sums.
        let mut c = [[0.0; 4]; 6];
        let mut weighted = [0.0; 2];
        for k in 0..NODES {
            for (row, ck) in rows.iter().zip(c.iter_mut()) {
                for (cki, tail) in ck.iter_mut().zip(&self.tail) {
                    *cki += tail[k] * row[k];
                }
            }
            weighted[0] += self.w[k] * rows[4][k];
            weighted[1] += self.w[k] * rows[5][k];
        }
        let leading = 2.0 / ((NODES + 1) as f64 * (2 * NODES - 1) as f64);
        let mut panel = [0.0; 2];
        let mut more = [0.0; 2];
        for i in 0..2 {
            let outer = Self::extrapolated(Self::decay(&c[i]));
            let (tau, r) = Self::decay(&c[2 + i]);
            // The next term, `c_{n+1} ≈ τ·r²`'s, is weighted by `u`'s `P_{n−2}` coefficient:
            // both terms, so that a `u` whose `P_{n−1}` one nearly vanishes (nearly even on
            // the panel) is not taken for an exact panel.
            let weight = r * c[4 + i][0].abs() + r * r * c[4 + i][1].abs();
            let own = INNER_SAFETY * hh * tau * leading * weight;
            panel[i] = hh * (outer + (carried[i] * weighted[i] + own));
            more[i] = hh * Self::extrapolated((tau, r));
        }
        (panel, more)
    }
}

fn rule() -> &'static Rule {
    static RULE: OnceLock<Rule> = OnceLock::new();
    RULE.get_or_init(|| {
        let (x, w) = gauss_legendre(NODES);
        let (y, v) = gauss_legendre(2 * NODES);
        let basis = |j: usize, t: f64| {
            (0..NODES)
                .filter(|&m| m != j)
                .map(|m| (t - x[m]) / (x[j] - x[m]))
                .product::<f64>()
        };
        let s: Vec<[f64; NODES]> = (0..NODES)
            .map(|k| {
                let half = 0.5 * (x[k] + 1.0);
                std::array::from_fn(|j| {
                    (0..2 * NODES)
                        .map(|i| v[i] * half * basis(j, -1.0 + half * (y[i] + 1.0)))
                        .sum()
                })
            })
            .collect();
        let tail = std::array::from_fn(|i| {
            let j = NODES - 1 - i;
            std::array::from_fn(|k| {
                // P_j(x_k) by the three-term recurrence.
                let (mut p0, mut p1) = (1.0, x[k]);
                for m in 2..=j {
                    let mf = m as f64;
                    let p2 = ((2.0 * mf - 1.0) * x[k] * p1 - (mf - 1.0) * p0) / mf;
                    p0 = p1;
                    p1 = p2;
                }
                let pj = if j == 0 { p0 } else { p1 };
                0.5 * (2 * j + 1) as f64 * w[k] * pj
            })
        });
        let st = std::array::from_fn(|m| std::array::from_fn(|k| s[k][m]));
        Rule { x, w, s, st, tail }
    })
}

/// The averages of Eqs. (14) and (17) over a contact of duration `duration` (s) that
/// starts with the hand at rest, from a function giving the hand velocity (m/s) and the
/// contact force (N) at time `t` after the contact start.
///
/// Composite Gauss–Legendre (12 nodes a panel) for the outer average; the inner
/// cumulative integrals `∫F`, `∫ẋ_h·F` to each node are the sums over whole panels plus
/// the integral of the panel's interpolating polynomial from its start to the node, on
/// the same nodes (spectral integration), so each panel costs 12 samples. The first of
/// `P` equal panels is graded geometrically toward `t = 0` (three sub-panels, ratio 4),
/// where both integrands are ratios of vanishing quantities and the inner integrals must
/// be accurate relative to their own small size. The estimate on `P = 2` panels is the
/// result where its own error estimates (the Legendre tails of its samples) are within
/// 1e-12 of both averages; otherwise `P` goes from 1 and doubles from 2 until two
/// successive estimates agree to 1e-11 relative. A hand velocity that is not positive at
/// any node makes both averages [`Undefined::HandReverses`].
pub fn contact_averages(duration: f64, sample: impl Fn(f64) -> (f64, f64)) -> Averages {
    contact_averages_of_panels(
        duration,
        |t: &PanelNodes, v: &mut PanelNodes, f: &mut PanelNodes| {
            // Node by node, up to the first that makes the averages undefined (the rest read
            // as not finite): `sample` is not called past a reversal.
            let mut undefined = false;
            for k in 0..NODES {
                (v[k], f[k]) = if undefined {
                    (f64::NAN, f64::NAN)
                } else {
                    sample(t[k])
                };
                undefined = undefined || v[k] <= 0.0 || !v[k].is_finite() || !f[k].is_finite();
            }
        },
    )
}

/// The polynomials `coefs[i]` (lowest power first) by Horner's rule at the first `count`
/// nodes `x` (the others 0): every node up to `count`, in blocks of four, and the
/// polynomials side by side, each node's chain of products and sums in the order of its
/// own Horner sum (the same numbers as one node after the other), their sums in
/// registers. All the blocks' chains advance together, a term at a time: one chain's
/// product waits for its previous sum, and the others fill that wait. A block's nodes
/// past `count` are summed too, and not read.
#[inline(always)]
pub(crate) fn horner_at_nodes<const P: usize, const N: usize>(
    coefs: [&[f64; N]; P],
    x: &PanelNodes,
    count: usize,
) -> [PanelNodes; P] {
    let mut out = match count.div_ceil(4) {
        0 => [[0.0; NODES]; P],
        1 => horner_blocks::<P, N, 1>(coefs, x),
        2 => horner_blocks::<P, N, 2>(coefs, x),
        _ => horner_blocks::<P, N, { NODES / 4 }>(coefs, x),
    };
    for o in &mut out {
        o[count..].fill(0.0);
    }
    out
}

/// [`horner_at_nodes`] at the first `4·B` nodes (the others 0).
#[inline(always)]
fn horner_blocks<const P: usize, const N: usize, const B: usize>(
    coefs: [&[f64; N]; P],
    x: &PanelNodes,
) -> [PanelNodes; P] {
    let mut acc = [[[0.0; 4]; B]; P];
    for n in (0..N).rev() {
        for (a, c) in acc.iter_mut().zip(&coefs) {
            for (block, ab) in a.iter_mut().enumerate() {
                for j in 0..4 {
                    ab[j] = ab[j] * x[4 * block + j] + c[n];
                }
            }
        }
    }
    let mut out = [[0.0; NODES]; P];
    for (o, a) in out.iter_mut().zip(&acc) {
        for (block, ab) in a.iter().enumerate() {
            o[4 * block..4 * block + 4].copy_from_slice(ab);
        }
    }
    out
}

/// The nodes of one panel of [`contact_averages`], in increasing time order.
pub(crate) type PanelNodes = [f64; NODES];

/// What samples a contact for [`contact_averages_of_panels`]: given a panel's nodes `t`
/// (increasing), it writes the hand velocity `v` and the force `f` at each. A closure is
/// one; a type of its own, whose method is `#[inline(always)]`, is compiled into each
/// instruction set's quadrature ([`crate::numerics::has_wide_vectors`]).
pub(crate) trait PanelSampler {
    /// `v`, `f` at the nodes `t`.
    fn sample(&mut self, t: &PanelNodes, v: &mut PanelNodes, f: &mut PanelNodes);
}

impl<F: FnMut(&PanelNodes, &mut PanelNodes, &mut PanelNodes)> PanelSampler for F {
    #[inline(always)]
    fn sample(&mut self, t: &PanelNodes, v: &mut PanelNodes, f: &mut PanelNodes) {
        self(t, v, f)
    }
}

/// [`contact_averages`] from a function that samples a whole panel at once: given the
/// panel's nodes `t` (increasing), it writes the hand velocity `v` and the force `f` at
/// each, so that a sampler can interleave the nodes' independent work (the same numbers
/// as node by node).
///
/// The estimate on `P = 2` panels is taken first, with error estimates of its own
/// ([`averages_on_panels`]); where they are within [`ONE_PASS_TOL`] of both averages it
/// is the result, without the `P = 1` estimate that would only confirm it (and where
/// that test passes too, the same number). Otherwise the estimates go on as before:
/// `P = 1`, then `P` doubling from 4, each compared with the one before. Over random
/// contacts the estimates the one-pass test accepts are within 3.0e-13 of the converged
/// averages; those the two-estimate test alone accepted, within 3e-11
/// (`one_pass_averages_hold_a_tenth_of_the_tolerance` in `engine::exact`). The
/// estimates are not bounds: with [`INNER_SAFETY`] 3 instead of 10 the test accepted
/// nearly undamped contacts 3e-11 off (a layer at the contact's start, `t ~ d_c/k_c`,
/// far thinner than the first panel, which its nodes do not see and the two-estimate
/// test missed as well). A hand velocity that is not positive at a node of `P = 1` but
/// at none of `P = 2` is not seen either; a reversal inside the first contact has made
/// it sticky before its averages are taken ([`crate::virtual_mass::Undefined::HandReverses`]).
pub(crate) fn contact_averages_of_panels(duration: f64, mut sample: impl PanelSampler) -> Averages {
    let close = |a: (f64, f64), b: (f64, f64)| {
        let close = |a: f64, b: f64| (a - b).abs() <= REL_TOL * a.abs().max(b.abs());
        close(a.0, b.0) && close(a.1, b.1)
    };
    let mut estimate =
        |panels: usize, errors: bool| averages_on_panels(duration, panels, errors, &mut sample);
    let mut prev = match estimate(2, true) {
        Ok((est, err))
            if err[0] <= ONE_PASS_TOL * est.0.abs() && err[1] <= ONE_PASS_TOL * est.1.abs() =>
        {
            return Averages::converged(est);
        }
        Ok((est, _)) => est,
        Err(u) => return Averages::undefined(u),
    };
    match estimate(1, false) {
        Ok((coarse, _)) if close(prev, coarse) => return Averages::converged(prev),
        Ok(_) => {}
        Err(u) => return Averages::undefined(u),
    }
    let mut panels = 4;
    loop {
        let est = match estimate(panels, false) {
            Ok((e, _)) => e,
            Err(u) => return Averages::undefined(u),
        };
        if close(est, prev) {
            return Averages::converged(est);
        }
        if panels >= MAX_PANELS {
            return Averages::undefined(Undefined::NotConverged);
        }
        prev = est;
        panels *= 2;
    }
}

/// [`averages_on_panels`] with its error estimates, for tests: the `(impulse, energy)`
/// estimate on `panels` panels and the estimates of their errors.
#[cfg(test)]
pub(crate) fn averages_at(
    duration: f64,
    panels: usize,
    mut sample: impl PanelSampler,
) -> Result<((f64, f64), [f64; 2]), Undefined> {
    averages_on_panels(duration, panels, true, &mut sample)
}

/// [`averages_on_panels`] (with its error estimates) as built and compiled for AVX2, for
/// tests: `None` where there is no twin to compare, on a processor without AVX2 and FMA
/// ([`crate::numerics::has_wide_vectors`]) or off x86-64.
#[cfg(test)]
#[allow(clippy::type_complexity)]
pub(crate) fn averages_on_both_builds(
    duration: f64,
    panels: usize,
    mut sample: impl PanelSampler,
) -> Option<[Result<((f64, f64), [f64; 2]), Undefined>; 2]> {
    #[cfg(target_arch = "x86_64")]
    if crate::numerics::has_wide_vectors() {
        let built = averages_on_panels_as_built(duration, panels, true, &mut sample);
        // SAFETY: the processor has the features the twin is compiled for.
        let wide = unsafe { averages_on_panels_wide(duration, panels, true, &mut sample) };
        return Some([built, wide]);
    }
    let _ = (duration, panels, &mut sample);
    None
}

/// The estimate of [`contact_averages_of_panels`] on `panels` equal panels, the first
/// graded: the `(impulse, energy)` averages, and, with `errors`, estimates of their
/// errors (else 0), summed over the panels ([`Rule::panel_errors`]).
fn averages_on_panels(
    duration: f64,
    panels: usize,
    errors: bool,
    sample: &mut impl PanelSampler,
) -> Result<((f64, f64), [f64; 2]), Undefined> {
    #[cfg(target_arch = "x86_64")]
    if crate::numerics::has_wide_vectors() {
        // SAFETY: the processor has the features the twin is compiled for.
        return unsafe { averages_on_panels_wide(duration, panels, errors, sample) };
    }
    averages_on_panels_as_built(duration, panels, errors, sample)
}

/// [`averages_on_panels`] compiled for AVX2 ([`crate::numerics::has_wide_vectors`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn averages_on_panels_wide(
    duration: f64,
    panels: usize,
    errors: bool,
    sample: &mut impl PanelSampler,
) -> Result<((f64, f64), [f64; 2]), Undefined> {
    averages_on_panels_as_built(duration, panels, errors, sample)
}

/// [`averages_on_panels`]' work, for each instruction set it is compiled for.
#[inline(always)]
fn averages_on_panels_as_built(
    duration: f64,
    panels: usize,
    errors: bool,
    sample: &mut impl PanelSampler,
) -> Result<((f64, f64), [f64; 2]), Undefined> {
    let r = rule();
    let h = duration / panels as f64;
    let (mut imp_acc, mut work_acc) = (0.0, 0.0);
    let (mut out_imp, mut out_energy) = (0.0, 0.0);
    // The error estimates: of the outer sums, and of the inner integrals carried from
    // the panels before.
    let mut err = [0.0; 2];
    let mut carried = [0.0; 2];
    let mut v = [0.0; NODES];
    let mut f = [0.0; NODES];
    let graded = (0..GRADING).map(|g| {
        let lo = if g == 0 {
            0.0
        } else {
            h * 0.25f64.powi((GRADING - g) as i32)
        };
        (lo, h * 0.25f64.powi((GRADING - 1 - g) as i32))
    });
    let uniform = (1..panels).map(|j| (j as f64 * h, (j + 1) as f64 * h));
    for (a, b) in graded.chain(uniform) {
        let h = b - a;
        let t = std::array::from_fn(|k| a + 0.5 * h * (1.0 + r.x[k]));
        sample.sample(&t, &mut v, &mut f);
        if !(0..NODES).fold(true, |ok, k| ok & usable(v[k], f[k])) {
            return Err(Undefined::HandReverses);
        }
        // `Σ_m S[k][m]·f_m` and `Σ_m S[k][m]·v_m·f_m`, each summed in the order of `m`,
        // for four nodes `k` at a time, so that the sums stay in registers.
        let (mut ii, mut ww) = ([0.0; NODES], [0.0; NODES]);
        for block in 0..NODES / 4 {
            let (mut i4, mut w4) = ([0.0; 4], [0.0; 4]);
            for m in 0..NODES {
                let (vm, fm) = (v[m], f[m]);
                let s = &r.st[m][4 * block..4 * block + 4];
                for j in 0..4 {
                    i4[j] += s[j] * fm;
                    w4[j] += s[j] * vm * fm;
                }
            }
            ii[4 * block..4 * block + 4].copy_from_slice(&i4);
            ww[4 * block..4 * block + 4].copy_from_slice(&w4);
        }
        let (mut imp, mut work) = ([0.0; NODES], [0.0; NODES]);
        for k in 0..NODES {
            imp[k] = imp_acc + 0.5 * h * ii[k];
            work[k] = work_acc + 0.5 * h * ww[k];
            out_imp += 0.5 * h * r.w[k] * imp[k] / v[k];
            out_energy += 0.5 * h * r.w[k] * 2.0 * work[k] / (v[k] * v[k]);
        }
        if errors {
            let (panel, more) = r.panel_errors(0.5 * h, &v, &f, &imp, &work, carried);
            for i in 0..2 {
                err[i] += panel[i];
                carried[i] += more[i];
            }
        }
        imp_acc += 0.5 * h * (0..NODES).map(|k| r.w[k] * f[k]).sum::<f64>();
        work_acc += 0.5 * h * (0..NODES).map(|k| r.w[k] * v[k] * f[k]).sum::<f64>();
    }
    Ok((
        (out_imp / duration, out_energy / duration),
        [err[0] / duration, err[1] / duration],
    ))
}

/// The paper's prediction of the virtual mass from the half-sine force approximation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    /// Force frequency `ω`, rad/s: the higher root of Eq. (24).
    pub omega: f64,
    /// Free-end approximation `ω' = sqrt(k_c/m̃)` of Eq. (26), rad/s.
    pub omega_free_end: f64,
    /// Predicted contact duration `π/ω`, s.
    pub duration: f64,
    /// Impulse-based prediction (Eq. 14), kg.
    pub impulse: Vmi,
    /// Energy-based prediction (Eq. 17), kg.
    pub energy: Vmi,
}

/// The higher undamped natural frequency of the coupled system, Eq. (24), rad/s:
/// `ω² = ½[ω1² + ω2²(1+μ)] + ½·sqrt([ω1² + ω2²(1+μ)]² − 4ω1²ω2²)`, with
/// `ω1² = k_i/m_i`, `ω2² = k_c/m_t`, `μ = m_t/m_i` (Eq. 25).
pub fn contact_frequency(hand: &Impedance, target_mass: f64, contact_stiffness: f64) -> f64 {
    let w1 = hand.stiffness / hand.mass;
    let w2 = contact_stiffness / target_mass;
    let mu = target_mass / hand.mass;
    let s = w1 + w2 * (1.0 + mu);
    let disc = (s * s - 4.0 * w1 * w2).max(0.0).sqrt();
    (0.5 * (s + disc)).sqrt()
}

/// Hand velocity (m/s) at time `t` under the force `sin(ωt)` (N) from rest (Eq. 18), in
/// closed form: the particular response `Im[H·e^{iωt}]`, `H = 1/(k − mω² + i·dω)`, plus
/// the free response that cancels its initial state, propagated exactly.
///
/// Near `t = 0` the two parts cancel to `O(t²)`; there (`ω·t` and the hand's rates times
/// `t` at most 0.5) the velocity is summed instead from its Taylor series, whose
/// coefficients follow from Eq. (18): `m(n+2)(n+1)a_{n+2} + d(n+1)a_{n+1} + k·a_n = s_n`
/// with `sin(ωt) = Σ s_n tⁿ` and `a_0 = a_1 = 0`.
pub fn half_sine_hand_velocity(hand: &Impedance, omega: f64, t: f64) -> f64 {
    HalfSine::new(hand, omega).sample(t).0
}

/// Terms of the Taylor series of the half-sine response (an entire function: at
/// `rate·t ≤ 0.5` the coefficients fall like `0.5ⁿ/n!` and the tail is below rounding).
const TAYLOR_TERMS: usize = 30;

/// The hand's response to the half-sine force `F = sin(ωt)` from rest (Eq. 18), with
/// everything that does not depend on `t` computed once per prediction: the Taylor
/// coefficients of `ẋ_h` and of the work `W = ∫ẋ_h·F dt`, the frequency response `H`
/// and the free response's initial state.
struct HalfSine {
    hand: Impedance,
    /// The hand's oscillator, for the free response's propagator.
    osc: Oscillator,
    omega: f64,
    /// Up to this time the Taylor series are summed, s.
    taylor_until: f64,
    /// `ẋ_h = t·Σ c_n·tⁿ`, `c_n = (n+2)·a_{n+2}`.
    velocity: [f64; TAYLOR_TERMS],
    /// `W = t⁴·Σ w_n·tⁿ`.
    work: [f64; TAYLOR_TERMS],
    /// `H = a + i·b`.
    a: f64,
    b: f64,
    /// `G(s) = (p·y + q·y')·sin ωs + (r·y + u·y')·cos ωs` has `G' = y·sin ωs` for every
    /// free response `y` of the hand (`m·y'' + d·y' + k·y = 0`), `[p, q, r, u]`; and
    /// `G(0)` for the free velocity that cancels the particular response's initial state.
    g: [f64; 4],
    g0: f64,
}

impl HalfSine {
    fn new(hand: &Impedance, omega: f64) -> Self {
        let (m, d, k) = (hand.mass, hand.damping, hand.stiffness);
        let rate = omega.max(d / m).max((k / m).sqrt());
        let mut a = [0.0f64; TAYLOR_TERMS + 2];
        let mut velocity = [0.0; TAYLOR_TERMS];
        // sin(ωt) = Σ sines[n]·tⁿ.
        let mut sines = [0.0; TAYLOR_TERMS];
        // ẋ_h·F = Σ_p (Σ_j c_{j−1}·s_{p−j}) t^p from p = 3 on (ẋ_h = O(t²), F = O(t)), so
        // W = Σ_p [..]·t^{p+1}/(p+1) = t⁴·Σ_n w_n tⁿ with p = n + 3. The last two terms
        // would need velocity terms beyond the series: left at 0.
        let mut work = [0.0; TAYLOR_TERMS];
        let mut s_n = omega; // coefficient of t¹ in sin(ωt)
        for n in 0..TAYLOR_TERMS {
            let sn = if n % 2 == 1 { s_n } else { 0.0 };
            sines[n] = sn;
            if n % 2 == 1 {
                s_n *= -omega * omega / ((n + 1) as f64 * (n + 2) as f64);
            }
            // `w_{p−3}` for `p = n + 1`, whose terms are all known by now (the velocity's
            // up to `c_{n−1}`, the sine's up to `s_n`): summed while the recurrence below
            // waits on its division.
            let p = n + 1;
            if p >= 3 {
                let conv: f64 = (1..p).map(|j| velocity[j - 1] * sines[p - j]).sum();
                work[p - 3] = conv / (p + 1) as f64;
            }
            a[n + 2] = (sn - d * (n + 1) as f64 * a[n + 1] - k * a[n])
                / (m * (n + 2) as f64 * (n + 1) as f64);
            velocity[n] = (n + 2) as f64 * a[n + 2];
        }
        let re = k - m * omega * omega;
        let im = d * omega;
        let nn = re * re + im * im;
        let (a, b) = (re / nn, -im / nn);
        // G' = y·sin ωs for y'' = −(d/m)·y' − (k/m)·y: matching the terms in y, y' of
        // sin and cos gives q = −m·a, u = m·b, p = k·b/ω, r = d·b + m·a·ω (H = a + i·b).
        let g = [k * b / omega, -m * a, d * b + m * a * omega, m * b];
        // The free velocity starts at −a·ω (position −b): y'(0) = (d·a·ω + k·b)/m.
        let (y0, dy0) = (-a * omega, (d * a * omega + k * b) / m);
        HalfSine {
            hand: *hand,
            osc: Oscillator::new(m, d, k),
            omega,
            taylor_until: 0.5 / rate,
            velocity,
            work,
            a,
            b,
            g,
            g0: g[2] * y0 + g[3] * dy0,
        }
    }

    /// `(ẋ_h, F, ∫_0^t F dt)` at time `t`; `∫F = (1 − cos ωt)/ω = 2·sin²(ωt/2)/ω`, exact
    /// relative to its size near `t = 0`.
    fn sample(&self, t: f64) -> (f64, f64, f64) {
        let (v, sin, impulse, _, _) = self.sample_with::<false>(t);
        (v, sin, impulse)
    }

    /// [`HalfSine::sample`] and, with `WORK`, `W = ∫_0^t ẋ_h·F dt` and a bound for its
    /// rounding error (else 0 and 0). Up to `4·taylor_until` (`rate·t ≤ 2`) `W` is its
    /// Taylor series (the terms at most `e²` times the sum, 28 of them: the remainder is
    /// below `2²⁸/28! < 1e-21` of it); beyond, in closed form from the same sines and
    /// exponentials, `W = (a/2)·sin²ωt − (b/2)·(ωt − sin ωt·cos ωt) + G(t) − G(0)` (the
    /// particular response's part and the free response's, [`HalfSine::g`]), whose terms
    /// cancel where the hand is heavily damped: the bound is `8ε` times the sum of their
    /// magnitudes.
    #[inline(always)]
    fn sample_with<const WORK: bool>(&self, t: f64) -> (f64, f64, f64, f64, f64) {
        let series = (WORK && t <= 4.0 * self.taylor_until).then(|| self.work_series(t));
        let velocity = (t <= self.taylor_until)
            .then(|| t * self.velocity.iter().rev().fold(0.0, |acc, c| acc * t + c));
        self.sample_from::<WORK>(t, series, velocity)
    }

    /// [`HalfSine::sample_with`] given the Taylor series' `W` (`series`, where `WORK` and
    /// `t ≤ 4·taylor_until`) and `ẋ_h` (`velocity`, where `t ≤ taylor_until`).
    #[inline(always)]
    fn sample_from<const WORK: bool>(
        &self,
        t: f64,
        series: Option<f64>,
        velocity: Option<f64>,
    ) -> (f64, f64, f64, f64, f64) {
        let omega = self.omega;
        let (sh, ch) = libm::sincos(0.5 * omega * t);
        let (sin, cos) = (2.0 * sh * ch, (ch - sh) * (ch + sh));
        let impulse = 2.0 * sh * sh / omega;
        let series_work = series.is_some();
        let w = series.unwrap_or(0.0);
        if let Some(v) = velocity {
            return (v, sin, impulse, w, 0.0);
        }
        let (m, d, k) = (self.hand.mass, self.hand.damping, self.hand.stiffness);
        let (a, b) = (self.a, self.b);
        let p = self.osc.propagator(t);
        let (x0, v0) = (-b, -a * omega);
        let v_hom = p[1][0] * x0 + p[1][1] * v0;
        let v_part = a * omega * cos - b * omega * sin;
        if !WORK || series_work {
            return (v_hom + v_part, sin, impulse, w, 0.0);
        }
        let x_hom = p[0][0] * x0 + p[0][1] * v0;
        let dv_hom = -(d * v_hom + k * x_hom) / m;
        let [gp, gq, gr, gu] = self.g;
        let g = (gp * v_hom + gq * dv_hom) * sin + (gr * v_hom + gu * dv_hom) * cos;
        let terms = [
            0.5 * a * sin * sin,
            -0.5 * b * (omega * t - sin * cos),
            g,
            -self.g0,
        ];
        let w = terms.iter().sum::<f64>();
        let size = 0.5 * (b * omega * t).abs()
            + terms.iter().map(|x| x.abs()).sum::<f64>()
            + (gp * v_hom).abs()
            + (gq * dv_hom).abs()
            + (gr * v_hom).abs()
            + (gu * dv_hom).abs();
        (v_hom + v_part, sin, impulse, w, 8.0 * f64::EPSILON * size)
    }

    /// [`HalfSine::sample_with`] at each node `t` of a panel (increasing), the same numbers:
    /// the Taylor series of the nodes that take them (a prefix of the panel) summed by
    /// Horner's rule for all those nodes at once, each node's chain of products
    /// interleaved with the others'.
    fn sample_panel<const WORK: bool>(
        &self,
        t: &[f64; NODES],
    ) -> [(f64, f64, f64, f64, f64); NODES] {
        let prefix = |until: f64| t.iter().take_while(|&&tk| tk <= until).count();
        let series_work = if WORK {
            prefix(4.0 * self.taylor_until)
        } else {
            0
        };
        let series_velocity = prefix(self.taylor_until);
        // Side by side where both are summed at the same nodes.
        let [w, v] = if series_work == series_velocity {
            horner_at_nodes([&self.work, &self.velocity], t, series_work)
        } else {
            let [w] = horner_at_nodes([&self.work], t, series_work);
            let [v] = horner_at_nodes([&self.velocity], t, series_velocity);
            [w, v]
        };
        std::array::from_fn(|k| {
            let tk = t[k];
            let series = if k < series_work {
                let t2 = tk * tk;
                Some(t2 * t2 * w[k])
            } else {
                None
            };
            let velocity = (k < series_velocity).then(|| tk * v[k]);
            self.sample_from::<WORK>(tk, series, velocity)
        })
    }

    /// `W = ∫_0^t ẋ_h·F dt` from its Taylor series, for `t ≤ 4·taylor_until`.
    fn work_series(&self, t: f64) -> f64 {
        let t2 = t * t;
        t2 * t2 * self.work.iter().rev().fold(0.0, |acc, c| acc * t + c)
    }
}

/// One panel of the prediction's quadrature: `∫(∫F)/ẋ_h` (Eq. 14's outer integrand,
/// with `∫F` exact), `∫2/ẋ_h²`, `∫2(W − W(a))/ẋ_h²` and `ΔW = ∫ẋ_h·F`; Eq. (17)'s outer
/// integral over the panel is `W(a)·∫2/ẋ_h² + ∫2(W − W(a))/ẋ_h²`.
#[derive(Clone, Copy, Debug, Default)]
struct HalfSinePanel {
    impulse: f64,
    inv_v2: f64,
    work: f64,
    dw: f64,
    /// Only for an initial panel: `∫2W/ẋ_h²` with `W` in closed form (its own Eq. 17
    /// outer integral, no inner quadrature), and the error estimates ([`Rule::error`]) of
    /// `impulse` and of `work_abs`.
    work_abs: f64,
    err: [f64; 2],
    /// The largest bound of the closed form's rounding relative to `W` at a node.
    w_rounding: f64,
}

impl HalfSinePanel {
    /// `self` followed by `o` as one panel.
    fn then(&self, o: &HalfSinePanel) -> HalfSinePanel {
        HalfSinePanel {
            impulse: self.impulse + o.impulse,
            inv_v2: self.inv_v2 + o.inv_v2,
            work: self.work + o.work + self.dw * o.inv_v2,
            dw: self.dw + o.dw,
            work_abs: self.work_abs + o.work_abs,
            err: [self.err[0] + o.err[0], self.err[1] + o.err[1]],
            w_rounding: self.w_rounding.max(o.w_rounding),
        }
    }
}

/// A prediction panel's samples at its nodes: `ẋ_h`, `ẋ_h·F`, and `W` where the
/// panel's sampling computed it (else 0).
struct PanelSamples {
    v: [f64; NODES],
    vf: [f64; NODES],
    w_at: [f64; NODES],
}

/// Most panels of one prediction before its averages count as not converged.
const MAX_HALF_SINE_PANELS: usize = 4096;
/// Deepest bisection of a prediction's initial panel.
const MAX_DEPTH: u32 = 48;

impl HalfSine {
    /// The panel `[a, b]`: 12 Gauss–Legendre nodes for the outer integrals; `W − W(a)` at
    /// the nodes from the Taylor series up to `taylor_until`, else by integrating the
    /// panel's interpolating polynomial of `ẋ_h·F` from `a` to each node (spectral
    /// integration on the same nodes). Without `energy`, only the impulse sum (the same
    /// number either way).
    fn panel(
        &self,
        a: f64,
        b: f64,
        energy: bool,
        estimate: bool,
    ) -> Result<HalfSinePanel, Undefined> {
        let (mut p, nodes) = self.panel_outer(a, b, energy, estimate)?;
        if energy {
            self.panel_work(a, b, estimate, &nodes, &mut p);
        }
        Ok(p)
    }

    /// [`HalfSine::panel`] but for its Eq. 17 sums with an inner quadrature (`work` and
    /// `dw`, left at 0), and the panel's samples that [`HalfSine::panel_work`] takes them
    /// from.
    fn panel_outer(
        &self,
        a: f64,
        b: f64,
        energy: bool,
        estimate: bool,
    ) -> Result<(HalfSinePanel, PanelSamples), Undefined> {
        let r = rule();
        let h = 0.5 * (b - a);
        let mut v = [0.0; NODES];
        let mut vf = [0.0; NODES];
        // `W` at the nodes, with the one-pass estimates (else 0).
        let mut w_at = [0.0; NODES];
        let mut g = [[0.0; NODES]; 2];
        let mut p = HalfSinePanel::default();
        let t = std::array::from_fn(|k| a + h * (1.0 + r.x[k]));
        let samples = if estimate && energy {
            self.sample_panel::<true>(&t)
        } else {
            self.sample_panel::<false>(&t)
        };
        if !samples
            .iter()
            .fold(true, |ok, &(vk, fk, ..)| ok & usable(vk, fk))
        {
            return Err(Undefined::HandReverses);
        }
        for (k, &(vk, fk, ik, wk, wr)) in samples.iter().enumerate() {
            v[k] = vk;
            vf[k] = vk * fk;
            w_at[k] = wk;
            g[0][k] = ik / vk;
            g[1][k] = 2.0 * wk / (vk * vk);
            p.impulse += h * r.w[k] * g[0][k];
            p.inv_v2 += h * r.w[k] * 2.0 / (vk * vk);
            p.work_abs += h * r.w[k] * g[1][k];
            p.w_rounding = p.w_rounding.max(wr / wk.abs());
        }
        if estimate {
            p.err[0] = h * r.error(&g[0]);
        }
        if energy && estimate {
            p.err[1] = h * r.error(&g[1]);
        }
        Ok((p, PanelSamples { v, vf, w_at }))
    }

    /// The Eq. 17 sums of [`HalfSine::panel`] that need `W − W(a)` at the nodes (`work`,
    /// and `dw`), from the panel's samples.
    fn panel_work(
        &self,
        a: f64,
        b: f64,
        estimate: bool,
        nodes: &PanelSamples,
        p: &mut HalfSinePanel,
    ) {
        let r = rule();
        let h = 0.5 * (b - a);
        let PanelSamples { v, vf, w_at } = nodes;
        if b <= self.taylor_until {
            let wa = self.work_series(a);
            for (k, vk) in v.iter().enumerate() {
                // The sample's own `W` there is this series at the same time.
                let wk = if estimate {
                    w_at[k]
                } else {
                    self.work_series(a + h * (1.0 + r.x[k]))
                } - wa;
                p.work += h * r.w[k] * 2.0 * wk / (vk * vk);
            }
            p.dw = self.work_series(b) - wa;
        } else {
            for k in 0..NODES {
                let wk = h * (0..NODES).map(|m| r.s[k][m] * vf[m]).sum::<f64>();
                p.work += h * r.w[k] * 2.0 * wk / (v[k] * v[k]);
                p.dw += h * r.w[k] * vf[k];
            }
        }
    }

    /// The initial panels: `[0, taylor_until]`, then geometrically growing ones (ratio 4)
    /// to the end of the contact, which follow a fast transient of a heavily damped hand.
    fn initial_panels(&self, duration: f64) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        let mut a = 0.0;
        let mut b = self.taylor_until.min(duration);
        loop {
            out.push((a, b));
            if b >= duration {
                return out;
            }
            a = b;
            b = if 4.0 * b >= 0.75 * duration {
                duration
            } else {
                4.0 * b
            };
        }
    }

    /// The averages of Eqs. (14) and (17) over `[0, duration]` (only Eq. 14's when
    /// `energy` is false), each on its own adaptive mesh: a panel is bisected until its
    /// halves agree with it to 1e-11 of the contact's total (in proportion to its width),
    /// depth-first in time order, so the refinement goes where the integrand needs it —
    /// toward the end of the contact, where a heavily damped hand's `ẋ_h` nearly vanishes
    /// and `1/ẋ_h` peaks. The totals the tolerance refers to are the initial panels'
    /// estimates, replaced by the result when that is more than twice smaller. A hand
    /// velocity that is not positive at a node makes the averages
    /// [`Undefined::HandReverses`]; more than 4096 panels, [`Undefined::NotConverged`].
    ///
    /// First, though, each average is taken from the initial panels alone where their
    /// own error estimates ([`Rule::error`]) are within [`ONE_PASS_TOL`] of it: Eq. 14's
    /// inner integral is exact, and Eq. 17's, `W`, is then in closed form
    /// ([`HalfSine::sample_with`]), so only the outer integrals are approximated — a third
    /// of the samples of the adaptive meshes, which bisect every initial panel at least
    /// once.
    fn averages(&self, duration: f64, energy: bool) -> Averages {
        self.averages_with(duration, energy, true)
    }

    /// [`HalfSine::averages`], with the one-pass shortcut only if `one_pass`.
    fn averages_with(&self, duration: f64, energy: bool, one_pass: bool) -> Averages {
        // The initial panels without their inner quadrature of `W`, which only the
        // adaptive meshes below read (they sample the initial panels again, for it).
        let panels = self.initial_panels(duration);
        let mut first = HalfSinePanel::default();
        for &(a, b) in &panels {
            match self.panel_outer(a, b, energy, true) {
                Ok((p, _)) => first = first.then(&p),
                Err(u) => return Averages::undefined(u),
            }
        }
        let mut need = [true, energy];
        let mut out: [Vmi; 2] = [Err(Undefined::NotConverged); 2];
        // The initial panels alone, where their own error estimates are well within the
        // tolerance (Eq. 17 with `W` in closed form: no inner quadrature).
        if one_pass && first.err[0] <= ONE_PASS_TOL * first.impulse.abs() {
            out[0] = Ok(first.impulse / duration);
            need[0] = false;
        }
        if one_pass
            && energy
            && first.err[1] <= ONE_PASS_TOL * first.work_abs.abs()
            && first.w_rounding <= ONE_PASS_TOL
        {
            out[1] = Ok(first.work_abs / duration);
            need[1] = false;
        }
        if !need[0] && !need[1] {
            return Averages {
                impulse: out[0],
                energy: if energy {
                    out[1]
                } else {
                    Err(Undefined::NotConverged)
                },
            };
        }
        let initial = match panels
            .into_iter()
            .map(|(a, b)| self.panel(a, b, energy, true).map(|p| (a, b, p)))
            .collect::<Result<Vec<_>, _>>()
        {
            Ok(p) => p,
            Err(u) => return Averages::undefined(u),
        };
        let first = initial
            .iter()
            .fold(HalfSinePanel::default(), |acc, p| acc.then(&p.2));
        let mut scale = [first.impulse.abs(), first.work.abs(), first.dw.abs()];
        for _ in 0..3 {
            let total = match self.adapt(duration, &initial, scale, need) {
                Ok(t) => t,
                Err(u) => {
                    for i in 0..2 {
                        if need[i] {
                            out[i] = Err(u);
                        }
                    }
                    break;
                }
            };
            let got = [total.impulse.abs(), total.work.abs(), total.dw.abs()];
            let settled = [
                got[0] >= 0.5 * scale[0],
                got[1] >= 0.5 * scale[1] && got[2] >= 0.5 * scale[2],
            ];
            for i in 0..2 {
                if need[i] && settled[i] {
                    out[i] = Ok(if i == 0 { total.impulse } else { total.work } / duration);
                    need[i] = false;
                }
            }
            if !need[0] && !need[1] {
                break;
            }
            scale = std::array::from_fn(|i| got[i].min(scale[i]));
        }
        if !energy {
            out[1] = Err(Undefined::NotConverged);
        } else if out[0].is_err() {
            // The impulse average is the impulse mesh's alone, whatever the energy mesh
            // met (a node where the energy mesh alone sampled, or its panel budget).
            out[0] = self.averages_with(duration, false, one_pass).impulse;
        }
        Averages {
            impulse: out[0],
            energy: out[1],
        }
    }

    /// The adaptive sums behind [`HalfSine::averages`]: `need[0]` the impulse mesh,
    /// `need[1]` the energy mesh, tolerances relative to `scale` (impulse, energy, `W`).
    /// The impulse total does not depend on whether the energy mesh is refined too.
    fn adapt(
        &self,
        duration: f64,
        initial: &[(f64, f64, HalfSinePanel)],
        scale: [f64; 3],
        need: [bool; 2],
    ) -> Result<HalfSinePanel, Undefined> {
        let mut total = HalfSinePanel::default();
        let mut panels = 0usize;
        // Pending panels, the next in time order on top: (a, b, depth, estimate, needs).
        let mut stack: Vec<(f64, f64, u32, HalfSinePanel, [bool; 2])> = initial
            .iter()
            .rev()
            .map(|&(a, b, p)| (a, b, 0, p, need))
            .collect();
        while let Some((a, b, depth, whole, need)) = stack.pop() {
            let m = 0.5 * (a + b);
            let left = self.panel(a, m, need[1], false)?;
            let right = self.panel(m, b, need[1], false)?;
            let halves = left.then(&right);
            let frac = REL_TOL * (b - a) / duration;
            let close = |x: f64, y: f64, s: f64| {
                (x - y).abs() <= (frac * s).max(64.0 * f64::EPSILON * x.abs().max(y.abs()))
            };
            let wa = total.dw;
            let imp_ok = close(whole.impulse, halves.impulse, scale[0]);
            let work_ok = close(
                wa * whole.inv_v2 + whole.work,
                wa * halves.inv_v2 + halves.work,
                scale[1],
            ) && close(whole.dw, halves.dw, scale[2]);
            let mut rest = need;
            if need[0] && imp_ok {
                total.impulse += halves.impulse;
                rest[0] = false;
            }
            if need[1] && work_ok {
                total.work += wa * halves.inv_v2 + halves.work;
                total.dw += halves.dw;
                rest[1] = false;
            }
            if rest[0] || rest[1] {
                if depth >= MAX_DEPTH {
                    return Err(Undefined::NotConverged);
                }
                panels += 2;
                if panels > MAX_HALF_SINE_PANELS {
                    return Err(Undefined::NotConverged);
                }
                stack.push((m, b, depth + 1, right, rest));
                stack.push((a, m, depth + 1, left, rest));
            }
        }
        Ok(total)
    }
}

/// The impulse-based prediction of [`predict`] alone (Eq. 14 on the half-sine force),
/// kg: the same number, bit for bit, at about half the cost. What `recommend` screens and
/// verifies by.
pub fn predict_impulse(scenario: &Scenario) -> Vmi {
    let hand = scenario.hand;
    let omega = contact_frequency(&hand, scenario.target.mass, scenario.contact.stiffness);
    HalfSine::new(&hand, omega)
        .averages(std::f64::consts::PI / omega, false)
        .impulse
}

/// The prediction of Eqs. (18)–(27) for a scenario's hand, target and contact stiffness:
/// the linear contact's `k_c` (under a non-linear law, give it the law's linear stand-in,
/// [`crate::simulation::linear_stand_in`], as the reports do).
///
/// ```
/// use vmitune::{predict, Scenario, Impedance};
/// // A free hand (d_i = k_i = 0) is a pure mass: every prediction equals m_i.
/// let s = Scenario::paper_fig5().with_hand(Impedance::new(10.0, 0.0, 0.0));
/// let p = predict(&s);
/// assert!((p.impulse.unwrap() - 10.0).abs() < 1e-9);
/// assert!((p.energy.unwrap() - 10.0).abs() < 1e-9);
/// ```
pub fn predict(scenario: &Scenario) -> Prediction {
    let hand = scenario.hand;
    let omega = contact_frequency(&hand, scenario.target.mass, scenario.contact.stiffness);
    let omega_free_end = (scenario.contact.stiffness / scenario.reduced_mass()).sqrt();
    let duration = std::f64::consts::PI / omega;
    let avg = HalfSine::new(&hand, omega).averages(duration, true);
    Prediction {
        omega,
        omega_free_end,
        duration,
        impulse: avg.impulse,
        energy: avg.energy,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Scenario;

    /// Hands from the paper's to heavily damped ones whose `ẋ_h` nearly vanishes at the
    /// end of the half-sine (`d_i/m_i ≫ ω`), against a 1.5 t target.
    fn hands() -> Vec<(Impedance, f64, f64)> {
        let mut out = vec![
            (Impedance::new(10.0, 300.0, 50.0), 50.0, 50_000.0),
            (Impedance::new(10.0, 0.0, 50.0), 50.0, 5_000.0),
            (Impedance::new(10.0, 100.0, 50.0), 50.0, 50_000.0),
            (Impedance::new(774.0, 2902.0, 21224.0), 1500.0, 2e5),
            (Impedance::new(15.0, 33957.0, 71369.0), 1500.0, 2e5),
            (Impedance::new(15.0, 61516.9, 3657.5), 1500.0, 2e5),
            (Impedance::new(18.7, 45704.8, 103466.8), 1500.0, 2e5),
        ];
        // Critically damped and over-damped hands.
        out.push((Impedance::new(4.0, 8.0, 4.0), 50.0, 5_000.0));
        out.push((Impedance::new(4.0, 800.0, 4.0), 50.0, 5_000.0));
        out
    }

    fn scenario(hand: Impedance, mt: f64, kc: f64) -> Scenario {
        let mut s = Scenario::paper_fig5().with_hand(hand);
        s.target.mass = mt;
        s.contact.stiffness = kc;
        s
    }

    #[test]
    fn the_impulse_alone_is_the_predictions_impulse_bit_for_bit() {
        for (h, mt, kc) in hands() {
            let s = scenario(h, mt, kc);
            assert_eq!(predict_impulse(&s), predict(&s).impulse, "{h:?}");
        }
    }

    #[test]
    fn predictions_match_a_uniform_mesh_where_that_converges() {
        // The general-purpose averages on the same response (uniform panels doubled until
        // two agree to 1e-11, graded toward t = 0), where they converge.
        for (h, mt, kc) in hands() {
            let s = scenario(h, mt, kc);
            let p = predict(&s);
            let r = contact_averages(p.duration, |t| {
                (half_sine_hand_velocity(&h, p.omega, t), (p.omega * t).sin())
            });
            let (Ok(ri), Ok(re)) = (r.impulse, r.energy) else {
                continue;
            };
            let (pi, pe) = (p.impulse.unwrap(), p.energy.unwrap());
            assert!((pi - ri).abs() <= 1e-10 * ri, "{h:?}: impulse {pi} vs {ri}");
            assert!((pe - re).abs() <= 1e-9 * re, "{h:?}: energy {pe} vs {re}");
        }
    }

    #[test]
    fn a_hand_whose_velocity_nearly_vanishes_at_the_end_still_converges() {
        // d_i/m_i = 5500/s against ω ≈ 153 rad/s: ẋ_h(T) is 1.6 % of its peak, and 1/ẋ_h
        // peaks there; 512 uniform panels did not converge.
        let h = Impedance::new(15.0, 82799.3, 150000.0);
        let s = scenario(h, 1500.0, 2e5);
        let p = predict(&s);
        let (pi, pe) = (p.impulse.unwrap(), p.energy.unwrap());
        // Against a brute-force midpoint rule on 2·10⁶ cells (inner integrals cumulative):
        // its error is O(h²) away from the ends, which are resolved by the cell count.
        let n = 2_000_000;
        let dt = p.duration / n as f64;
        let (mut imp, mut work, mut oi, mut oe) = (0.0, 0.0, 0.0, 0.0);
        let resp = HalfSine::new(&h, p.omega);
        for i in 0..n {
            let t = (i as f64 + 0.5) * dt;
            let (v, f, _) = resp.sample(t);
            let (imp_mid, work_mid) = (imp + 0.5 * f * dt, work + 0.5 * v * f * dt);
            oi += imp_mid / v * dt;
            oe += 2.0 * work_mid / (v * v) * dt;
            imp += f * dt;
            work += v * f * dt;
        }
        let (ri, re) = (oi / p.duration, oe / p.duration);
        assert!((pi - ri).abs() <= 1e-6 * ri, "impulse {pi} vs {ri}");
        assert!((pe - re).abs() <= 1e-5 * re, "energy {pe} vs {re}");
    }

    /// The paper's hands scaled by `A` (Fig. 5's sweep), against its target and contact.
    fn fig5_hands() -> Vec<(Impedance, f64, f64)> {
        (0..40)
            .map(|i| {
                let a = 0.5 + 4.5 * f64::from(i) / 39.0;
                (Impedance::new(10.0, 300.0, 50.0).scaled(a), 50.0, 50_000.0)
            })
            .collect()
    }

    #[test]
    fn the_closed_form_work_is_the_quadrature_of_the_power() {
        // W = ∫ẋ_h·sin(ωt) dt by composite 24-point Gauss–Legendre on 64 panels of the
        // sampled power (its ẋ_h from the propagator, not from G), at times on both sides
        // of the switch from the Taylor series.
        let (x, w) = crate::numerics::gauss_legendre(24);
        for (h, mt, kc) in hands().into_iter().chain(fig5_hands()) {
            let omega = contact_frequency(&h, mt, kc);
            let r = HalfSine::new(&h, omega);
            let duration = std::f64::consts::PI / omega;
            for t in [
                0.5 * r.taylor_until,
                2.0 * r.taylor_until,
                6.0 * r.taylor_until,
                0.3 * duration,
                0.7 * duration,
                duration,
            ] {
                if t > duration {
                    continue;
                }
                let cell = t / 64.0;
                let quad: f64 = (0..64)
                    .flat_map(|j| x.iter().zip(&w).map(move |(xi, wi)| (j, xi, wi)))
                    .map(|(j, xi, wi)| {
                        let s = cell * (j as f64 + 0.5 * (1.0 + xi));
                        let (v, f, _) = r.sample(s);
                        0.5 * cell * wi * v * f
                    })
                    .sum();
                let (_, _, _, closed, bound) = r.sample_with::<true>(t);
                // The bound holds (beside the quadrature's own rounding), and where it
                // admits the one-pass averages the closed form is within 1e-12.
                let diff = (closed - quad).abs();
                assert!(
                    diff <= bound + 1e-14 * quad.abs(),
                    "{h:?} at {t} s: {closed} vs {quad}, bound {bound}"
                );
                if bound <= ONE_PASS_TOL * closed.abs() {
                    assert!(diff <= 1e-12 * quad.abs(), "{h:?} at {t} s");
                }
            }
        }
    }

    #[test]
    fn one_pass_predictions_are_the_adaptive_meshes_ones() {
        // Where the initial panels' own estimates accept them, the averages agree with
        // the adaptive meshes' (which bisect every panel at least once) to 1e-12; else
        // they are the same numbers.
        let mut taken = 0;
        for (h, mt, kc) in hands().into_iter().chain(fig5_hands()) {
            let omega = contact_frequency(&h, mt, kc);
            let r = HalfSine::new(&h, omega);
            let d = std::f64::consts::PI / omega;
            for energy in [true, false] {
                let one = r.averages(d, energy);
                let adaptive = r.averages_with(d, energy, false);
                for (a, b) in [
                    (one.impulse, adaptive.impulse),
                    (one.energy, adaptive.energy),
                ] {
                    match (a, b) {
                        (Ok(x), Ok(y)) => {
                            assert!((x - y).abs() <= 1e-12 * y.abs(), "{h:?}: {x} vs {y}");
                            taken += usize::from(x != y);
                        }
                        (x, y) => assert_eq!(x, y, "{h:?}"),
                    }
                }
            }
        }
        assert!(taken >= 60, "{taken}");
    }

    #[test]
    fn horner_at_nodes_is_each_nodes_own_horner_sum_bit_for_bit() {
        // Coefficients and nodes of mixed signs and sizes, every prefix length.
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 4.0
        };
        for _ in 0..50 {
            let p: [f64; 24] = std::array::from_fn(|n| next() * 10f64.powi(-(n as i32)));
            let q: [f64; 24] = std::array::from_fn(|_| next());
            let x: PanelNodes = std::array::from_fn(|_| next());
            for count in 0..=NODES {
                let [hp, hq] = horner_at_nodes([&p, &q], &x, count);
                for k in 0..NODES {
                    let own = |c: &[f64; 24]| c.iter().rev().fold(0.0, |a, &c| a * x[k] + c);
                    let (ep, eq) = if k < count {
                        (own(&p), own(&q))
                    } else {
                        (0.0, 0.0)
                    };
                    assert_eq!(hp[k].to_bits(), ep.to_bits(), "count {count}, node {k}");
                    assert_eq!(hq[k].to_bits(), eq.to_bits(), "count {count}, node {k}");
                }
            }
        }
    }

    #[test]
    fn the_taylor_series_meet_the_closed_form() {
        for (h, mt, kc) in hands() {
            let omega = contact_frequency(&h, mt, kc);
            let r = HalfSine::new(&h, omega);
            let t = r.taylor_until;
            // Just past the switch, by the closed form, and just before, by the series.
            let (v_closed, _, _) = r.sample(t * (1.0 + 1e-12));
            let (v_series, _, _) = r.sample(t);
            assert!((v_closed - v_series).abs() <= 1e-9 * v_series, "{h:?}");
            // The work series against the quadrature of ẋ_h·F on [0, t].
            let (x, w) = crate::numerics::gauss_legendre(24);
            let quad: f64 = x
                .iter()
                .zip(&w)
                .map(|(xi, wi)| {
                    let (v, f, _) = r.sample(0.5 * t * (1.0 + xi));
                    0.5 * t * wi * v * f
                })
                .sum();
            let series = r.work_series(t);
            assert!(
                (quad - series).abs() <= 1e-12 * series,
                "{h:?}: {quad} vs {series}"
            );
        }
    }
}

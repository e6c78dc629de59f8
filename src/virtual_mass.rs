//! Virtual mass of the impedance system, VMI (PHYSICS.md section 5; paper section IV).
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
//! ([`crate::numerics::oscillator_propagator`]). Both averages are independent of the
//! force's amplitude.

use crate::model::{Impedance, Scenario};
use crate::numerics::{gauss_legendre, oscillator_propagator};
use crate::simulation::Simulation;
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

/// The first contact's simulated virtual mass (Eq. 11 inverted) with restitution `e`.
pub fn first_contact_virtual_mass(sim: &Simulation, e: f64) -> Vmi {
    let c = sim.first_contact();
    let after = c.target_velocity_after.ok_or(Undefined::ContactNotEnded)?;
    simulated_virtual_mass(
        sim.scenario.target.mass,
        e,
        c.hand_velocity_before,
        c.target_velocity_before,
        after,
    )
}

/// The impulse- (Eq. 14) and energy-based (Eq. 17) averages over one contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Averages {
    /// Impulse-based virtual mass, kg.
    pub impulse: Vmi,
    /// Energy-based virtual mass, kg.
    pub energy: Vmi,
}

const NODES: usize = 12;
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
        let s = (0..NODES)
            .map(|k| {
                let half = 0.5 * (x[k] + 1.0);
                std::array::from_fn(|j| {
                    (0..2 * NODES)
                        .map(|i| v[i] * half * basis(j, -1.0 + half * (y[i] + 1.0)))
                        .sum()
                })
            })
            .collect();
        Rule { x, w, s }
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
/// `P` equal panels is graded geometrically toward `t = 0` (eight sub-panels, ratio 4),
/// where both integrands are ratios of vanishing quantities and the inner integrals must
/// be accurate relative to their own small size. `P` doubles until two successive
/// estimates agree to 1e-11 relative. A hand
/// velocity that is not positive at any node makes both averages
/// [`Undefined::HandReverses`].
pub fn contact_averages(duration: f64, sample: impl Fn(f64) -> (f64, f64)) -> Averages {
    let r = rule();
    let mut prev: Option<(f64, f64)> = None;
    let mut panels = 1;
    let undefined = |u| Averages {
        impulse: Err(u),
        energy: Err(u),
    };
    loop {
        let h = duration / panels as f64;
        let (mut imp_acc, mut work_acc) = (0.0, 0.0);
        let (mut out_imp, mut out_energy) = (0.0, 0.0);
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
            for k in 0..NODES {
                let (vk, fk) = sample(a + 0.5 * h * (1.0 + r.x[k]));
                if vk <= 0.0 || !vk.is_finite() || !fk.is_finite() {
                    return undefined(Undefined::HandReverses);
                }
                v[k] = vk;
                f[k] = fk;
            }
            for k in 0..NODES {
                let (mut ii, mut ww) = (0.0, 0.0);
                for m in 0..NODES {
                    ii += r.s[k][m] * f[m];
                    ww += r.s[k][m] * v[m] * f[m];
                }
                let imp = imp_acc + 0.5 * h * ii;
                let work = work_acc + 0.5 * h * ww;
                out_imp += 0.5 * h * r.w[k] * imp / v[k];
                out_energy += 0.5 * h * r.w[k] * 2.0 * work / (v[k] * v[k]);
            }
            imp_acc += 0.5 * h * (0..NODES).map(|k| r.w[k] * f[k]).sum::<f64>();
            work_acc += 0.5 * h * (0..NODES).map(|k| r.w[k] * v[k] * f[k]).sum::<f64>();
        }
        let est = (out_imp / duration, out_energy / duration);
        if let Some(p) = prev {
            let close = |a: f64, b: f64| (a - b).abs() <= REL_TOL * a.abs().max(b.abs());
            if close(est.0, p.0) && close(est.1, p.1) {
                return Averages {
                    impulse: Ok(est.0),
                    energy: Ok(est.1),
                };
            }
        }
        if panels >= MAX_PANELS {
            return undefined(Undefined::NotConverged);
        }
        prev = Some(est);
        panels *= 2;
    }
}

/// The averages over the simulated first contact, from the exact state and force.
pub fn simulated_averages(sim: &Simulation) -> Averages {
    let c = sim.first_contact();
    let Some(duration) = c.duration else {
        let u = Undefined::ContactNotEnded;
        return Averages {
            impulse: Err(u),
            energy: Err(u),
        };
    };
    if c.sticky {
        let u = Undefined::HandReverses;
        return Averages {
            impulse: Err(u),
            energy: Err(u),
        };
    }
    let dynamics = crate::simulation::Dynamics::new(&sim.scenario);
    let x0 = sim.segments[0].state;
    let a = dynamics.contact;
    contact_averages(duration, |t| {
        let x = (a * t).exp() * x0;
        (x[2], dynamics.contact_force(&x))
    })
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
    let (m, d, k) = (hand.mass, hand.damping, hand.stiffness);
    let rate = omega.max(d / m).max((k / m).sqrt());
    if rate * t <= 0.5 {
        // x = Σ a_n tⁿ; v = Σ n·a_n·t^{n−1}, 30 terms: the tail is below 2^-30 of the sum.
        let mut a = [0.0f64; 32];
        let mut s_n = omega; // coefficient of t¹ in sin(ωt)
        let mut v = 0.0;
        let mut tp = 1.0; // t^{n+1}
        for n in 0..30 {
            let sn = if n % 2 == 1 { s_n } else { 0.0 };
            if n % 2 == 1 {
                s_n *= -omega * omega / ((n + 1) as f64 * (n + 2) as f64);
            }
            a[n + 2] = (sn - d * (n + 1) as f64 * a[n + 1] - k * a[n])
                / (m * (n + 2) as f64 * (n + 1) as f64);
            tp *= t;
            v += (n + 2) as f64 * a[n + 2] * tp;
        }
        return v;
    }
    let re = k - m * omega * omega;
    let im = d * omega;
    let n = re * re + im * im;
    let (a, b) = (re / n, -im / n); // H = a + i·b
    let p = oscillator_propagator(m, d, k, t);
    let (x0, v0) = (-b, -a * omega);
    let v_hom = p[1][0] * x0 + p[1][1] * v0;
    let v_part = a * omega * (omega * t).cos() - b * omega * (omega * t).sin();
    v_hom + v_part
}

/// The prediction of Eqs. (18)–(27) for a scenario's hand, target and contact stiffness.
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
    let avg = contact_averages(duration, |t| {
        (half_sine_hand_velocity(&hand, omega, t), (omega * t).sin())
    });
    Prediction {
        omega,
        omega_free_end,
        duration,
        impulse: avg.impulse,
        energy: avg.energy,
    }
}

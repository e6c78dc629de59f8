//! Verifying one candidate hand over a set of scenarios with the full simulation, and the
//! uncertainty set itself (every corner plus seeded Monte Carlo draws).

use super::problem::{Constraints, DesignProblem, Objective};
use crate::model::{Impedance, Scenario};
use crate::restitution::matching_boundary;
use crate::simulation::{Outcome, simulate};
use crate::virtual_mass::{first_contact_virtual_mass, predict};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::Serialize;

/// Numerical tolerance of the margin test: a utilization up to `1 + 1e-9` passes, so a
/// design exactly on the margin boundary passes whatever the last bits of its
/// simulation.
pub const UTILIZATION_TOLERANCE: f64 = 1e-9;

/// The result of one scenario for one candidate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CaseResult {
    /// Target mass of the scenario, kg.
    pub target_mass: f64,
    /// Approach speed, m/s.
    pub approach_speed: f64,
    /// Contact stiffness, N/m.
    pub contact_stiffness: f64,
    /// Contact damping, N·s/m.
    pub contact_damping: f64,
    /// Boundary restitution `e` of the scenario.
    pub restitution: f64,
    /// First-contact `e_R` (`None`: the first contact did not end).
    pub e_r: Option<f64>,
    /// The largest `e_R` the margin allows, `−γ·e/(1−γ+e)`.
    pub e_r_limit: f64,
    /// Simulated `m_v` (Eq. 11 inverted), kg.
    pub simulated: Option<f64>,
    /// Impulse-based predicted `m_v` (Eq. 14 on the half-sine force), kg.
    pub predicted: Option<f64>,
    /// Energy-based predicted `m_v` (Eq. 17), kg.
    pub predicted_energy: Option<f64>,
    /// `m_v·e / ((1−γ)·m_t)` for the simulated `m_v`: at most 1 meets the margin
    /// (infinite when `m_v` is undefined).
    pub utilization: f64,
    /// The same for the predicted `m_v`.
    pub predicted_utilization: f64,
    /// Largest contact force over every contact, N.
    pub peak_force: f64,
    /// Stroke over the whole run, m (infinite when unbounded).
    pub stroke: f64,
    /// Number of contacts.
    pub contacts: usize,
    /// Outcome of the run.
    pub outcome: Outcome,
    /// Target velocity relative to the equilibrium point at the end of the run, as a
    /// fraction of `v0` (negative: moving away).
    pub final_relative_velocity: f64,
    /// The first contact was sticky.
    pub sticky: bool,
    /// With a non-linear contact law: the law, the impact speed and the `e(v)` this
    /// scenario was held to ([`super::nonlinear`]); absent for the linear law.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub law: Option<super::nonlinear::LawCaseInfo>,
}

/// Simulates one scenario with margin `γ`.
pub fn evaluate_case(
    scenario: &Scenario,
    margin: f64,
    settings: &crate::SimulationSettings,
) -> crate::Result<CaseResult> {
    let sim = simulate(scenario, settings)?;
    let b = matching_boundary(&scenario.contact, scenario.target.mass);
    let e = b.restitution;
    let mt = scenario.target.mass;
    let util = |m: f64| m * e / ((1.0 - margin) * mt);
    let simulated = first_contact_virtual_mass(&sim, e).ok();
    let p = predict(scenario);
    let first = sim.first_contact();
    Ok(CaseResult {
        target_mass: mt,
        approach_speed: scenario.target.approach_speed,
        contact_stiffness: scenario.contact.stiffness,
        contact_damping: scenario.contact.damping,
        restitution: e,
        e_r: first.e_r,
        e_r_limit: b.e_r_limit(margin),
        simulated,
        predicted: p.impulse.ok(),
        predicted_energy: p.energy.ok(),
        utilization: simulated.map_or(f64::INFINITY, util),
        predicted_utilization: p.impulse.map_or(f64::INFINITY, util),
        peak_force: sim
            .contacts
            .iter()
            .map(|c| c.peak_force)
            .fold(0.0, f64::max),
        stroke: sim.stroke.unwrap_or(f64::INFINITY),
        contacts: sim.contacts.len(),
        outcome: sim.outcome(),
        final_relative_velocity: sim.final_state[3] / scenario.target.approach_speed,
        sticky: first.sticky,
        law: None,
    })
}

/// A candidate verified over a set of scenarios.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// The hand.
    pub hand: Impedance,
    /// Result of the first scenario of the set (the nominal one).
    pub nominal: CaseResult,
    /// The scenario with the largest utilization.
    pub worst: CaseResult,
    /// Largest utilization of the simulated `m_v` over the set.
    pub worst_utilization: f64,
    /// Largest utilization of the predicted `m_v` over the set.
    pub worst_predicted_utilization: f64,
    /// Largest peak force over the set, N.
    pub max_peak_force: f64,
    /// Largest stroke over the set, m.
    pub max_stroke: f64,
    /// Number of scenarios.
    pub cases: usize,
    /// What fails, one line each (empty: the candidate passes).
    pub failures: Vec<String>,
}

impl Evaluation {
    /// Whether every scenario meets the margin and every constraint.
    pub fn pass(&self) -> bool {
        self.failures.is_empty()
    }

    /// How far the candidate misses, as the largest relative excess over a limit
    /// (≤ 0 when it passes).
    pub fn excess(&self, c: &Constraints) -> f64 {
        let mut x = (self.worst_utilization - 1.0).max(self.worst_predicted_utilization - 1.0);
        if let Some(s) = c.max_stroke {
            x = x.max(self.max_stroke / s - 1.0);
        }
        if let Some(f) = c.max_peak_force {
            x = x.max(self.max_peak_force / f - 1.0);
        }
        x
    }

    /// The objective as a number to minimise.
    pub fn cost(&self, objective: Objective) -> f64 {
        match objective {
            Objective::Match => -self.worst_utilization,
            Objective::MinForce => self.max_peak_force,
            Objective::MinStroke => self.max_stroke,
        }
    }
}

/// The result of every scenario for a hand, in order, simulated in parallel.
pub fn evaluate_cases(
    problem: &DesignProblem,
    hand: Impedance,
    scenarios: &[Scenario],
) -> crate::Result<Vec<CaseResult>> {
    let margin = problem.settings.margin;
    scenarios
        .par_iter()
        .map(|s| evaluate_case(&s.with_hand(hand), margin, &problem.simulation))
        .collect()
}

/// Verifies a hand over `scenarios` (the first is the nominal one) with the full
/// simulation of each.
pub fn evaluate(
    problem: &DesignProblem,
    hand: Impedance,
    scenarios: &[Scenario],
) -> crate::Result<Evaluation> {
    Ok(summarize(
        problem,
        hand,
        &evaluate_cases(problem, hand, scenarios)?,
    ))
}

/// Sequential [`evaluate`], for callers that are already parallel.
pub fn evaluate_seq(
    problem: &DesignProblem,
    hand: Impedance,
    scenarios: &[Scenario],
) -> crate::Result<Evaluation> {
    let margin = problem.settings.margin;
    let results = scenarios
        .iter()
        .map(|s| evaluate_case(&s.with_hand(hand), margin, &problem.simulation))
        .collect::<crate::Result<Vec<_>>>()?;
    Ok(summarize(problem, hand, &results))
}

/// The evaluation of a hand from its per-scenario results (the first is the nominal one).
pub fn summarize(problem: &DesignProblem, hand: Impedance, results: &[CaseResult]) -> Evaluation {
    let mut worst = 0;
    for (i, r) in results.iter().enumerate() {
        if r.utilization > results[worst].utilization {
            worst = i;
        }
    }
    let max = |f: fn(&CaseResult) -> f64| results.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    let worst_utilization = results[worst].utilization;
    let worst_predicted_utilization = max(|r| r.predicted_utilization);
    let max_peak_force = max(|r| r.peak_force);
    let max_stroke = max(|r| r.stroke);
    let c = &problem.constraints;
    let mut failures = Vec::new();
    if worst_utilization > 1.0 + UTILIZATION_TOLERANCE {
        let w = &results[worst];
        failures.push(match (w.e_r, w.simulated) {
            (Some(e_r), Some(_)) => format!(
                "simulated m_v exceeds the margin target by {:.2} % (e_R = {:.5} > {:.5})",
                100.0 * (worst_utilization - 1.0),
                e_r,
                w.e_r_limit
            ),
            (None, _) => "the first contact did not end, so e_R is undefined".into(),
            (Some(e_r), None) => {
                format!("e_R = {e_r:.5} ≥ e: no virtual mass explains the rebound")
            }
        });
    }
    if worst_predicted_utilization > 1.0 + UTILIZATION_TOLERANCE {
        failures.push(if worst_predicted_utilization.is_finite() {
            format!(
                "predicted m_v exceeds the margin target by {:.2} %",
                100.0 * (worst_predicted_utilization - 1.0)
            )
        } else {
            "the predicted m_v is undefined (the hand reverses under the half-sine force)".into()
        });
    }
    if results.iter().any(|r| r.e_r.is_some_and(|e| e <= -1.0)) {
        failures.push("e_R ≤ −1: the target passes through".into());
    }
    if let Some(s) = c.max_stroke
        && max_stroke > s
    {
        failures.push(format!(
            "stroke {max_stroke:.6e} m exceeds max_stroke {s:e} m"
        ));
    }
    if let Some(f) = c.max_peak_force
        && max_peak_force > f
    {
        failures.push(format!(
            "peak force {max_peak_force:.6e} N exceeds max_peak_force {f:e} N"
        ));
    }
    Evaluation {
        hand,
        nominal: results[0],
        worst: results[worst],
        worst_utilization,
        worst_predicted_utilization,
        max_peak_force,
        max_stroke,
        cases: results.len(),
        failures,
    }
}

/// The uncertain parameters with a non-degenerate range, as `(index, range)`:
/// 0 `m_t`, 1 `v0`, 2 `k_c`, 3 `d_c`.
fn uncertain(problem: &DesignProblem) -> Vec<(usize, crate::problem::Range)> {
    let u = &problem.uncertainty;
    [
        u.target_mass,
        u.approach_speed,
        u.contact_stiffness,
        u.contact_damping,
    ]
    .into_iter()
    .enumerate()
    .filter_map(|(i, r)| r.filter(|r| r.hi > r.lo).map(|r| (i, r)))
    .collect()
}

fn set_param(s: &mut Scenario, i: usize, v: f64) {
    match i {
        0 => s.target.mass = v,
        1 => s.target.approach_speed = v,
        2 => s.contact.stiffness = v,
        _ => s.contact.damping = v,
    }
}

/// The nominal scenario followed by every corner of the uncertainty box.
pub fn corner_set(problem: &DesignProblem) -> Vec<Scenario> {
    let params = uncertain(problem);
    let mut out = vec![problem.nominal];
    for mask in 0..(1usize << params.len()) {
        let mut s = problem.nominal;
        for (bit, (i, r)) in params.iter().enumerate() {
            set_param(&mut s, *i, if mask >> bit & 1 == 1 { r.hi } else { r.lo });
        }
        out.push(s);
    }
    if params.is_empty() {
        out.truncate(1);
    }
    out
}

/// For each uncertain parameter, `points` evenly spaced values across its range with the
/// others nominal (none when `points` is 0).
pub fn sweep_set(problem: &DesignProblem, points: usize) -> Vec<Scenario> {
    let mut out = Vec::new();
    for (i, r) in uncertain(problem) {
        for k in 0..points {
            let t = if points == 1 {
                0.5
            } else {
                k as f64 / (points - 1) as f64
            };
            let mut s = problem.nominal;
            set_param(&mut s, i, r.lo + t * (r.hi - r.lo));
            out.push(s);
        }
    }
    out
}

/// `n` scenarios drawn uniformly from the uncertainty box with a ChaCha8 generator seeded
/// by `seed`: the same seed gives the same draws on every machine and thread count.
pub fn monte_carlo_set(problem: &DesignProblem, n: usize, seed: u64) -> Vec<Scenario> {
    let params = uncertain(problem);
    if params.is_empty() {
        return Vec::new();
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut s = problem.nominal;
            for (i, r) in &params {
                let u: f64 = rng.random();
                set_param(&mut s, *i, r.lo + u * (r.hi - r.lo));
            }
            s
        })
        .collect()
}

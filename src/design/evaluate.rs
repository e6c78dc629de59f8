//! Verifying one candidate hand over a set of scenarios with the full simulation, and the
//! uncertainty set itself (every corner plus seeded Monte Carlo draws).
//!
//! How a scenario is simulated is a [`CaseEvaluator`]: [`LinearCases`] here (the exact
//! linear engine), `LawCases` in [`super::law`] (a contact law's Runge–Kutta engine). The
//! search ([`super::search`]) is generic over it.

use super::objective::{Objective, Quantity};
use super::problem::{Constraints, DesignProblem};
use crate::model::{Impedance, Scenario};
use crate::restitution::{Boundary, matching_boundary};
use crate::simulation::{ContactRecord, Outcome, Simulation, first_contact, simulate};
use crate::virtual_mass::{Vmi, predict, predict_impulse};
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
    /// scenario was held to ([`super::law`]); absent for the linear law.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub law: Option<LawCaseInfo>,
    /// With a grasp: the capture sequence of this scenario (docs/physics.md section 10).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capture: Option<CaseCapture>,
    /// When the last contact of the run ended, s (`None`: it did not): the time a target
    /// pushed away leaves the hand.
    #[serde(skip)]
    pub last_contact_end: Option<f64>,
    /// With a controller: the spectral radius of the sampled loop's one-period maps in
    /// this scenario (docs/physics.md section 11; above 1 + 1e-9 the case fails); absent
    /// for the ideal hand.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spectral_radius: Option<f64>,
    /// With a controller and a grasp: the spectral radius of the held loop's one-period
    /// map (docs/physics.md section 11, "The realized capture sequence"; above 1 + 1e-9
    /// the case fails); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held_spectral_radius: Option<f64>,
    /// With a controller: the sampling clock's phase in this scenario, periods
    /// (`controller.phase`, swept over `controller.phase_range` when uncertain); absent for
    /// the ideal hand.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub control_phase: Option<f64>,
}

impl CaseResult {
    /// Whether the case's sampled loop, if any, is unstable.
    pub fn loop_unstable(&self) -> bool {
        self.spectral_radius
            .is_some_and(|r| r > crate::engine::sampled::STABLE_RADIUS)
    }

    /// Whether the case's held loop, if any, is unstable.
    pub fn held_loop_unstable(&self) -> bool {
        self.held_spectral_radius
            .is_some_and(|r| r > crate::engine::sampled::STABLE_RADIUS)
    }
}

/// The capture sequence of one scenario (docs/physics.md section 10).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CaseCapture {
    /// The closing time `t_g` of this scenario, s.
    pub closing_time: f64,
    /// `t_c = t_l + t_g`, s.
    pub closing_end: f64,
    /// The capture window `W`, s (`null`: open, unbounded).
    pub window: Option<f64>,
    /// Why the window is open (`null` when it closes).
    pub window_open: Option<crate::capture::OpenWindow>,
    /// Whether the fingers hold the target at `t_c`.
    pub captured: bool,
    /// `|δ̇(t_c)|`, m/s.
    pub relative_speed_at_closure: Option<f64>,
    /// The largest catch speed allowed, m/s (`null`: no limit).
    pub max_catch_speed: Option<f64>,
    /// Largest `|x_h − x_hd|` over the whole sequence, m (`null`: not captured, or
    /// unbounded).
    pub total_stroke: Option<f64>,
    /// Why the fingers do not hold it (`null` when captured).
    pub miss: Option<crate::capture::Miss>,
}

impl CaseCapture {
    /// The capture utilization `(1 + μ)·t_c/W` with time margin `μ` (0 for an open
    /// window): at most 1 meets the requirement.
    pub fn utilization(&self, time_margin: f64) -> f64 {
        crate::capture::utilization(self.closing_end, self.window, time_margin)
    }

    /// `|δ̇(t_c)|/max_catch_speed − 1` (≤ 0 within the limit; −∞ without one; +∞ when the
    /// run ended before `t_c`).
    pub fn speed_excess(&self) -> f64 {
        match (self.relative_speed_at_closure, self.max_catch_speed) {
            // Escaped before the closing: the window's failure, not the speed's.
            _ if self.miss == Some(crate::capture::Miss::Escaped) => f64::NEG_INFINITY,
            (None, _) => f64::INFINITY,
            (Some(v), Some(limit)) => v / limit - 1.0,
            (Some(_), None) => f64::NEG_INFINITY,
        }
    }
}

/// The engine that simulated a scenario, as reports name it.
pub use crate::simulation::EngineKind as Engine;

/// What a scenario of a non-linear problem was held to, for reports.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LawCaseInfo {
    /// The engine that simulated it (`runge-kutta`).
    pub engine: Engine,
    /// The law's name.
    pub law: &'static str,
    /// The law's stiffness `k` in this scenario, N/mⁿ.
    pub law_stiffness: f64,
    /// The first impact's relative speed (the scenario's `v0`), m/s.
    pub impact_speed: f64,
    /// `e(v)`: the boundary restitution at this impact speed and target mass.
    pub restitution: f64,
    /// `m_t/e(v)`, kg (`null` when `e = 0`).
    pub virtual_mass_limit: Option<f64>,
}

/// Simulates one scenario with margin `γ`.
pub fn evaluate_case(
    scenario: &Scenario,
    margin: f64,
    settings: &crate::SimulationSettings,
) -> crate::Result<CaseResult> {
    let sim = simulate(scenario, settings)?;
    let b = matching_boundary(&scenario.contact, scenario.target.mass);
    let p = predict(scenario);
    Ok(case_result(
        scenario,
        margin,
        &b,
        &sim,
        (p.impulse, p.energy),
    ))
}

/// The result of one scenario from its full run `sim` and its predicted virtual masses
/// `(impulse-based, energy-based)` (Eqs. 14, 17), with the scenario's matching boundary
/// `b` and margin `γ`.
pub fn case_result(
    scenario: &Scenario,
    margin: f64,
    b: &Boundary,
    sim: &Simulation,
    (impulse, energy): (Vmi, Vmi),
) -> CaseResult {
    let e = b.restitution;
    let mt = scenario.target.mass;
    let util = |m: f64| m * e / ((1.0 - margin) * mt);
    let simulated = sim.first_contact_virtual_mass(e).ok();
    let first = sim.first_contact();
    // Caught, the run after t_c does not happen: its stroke is the sequence's, and only
    // the contacts that start before t_c count.
    let caught = sim.capture.as_ref().filter(|c| c.captured());
    let stroke = match caught {
        Some(c) => c.total_stroke().unwrap_or(f64::INFINITY),
        None => sim.stroke.unwrap_or(f64::INFINITY),
    };
    CaseResult {
        target_mass: mt,
        approach_speed: scenario.target.approach_speed,
        contact_stiffness: scenario.contact.stiffness,
        contact_damping: scenario.contact.damping,
        restitution: e,
        e_r: first.e_r,
        e_r_limit: b.e_r_limit(margin),
        simulated,
        predicted: impulse.ok(),
        predicted_energy: energy.ok(),
        utilization: simulated.map_or(f64::INFINITY, util),
        predicted_utilization: impulse.map_or(f64::INFINITY, util),
        peak_force: peak_force_before(&sim.contacts, caught.map(|k| k.grasp.closing_end())),
        stroke,
        contacts: sim.contacts.len(),
        outcome: sim.outcome(),
        final_relative_velocity: sim.final_state[3] / scenario.target.approach_speed,
        sticky: first.sticky,
        law: None,
        capture: sim.capture.as_ref().map(|c| CaseCapture {
            closing_time: c.grasp.closing_time,
            closing_end: c.grasp.closing_end(),
            window: c.window.ok(),
            window_open: c.window.err(),
            captured: c.captured(),
            relative_speed_at_closure: c.relative_speed_at_closure,
            max_catch_speed: c.grasp.max_catch_speed,
            total_stroke: c.total_stroke(),
            miss: c.miss,
        }),
        last_contact_end: sim.contacts.last().and_then(|c| c.end),
        spectral_radius: None,
        held_spectral_radius: None,
        control_phase: None,
    }
}

/// The largest peak force of the contacts that start before `until` (s; every contact
/// with `None`), N: a caught run's contacts are those before the closing (docs/physics.md
/// section 10).
fn peak_force_before(contacts: &[crate::simulation::ContactRecord], until: Option<f64>) -> f64 {
    contacts
        .iter()
        .filter(|c| until.is_none_or(|t| c.start < t))
        .map(|c| c.peak_force)
        .fold(0.0, f64::max)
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
    /// With a grasp: the capture requirement over the set.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capture: Option<CaptureSummary>,
}

/// The capture requirement `W ≥ (1 + μ)·(t_l + t_g)` over a scenario set.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CaptureSummary {
    /// The time margin `μ`.
    pub time_margin: f64,
    /// Largest capture utilization `(1 + μ)·t_c/W` over the set (at most 1 passes).
    pub worst_utilization: f64,
    /// The shortest window over the set, s (`null`: every window open, unbounded).
    pub shortest_window: Option<f64>,
    /// The scenario with the largest capture utilization, its window the shortest against
    /// its own closing (the first, when every window is open).
    pub worst: CaseResult,
    /// Largest `|δ̇(t_c)|/max_catch_speed − 1` over the set (`null`: no speed limit).
    pub speed_excess: Option<f64>,
    /// Scenarios the fingers do not hold at `t_c` (escaped, too fast, or run ended).
    pub missed: usize,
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
        if let Some(k) = &self.capture {
            x = x.max(k.worst_utilization - 1.0);
            if let Some(v) = k.speed_excess {
                x = x.max(v);
            }
        }
        if let Some(s) = c.max_stroke {
            x = x.max(self.max_stroke / s - 1.0);
        }
        if let Some(f) = c.max_peak_force {
            x = x.max(self.max_peak_force / f - 1.0);
        }
        x
    }

    /// The value of a worst-case quantity.
    pub fn quantity(&self, q: Quantity) -> f64 {
        match q {
            Quantity::Utilization => self.worst_utilization,
            Quantity::PredictedUtilization => self.worst_predicted_utilization,
            Quantity::Stroke => self.max_stroke,
            Quantity::PeakForce => self.max_peak_force,
            Quantity::CaptureUtilization => self.capture.map_or(0.0, |c| c.worst_utilization),
            Quantity::Window => self
                .capture
                .and_then(|c| c.shortest_window)
                .unwrap_or(f64::INFINITY),
        }
    }

    /// The objective as a number to minimise: its quantity, negated when maximised.
    pub fn cost(&self, objective: Objective) -> f64 {
        let spec = objective.spec();
        spec.aim.cost(self.quantity(spec.quantity))
    }
}

/// How the scenarios of a problem are simulated for a candidate hand: the search and the
/// validation are generic over it. A scenario is first made ready ([`CaseEvaluator::prepare`],
/// e.g. its boundary computed once for every candidate), then simulated with each hand
/// ([`CaseEvaluator::case`]).
pub trait CaseEvaluator: Sync {
    /// A scenario made ready for [`CaseEvaluator::case`].
    type Case: Send + Sync;

    /// The problem whose margin, constraints and simulation settings apply.
    fn problem(&self) -> &DesignProblem;

    /// The scenarios made ready, in order.
    fn prepare(&self, scenarios: &[Scenario]) -> crate::Result<Vec<Self::Case>>;

    /// The result of one case with `hand`.
    fn case(&self, case: &Self::Case, hand: Impedance) -> crate::Result<CaseResult>;

    /// The result of every case for `hand`, in order, simulated in parallel.
    fn cases(&self, hand: Impedance, cases: &[Self::Case]) -> crate::Result<Vec<CaseResult>> {
        cases.par_iter().map(|c| self.case(c, hand)).collect()
    }

    /// Verifies `hand` over `cases` (the first is the nominal one), in parallel.
    fn evaluate(&self, hand: Impedance, cases: &[Self::Case]) -> crate::Result<Evaluation> {
        Ok(summarize(self.problem(), hand, &self.cases(hand, cases)?))
    }

    /// Sequential [`CaseEvaluator::evaluate`], for callers that are already parallel.
    fn evaluate_seq(&self, hand: Impedance, cases: &[Self::Case]) -> crate::Result<Evaluation> {
        let results = cases
            .iter()
            .map(|c| self.case(c, hand))
            .collect::<crate::Result<Vec<_>>>()?;
        Ok(summarize(self.problem(), hand, &results))
    }

    // What [`Verifier`] needs to decide a candidate with less than every whole run: each
    // the same engine code as [`CaseEvaluator::case`], so the same numbers.

    /// The scenario of a case (its hand is replaced by each candidate's).
    fn scenario<'c>(&self, case: &'c Self::Case) -> &'c Scenario;

    /// The matching boundary a case is held to.
    fn boundary(&self, case: &Self::Case) -> Boundary;

    /// The first contact alone of a case with `hand` (that of its whole run, to the bit),
    /// with the impulse-based predicted `m_v` when [`CaseEvaluator::case`] takes it from
    /// the simulated contact (`None`: the half-sine prediction of the scenario,
    /// [`predict_impulse`]).
    fn first_contact(
        &self,
        case: &Self::Case,
        hand: Impedance,
    ) -> crate::Result<(ContactRecord, Option<Vmi>)>;

    /// The run of a case with `hand` under `settings` (the problem's, its horizon or
    /// contact bound cut shorter: the whole run's motion up to the cut).
    fn run(
        &self,
        case: &Self::Case,
        hand: Impedance,
        settings: &crate::SimulationSettings,
    ) -> crate::Result<Simulation>;

    /// The horizon of the whole run of a case with `hand`, s.
    fn run_horizon(&self, case: &Self::Case, hand: Impedance) -> crate::Result<f64>;

    /// Whether the linear contact's energy bounds ([`stroke_bound`], [`peak_force_bound`])
    /// apply to the cases: otherwise the stroke and peak-force limits are settled by runs.
    fn energy_bounds(&self) -> bool;

    /// Whether the hand's realization is stable in a case (docs/physics.md section 11):
    /// always for the ideal impedance hand.
    fn loop_stable(&self, _case: &Self::Case, _hand: Impedance) -> crate::Result<bool> {
        Ok(true)
    }
}

/// The exact linear engine ([`evaluate_case`]): a case is the scenario itself.
#[derive(Clone, Copy, Debug)]
pub struct LinearCases<'a>(pub &'a DesignProblem);

impl CaseEvaluator for LinearCases<'_> {
    type Case = Scenario;

    fn problem(&self) -> &DesignProblem {
        self.0
    }

    fn prepare(&self, scenarios: &[Scenario]) -> crate::Result<Vec<Scenario>> {
        Ok(scenarios.to_vec())
    }

    fn case(&self, case: &Scenario, hand: Impedance) -> crate::Result<CaseResult> {
        let p = self.0;
        evaluate_case(&case.with_hand(hand), p.settings.margin, &p.simulation)
    }

    fn scenario<'c>(&self, case: &'c Scenario) -> &'c Scenario {
        case
    }

    fn boundary(&self, case: &Scenario) -> Boundary {
        matching_boundary(&case.contact, case.target.mass)
    }

    fn first_contact(
        &self,
        case: &Scenario,
        hand: Impedance,
    ) -> crate::Result<(ContactRecord, Option<Vmi>)> {
        Ok((
            first_contact(&case.with_hand(hand), &self.0.simulation)?,
            None,
        ))
    }

    fn run(
        &self,
        case: &Scenario,
        hand: Impedance,
        settings: &crate::SimulationSettings,
    ) -> crate::Result<Simulation> {
        simulate(&case.with_hand(hand), settings)
    }

    fn run_horizon(&self, case: &Scenario, hand: Impedance) -> crate::Result<f64> {
        crate::simulation::run_horizon(&case.with_hand(hand), &self.0.simulation)
    }

    fn energy_bounds(&self) -> bool {
        true
    }
}

/// The result of every scenario for a hand, in order, simulated in parallel by the exact
/// linear engine.
pub fn evaluate_cases(
    problem: &DesignProblem,
    hand: Impedance,
    scenarios: &[Scenario],
) -> crate::Result<Vec<CaseResult>> {
    LinearCases(problem).cases(hand, scenarios)
}

/// Verifies a hand over `scenarios` (the first is the nominal one) with the full
/// simulation of each by the exact linear engine.
pub fn evaluate(
    problem: &DesignProblem,
    hand: Impedance,
    scenarios: &[Scenario],
) -> crate::Result<Evaluation> {
    LinearCases(problem).evaluate(hand, scenarios)
}

/// Sequential [`evaluate`], for callers that are already parallel.
pub fn evaluate_seq(
    problem: &DesignProblem,
    hand: Impedance,
    scenarios: &[Scenario],
) -> crate::Result<Evaluation> {
    LinearCases(problem).evaluate_seq(hand, scenarios)
}

/// The evaluation of a hand from its per-scenario results (the first is the nominal one).
pub fn summarize(problem: &DesignProblem, hand: Impedance, results: &[CaseResult]) -> Evaluation {
    let max = |f: fn(&CaseResult) -> f64| results.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    // The worst case is the first within 1e-12 (relative) of the largest utilization:
    // cases equal in exact arithmetic are not ranked by their rounding. (A first contact
    // from rest is linear in v0, so corners that differ only in v0 tie, and which one
    // came out larger in the last digits used to depend on how the roots were found.)
    let worst_utilization = max(|r| r.utilization);
    let worst = results
        .iter()
        .position(|r| {
            r.utilization == worst_utilization
                || r.utilization >= worst_utilization - 1e-12 * worst_utilization.abs()
        })
        .unwrap_or(0);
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
    // The sampled loop (in contact and apart) and, with a grasp, the held loop.
    type Radius = fn(&CaseResult) -> Option<f64>;
    let loops: [(&str, Radius); 2] = [
        ("sampled", |r| r.spectral_radius),
        ("held", |r| r.held_spectral_radius),
    ];
    for (name, radius) in loops {
        let unstable = results
            .iter()
            .filter(|r| radius(r).is_some_and(|x| x > crate::engine::sampled::STABLE_RADIUS))
            .count();
        if unstable > 0 {
            failures.push(format!(
                "the {name} loop is unstable in {unstable} of {} scenarios (largest spectral radius {:.6})",
                results.len(),
                results.iter().filter_map(radius).fold(0.0, f64::max)
            ));
        }
    }
    if let Some(s) = c.max_stroke
        && max_stroke > s
    {
        failures.push(if max_stroke.is_finite() {
            format!("stroke {max_stroke:.6e} m exceeds max_stroke {s:e} m")
        } else {
            // Unbounded, or not bounded: a realized held pair not at rest within its
            // budget claims no bound (docs/physics.md section 11).
            format!("stroke not bounded, against max_stroke {s:e} m")
        });
    }
    if let Some(f) = c.max_peak_force
        && max_peak_force > f
    {
        failures.push(format!(
            "peak force {max_peak_force:.6e} N exceeds max_peak_force {f:e} N"
        ));
    }
    let capture = problem
        .capture
        .map(|req| capture_summary(req.time_margin, results, &mut failures));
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
        capture,
    }
}

/// The capture requirement over `results` with time margin `μ`, its failures added to
/// `failures` (docs/physics.md section 10): every scenario must be held at `t_c` and keep
/// `W ≥ (1 + μ)·t_c`.
fn capture_summary(mu: f64, results: &[CaseResult], failures: &mut Vec<String>) -> CaptureSummary {
    let cases: Vec<(usize, CaseCapture)> = results
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.capture.map(|c| (i, c)))
        .collect();
    let util = |c: &CaseCapture| c.utilization(mu);
    let worst_utilization = cases.iter().map(|(_, c)| util(c)).fold(0.0, f64::max);
    let shortest = cases
        .iter()
        .filter_map(|(i, c)| c.window.map(|w| (*i, w)))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    // The worst scenario: the largest utilization (the window shortest against its own
    // closing), the first of equals; with every window open, the first.
    let worst = cases
        .iter()
        .filter(|(_, c)| util(c) == worst_utilization && c.window.is_some())
        .map(|(i, _)| *i)
        .next()
        .unwrap_or(0);
    let speed_excess = cases
        .iter()
        .filter(|(_, c)| c.max_catch_speed.is_some() || c.relative_speed_at_closure.is_none())
        .map(|(_, c)| c.speed_excess())
        .reduce(f64::max);
    let missed = cases.iter().filter(|(_, c)| !c.captured).count();
    if cases
        .iter()
        .any(|(_, c)| c.window_open == Some(crate::capture::OpenWindow::Unlocated))
    {
        failures.push(
            "a capture window's end was not located within the engine's sampling budget".into(),
        );
    }
    if worst_utilization > 1.0 + UTILIZATION_TOLERANCE {
        let (i, c) = cases
            .iter()
            .max_by(|a, b| util(&a.1).total_cmp(&util(&b.1)).then(b.0.cmp(&a.0)))
            .expect("a utilization above 1 has a case");
        let r = &results[*i];
        failures.push(format!(
            "capture window W = {:.6e} s < (1 + μ)·(t_l + t_g) = {:.6e} s (μ = {mu}) for m_t = {} kg, v0 = {} m/s, k_c = {} N/m, t_g = {} s: the target leaves the capture depth too soon",
            c.window.unwrap_or(f64::INFINITY),
            (1.0 + mu) * c.closing_end,
            r.target_mass,
            r.approach_speed,
            r.contact_stiffness,
            c.closing_time
        ));
    }
    if let Some(v) = speed_excess
        && v > UTILIZATION_TOLERANCE
    {
        failures.push(if v.is_finite() {
            format!(
                "the relative speed at the closing exceeds max_catch_speed by {:.2} %",
                100.0 * v
            )
        } else {
            "a run stopped (horizon or contact bound) before the gripper closed".into()
        });
    }
    CaptureSummary {
        time_margin: mu,
        worst_utilization,
        shortest_window: shortest.map(|(_, w)| w),
        worst: results[worst],
        speed_excess,
        missed,
    }
}

/// Largest gap allowed between a first-contact `e_R` (utilization) from
/// [`first_contact`] and the same from [`simulate`]'s first contact (the same engine
/// code, so they agree to rounding): a candidate whose utilization is within it of the
/// margin test is decided by the full runs instead.
const FIRST_CONTACT_SLACK: f64 = 1e-12;

/// A candidate's pass or fail over a scenario set, decided with as little simulation as
/// the numbers allow but always as [`CaseEvaluator::evaluate`] would decide it
/// ([`Evaluation::pass`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Verdict {
    /// Some scenario fails the margin or a constraint.
    Fail,
    /// Every scenario passes.
    Pass {
        /// Largest first-contact utilization over the set ([`Evaluation::worst_utilization`]).
        worst_utilization: f64,
    },
}

/// Decides [`Verdict`]s over one set of cases of a [`CaseEvaluator`] (the first being the
/// nominal one), with the evaluator's engine (the exact linear one, or a contact law's
/// Runge–Kutta engine).
///
/// The margin test needs only the first contact (`e_R` and the simulated `m_v` of
/// Eq. 11 inverted) and the impulse-based prediction (Eq. 14), so those come first, each
/// case's first contact alone ([`CaseEvaluator::first_contact`]) before any prediction,
/// and the first failure ends the candidate. The capture requirement is settled by runs
/// cut at `(1 + μ)·t_c`. The stroke and peak-force limits concern the whole run; they are
/// settled by the energy bounds of [`stroke_bound`] and [`peak_force_bound`] when those
/// apply ([`CaseEvaluator::energy_bounds`]) and are within the limits, else by runs
/// ([`CaseEvaluator::run`]), again stopping at the first failure. Case order changes the
/// work, never the verdict.
pub struct Verifier<'a, E: CaseEvaluator> {
    ev: &'a E,
    cases: &'a [E::Case],
    boundaries: Vec<Boundary>,
    /// Smallest virtual-mass target `(1 − γ)·m_t/e` first: the likeliest to fail.
    first_order: Vec<usize>,
    /// Largest kinetic energy `m_t·v0²/2` first: the longest stroke.
    run_order: Vec<usize>,
}

/// An upper bound on the stroke `max |x_h − x_hd|` of a whole run, m (infinite without
/// a spring): the energy `½m_i·ẋ_h² + ½k_i·x_h² + ½m_t·ẋ_t² (+ ½k_c·δ² in contact)` in
/// the equilibrium point's frame starts at `½m_t·v0²` and never grows (its rate is
/// `−d_i·ẋ_h² − d_c·δ̇²`, and a separation only drops the contact term), so
/// `½k_i·x_h² ≤ ½m_t·v0²`, i.e. `|x_h| ≤ v0·sqrt(m_t/k_i)`.
pub fn stroke_bound(s: &Scenario) -> f64 {
    if s.hand.stiffness > 0.0 {
        s.target.approach_speed * (s.target.mass / s.hand.stiffness).sqrt()
    } else {
        f64::INFINITY
    }
}

/// An upper bound on the peak contact force `k_c·δ + d_c·δ̇` over every contact of a
/// whole run, N: with the energy `E ≤ ½m_t·v0²` of [`stroke_bound`],
/// `k_c·δ + d_c·|ẋ_t − ẋ_h| ≤ sqrt(2E·(k_c + d_c²·(1/m_t + 1/m_i)))` by Cauchy–Schwarz.
pub fn peak_force_bound(s: &Scenario) -> f64 {
    let e0 = 0.5 * s.target.mass * s.target.approach_speed.powi(2);
    let c = &s.contact;
    (2.0 * e0 * (c.stiffness + c.damping.powi(2) * (1.0 / s.target.mass + 1.0 / s.hand.mass)))
        .sqrt()
}

/// Contacts of the run that [`Verifier`] simulates first; the rest of the run only when
/// they do not settle it.
const PREFIX_CONTACTS: usize = 8;

/// Whether the rest of a run cut by its contact bound (`sim`, stopped at the start of a
/// further contact) stays within the stroke and peak-force limits: the energy bounds of
/// [`stroke_bound`] and [`peak_force_bound`] from the energy left at the cut, which never
/// grows after it, together with the extremes of the run so far.
fn rest_within(sim: &Simulation, c: &Constraints) -> bool {
    let s = &sim.scenario;
    let x = &sim.final_state;
    let delta = (x[1] - x[0]).max(0.0);
    let energy = 0.5
        * (s.hand.mass * x[2] * x[2]
            + s.hand.stiffness * x[0] * x[0]
            + s.target.mass * x[3] * x[3]
            + s.contact.stiffness * delta * delta);
    let stroke_rest = if s.hand.stiffness > 0.0 {
        (2.0 * energy / s.hand.stiffness).sqrt()
    } else {
        f64::INFINITY
    };
    let k = &s.contact;
    let force_rest = (2.0
        * energy
        * (k.stiffness + k.damping.powi(2) * (1.0 / s.target.mass + 1.0 / s.hand.mass)))
        .sqrt();
    let stroke = sim.stroke.unwrap_or(f64::INFINITY).max(stroke_rest);
    let peak = peak_force_before(&sim.contacts, None).max(force_rest);
    c.max_stroke.is_none_or(|l| stroke * (1.0 + 1e-9) <= l)
        && c.max_peak_force.is_none_or(|l| peak * (1.0 + 1e-9) <= l)
}

/// A lower bound on the [`Evaluation::excess`] of a full evaluation that includes the
/// case of `sim`, a run of it up to a cut (a horizon or a contact bound: the whole run's
/// motion up to there), under the limits `c` and the capture requirement's time margin
/// `mu` (`None`: no requirement): the whole run's stroke, peak force and
/// capture utilization are at least those seen so far.
///
/// With a grasp the full evaluation's stroke is the sequence's total stroke when caught and
/// the run's without the fingers when not, each at least the stroke before `t_c`; the total
/// stroke itself where the run is caught clear of every capture limit (a window or a speed
/// within [`CAPTURE_SLACK`] of its limit could go the other way in the whole run). Its peak
/// force is that of the contacts that start before `t_c` when caught, of every contact when
/// not: at least those before `t_c` either way. Without a grasp, the stroke and the peak
/// force so far.
fn run_bound(sim: &Simulation, c: &Constraints, mu: Option<f64>) -> f64 {
    let mut x = f64::NEG_INFINITY;
    let (stroke, until) = match &sim.capture {
        Some(k) => {
            let tc = k.grasp.closing_end();
            let clear = |v: f64, limit: f64| (v / limit - 1.0).abs() > CAPTURE_SLACK;
            let window_clear = match k.window {
                Ok(w) => clear(w, tc),
                Err(open) => open != crate::capture::OpenWindow::Unlocated,
            };
            let speed_clear = match (k.relative_speed_at_closure, k.grasp.max_catch_speed) {
                (Some(v), Some(l)) => clear(v, l),
                (Some(_), None) => true,
                (None, _) => false,
            };
            if let (Ok(_), Some(mu)) = (k.window, mu) {
                // The window ends inside the run: the whole run's is the same.
                x = x.max(k.utilization(mu) - 1.0);
            }
            let stroke = match k.total_stroke() {
                Some(t) if k.captured() && window_clear && speed_clear => Some(t),
                _ => k.stroke_before,
            };
            (stroke, Some(tc))
        }
        None => (sim.stroke, None),
    };
    if let (Some(l), Some(s)) = (c.max_stroke, stroke) {
        x = x.max(s / l - 1.0);
    }
    if let Some(f) = c.max_peak_force {
        x = x.max(peak_force_before(&sim.contacts, until) / f - 1.0);
    }
    x
}

/// `x` lowered by a relative `1e-8` (a bound from a run cut short agrees with the whole
/// run's numbers to rounding only); infinite as it is, and `−∞` for a NaN (no bound).
fn slack_below(x: f64) -> f64 {
    if x.is_nan() {
        f64::NEG_INFINITY
    } else if x.is_infinite() {
        x
    } else {
        x - 1e-8 * (1.0 + x.abs())
    }
}

/// Relative distance from a limit within which [`Verifier::capture_verdict`] leaves the
/// verdict to the whole runs: its short runs give the same values to rounding only.
const CAPTURE_SLACK: f64 = 1e-9;

impl<'a, E: CaseEvaluator> Verifier<'a, E> {
    /// The verdict of the whole evaluation ([`CaseEvaluator::evaluate_seq`]).
    fn full_verdict(&self, hand: Impedance, bound: &mut f64) -> crate::Result<Verdict> {
        let full = self.ev.evaluate_seq(hand, self.cases)?;
        *bound = bound.max(full.excess(&self.ev.problem().constraints));
        Ok(if full.pass() {
            Verdict::Pass {
                worst_utilization: full.worst_utilization,
            }
        } else {
            Verdict::Fail
        })
    }

    /// The capture requirement and the whole-sequence limits of a problem with a grasp
    /// (time margin `mu`), decided from runs cut at `(1 + μ)·t_c`: what happens later
    /// cannot change them. Caught, the run after `t_c` does not happen (the stroke is the
    /// closing's and the held phase's, the peak force that of the contacts before `t_c`),
    /// and `W ≥ (1 + μ)·t_c` is all the requirement asks of the window. `Some(pass)`, or
    /// `None` when a value is within [`CAPTURE_SLACK`] of its limit, a contact is still
    /// open at the cut, or a run stopped before `t_c`: the whole runs decide then.
    fn capture_verdict(
        &self,
        hand: Impedance,
        mu: f64,
        bound: &mut f64,
    ) -> crate::Result<Option<bool>> {
        let p = self.ev.problem();
        let c = &p.constraints;
        for &i in &self.run_order {
            let case = &self.cases[i];
            let Some(sim) = self.cut_run(case, hand, mu)? else {
                return Ok(None);
            };
            *bound = bound.max(run_bound(&sim, c, Some(mu)));
            let grasp = self.ev.scenario(case).grasp.expect("a cut run has a grasp");
            let Some(k) = sim.capture else {
                return Ok(None);
            };
            if k.window == Err(crate::capture::OpenWindow::Unlocated) {
                return Ok(None);
            }
            let tc = grasp.closing_end();
            let near = |v: f64, limit: f64| (v / limit - 1.0).abs() <= CAPTURE_SLACK;
            match k.miss {
                Some(crate::capture::Miss::RunEnded) => return Ok(None),
                Some(_) => {
                    // Escaped (W < t_c) or too fast: unless within rounding of the limit.
                    let close = match (k.window, k.relative_speed_at_closure, grasp.max_catch_speed)
                    {
                        (Ok(w), _, _) if w < tc => near(w, tc),
                        (_, Some(v), Some(l)) => near(v, l),
                        _ => true,
                    };
                    return Ok(if close { None } else { Some(false) });
                }
                None => {}
            }
            if let Ok(w) = k.window {
                let required = (1.0 + mu) * tc;
                if near(w, required) {
                    return Ok(None);
                }
                if w < required {
                    return Ok(Some(false));
                }
            }
            if let Some(v) = grasp.max_catch_speed {
                let speed = k.relative_speed_at_closure.unwrap_or(f64::INFINITY);
                if near(speed, v) {
                    return Ok(None);
                }
            }
            if let Some(limit) = c.max_stroke {
                let stroke = k.total_stroke().unwrap_or(f64::INFINITY);
                if near(stroke, limit) {
                    return Ok(None);
                }
                if stroke > limit {
                    return Ok(Some(false));
                }
            }
            if let Some(limit) = c.max_peak_force {
                if sim.contacts.iter().any(|r| r.start < tc && r.end.is_none()) {
                    return Ok(None);
                }
                let peak = peak_force_before(&sim.contacts, Some(tc));
                if near(peak, limit) {
                    return Ok(None);
                }
                if peak > limit {
                    return Ok(Some(false));
                }
            }
        }
        Ok(Some(true))
    }

    /// The run of `case` with `hand` cut at `(1 + μ)·t_c` (or at its whole run's horizon
    /// when that comes first: the same run to it); `None` without a grasp.
    fn cut_run(
        &self,
        case: &E::Case,
        hand: Impedance,
        mu: f64,
    ) -> crate::Result<Option<Simulation>> {
        let Some(grasp) = self.ev.scenario(case).grasp else {
            return Ok(None);
        };
        let cut = (1.0 + mu) * grasp.closing_end() * (1.0 + 4.0 * CAPTURE_SLACK);
        let horizon = self.ev.run_horizon(case, hand)?.min(cut);
        let settings = self.ev.problem().simulation.horizon(Some(horizon));
        Ok(Some(self.ev.run(case, hand, &settings)?))
    }

    /// Whether a lower bound on the [`Evaluation::excess`] of `hand`'s full evaluation over
    /// the cases exceeds `top`, from what is cheaper than that evaluation, stopping as soon
    /// as it does: every case's first contact (its simulated and predicted utilizations
    /// and its peak force, the full evaluation's own numbers), then a short run of each
    /// case (cut at `(1 + μ)·t_c` with a grasp, else its first few contacts: the stroke,
    /// force and capture window so far, which the rest of the run can only raise).
    /// `false` means only that the bound does not rule it out.
    pub fn excess_exceeds(&self, hand: Impedance, top: f64) -> crate::Result<bool> {
        let p = self.ev.problem();
        let (margin, c) = (p.settings.margin, &p.constraints);
        let mu = p.capture.map(|r| r.time_margin);
        let above = |bound: f64| slack_below(bound) > top;
        for &i in &self.first_order {
            let case = &self.cases[i];
            let (fc, m) = self.ev.first_contact(case, hand)?;
            let s = self.ev.scenario(case).with_hand(hand);
            let e = self.boundaries[i].restitution;
            let util = |m: f64| m * e / ((1.0 - margin) * s.target.mass);
            let u = fc
                .virtual_mass(s.target.mass, e)
                .ok()
                .map_or(f64::INFINITY, util);
            let m = m.unwrap_or_else(|| predict_impulse(&s));
            let pu = m.map_or(f64::INFINITY, util);
            let force = c
                .max_peak_force
                .map_or(f64::NEG_INFINITY, |f| fc.peak_force / f - 1.0);
            if above((u - 1.0).max(pu - 1.0).max(force)) {
                return Ok(true);
            }
        }
        for &i in &self.run_order {
            let case = &self.cases[i];
            let sim = match mu {
                Some(mu) => self.cut_run(case, hand, mu)?,
                None => None,
            };
            let sim = match sim {
                Some(sim) => sim,
                None => {
                    let prefix = p
                        .simulation
                        .max_contacts(PREFIX_CONTACTS.min(p.simulation.max_contacts));
                    self.ev.run(case, hand, &prefix)?
                }
            };
            if above(run_bound(&sim, c, mu)) {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// A verifier of the candidates of `ev`'s problem over `cases`.
    pub fn new(ev: &'a E, cases: &'a [E::Case]) -> Self {
        let margin = ev.problem().settings.margin;
        let boundaries: Vec<Boundary> = cases.iter().map(|c| ev.boundary(c)).collect();
        let scenarios: Vec<&Scenario> = cases.iter().map(|c| ev.scenario(c)).collect();
        let target = |i: usize| {
            boundaries[i]
                .virtual_mass_target(margin)
                .unwrap_or(f64::INFINITY)
        };
        let mut first_order: Vec<usize> = (0..cases.len()).collect();
        first_order.sort_by(|&a, &b| target(a).total_cmp(&target(b)).then(a.cmp(&b)));
        let energy =
            |i: usize| scenarios[i].target.mass * scenarios[i].target.approach_speed.powi(2);
        let mut run_order: Vec<usize> = (0..cases.len()).collect();
        run_order.sort_by(|&a, &b| energy(b).total_cmp(&energy(a)).then(a.cmp(&b)));
        Verifier {
            ev,
            cases,
            boundaries,
            first_order,
            run_order,
        }
    }

    /// The verdict on `hand`; `nominal_impulse` is the impulse-based prediction of the
    /// first case when the caller already has it (the screening's).
    pub fn verdict(
        &self,
        hand: Impedance,
        nominal_impulse: Option<crate::virtual_mass::Vmi>,
    ) -> crate::Result<Verdict> {
        Ok(self.verdict_bound(hand, nominal_impulse)?.0)
    }

    /// [`Verifier::verdict`] with a lower bound on the [`Evaluation::excess`] of the full
    /// evaluation from what the verdict computed (as [`Verifier::excess_exceeds`], over the
    /// cases it reached; `−∞` when it computed nothing that bounds it).
    pub fn verdict_bound(
        &self,
        hand: Impedance,
        nominal_impulse: Option<crate::virtual_mass::Vmi>,
    ) -> crate::Result<(Verdict, f64)> {
        let mut bound = f64::NEG_INFINITY;
        let v = self.verdict_inner(hand, nominal_impulse, &mut bound)?;
        Ok((v, slack_below(bound)))
    }

    fn verdict_inner(
        &self,
        hand: Impedance,
        nominal_impulse: Option<crate::virtual_mass::Vmi>,
        bound: &mut f64,
    ) -> crate::Result<Verdict> {
        let p = self.ev.problem();
        let (margin, settings, c) = (p.settings.margin, &p.simulation, &p.constraints);
        let mu = p.capture.map(|r| r.time_margin);
        let limit = 1.0 + UTILIZATION_TOLERANCE;
        let mut worst = f64::NEG_INFINITY;
        let mut near_limit = false;
        // The predictions that come with the simulated first contacts.
        let mut predicted: Vec<Option<Vmi>> = vec![None; self.cases.len()];
        for case in self.cases {
            if !self.ev.loop_stable(case, hand)? {
                return Ok(Verdict::Fail);
            }
        }
        for &i in &self.first_order {
            let (fc, m) = self.ev.first_contact(&self.cases[i], hand)?;
            predicted[i] = m;
            let e = self.boundaries[i].restitution;
            let mt = self.ev.scenario(&self.cases[i]).target.mass;
            let m_v = fc.virtual_mass(mt, e).ok();
            let u = m_v.map_or(f64::INFINITY, |m| m * e / ((1.0 - margin) * mt));
            // The first contact's peak force is at most the run's.
            let force_excess = c
                .max_peak_force
                .map_or(f64::NEG_INFINITY, |f| fc.peak_force / f - 1.0);
            *bound = bound.max(u - 1.0).max(force_excess);
            if u > limit + FIRST_CONTACT_SLACK
                || fc.e_r.is_some_and(|e_r| e_r <= -1.0)
                || force_excess > FIRST_CONTACT_SLACK
            {
                return Ok(Verdict::Fail);
            }
            near_limit |= u > limit - FIRST_CONTACT_SLACK || force_excess > -FIRST_CONTACT_SLACK;
            worst = worst.max(u);
        }
        for &i in &self.first_order {
            let s = self.ev.scenario(&self.cases[i]).with_hand(hand);
            let m = match (predicted[i], nominal_impulse) {
                (Some(m), _) => m,
                (None, Some(m)) if i == 0 => m,
                _ => predict_impulse(&s),
            };
            let e = self.boundaries[i].restitution;
            let u = m.map_or(f64::INFINITY, |m| m * e / ((1.0 - margin) * s.target.mass));
            *bound = bound.max(u - 1.0);
            if u > limit {
                return Ok(Verdict::Fail);
            }
        }
        if let (false, Some(req)) = (near_limit, p.capture) {
            return match self.capture_verdict(hand, req.time_margin, bound)? {
                Some(true) => Ok(Verdict::Pass {
                    worst_utilization: worst,
                }),
                Some(false) => Ok(Verdict::Fail),
                None => self.full_verdict(hand, bound),
            };
        }
        if near_limit {
            return self.full_verdict(hand, bound);
        }
        let bounds = self.ev.energy_bounds();
        let within = |bound: fn(&Scenario) -> f64, limit: Option<f64>| {
            limit.is_none_or(|l| {
                bounds
                    && self
                        .cases
                        .iter()
                        .all(|k| bound(&self.ev.scenario(k).with_hand(hand)) * (1.0 + 1e-9) <= l)
            })
        };
        if within(stroke_bound, c.max_stroke) && within(peak_force_bound, c.max_peak_force) {
            return Ok(Verdict::Pass {
                worst_utilization: worst,
            });
        }
        // Each run's first contacts, then, when those neither fail nor bound the rest
        // within the limits, the whole run (at once without the energy bounds).
        let prefix = settings.max_contacts(PREFIX_CONTACTS.min(settings.max_contacts));
        let exceeds = |sim: &Simulation| {
            let stroke = sim.stroke.unwrap_or(f64::INFINITY);
            let peak = peak_force_before(&sim.contacts, None);
            c.max_stroke.is_some_and(|l| stroke > l) || c.max_peak_force.is_some_and(|l| peak > l)
        };
        for &i in &self.run_order {
            let case = &self.cases[i];
            if bounds {
                let sim = self.ev.run(case, hand, &prefix)?;
                *bound = bound.max(run_bound(&sim, c, mu));
                if exceeds(&sim) {
                    return Ok(Verdict::Fail);
                }
                if sim.stop_reason != crate::simulation::StopReason::MaxContacts
                    || prefix.max_contacts == settings.max_contacts
                    || rest_within(&sim, c)
                {
                    continue;
                }
            }
            let sim = self.ev.run(case, hand, settings)?;
            *bound = bound.max(run_bound(&sim, c, mu));
            if exceeds(&sim) {
                return Ok(Verdict::Fail);
            }
        }
        Ok(Verdict::Pass {
            worst_utilization: worst,
        })
    }
}

/// The uncertain parameters with a non-degenerate range, as `(index, range)`:
/// 0 `m_t`, 1 `v0`, 2 `k_c`, 3 `d_c`, 4 the closing time `t_g`, 5 the control clock's
/// phase.
fn uncertain(problem: &DesignProblem) -> Vec<(usize, crate::problem::Range)> {
    let u = &problem.uncertainty;
    [
        u.target_mass,
        u.approach_speed,
        u.contact_stiffness,
        u.contact_damping,
        u.closing_time.filter(|_| problem.nominal.grasp.is_some()),
        u.control_phase
            .filter(|_| problem.nominal.controller.is_some()),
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
        3 => s.contact.damping = v,
        4 => s.grasp = s.grasp.map(|g| g.with_closing_time(v)),
        _ => s.controller = s.controller.map(|c| c.phase(v)),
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::design::DesignOverrides;
    use crate::problem::{ProblemFile, ScenarioOverrides};

    pub(crate) fn problem(file: &str, o: &DesignOverrides) -> DesignProblem {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("problems")
            .join(file);
        let f = ProblemFile::load(&path).unwrap();
        DesignProblem::from_file(&f, &ScenarioOverrides::default(), o).unwrap()
    }

    /// Every hand of a `n³` log grid over the problem's box.
    fn grid(p: &DesignProblem, n: usize) -> Vec<Impedance> {
        let b = p.bounds.log_box();
        let at =
            |j: usize, i: usize| (b[j].0 + (b[j].1 - b[j].0) * i as f64 / (n - 1) as f64).exp();
        (0..n * n * n)
            .map(|i| Impedance::new(at(0, i / (n * n)), at(1, (i / n) % n), at(2, i % n)))
            .collect()
    }

    #[test]
    fn first_contact_alone_is_the_full_runs_first_contact() {
        let p = problem("upper-stage-1500kg.json", &DesignOverrides::default());
        for hand in grid(&p, 5) {
            for s in corner_set(&p) {
                let s = s.with_hand(hand);
                let alone = first_contact(&s, &p.simulation).unwrap();
                let full = simulate(&s, &p.simulation).unwrap();
                assert_eq!(alone, full.contacts[0], "{s:?}");
            }
        }
    }

    #[test]
    fn energy_bounds_hold_over_whole_runs() {
        let p = problem("upper-stage-1500kg.json", &DesignOverrides::default());
        let mut tight = (0.0f64, 0.0f64);
        for hand in grid(&p, 6) {
            for s in corner_set(&p) {
                let s = s.with_hand(hand);
                let sim = simulate(&s, &p.simulation).unwrap();
                let stroke = sim.stroke.unwrap();
                let peak = sim
                    .contacts
                    .iter()
                    .map(|c| c.peak_force)
                    .fold(0.0, f64::max);
                assert!(stroke <= stroke_bound(&s) * (1.0 + 1e-12), "{s:?}");
                assert!(peak <= peak_force_bound(&s) * (1.0 + 1e-12), "{s:?}");
                tight.0 = tight.0.max(stroke / stroke_bound(&s));
                tight.1 = tight.1.max(peak / peak_force_bound(&s));
            }
        }
        // Not vacuous: some runs come close to each bound.
        assert!(tight.0 > 0.5 && tight.1 > 0.5, "{tight:?}");
    }

    #[test]
    fn verdicts_are_the_full_evaluations_pass() {
        // The default problem (energy bounds settle most candidates), a tight stroke
        // (full runs settle them), a tight force, and a margin on a free-flying CubeSat.
        let tight = |stroke: Option<f64>, force: Option<f64>| DesignOverrides {
            max_stroke: stroke,
            max_peak_force: force,
            ..DesignOverrides::default()
        };
        let cases = [
            ("upper-stage-1500kg.json", DesignOverrides::default()),
            ("upper-stage-1500kg.json", tight(Some(0.02), None)),
            ("upper-stage-1500kg.json", tight(None, Some(600.0))),
            ("cubesat-12kg.json", tight(Some(0.01), Some(50.0))),
            ("cubesat-12kg.json", DesignOverrides::default()),
            ("paper-target.json", DesignOverrides::default()),
        ];
        // Each with its shipped gripper, a slow one that the capture requirement fails
        // for some hands (the verdict from runs cut at (1 + μ)·t_c), and none.
        let grippers = |p: &DesignProblem| {
            let g = p.nominal.grasp.expect("the shipped problem has a gripper");
            [
                (Some(g), true),
                (Some(g.with_closing_time(8.0 * g.closing_time)), false),
                (None, true),
            ]
        };
        for (file, o) in cases {
            let shipped = problem(file, &o);
            // `some_pass`: some hand of the grid passes (not so with the slow gripper,
            // which can fail them all).
            for (grasp, some_pass) in grippers(&shipped) {
                let mut p = shipped;
                p.nominal.grasp = grasp;
                if grasp.is_none() {
                    p.capture = None;
                }
                p.uncertainty.closing_time = None;
                let corners = corner_set(&p);
                let linear = LinearCases(&p);
                let v = Verifier::new(&linear, &corners);
                let (mut pass, mut fail) = (0, 0);
                for hand in grid(&p, 8) {
                    let full = evaluate_seq(&p, hand, &corners).unwrap();
                    let verdict = v.verdict(hand, None).unwrap();
                    let expected = if full.pass() {
                        pass += 1;
                        Verdict::Pass {
                            worst_utilization: full.worst_utilization,
                        }
                    } else {
                        fail += 1;
                        Verdict::Fail
                    };
                    assert_eq!(verdict, expected, "{file} {o:?} {grasp:?}: {hand:?}");
                }
                assert!(
                    (pass > 0 || !some_pass) && fail > 0,
                    "{file} {o:?} {grasp:?}: {pass} pass, {fail} fail"
                );
            }
        }
    }
}

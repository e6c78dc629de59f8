//! `recommend` and `validate` through a contact law of Eq. (2) ([`crate::contact_law`]),
//! with every verification by the Runge–Kutta engine ([`crate::collision`]).
//!
//! **The boundary of each scenario.** Through a non-linear law the restitution of the
//! contact surface depends on the impact speed, `e = e(v)` (and, for some laws, on the
//! masses), so the matching boundary `m_t/e(v)` (docs/physics.md section 4) belongs to each
//! scenario, not to the problem: every scenario of the uncertainty set — the nominal one,
//! the corners of `m_t`, `v0` and the law's stiffness `k`, the Monte Carlo draws and the
//! one-parameter sweeps — gets its own, the fixed point `e = e_law(m_t/(1 + e), v0)` of
//! simulated free collisions ([`crate::collision::matching_boundary`]; a measured
//! `contact.restitution` replaces it). It does not depend on the hand, so [`prepare`]
//! computes it once per scenario and every candidate shares it.
//!
//! **What is held to the margin** `m_v ≤ (1 − γ)·m_t/e(v)` (section 6), in every scenario,
//! comes from the Runge–Kutta run of that scenario:
//! - the simulated `m_v` (Eq. 11 inverted) of its first contact, with that scenario's
//!   `e(v)` (exactly `e_R ≤ −γ·e/(1 − γ + e)`);
//! - as the second, predicted `m_v` ([`CaseResult::predicted`]): for a non-linear law the
//!   impulse-based average of Eq. (14) over the simulated first contact (the half-sine
//!   force of Eqs. 18–27 approximates the *linear* contact, so it has no meaning of its
//!   own for a Hertzian force); for the linear law the paper's half-sine prediction, as
//!   on the exact path (so that both paths hold the same two numbers).
//!
//! **The search** ([`search`]: after the same Clarabel feasibility check and log grid as
//! the linear path, [`super::search::start`], [`search_from_grid`]; the refinement and
//! validation are the linear path's, [`super::search::finish`], with the law's
//! [`LawCases`] plugged in as the case evaluator):
//! 1. *screen* by the nominal half-sine prediction with the law's equivalent stiffness
//!    `k_eq` at the candidate's reduced mass ([`crate::collision::equivalent_stiffness`])
//!    against the nominal `(1 − γ)·m_t/e(v0)`;
//! 2. *rank* every survivor by the exact linear engine over the corners, each corner's law
//!    replaced by the linear contact whose free collision at the candidate's reduced mass
//!    lasts as long and rebounds as much ([`linearized_contact`]), held to the corner's
//!    `e(v)`: a filter at microseconds a run, never reported;
//! 3. *verify* the ranked survivors best first (for `match`: nearest the margin boundary
//!    from below) by the Runge–Kutta engine over the nominal scenario and every corner, in
//!    rounds of [`VERIFY_BUDGET`], until [`super::search`]'s number of finalists pass or
//!    [`VERIFY_ROUNDS`] rounds are spent;
//! 4. *refine* the best few by the linear path's trust-region steps, every probe and step
//!    verified by the Runge–Kutta engine;
//! 5. *validate* the finalists by the Runge–Kutta engine over the corners plus the seeded
//!    draws (default [`super::problem::DEFAULT_NONLINEAR_SAMPLES`]).

use super::constraints::LinearConstraint;
use super::evaluate::{
    CaseEvaluator, CaseResult, Evaluation, case_result, corner_set, evaluate_seq,
};
use super::problem::DesignProblem;
use super::search::{
    SearchOutcome, SearchResult, SearchStats, Start, VALIDATED, finish, hand_of, ranked,
};
use crate::contact_law::ContactLaw;
use crate::error::{Error, Result};
use crate::model::{Contact, Impedance, Scenario, SeparationRule};
use crate::progress::{self, Progress};
use crate::restitution::Boundary;
use crate::simulation::SimulationSettings;
use crate::virtual_mass::predict;
use rayon::prelude::*;
use std::collections::HashMap;

pub use super::evaluate::{Engine, LawCaseInfo};
pub use super::search::NonlinearSearchStats;

/// The engine named in reports for every verification of this path.
pub const ENGINE: Engine = Engine::RungeKutta;
/// Candidates verified by the Runge–Kutta engine per round.
pub const VERIFY_BUDGET: usize = 64;
/// Largest number of verification rounds.
pub const VERIFY_ROUNDS: usize = 4;

/// A scenario of the uncertainty set made ready for the Runge–Kutta engine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawCase {
    /// The scenario (its hand is replaced by each candidate).
    pub scenario: Scenario,
    /// The law with this scenario's stiffness.
    pub law: ContactLaw,
    /// Its boundary: `e(v)` at its impact speed and target mass.
    pub boundary: Boundary,
}

fn no_law() -> Error {
    Error::Numerical {
        what: "non-linear design",
        message: "the design problem has no contact law".into(),
    }
}

/// The problem's law with the stiffness of scenario `s` (for the linear law, its `k_c`
/// and `d_c`).
pub fn case_law(problem: &DesignProblem, s: &Scenario) -> Result<ContactLaw> {
    Ok(match problem.law.ok_or_else(no_law)? {
        ContactLaw::Linear { .. } => ContactLaw::from_contact(&s.contact),
        law => law.with_stiffness(s.contact.stiffness),
    })
}

/// The boundary of one scenario: a measured `e` as given, else the fixed point of
/// simulated free collisions at its impact speed and target mass.
pub fn case_boundary(law: &ContactLaw, s: &Scenario) -> Result<Boundary> {
    match s.contact.restitution {
        Some(_) => Ok(crate::restitution::matching_boundary(
            &s.contact,
            s.target.mass,
        )),
        None => crate::collision::matching_boundary(
            law,
            s.contact.separation,
            s.target.mass,
            s.target.approach_speed,
        ),
    }
}

/// The scenarios with their laws and boundaries, computed in parallel (in order).
pub fn prepare(problem: &DesignProblem, scenarios: &[Scenario]) -> Result<Vec<LawCase>> {
    scenarios
        .par_iter()
        .map(|s| {
            let law = case_law(problem, s)?;
            Ok(LawCase {
                scenario: *s,
                law,
                boundary: case_boundary(&law, s)?,
            })
        })
        .collect()
}

/// Simulates one scenario with the hand `hand` by the Runge–Kutta engine (every
/// contact), with margin `γ` and the scenario's own `e(v)`.
pub fn evaluate_law_case(
    case: &LawCase,
    hand: Impedance,
    margin: f64,
    settings: &SimulationSettings,
) -> Result<CaseResult> {
    let scenario = case.scenario.with_hand(hand);
    let sim = &crate::simulation::simulate_with(
        crate::simulation::EngineKind::RungeKutta,
        &scenario.with_law(case.law),
        settings,
    )?;
    let b = &case.boundary;
    let predicted = if case.law.is_linear() {
        let p = predict(&scenario);
        (p.impulse, p.energy)
    } else {
        let a = sim.first_contact_averages();
        (a.impulse, a.energy)
    };
    let mut result = case_result(&scenario, margin, b, sim, predicted);
    // The law's damping `d` of Eq. 2, and what this scenario was held to.
    result.contact_damping = sim.force_law().map_or(0.0, |l| l.damping);
    result.law = Some(LawCaseInfo {
        engine: ENGINE,
        law: case.law.name(),
        law_stiffness: case.law.spring().0,
        impact_speed: scenario.target.approach_speed,
        restitution: b.restitution,
        virtual_mass_limit: b.virtual_mass_limit,
    });
    Ok(result)
}

/// The Runge–Kutta engine through the problem's contact law ([`evaluate_law_case`]): a
/// case is a [`LawCase`] ([`prepare`]).
#[derive(Clone, Copy, Debug)]
pub struct LawCases<'a>(pub &'a DesignProblem);

impl CaseEvaluator for LawCases<'_> {
    type Case = LawCase;

    fn problem(&self) -> &DesignProblem {
        self.0
    }

    fn prepare(&self, scenarios: &[Scenario]) -> Result<Vec<LawCase>> {
        prepare(self.0, scenarios)
    }

    fn case(&self, case: &LawCase, hand: Impedance) -> Result<CaseResult> {
        let p = self.0;
        evaluate_law_case(case, hand, p.settings.margin, &p.simulation)
    }
}

/// Every case for `hand`, in order, simulated in parallel.
pub fn evaluate_law_cases(
    problem: &DesignProblem,
    hand: Impedance,
    cases: &[LawCase],
) -> Result<Vec<CaseResult>> {
    LawCases(problem).cases(hand, cases)
}

/// The linear stand-in of `law` for a free collision of reduced mass `m̃` (kg) at impact
/// speed `v` (m/s): `(k_eq, contact)` where `k_eq = m̃·(π/T)²` is the undamped linear
/// stiffness lasting as long as the law's collision (`T` its duration) and `contact` the
/// Kelvin–Voigt contact (`penetration` rule) that lasts as long *and* rebounds with the
/// same `e_c`: `ζ = −ln e_c/sqrt(π² + ln² e_c)`, `ω0 = (π/T)/sqrt(1 − ζ²)`,
/// `k_c = m̃·ω0²`, `d_c = 2ζ·m̃·ω0` (inverting docs/physics.md section 4's closed form).
/// `None` when the collision does not end or does not rebound, or the stand-in is outside
/// the linear model's ranges. Used for screening only.
pub fn linearized_contact(
    law: &ContactLaw,
    reduced_mass: f64,
    speed: f64,
) -> Result<Option<(f64, Contact)>> {
    let resolved = law.resolve(speed)?;
    let c = crate::collision::free_collision(
        &resolved,
        SeparationRule::Penetration,
        reduced_mass,
        speed,
    )?;
    let Some(t) = c.duration.filter(|t| *t > 0.0) else {
        return Ok(None);
    };
    let e = c.restitution;
    if !(e > 0.0 && e <= 1.0) {
        return Ok(None);
    }
    let pi = std::f64::consts::PI;
    let wd = pi / t;
    let l = e.ln();
    let zeta = -l / (pi * pi + l * l).sqrt();
    let w0 = wd / (1.0 - zeta * zeta).sqrt();
    let m = reduced_mass;
    let contact = Contact::new(
        m * w0 * w0,
        2.0 * zeta * m * w0,
        SeparationRule::Penetration,
    );
    let k_eq = m * wd * wd;
    Ok((contact.validate().is_ok() && k_eq.is_finite()).then_some((k_eq, contact)))
}

/// The linear stand-ins of one hand mass for each corner: `(k_eq, contact)`.
type StandIns = Vec<Option<(f64, Contact)>>;

/// The whole search of `recommend` through the problem's contact law, reporting its
/// stages to `progress` (the result does not depend on it).
pub fn search(problem: &DesignProblem, progress: Option<&dyn Progress>) -> Result<SearchResult> {
    match super::search::start(problem)? {
        Start::Grid {
            lin,
            feasible,
            stats,
        } => search_from_grid(problem, &lin, &feasible, stats, progress),
        Start::Infeasible(result) => Ok(*result),
    }
}

/// The rest of [`search`] from the grid points that meet the linear constraints.
pub fn search_from_grid(
    problem: &DesignProblem,
    lin: &[LinearConstraint],
    feasible: &[[f64; 3]],
    mut stats: SearchStats,
    progress: Option<&dyn Progress>,
) -> Result<SearchResult> {
    let law = problem.law.ok_or_else(no_law)?;
    let ev = LawCases(problem);
    let margin = problem.settings.margin;
    let objective = problem.settings.objective;
    let corner_scenarios = corner_set(problem);
    let corners = prepare(problem, &corner_scenarios)?;
    stats.corner_cases = corners.len();

    // Linear stand-ins per distinct hand mass of the grid and corner (exact for the
    // linear law), computed once.
    let mut masses: Vec<f64> = feasible.iter().map(|z| z[0]).collect();
    masses.sort_by(f64::total_cmp);
    masses.dedup();
    let stand_ins: HashMap<u64, StandIns> = masses
        .par_iter()
        .map(|&lnm| {
            let mi = lnm.exp();
            let per_corner = corners
                .iter()
                .map(|c| {
                    let s = &c.scenario;
                    if c.law.is_linear() {
                        return Some((s.contact.stiffness, s.contact));
                    }
                    let m = mi * s.target.mass / (mi + s.target.mass);
                    let (k_eq, fitted) =
                        linearized_contact(&c.law, m, s.target.approach_speed).ok()??;
                    let e = c.boundary.restitution;
                    let fitted = if e > 0.0 && e <= 1.0 {
                        fitted.with_restitution(Some(e))
                    } else {
                        fitted
                    };
                    Some((k_eq, fitted))
                })
                .collect();
            (lnm.to_bits(), per_corner)
        })
        .collect();

    // 1. Screen by the nominal half-sine prediction at k_eq.
    let target = corners[0]
        .boundary
        .virtual_mass_target(margin)
        .unwrap_or(f64::INFINITY);
    progress::stage(progress, "screening", feasible.len() as u64);
    let screened: Vec<[f64; 3]> = feasible
        .par_iter()
        .filter(|z| {
            let ok = match stand_ins[&z[0].to_bits()][0] {
                Some((k_eq, _)) => {
                    let mut s = problem.with_hand(hand_of(**z));
                    if !law.is_linear() {
                        s.contact = Contact::new(k_eq, 0.0, s.contact.separation);
                    }
                    predict(&s).impulse.is_ok_and(|m| m <= target)
                }
                // No stand-in: the prediction cannot screen it out.
                None => true,
            };
            progress::advance(progress, 1);
            ok
        })
        .copied()
        .collect();
    stats.screened = screened.len();

    // 2. Rank by the linearized exact engine over the corners (a filter only).
    let proxy_problem = DesignProblem {
        law: None,
        ..*problem
    };
    progress::stage(progress, "ranking", screened.len() as u64);
    let proxies: Vec<(Impedance, Option<Evaluation>)> = screened
        .par_iter()
        .map(|z| {
            let hand = hand_of(*z);
            let set: Option<Vec<Scenario>> = stand_ins[&z[0].to_bits()]
                .iter()
                .zip(&corners)
                .map(|(si, c)| {
                    si.map(|(_, contact)| Scenario {
                        contact,
                        ..c.scenario
                    })
                })
                .collect();
            let proxy = set.and_then(|set| evaluate_seq(&proxy_problem, hand, &set).ok());
            progress::advance(progress, 1);
            (hand, proxy)
        })
        .collect();
    let linearized = proxies.iter().filter(|(_, p)| p.is_some()).count();
    let mut pass = Vec::new();
    let mut fail = Vec::new();
    let mut unranked = Vec::new();
    for (hand, proxy) in proxies {
        match proxy {
            Some(p) if p.pass() => pass.push(p),
            Some(p) => fail.push(p),
            None => unranked.push(hand),
        }
    }
    fail.sort_by(|a, b| {
        a.excess(&problem.constraints)
            .total_cmp(&b.excess(&problem.constraints))
    });
    let queue: Vec<Impedance> = ranked(pass, objective)
        .into_iter()
        .chain(fail)
        .map(|e| e.hand)
        .chain(unranked)
        .collect();

    // 3. Verify by the Runge–Kutta engine, best ranked first, in rounds.
    let rounds_needed = queue.len().div_ceil(VERIFY_BUDGET).min(VERIFY_ROUNDS);
    progress::stage(
        progress,
        "verifying",
        queue.len().min(VERIFY_BUDGET * VERIFY_ROUNDS) as u64,
    );
    let mut verified: Vec<Evaluation> = Vec::new();
    let mut rounds = 0;
    for batch in queue.chunks(VERIFY_BUDGET).take(rounds_needed) {
        let evals = batch
            .par_iter()
            .map(|h| {
                let e = ev.evaluate_seq(*h, &corners);
                progress::advance(progress, 1);
                e
            })
            .collect::<Result<Vec<_>>>()?;
        verified.extend(evals);
        rounds += 1;
        if verified.iter().filter(|e| e.pass()).count() >= VALIDATED {
            break;
        }
    }
    stats.verified = verified.len();
    let (passing, failing): (Vec<_>, Vec<_>) = verified.into_iter().partition(|e| e.pass());
    stats.passing = passing.len();
    let mut nonlinear = NonlinearSearchStats {
        engine: ENGINE,
        law: law.name(),
        linearized,
        verify_budget: VERIFY_BUDGET,
        verify_rounds: rounds,
        boundary_cases: corners.len(),
    };
    let mut finalists = ranked(passing, objective);
    finalists.truncate(VALIDATED);
    if finalists.is_empty() {
        let closest = failing.into_iter().min_by(|a, b| {
            a.excess(&problem.constraints)
                .total_cmp(&b.excess(&problem.constraints))
        });
        stats.nonlinear = Some(nonlinear);
        return Ok(SearchResult {
            outcome: SearchOutcome::NoDesign { closest },
            stats,
            validation_cases: corners.len(),
        });
    }

    // 4. Refine the best few, every probe and step by the Runge–Kutta engine; 5. validate
    // over the corners plus the seeded draws, each with its own e(v).
    let mut result = finish(&ev, lin, corners, finalists, stats, progress)?;
    nonlinear.boundary_cases = result.validation_cases;
    result.stats.nonlinear = Some(nonlinear);
    Ok(result)
}

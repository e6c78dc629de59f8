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
//! the linear path, [`super::search::start`], [`search_from_grid`]; the verification,
//! ranking, refinement and validation are the linear path's, [`super::search::verify`],
//! with the law's [`LawCases`] plugged in as the case evaluator):
//! 1. *screen* by the nominal half-sine prediction with the law's equivalent stiffness
//!    `k_eq` at the candidate's reduced mass (that of its linear stand-in,
//!    [`linearized_contact`]) against the nominal `(1 − γ)·m_t/e(v0)`;
//! 2. *verify* every screened candidate by the Runge–Kutta engine over the nominal
//!    scenario and every corner, with the verdict of their whole runs reached by as
//!    little of them as settles it ([`super::evaluate::Verifier`]): every first contact
//!    alone (the one whose `(1 − γ)·m_t/e(v)` is smallest first), the candidate failing
//!    at the first that breaks the margin; then, with a grasp, the runs cut at
//!    `(1 + μ)·t_c`; whole runs only where those do not settle it (no energy bound of the
//!    linear contact applies through a law);
//! 3. *rank* the passing candidates by the objective, from their full evaluations where
//!    the ranking reads whole-run quantities;
//! 4. *refine* the best few by the linear path's trust-region steps, every probe and step
//!    verified by the Runge–Kutta engine;
//! 5. *validate* the finalists by the Runge–Kutta engine over the corners plus the seeded
//!    draws (default [`super::problem::DEFAULT_SAMPLES`], as on the linear path).
//!
//! **With a controller** (docs/physics.md section 11, "Through a non-linear law") the same
//! search and validation run the realized hand through the law in place of the ideal one
//! ([`LawCases`] with a controller): every case against its own `e(v)`, its prediction still the
//! ideal hand's averages through the law, its loop required stable.

use super::constraints::LinearConstraint;
use super::evaluate::{CaseEvaluator, CaseResult, case_result, corner_set};
use super::problem::DesignProblem;
use super::search::{SearchResult, SearchStats, Start, hand_of, verify};
use crate::contact_law::ContactLaw;
use crate::error::{Error, Result};
use crate::model::{Contact, Impedance, Scenario, SeparationRule};
use crate::progress::{self, Progress};
use crate::restitution::Boundary;
use crate::simulation::{ContactRecord, Simulation, SimulationSettings};
use crate::virtual_mass::{Vmi, predict};
use rayon::prelude::*;
use std::collections::HashMap;

pub use super::evaluate::{Engine, LawCaseInfo};
pub use super::search::NonlinearSearchStats;

/// The engine named in reports for every verification of this path.
pub const ENGINE: Engine = Engine::RungeKutta;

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
    let sim = &crate::simulation::simulate_with(ENGINE, &law_scenario(case, hand), settings)?;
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

/// The Runge–Kutta engine through the problem's contact law ([`evaluate_law_case`]), or,
/// when the problem has a controller, the realized hand through it
/// ([`evaluate_realized_law_case`], docs/physics.md section 11): a case is a [`LawCase`]
/// ([`prepare`]).
#[derive(Clone, Copy, Debug)]
pub struct LawCases<'a>(pub &'a DesignProblem);

impl LawCases<'_> {
    /// Whether the hand is the realized one (the problem has a controller).
    fn realized(&self) -> bool {
        self.0.nominal.controller.is_some()
    }

    /// The engine every run of a case goes through.
    fn engine(&self) -> Engine {
        if self.realized() {
            Engine::Sampled
        } else {
            ENGINE
        }
    }
}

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
        if self.realized() {
            evaluate_realized_law_case(case, hand, p.settings.margin, &p.simulation)
        } else {
            evaluate_law_case(case, hand, p.settings.margin, &p.simulation)
        }
    }

    fn scenario<'c>(&self, case: &'c LawCase) -> &'c Scenario {
        &case.scenario
    }

    fn boundary(&self, case: &LawCase) -> Boundary {
        case.boundary
    }

    fn first_contact(
        &self,
        case: &LawCase,
        hand: Impedance,
    ) -> Result<(ContactRecord, Option<Vmi>)> {
        let s = law_scenario(case, hand);
        let settings = &self.0.simulation;
        if self.realized() {
            let first = crate::simulation::first_contact_with(Engine::Sampled, &s, settings)?;
            // The prediction held to the margin, as the case's.
            let (impulse, _) = ideal_prediction(case, hand, settings)?;
            return Ok((first, Some(impulse)));
        }
        let (first, averages) = crate::simulation::law_first_contact(&s, settings)?;
        // As [`evaluate_law_case`]: the linear law's prediction is the half-sine one.
        Ok((first, (!case.law.is_linear()).then_some(averages.impulse)))
    }

    fn run(
        &self,
        case: &LawCase,
        hand: Impedance,
        settings: &SimulationSettings,
    ) -> Result<Simulation> {
        let s = law_scenario(case, hand);
        if self.realized() {
            Ok(crate::simulation::realize(&s, settings)?.0)
        } else {
            crate::simulation::simulate_with(ENGINE, &s, settings)
        }
    }

    fn run_horizon(&self, case: &LawCase, hand: Impedance) -> Result<f64> {
        let s = law_scenario(case, hand);
        crate::simulation::run_horizon_with(self.engine(), &s, &self.0.simulation)
    }

    /// The energy bounds are the linear contact's: through a law the limits are settled by
    /// runs.
    fn energy_bounds(&self) -> bool {
        false
    }

    /// Always for the ideal hand; the realized hand's loop (and held loop) by its radii.
    fn loop_stable(&self, case: &LawCase, hand: Impedance) -> Result<bool> {
        if !self.realized() {
            return Ok(true);
        }
        let s = law_scenario(case, hand);
        let held = super::realized::held_radius(&s)
            .is_none_or(|r| r <= crate::engine::sampled::STABLE_RADIUS);
        Ok(held && crate::simulation::realization(&s, &self.0.simulation)?.stable)
    }
}

/// Simulates one scenario with a controller and the hand `hand` through its law: the
/// realized run through the law (docs/physics.md section 11, "Through a non-linear law",
/// its design), held against the scenario's own `e(v)` with margin `γ`; the prediction is
/// the ideal hand's, as [`evaluate_law_case`]'s (the half-sine one for the linear law, the
/// averages over its first contact through the law otherwise); the loop's radius that of
/// [`crate::simulation::realize`] (its contact map the law's linear stand-in's).
pub fn evaluate_realized_law_case(
    case: &LawCase,
    hand: Impedance,
    margin: f64,
    settings: &SimulationSettings,
) -> Result<CaseResult> {
    let scenario = case.scenario.with_hand(hand);
    let through = law_scenario(case, hand);
    let (sim, realization) = crate::simulation::realize(&through, settings)?;
    let predicted = ideal_prediction(case, hand, settings)?;
    let b = &case.boundary;
    let mut result = case_result(&scenario, margin, b, &sim, predicted);
    let v0 = scenario.target.approach_speed;
    result.contact_damping = case.law.resolve(v0).map_or(0.0, |l| l.damping);
    result.law = Some(LawCaseInfo {
        engine: Engine::Sampled,
        law: case.law.name(),
        law_stiffness: case.law.spring().0,
        impact_speed: v0,
        restitution: b.restitution,
        virtual_mass_limit: b.virtual_mass_limit,
    });
    result.spectral_radius = Some(realization.spectral_radius);
    // A grasp with a controller is refused through a non-linear law; the linear law (a
    // library's through_runge_kutta) holds its held loop as the realized hand's does.
    result.held_spectral_radius = super::realized::held_radius(&through);
    result.control_phase = scenario.controller.map(|c| c.phase);
    Ok(result)
}

/// The ideal hand's prediction `(impulse, energy)` of `case` with `hand`, as
/// [`evaluate_law_case`] holds it: the half-sine one for the linear law, else the
/// averages of Eqs. 14 and 17 over its first contact through the law.
fn ideal_prediction(
    case: &LawCase,
    hand: Impedance,
    settings: &SimulationSettings,
) -> Result<(Vmi, Vmi)> {
    let ideal = law_scenario(case, hand).with_controller(None);
    Ok(if case.law.is_linear() {
        let p = predict(&case.scenario.with_hand(hand).with_controller(None));
        (p.impulse, p.energy)
    } else {
        let (_, a) = crate::simulation::law_first_contact(&ideal, settings)?;
        (a.impulse, a.energy)
    })
}

/// The scenario of `case` with `hand`, through its law: what the Runge–Kutta engine runs.
fn law_scenario(case: &LawCase, hand: Impedance) -> Scenario {
    case.scenario.with_hand(hand).with_law(case.law)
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

/// The whole search of `recommend` through the problem's contact law, reporting its
/// stages (`screening`, `verifying`, `refining`, `validating`) to `progress` (the result
/// does not depend on it).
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
    let margin = problem.settings.margin;
    let corners = prepare(problem, &corner_set(problem))?;
    let nominal = &corners[0];

    // The law's equivalent stiffness at the nominal scenario, per distinct hand mass of the
    // grid (exact for the linear law), computed once.
    let mut masses: Vec<f64> = feasible.iter().map(|z| z[0]).collect();
    masses.sort_by(f64::total_cmp);
    masses.dedup();
    let stiffness: HashMap<u64, Option<f64>> = masses
        .par_iter()
        .map(|&lnm| {
            let s = &nominal.scenario;
            let k_eq = if nominal.law.is_linear() {
                Some(s.contact.stiffness)
            } else {
                let (mi, mt) = (lnm.exp(), s.target.mass);
                linearized_contact(&nominal.law, mi * mt / (mi + mt), s.target.approach_speed)
                    .ok()
                    .flatten()
                    .map(|(k_eq, _)| k_eq)
            };
            (lnm.to_bits(), k_eq)
        })
        .collect();

    // 1. Screen by the nominal half-sine prediction at k_eq.
    let target = nominal
        .boundary
        .virtual_mass_target(margin)
        .unwrap_or(f64::INFINITY);
    progress::stage(progress, "screening", feasible.len() as u64);
    let screened: Vec<([f64; 3], Option<Vmi>)> = feasible
        .par_iter()
        .filter(|z| {
            let ok = match stiffness[&z[0].to_bits()] {
                Some(k_eq) => {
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
        .map(|z| (*z, None))
        .collect();
    stats.screened = screened.len();

    // 2. Verify every one over the nominal scenario and every corner by the Runge–Kutta
    // engine (first contacts, then runs cut at the closing, whole runs only where those
    // do not settle it); 3. rank, refine and validate, every run by the Runge–Kutta
    // engine, each scenario with its own e(v).
    // (With a controller every run is the realized hand's through the law.)
    let ev = LawCases(problem);
    let mut result = verify(&ev, lin, &screened, corners, stats, progress)?;
    result.stats.nonlinear = Some(NonlinearSearchStats {
        engine: ev.engine(),
        law: law.name(),
        boundary_cases: result.validation_cases,
    });
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::DesignOverrides;
    use crate::design::evaluate::tests::problem;
    use crate::design::evaluate::{Verdict, Verifier};

    /// Every hand of a `n³` log grid over the problem's box.
    fn grid(p: &DesignProblem, n: usize) -> Vec<Impedance> {
        let b = p.bounds.log_box();
        let at = |j: usize, i: usize| b[j].0 + (b[j].1 - b[j].0) * i as f64 / (n - 1) as f64;
        (0..n * n * n)
            .map(|i| hand_of([at(0, i / (n * n)), at(1, (i / n) % n), at(2, i % n)]))
            .collect()
    }

    /// On an `n³` grid of `p`'s box, the verifier's verdict of every hand through the law
    /// is its full evaluation's, and some hands pass while others fail (`what`: the case,
    /// for the messages).
    fn verdicts_are_the_full_evaluations(p: &DesignProblem, n: usize, what: &str) {
        let ev = LawCases(p);
        let corners = prepare(p, &corner_set(p)).unwrap();
        let v = Verifier::new(&ev, &corners);
        let outcomes: Vec<(Verdict, Verdict)> = grid(p, n)
            .into_par_iter()
            .map(|hand| {
                let full = ev.evaluate_seq(hand, &corners).unwrap();
                let expected = if full.pass() {
                    Verdict::Pass {
                        worst_utilization: full.worst_utilization,
                    }
                } else {
                    Verdict::Fail
                };
                (v.verdict(hand, None).unwrap(), expected)
            })
            .collect();
        for (i, (got, expected)) in outcomes.iter().enumerate() {
            assert_eq!(got, expected, "{what}: hand {i}");
        }
        let pass = outcomes.iter().filter(|(_, e)| *e != Verdict::Fail).count();
        assert!(
            pass > 0 && pass < outcomes.len(),
            "{what}: {pass} of {} pass",
            outcomes.len()
        );
    }

    #[test]
    fn realized_law_verdicts_are_the_full_evaluations_pass() {
        // The shipped problem without its gripper, with controllers at which some hands
        // of the grid fail with the realized hand while others pass: the verifier's
        // shortcuts (first contacts, the loop's stability) reach the full evaluation's
        // verdict.
        let mut p = problem("hertz-geometry.json", &DesignOverrides::default());
        p.nominal.grasp = None;
        p.capture = None;
        for c in [
            crate::Controller::new(100.0),
            crate::Controller::new(150.0).phase(0.5),
        ] {
            p.nominal.controller = Some(c);
            verdicts_are_the_full_evaluations(&p, 3, &format!("{c:?}"));
        }
    }

    /// The verdicts through the ideal hand's law runs are those of the full evaluation.
    #[test]
    fn law_verdicts_are_the_full_evaluations_pass() {
        // The shipped gripper (runs cut at the closing settle the capture and the stroke),
        // a slow one that fails some hands, and none (whole runs settle the stroke).
        let shipped = problem("hertz-geometry.json", &DesignOverrides::default());
        let g = shipped
            .nominal
            .grasp
            .expect("the shipped problem has a gripper");
        for (grasp, n) in [
            (Some(g), 4),
            (Some(g.with_closing_time(5.0 * g.closing_time)), 3),
            (None, 3),
        ] {
            let mut p = shipped;
            p.nominal.grasp = grasp;
            if grasp.is_none() {
                p.capture = None;
            }
            verdicts_are_the_full_evaluations(&p, n, &format!("{grasp:?}"));
        }
    }
}

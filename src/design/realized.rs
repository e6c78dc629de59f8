//! Design with the realized hand (docs/physics.md section 11): the candidates of a
//! problem with a controller are verified by the realized run of every scenario
//! ([`RealizedCases`], plugged into the same search and validation as the ideal hand's
//! [`super::evaluate::LinearCases`]); the ideal model and the VMI prediction only screen.
//! What a design's realization is reported as ([`DesignRealization`]); the bisection on the
//! rate that finds its minimum control rate is [`super::rate`].

use super::evaluate::{CaseEvaluator, CaseResult, case_result};
use super::problem::DesignProblem;
use crate::error::Result;
use crate::model::{Impedance, Scenario};
use crate::restitution::{Boundary, matching_boundary};
use crate::simulation::{ContactRecord, EngineKind, Simulation, SimulationSettings};
use crate::virtual_mass::{Vmi, predict};
use serde::Serialize;

/// The realized hand's cases: a case is the scenario itself, with its controller.
#[derive(Clone, Copy, Debug)]
pub struct RealizedCases<'a>(pub &'a DesignProblem);

/// The result of one scenario with a controller and margin `γ`: the realized run's, the
/// half-sine prediction of the ideal hand (which screens), and the loop's spectral
/// radius.
pub fn realized_case(
    scenario: &Scenario,
    margin: f64,
    settings: &SimulationSettings,
) -> Result<CaseResult> {
    // With a grasp the run's capture sequence is the realized one (docs/physics.md
    // section 11, "The realized capture sequence"): the requirement of section 10 is held
    // on it as on the ideal hand's, and its held loop must be stable too.
    let (sim, realization) = crate::simulation::realize(scenario, settings)?;
    let b = matching_boundary(&scenario.contact, scenario.target.mass);
    let p = predict(&scenario.with_controller(None));
    let mut r = case_result(scenario, margin, &b, &sim, (p.impulse, p.energy));
    r.spectral_radius = Some(realization.spectral_radius);
    r.held_spectral_radius = held_radius(scenario);
    r.control_phase = scenario.controller.map(|c| c.phase);
    Ok(r)
}

/// The spectral radius of the held loop of a scenario with a controller and a grasp
/// ([`crate::capture::held_radius`]); `None` without either.
pub(super) fn held_radius(scenario: &Scenario) -> Option<f64> {
    let c = scenario.controller.filter(|_| scenario.grasp.is_some())?;
    Some(crate::capture::held_radius(
        &scenario.hand,
        &c,
        scenario.target.mass,
    ))
}

impl CaseEvaluator for RealizedCases<'_> {
    type Case = Scenario;

    fn problem(&self) -> &DesignProblem {
        self.0
    }

    fn prepare(&self, scenarios: &[Scenario]) -> Result<Vec<Scenario>> {
        Ok(scenarios.to_vec())
    }

    fn case(&self, case: &Scenario, hand: Impedance) -> Result<CaseResult> {
        let p = self.0;
        realized_case(&case.with_hand(hand), p.settings.margin, &p.simulation)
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
    ) -> Result<(ContactRecord, Option<Vmi>)> {
        let record = crate::simulation::first_contact_with(
            EngineKind::Sampled,
            &case.with_hand(hand),
            &self.0.simulation,
        )?;
        Ok((record, None))
    }

    fn run(
        &self,
        case: &Scenario,
        hand: Impedance,
        settings: &SimulationSettings,
    ) -> Result<Simulation> {
        Ok(crate::simulation::realize(&case.with_hand(hand), settings)?.0)
    }

    fn run_horizon(&self, case: &Scenario, hand: Impedance) -> Result<f64> {
        crate::simulation::run_horizon_with(
            EngineKind::Sampled,
            &case.with_hand(hand),
            &self.0.simulation,
        )
    }

    /// The energy bounds are the ideal hand's: the realized hand's stroke and peak force
    /// are settled by its runs.
    fn energy_bounds(&self) -> bool {
        false
    }

    fn loop_stable(&self, case: &Scenario, hand: Impedance) -> Result<bool> {
        let s = case.with_hand(hand);
        let held = held_radius(&s).is_none_or(|r| r <= crate::engine::sampled::STABLE_RADIUS);
        Ok(held && crate::simulation::realization(&s, &self.0.simulation)?.stable)
    }
}

/// The minimum control rate of a design: what [`super::rate::minimum_control_rate`]
/// found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MinimumRate {
    /// The lowest rate found at which the design passes, Hz (`null`: it does not pass at
    /// the problem's own rate).
    pub rate: Option<f64>,
    /// The highest rate found at which it fails, Hz (`null`: it passes down to
    /// [`super::rate::MIN_SEARCHED_RATE`]).
    pub failing_rate: Option<f64>,
    /// The bisection's relative tolerance.
    pub tolerance: f64,
    /// Validations run.
    pub validations: usize,
}

/// How a design's realization compares with its ideal impedance (docs/physics.md
/// section 11), for the `recommend` and `validate` reports of a problem with a
/// controller.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DesignRealization {
    /// The problem's control rate, Hz.
    pub rate: f64,
    /// Delay, periods.
    pub delay: u32,
    /// Servo bandwidth, rad/s (`null`: the ideal servo).
    pub servo_bandwidth: Option<f64>,
    /// The arm's mass, kg (`null`: the ideal servo).
    pub arm_mass: Option<f64>,
    /// Clock phase of the nominal scenario, periods.
    pub phase: f64,
    /// The minimum control rate at which the design meets every requirement.
    pub minimum_control_rate: MinimumRate,
    /// The nominal scenario's simulated virtual mass with the ideal impedance, kg.
    pub ideal_virtual_mass: Option<f64>,
    /// The same with the realized hand, kg.
    pub realized_virtual_mass: Option<f64>,
    /// The realization gap, realized minus ideal, kg.
    pub virtual_mass_gap: Option<f64>,
    /// The nominal scenario's first-contact `e_R` with the ideal impedance.
    pub ideal_e_r: Option<f64>,
    /// Whether the ideal impedance keeps the margin in the nominal scenario's first
    /// contact (`e_R` at most the margin's limit). When it does not, the realized hand
    /// keeps it only through the controller's sampling, delay and servo, and a faster
    /// controller, nearer the ideal impedance, may fail: the minimum control rate is then
    /// not a rate above which the design is safe.
    pub ideal_keeps_margin: bool,
    /// Whether the realized hand keeps it there (as `ideal_keeps_margin`).
    pub realized_keeps_margin: bool,
    /// The same with the realized hand.
    pub realized_e_r: Option<f64>,
    /// The nominal scenario's spectral radius of the sampled loop.
    pub spectral_radius: f64,
    /// Through a non-linear law: the stiffness `k_eq` (N/m) of the linear stand-in whose
    /// contact map gives the radius in contact, an indicator of the non-linear loop's
    /// stability, not a proof (docs/physics.md section 11); absent for the linear contact.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_stand_in_stiffness: Option<f64>,
}

impl DesignRealization {
    /// Two lines for the text reports.
    pub fn to_text(&self) -> String {
        let sg = |x: f64| crate::report::fmt_sig(x, 6);
        let opt = |x: Option<f64>| x.map_or("-".to_string(), sg);
        let m = &self.minimum_control_rate;
        let min = match (m.rate, m.failing_rate) {
            (Some(r), Some(f)) => format!("{} Hz (fails at {} Hz)", sg(r), sg(f)),
            (Some(r), None) => format!("at most {} Hz (passes down to it)", sg(r)),
            (None, _) => format!(
                "none: the design fails at the problem's {} Hz",
                sg(self.rate)
            ),
        };
        let mut caution = if self.ideal_keeps_margin || !self.realized_keeps_margin {
            String::new()
        } else {
            "warning    the ideal impedance does not keep the margin in the nominal scenario: \
             the realized hand keeps it through the controller's sampling, delay and servo, \
             so a faster controller, nearer the ideal impedance, may fail; validate at the \
             rate the flight computer runs (--control-rate)\n"
                .to_string()
        };
        if let Some(k) = self.contact_stand_in_stiffness {
            caution.push_str(&format!(
                "warning    through the contact law, each case's loop is taken as stable by \
                 the spectral radius in contact of its linear stand-in (k_c = {} N/m in the \
                 nominal scenario, no damping): an indicator, not a proof; the realized runs \
                 themselves are integrated through the law\n",
                sg(k)
            ));
        }
        format!(
            "control    {} Hz, delay {}: minimum control rate {min}\nrealized   nominal m_v = {} kg ideal, {} kg realized (gap {} kg); e_R {} ideal, {} realized; spectral radius {}\n{caution}",
            sg(self.rate),
            crate::report::count(self.delay as usize, "period", "periods"),
            opt(self.ideal_virtual_mass),
            opt(self.realized_virtual_mass),
            opt(self.virtual_mass_gap),
            opt(self.ideal_e_r),
            opt(self.realized_e_r),
            sg(self.spectral_radius)
        )
    }
}

//! Design with the realized hand (docs/physics.md section 11): the candidates of a
//! problem with a controller are verified by the realized run of every scenario
//! ([`RealizedCases`], plugged into the same search and validation as the ideal hand's
//! [`super::evaluate::LinearCases`]); the ideal model and the VMI prediction only screen.
//! [`minimum_control_rate`] finds, by bisection on the rate with the full simulation, the
//! lowest control rate at which a design still meets every requirement.

use super::evaluate::{CaseEvaluator, CaseResult, case_result};
use super::problem::DesignProblem;
use super::validate::{ValidationSettings, validate_design};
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
    let (sim, realization) = crate::simulation::realize(scenario, settings)?;
    let b = matching_boundary(&scenario.contact, scenario.target.mass);
    let p = predict(&scenario.with_controller(None));
    let mut r = case_result(scenario, margin, &b, &sim, (p.impulse, p.energy));
    r.spectral_radius = Some(realization.spectral_radius);
    Ok(r)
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
        crate::simulation::realization(&case.with_hand(hand), &self.0.simulation).map(|r| r.stable)
    }
}

/// Lowest control rate searched, Hz.
pub const MIN_SEARCHED_RATE: f64 = 1.0;
/// Relative width at which the bisection on the rate stops.
pub const RATE_TOLERANCE: f64 = 1e-3;

/// The minimum control rate of a design: what [`minimum_control_rate`] found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MinimumRate {
    /// The lowest rate found at which the design passes, Hz (`null`: it does not pass at
    /// the problem's own rate).
    pub rate: Option<f64>,
    /// The highest rate found at which it fails, Hz (`null`: it passes down to
    /// [`MIN_SEARCHED_RATE`]).
    pub failing_rate: Option<f64>,
    /// The bisection's relative tolerance.
    pub tolerance: f64,
    /// Validations run.
    pub validations: usize,
}

/// The lowest control rate at which `hand` still meets every requirement of `problem`
/// (validated over the same scenarios as `validate`, `settings`), by bisection on the
/// logarithm of the rate between [`MIN_SEARCHED_RATE`] and the problem's own rate, to a
/// relative width of [`RATE_TOLERANCE`]; the clock phase and delay stay the problem's.
/// It assumes that a design passing at one rate passes at every higher one up to the
/// problem's; the two rates it returns bracket the boundary it found either way, and
/// each is a full validation's verdict.
pub fn minimum_control_rate(
    problem: &DesignProblem,
    hand: Impedance,
    settings: &ValidationSettings,
) -> Result<MinimumRate> {
    let Some(controller) = problem.nominal.controller else {
        return Err(crate::Error::Missing {
            field: "controller".into(),
            hint: "the minimum control rate needs a problem with a controller".into(),
        });
    };
    let at = |rate: f64| -> Result<bool> {
        let p = problem.with_control_rate(rate);
        Ok(validate_design(&p, hand, settings)?.pass)
    };
    let mut validations = 1;
    let top = controller.rate;
    let out = |rate, failing_rate, validations| MinimumRate {
        rate,
        failing_rate,
        tolerance: RATE_TOLERANCE,
        validations,
    };
    if !at(top)? {
        return Ok(out(None, Some(top), validations));
    }
    let bottom = MIN_SEARCHED_RATE.min(top);
    validations += 1;
    if at(bottom)? {
        return Ok(out(Some(bottom), None, validations));
    }
    let (mut lo, mut hi) = (bottom, top);
    while hi / lo > 1.0 + RATE_TOLERANCE {
        let mid = (lo * hi).sqrt();
        validations += 1;
        if at(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(out(Some(hi), Some(lo), validations))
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
    /// The same with the realized hand.
    pub realized_e_r: Option<f64>,
    /// The nominal scenario's spectral radius of the sampled loop.
    pub spectral_radius: f64,
}

/// The [`DesignRealization`] of `hand` for a problem with a controller (`None` without
/// one): the nominal scenario ideal and realized, and [`minimum_control_rate`] over the
/// scenarios of `settings`.
pub fn design_realization(
    problem: &DesignProblem,
    hand: Impedance,
    settings: &ValidationSettings,
) -> Result<Option<DesignRealization>> {
    let Some(c) = problem.nominal.controller else {
        return Ok(None);
    };
    let s = problem.with_hand(hand);
    let sim = &problem.simulation;
    let ideal = crate::simulation::simulate(&s.with_controller(None), sim)?;
    let (realized, realization) = crate::simulation::realize(&s, sim)?;
    let e = matching_boundary(&s.contact, s.target.mass).restitution;
    let ideal_vm = ideal.first_contact_virtual_mass(e).ok();
    let realized_vm = realized.first_contact_virtual_mass(e).ok();
    Ok(Some(DesignRealization {
        rate: c.rate,
        delay: c.delay,
        servo_bandwidth: c.servo.map(|s| s.bandwidth),
        arm_mass: c.servo.map(|s| s.arm_mass),
        phase: c.phase,
        minimum_control_rate: minimum_control_rate(problem, hand, settings)?,
        ideal_virtual_mass: ideal_vm,
        realized_virtual_mass: realized_vm,
        virtual_mass_gap: realized_vm.zip(ideal_vm).map(|(r, i)| r - i),
        ideal_e_r: ideal.first_contact().e_r,
        realized_e_r: realized.first_contact().e_r,
        spectral_radius: realization.spectral_radius,
    }))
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
        format!(
            "control    {} Hz, delay {}: minimum control rate {min}\nrealized   nominal m_v = {} kg ideal, {} kg realized (gap {} kg); e_R {} ideal, {} realized; spectral radius {}\n",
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

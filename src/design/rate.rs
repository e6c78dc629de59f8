//! The minimum control rate of a design (docs/physics.md section 11): bisection on the
//! rate, each step a full validation with the realized hand ([`super::validate`] through
//! [`super::realized::RealizedCases`], or through a contact law
//! [`super::law::LawCases`] with its controller), and the realization attached to the `validate` and
//! `recommend` reports.

use super::problem::DesignProblem;
use super::realized::{DesignRealization, MinimumRate};
use super::report::RecommendReport;
use super::validate::{ValidationReport, ValidationSettings, validate_design};
use crate::error::Result;
use crate::model::Impedance;
use crate::restitution::matching_boundary;

/// Lowest control rate searched, Hz.
pub const MIN_SEARCHED_RATE: f64 = 1.0;
/// Relative width at which the bisection on the rate stops.
pub const RATE_TOLERANCE: f64 = 1e-3;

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
    // A run that diverges or outgrows the engine's budget at a rate is the design failing
    // there (`validate` at that rate refuses it); bad input is still an error.
    let at = |rate: f64| -> Result<bool> {
        let p = problem.with_control_rate(rate);
        match validate_design(&p, hand, settings) {
            Ok(r) => Ok(r.pass),
            Err(crate::Error::Numerical { .. }) => Ok(false),
            Err(e) => Err(e),
        }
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
    // Through a law, the nominal scenario through it against its own e(v0)
    // (docs/physics.md section 11, "Through a non-linear law").
    let (s, boundary) = match problem.law {
        Some(_) => {
            let law = super::law::case_law(problem, &s)?;
            (s.with_law(law), super::law::case_boundary(&law, &s)?)
        }
        None => (s, matching_boundary(&s.contact, s.target.mass)),
    };
    let ideal = crate::simulation::simulate(&s.with_controller(None), sim)?;
    let (realized, realization) = crate::simulation::realize(&s, sim)?;
    let e = boundary.restitution;
    let limit = boundary.e_r_limit(problem.settings.margin);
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
        ideal_keeps_margin: ideal.first_contact().e_r.is_some_and(|v| v <= limit),
        realized_keeps_margin: realized.first_contact().e_r.is_some_and(|v| v <= limit),
        realized_e_r: realized.first_contact().e_r,
        spectral_radius: realization.spectral_radius,
        contact_stand_in_stiffness: realization.contact_stand_in_stiffness,
    }))
}

impl ValidationReport {
    /// The same report with, for a problem with a controller, the design's realization
    /// and its minimum control rate over the scenarios of `settings`
    /// ([`design_realization`]); unchanged without one.
    pub fn with_realization(
        mut self,
        problem: &DesignProblem,
        settings: &ValidationSettings,
    ) -> Result<Self> {
        self.realization = design_realization(problem, self.design, settings)?;
        Ok(self)
    }
}

impl RecommendReport {
    /// The same report with, for a problem with a controller, the realization of the
    /// recommended (or closest) design and its minimum control rate over the scenarios
    /// `validate` checks by default (the problem's samples and seed,
    /// [`super::validate::DEFAULT_SWEEP_POINTS`]); unchanged without one.
    pub fn with_realization(mut self, problem: &DesignProblem) -> Result<Self> {
        let design = self.recommended.as_ref().or(self.closest.as_ref());
        if let Some(d) = design {
            let settings = ValidationSettings {
                samples: problem.settings.samples,
                seed: problem.settings.seed,
                sweep_points: super::validate::DEFAULT_SWEEP_POINTS,
            };
            let hand = Impedance::new(d.hand_mass, d.hand_damping, d.hand_stiffness);
            self.realization = design_realization(problem, hand, &settings)?;
        }
        Ok(self)
    }
}

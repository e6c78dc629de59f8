//! The design problem of `recommend`: the uncertain target and contact, the bounds on the
//! hand, the constraints, the margin and the objective.

use crate::contact_law::ContactLaw;
use crate::error::{Error, Result, check_range};
use crate::geometry::TargetGeometry;
use crate::model::{Impedance, MAX_COEFFICIENT, MAX_MASS, MIN_MASS, Scenario};
use crate::problem::{
    ProblemFile, Range, ScenarioOverrides, nominal_value as nominal, positive_range,
};
use crate::simulation::SimulationSettings;
use serde::Serialize;

pub use super::objective::Objective;

/// Default margin `γ`.
pub const DEFAULT_MARGIN: f64 = 0.2;
/// Default grid points per axis.
pub const DEFAULT_GRID: usize = 32;
/// Largest grid accepted per axis (`100³` candidates).
pub const MAX_GRID: usize = 100;
/// Default number of Monte Carlo samples.
pub const DEFAULT_SAMPLES: usize = 1000;
/// Largest number of Monte Carlo samples accepted.
pub const MAX_SAMPLES: usize = 100_000;
/// Default seed.
pub const DEFAULT_SEED: u64 = 1;

/// The target and contact with their uncertainty ranges (`None`: known exactly).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Uncertainty {
    /// Range of `m_t`, kg: the mass along the contact normal (for a target with a
    /// geometry, the effective masses of the ends of the body's mass range).
    pub target_mass: Option<Range>,
    /// Range of `v0`, m/s.
    pub approach_speed: Option<Range>,
    /// Range of `k_c`, N/m (with a non-linear law: of the law's stiffness `k`, N/mⁿ).
    pub contact_stiffness: Option<Range>,
    /// Range of `d_c`, N·s/m.
    pub contact_damping: Option<Range>,
    /// Range of the gripper's closing time `t_g`, s (with a grasp).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closing_time: Option<Range>,
    /// Range of the control clock's phase, periods (with a controller; docs/physics.md
    /// section 11).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub control_phase: Option<Range>,
}

/// The capture requirement of a problem with a grasp (docs/physics.md section 10): every
/// scenario must keep `W ≥ (1 + μ)·(t_l + t_g)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CaptureRequirement {
    /// Time margin `μ`.
    pub time_margin: f64,
}

/// Design constraints; `None` is unconstrained.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Default)]
pub struct Constraints {
    /// Largest stroke `max |x_h − x_hd|` over the whole run, m.
    pub max_stroke: Option<f64>,
    /// Largest peak contact force over every contact, N.
    pub max_peak_force: Option<f64>,
    /// Largest natural frequency `sqrt(k_i/m_i)`, rad/s.
    pub max_natural_frequency: Option<f64>,
    /// Allowed damping ratio `d_i/(2·sqrt(k_i·m_i))`.
    pub damping_ratio_range: Option<Range>,
}

/// Bounds of the design box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HandBounds {
    /// `m_i`, kg.
    pub mass: Range,
    /// `d_i`, N·s/m.
    pub damping: Range,
    /// `k_i`, N/m.
    pub stiffness: Range,
}

impl HandBounds {
    /// Defaults scaled to the target mass `m_t` (kg), wide enough for targets from 1 kg to
    /// 10 t: `m_i ∈ [m_t/100, 10·m_t]` kg, `d_i ∈ [m_t/100, 100·m_t]` N·s/m,
    /// `k_i ∈ [m_t/1000, 100·m_t]` N/m (natural frequencies from 0.01 to 100 rad/s),
    /// each clipped to the values a hand may take ([`Impedance::validate`]: `m_i` in
    /// `[MIN_MASS, MAX_MASS]`, `d_i`, `k_i` at most `MAX_COEFFICIENT`), so that every valid
    /// target mass gives a valid box: it is never empty, since `m_t/100 < 10·m_t`
    /// and `m_t ∈ [MIN_MASS, MAX_MASS]` keep `lo < hi` after clipping.
    pub fn scaled_to(target_mass: f64) -> Self {
        let r = |lo: f64, hi: f64, min: f64, max: f64| Range {
            lo: (lo * target_mass).clamp(min, max),
            hi: (hi * target_mass).clamp(min, max),
        };
        HandBounds {
            mass: r(0.01, 10.0, MIN_MASS, MAX_MASS),
            damping: r(0.01, 100.0, f64::MIN_POSITIVE, MAX_COEFFICIENT),
            stiffness: r(0.001, 100.0, f64::MIN_POSITIVE, MAX_COEFFICIENT),
        }
    }

    /// The box corner values in log space, `[(ln lo, ln hi); 3]`.
    pub fn log_box(&self) -> [(f64, f64); 3] {
        [self.mass, self.damping, self.stiffness].map(|r| (r.lo.ln(), r.hi.ln()))
    }
}

/// Settings of the search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DesignSettings {
    /// Margin `γ`, `0 ≤ γ < 1`.
    pub margin: f64,
    /// Objective.
    pub objective: Objective,
    /// Grid points per axis.
    pub grid: usize,
    /// Monte Carlo samples over the uncertainty set.
    pub samples: usize,
    /// Seed of the draws.
    pub seed: u64,
}

impl Default for DesignSettings {
    fn default() -> Self {
        DesignSettings {
            margin: DEFAULT_MARGIN,
            objective: Objective::Match,
            grid: DEFAULT_GRID,
            samples: DEFAULT_SAMPLES,
            seed: DEFAULT_SEED,
        }
    }
}

impl DesignSettings {
    /// Checks the margin, grid and samples.
    pub fn validate(&self) -> Result<()> {
        if !(self.margin.is_finite() && (0.0..1.0).contains(&self.margin)) {
            return Err(Error::invalid(
                "margin",
                crate::error::number(self.margin),
                "a number in [0, 1)",
            ));
        }
        if !(2..=MAX_GRID).contains(&self.grid) {
            return Err(Error::invalid(
                "grid",
                self.grid,
                format!("a whole number from 2 to {MAX_GRID}"),
            ));
        }
        if self.samples > MAX_SAMPLES {
            return Err(Error::invalid(
                "samples",
                self.samples,
                format!("a whole number from 0 to {MAX_SAMPLES}"),
            ));
        }
        Ok(())
    }
}

/// A whole design problem, validated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DesignProblem {
    /// The nominal scenario (its hand is a placeholder, replaced by each candidate). Under
    /// a contact law ([`DesignProblem::law`]) it is the search's linear stand-in, the law's
    /// `k` as a linear `k_c` with `d_c = 0`; simulate a candidate through the law with
    /// `nominal.with_law(law)`.
    pub nominal: Scenario,
    /// Uncertainty ranges.
    pub uncertainty: Uncertainty,
    /// Design box.
    pub bounds: HandBounds,
    /// Constraints.
    pub constraints: Constraints,
    /// Search settings.
    pub settings: DesignSettings,
    /// Simulation settings of every verification.
    pub simulation: SimulationSettings,
    /// The rigid target, when the problem gives `target.geometry`: `nominal.target.mass`
    /// and `uncertainty.target_mass` are then effective masses along the normal.
    pub rigid_target: Option<RigidTargetSpec>,
    /// The contact law when the scenarios are simulated by the Runge–Kutta engine
    /// ([`crate::collision`], see [`super::law`]); `None`: the exact linear engine.
    /// Its reference speed (hysteresis laws) is fixed at the nominal `v0`, so that its `α`
    /// is the material's and `e` depends on each scenario's impact speed. Every scenario
    /// (`nominal`, corners, draws) then carries the law's stiffness `k` (N/mⁿ) in
    /// `contact.stiffness` (for the linear law `k_c` and `d_c` as usual) and
    /// `uncertainty.contact_stiffness` is a range of `k`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub law: Option<ContactLaw>,
    /// With a grasp (`nominal.grasp`): the capture requirement.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capture: Option<CaptureRequirement>,
}

/// A target given as a rigid body (`target.geometry`), as the problem file gives it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RigidTargetSpec {
    /// The body's mass `m`, kg.
    pub mass: f64,
    /// Uncertainty range of the body's mass, kg.
    pub mass_range: Option<Range>,
    /// Inertia tensor, contact point and normal.
    pub geometry: TargetGeometry,
}

/// Design values given on the command line; each overrides the problem file's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DesignOverrides {
    /// `--target-mass-range`.
    pub target_mass_range: Option<Range>,
    /// `--approach-speed-range`.
    pub approach_speed_range: Option<Range>,
    /// `--contact-stiffness-range`.
    pub contact_stiffness_range: Option<Range>,
    /// `--contact-damping-range`.
    pub contact_damping_range: Option<Range>,
    /// `--hand-mass-range`.
    pub hand_mass_range: Option<Range>,
    /// `--hand-damping-range`.
    pub hand_damping_range: Option<Range>,
    /// `--hand-stiffness-range`.
    pub hand_stiffness_range: Option<Range>,
    /// `--max-stroke`, m.
    pub max_stroke: Option<f64>,
    /// `--max-peak-force`, N.
    pub max_peak_force: Option<f64>,
    /// `--max-natural-frequency`, rad/s.
    pub max_natural_frequency: Option<f64>,
    /// `--damping-ratio-range`.
    pub damping_ratio_range: Option<Range>,
    /// `--margin`.
    pub margin: Option<f64>,
    /// `--objective`.
    pub objective: Option<Objective>,
    /// `--grid`.
    pub grid: Option<usize>,
    /// `--samples`.
    pub samples: Option<usize>,
    /// `--seed`.
    pub seed: Option<u64>,
}

/// A range whose ends must both lie in `[min, max]`.
fn range_within(field: &str, r: Range, min: f64, max: f64, unit: &str) -> Result<Range> {
    check_range(&format!("{field}.lo"), r.lo, min, false, max, unit)?;
    check_range(&format!("{field}.hi"), r.hi, min, false, max, unit)?;
    Ok(r)
}

impl DesignProblem {
    /// The design problem of a problem file with command-line overrides applied.
    ///
    /// A non-linear `contact.law` (or `--contact-law`) makes a problem for the Runge–Kutta
    /// engine ([`DesignProblem::law`]): `contact.stiffness_range` is then a range of the
    /// law's `k` (N/mⁿ) holding its nominal `k` and a `contact.damping_range` is refused. With
    /// `target.geometry`, the target's mass and mass range are the body's, and the
    /// problem's `m_t` (nominal and range ends) their effective masses along the normal,
    /// with the inertia tensor as given.
    pub fn from_file(
        file: &ProblemFile,
        so: &ScenarioOverrides,
        o: &DesignOverrides,
    ) -> Result<Self> {
        let t = &file.target;
        let c = &file.contact;
        let target_mass_range = o.target_mass_range.or(t.mass_range);
        let approach_speed_range = o.approach_speed_range.or(t.approach_speed_range);
        let contact_stiffness_range = o.contact_stiffness_range.or(c.stiffness_range);
        let contact_damping_range = o.contact_damping_range.or(c.damping_range);
        // A linear `contact.law` (or `--contact-law`) gives k_c and d_c; another law its k.
        let (law, law_stiffness, law_damping) = match file.contact_model(so)? {
            crate::problem::ContactModel::Linear { stiffness, damping } => {
                (None, stiffness, damping)
            }
            crate::problem::ContactModel::Law(law) => {
                if let Some(r) = contact_damping_range {
                    return Err(Error::invalid(
                        "contact_damping_range",
                        format!("{}:{}", r.lo, r.hi),
                        format!(
                            "no damping range beside contact.law = {}: the law's damping is \
                             part of the law (give contact.stiffness_range for its k, {})",
                            law.name(),
                            law.stiffness_unit()
                        ),
                    ));
                }
                (Some(law), Some(law.spring().0), None)
            }
        };
        let stiffness_field = match &law {
            Some(l) => format!("contact.law.{}.stiffness", l.name()),
            None => "contact_stiffness".to_string(),
        };
        let so = ScenarioOverrides {
            target_mass: nominal("target_mass", so.target_mass.or(t.mass), target_mass_range)?,
            approach_speed: nominal(
                "approach_speed",
                so.approach_speed.or(t.approach_speed),
                approach_speed_range,
            )?,
            contact_stiffness: nominal(&stiffness_field, law_stiffness, contact_stiffness_range)?,
            contact_damping: nominal("contact_damping", law_damping, contact_damping_range)?,
            ..so.clone()
        };
        // The nominal values are resolved above, against the ranges in force (flags may
        // replace the file's): the scenario is built from them alone.
        let mut resolved = file.clone();
        resolved.target.mass_range = None;
        resolved.target.approach_speed_range = None;
        resolved.contact.stiffness_range = None;
        resolved.contact.damping_range = None;
        let file = &resolved;
        // The hand is replaced by every candidate; a placeholder validates the rest.
        let placeholder = Impedance::new(1.0, 0.0, 0.0);
        let (nominal, law) = match law {
            None => (file.scenario_with_hand(&so, placeholder)?, None),
            Some(law) => {
                // The target, rule and u through a linear stand-in contact (validated),
                // then the law's k in `contact.stiffness`.
                let stand_in = ScenarioOverrides {
                    contact_law: Some(ContactLaw::Linear {
                        stiffness: 1.0,
                        damping: 0.0,
                    }),
                    contact_stiffness: None,
                    contact_damping: None,
                    ..so.clone()
                };
                let mut s = file.scenario_with_hand(&stand_in, placeholder)?;
                let k = so.contact_stiffness.expect("a law has a stiffness");
                s.contact.stiffness = k;
                s.contact.damping = 0.0;
                let law = law
                    .with_stiffness(k)
                    .with_default_reference_speed(s.target.approach_speed);
                law.validate()?;
                // The search screens candidates on this linear stand-in (the law's k as a
                // linear k_c) and verifies them through the law ([`DesignProblem::law`]).
                s.law = None;
                (s, Some(law))
            }
        };
        // Through a law the realized hand is designed without a gripper: its capture
        // sequence is the linear contact's (docs/physics.md section 11).
        if let (Some(law), Some(_), Some(_)) = (&law, nominal.controller, nominal.grasp) {
            return Err(Error::invalid(
                "grasp",
                "given",
                format!(
                    "no grasp with a controller through the {} law: the capture sequence of \
                     a realized hand is modelled for the linear contact only (docs/physics.md \
                     section 11)",
                    law.name()
                ),
            ));
        }
        let check_unc = |field: &str,
                         r: Option<Range>,
                         lo: f64,
                         lo_open: bool,
                         max: f64,
                         unit: &str|
         -> Result<()> {
            if let Some(r) = r {
                check_range(&format!("{field}.lo"), r.lo, lo, lo_open, max, unit)?;
                check_range(&format!("{field}.hi"), r.hi, lo, lo_open, max, unit)?;
            }
            Ok(())
        };
        check_unc(
            "target_mass_range",
            target_mass_range,
            crate::model::MIN_MASS,
            false,
            MAX_MASS,
            "kg",
        )?;
        check_unc(
            "approach_speed_range",
            approach_speed_range,
            crate::model::MIN_APPROACH_SPEED,
            false,
            crate::model::MAX_SPEED,
            "m/s",
        )?;
        match law {
            None => check_unc(
                "contact_stiffness_range",
                contact_stiffness_range,
                crate::model::MIN_CONTACT_STIFFNESS,
                false,
                MAX_COEFFICIENT,
                "N/m",
            )?,
            Some(law) => check_unc(
                "contact_stiffness_range",
                contact_stiffness_range,
                crate::contact_law::MIN_LAW_STIFFNESS,
                false,
                crate::contact_law::MAX_LAW_COEFFICIENT,
                &format!("{} (the contact law's stiffness k)", law.stiffness_unit()),
            )?,
        }
        check_unc(
            "contact_damping_range",
            contact_damping_range,
            0.0,
            false,
            MAX_COEFFICIENT,
            "N·s/m",
        )?;
        // With a geometry, the body's mass range becomes a range of effective masses
        // (m_eff increases with m).
        let (target_mass_range, rigid_target) = match file.target_geometry() {
            Some(geometry) => {
                let along = |m: f64| file.target_mass_along_normal(m);
                let mapped = target_mass_range
                    .map(|r| -> Result<Range> {
                        Ok(Range {
                            lo: along(r.lo)?,
                            hi: along(r.hi)?,
                        })
                    })
                    .transpose()?;
                let spec = RigidTargetSpec {
                    mass: so
                        .target_mass
                        .expect("the nominal target mass was required"),
                    mass_range: target_mass_range,
                    geometry,
                };
                (mapped, Some(spec))
            }
            None => (target_mass_range, None),
        };
        let defaults = HandBounds::scaled_to(nominal.target.mass);
        let h = &file.hand;
        let bounds = HandBounds {
            // Every candidate must be a valid hand: m_i in [MIN_MASS, MAX_MASS].
            mass: range_within(
                "hand_mass_range",
                o.hand_mass_range.or(h.mass_range).unwrap_or(defaults.mass),
                MIN_MASS,
                MAX_MASS,
                "kg",
            )?,
            damping: positive_range(
                "hand_damping_range",
                o.hand_damping_range
                    .or(h.damping_range)
                    .unwrap_or(defaults.damping),
                MAX_COEFFICIENT,
                "N·s/m",
            )?,
            stiffness: positive_range(
                "hand_stiffness_range",
                o.hand_stiffness_range
                    .or(h.stiffness_range)
                    .unwrap_or(defaults.stiffness),
                MAX_COEFFICIENT,
                "N/m",
            )?,
        };
        let fc = &file.constraints;
        let constraints = Constraints {
            max_stroke: o.max_stroke.or(fc.max_stroke),
            max_peak_force: o.max_peak_force.or(fc.max_peak_force),
            max_natural_frequency: o.max_natural_frequency.or(fc.max_natural_frequency),
            damping_ratio_range: o.damping_ratio_range.or(fc.damping_ratio_range),
        };
        if let Some(v) = constraints.max_stroke {
            check_range("max_stroke", v, 0.0, true, 1e6, "m")?;
        }
        if let Some(v) = constraints.max_peak_force {
            check_range("max_peak_force", v, 0.0, true, 1e15, "N")?;
        }
        if let Some(v) = constraints.max_natural_frequency {
            check_range("max_natural_frequency", v, 0.0, true, 1e9, "rad/s")?;
        }
        if let Some(r) = constraints.damping_ratio_range {
            positive_range("damping_ratio_range", r, 1e6, "(dimensionless)")?;
        }
        let fd = &file.design;
        let objective = match o.objective {
            Some(obj) => obj,
            None => match &fd.objective {
                Some(s) => s.parse()?,
                None => Objective::Match,
            },
        };
        let settings = DesignSettings {
            margin: o.margin.or(fd.margin).unwrap_or(DEFAULT_MARGIN),
            objective,
            grid: o.grid.or(fd.grid).unwrap_or(DEFAULT_GRID),
            samples: o.samples.or(fd.samples).unwrap_or(DEFAULT_SAMPLES),
            seed: o.seed.or(fd.seed).unwrap_or(DEFAULT_SEED),
        };
        settings.validate()?;
        let simulation = file.settings(&so)?;
        if settings.objective == Objective::MaxWindow && nominal.grasp.is_none() {
            return Err(Error::invalid(
                "objective",
                "max-window",
                "a problem with a grasp (grasp.closing_time and grasp.capture_depth, or \
                 --closing-time and --capture-depth): it maximises the capture window",
            ));
        }
        let capture = match nominal.grasp {
            Some(_) => Some(CaptureRequirement {
                time_margin: file.time_margin(&so)?,
            }),
            None => None,
        };
        Ok(DesignProblem {
            nominal,
            uncertainty: Uncertainty {
                target_mass: target_mass_range,
                approach_speed: approach_speed_range,
                contact_stiffness: contact_stiffness_range,
                contact_damping: contact_damping_range,
                closing_time: file
                    .closing_time_range(&so)
                    .filter(|_| nominal.grasp.is_some()),
                // Unless a phase is given on the command line, which fixes it.
                control_phase: file
                    .controller
                    .as_ref()
                    .and_then(|c| c.phase_range)
                    .filter(|_| nominal.controller.is_some() && so.controller.phase.is_none()),
            },
            capture,
            bounds,
            constraints,
            settings,
            simulation,
            rigid_target,
            law,
        })
    }

    /// The problem written back as a fully resolved problem file: reading it gives the
    /// same problem (this is how `validate --report` reads a `recommend` report back).
    pub fn to_problem_file(&self) -> ProblemFile {
        use crate::problem::{
            ConstraintsSection, ContactSection, DesignSection, HandSection, SimulationSection,
            TargetSection,
        };
        let n = &self.nominal;
        let u = &self.uncertainty;
        let c = &self.constraints;
        let s = &self.settings;
        ProblemFile {
            description: None,
            hand: HandSection {
                mass_range: Some(self.bounds.mass),
                damping_range: Some(self.bounds.damping),
                stiffness_range: Some(self.bounds.stiffness),
                ..Default::default()
            },
            target: match &self.rigid_target {
                Some(r) => TargetSection {
                    mass: Some(r.mass),
                    mass_range: r.mass_range,
                    approach_speed: Some(n.target.approach_speed),
                    approach_speed_range: u.approach_speed,
                    geometry: Some(r.geometry),
                },
                None => TargetSection {
                    mass: Some(n.target.mass),
                    mass_range: u.target_mass,
                    approach_speed: Some(n.target.approach_speed),
                    approach_speed_range: u.approach_speed,
                    geometry: None,
                },
            },
            contact: match self.law {
                // A non-linear law is the whole contact model; the stiffness range is its k's.
                Some(law) if !law.is_linear() => ContactSection {
                    stiffness: None,
                    stiffness_range: u.contact_stiffness,
                    damping: None,
                    damping_range: None,
                    separation: Some(n.contact.separation),
                    restitution: n.contact.restitution,
                    law: Some(law.with_stiffness(n.contact.stiffness)),
                },
                _ => ContactSection {
                    stiffness: Some(n.contact.stiffness),
                    stiffness_range: u.contact_stiffness,
                    damping: Some(n.contact.damping),
                    damping_range: u.contact_damping,
                    separation: Some(n.contact.separation),
                    restitution: n.contact.restitution,
                    law: None,
                },
            },
            equilibrium_velocity: Some(n.equilibrium_velocity),
            simulation: SimulationSection {
                horizon: self.simulation.horizon,
                max_contacts: Some(self.simulation.max_contacts),
            },
            constraints: ConstraintsSection {
                max_stroke: c.max_stroke,
                max_peak_force: c.max_peak_force,
                max_natural_frequency: c.max_natural_frequency,
                damping_ratio_range: c.damping_ratio_range,
            },
            design: DesignSection {
                margin: Some(s.margin),
                objective: Some(s.objective.as_str().into()),
                grid: Some(s.grid),
                samples: Some(s.samples),
                seed: Some(s.seed),
            },
            grasp: n.grasp.map(|g| crate::problem::GraspSection {
                closing_time: Some(g.closing_time),
                capture_depth: Some(g.capture_depth),
                latency: Some(g.latency),
                max_catch_speed: g.max_catch_speed,
                closing_time_range: u.closing_time,
                time_margin: self.capture.map(|c| c.time_margin),
            }),
            controller: n.controller.map(|c| crate::problem::ControllerSection {
                rate: Some(c.rate),
                delay: Some(c.delay),
                servo_bandwidth: c.servo.map(|s| s.bandwidth),
                arm_mass: c.servo.map(|s| s.arm_mass),
                phase: Some(c.phase),
                phase_range: u.control_phase,
            }),
        }
    }

    /// The same problem simulated by the Runge–Kutta engine through the linear law of
    /// its contact (`k_c`, `d_c`): a check of the non-linear design path against the exact
    /// one (the engines agree to 1e-9 in `e_R`). A problem that already has a law is
    /// returned unchanged.
    #[must_use]
    pub fn through_runge_kutta(mut self) -> Self {
        if self.law.is_none() {
            self.law = Some(ContactLaw::from_contact(&self.nominal.contact));
        }
        self
    }

    /// The [`crate::problem::unit_warnings`] of the problem: its nominal approach speed,
    /// the range of it and the stroke limit, for `recommend`, `validate` and `plot map`.
    pub fn unit_warnings(&self) -> Vec<String> {
        crate::problem::unit_warnings(
            Some(self.nominal.target.approach_speed),
            self.uncertainty.approach_speed,
            self.constraints.max_stroke,
        )
    }

    /// The nominal scenario with a candidate hand.
    pub fn with_hand(&self, hand: Impedance) -> Scenario {
        self.nominal.with_hand(hand)
    }

    /// The same problem with its controller at another rate, Hz (no controller: the
    /// same problem).
    #[must_use]
    pub fn with_control_rate(&self, rate: f64) -> Self {
        let mut p = *self;
        p.nominal.controller = p.nominal.controller.map(|c| c.with_rate(rate));
        p
    }
}

/// A [`DesignProblem`] given in code, field by field, for library callers (no file, no
/// command-line types): [`DesignProblem::builder`], then the setters of what differs
/// from the defaults, then [`DesignProblemBuilder::build`], which validates every field
/// exactly as a problem file's are (the builder fills a [`ProblemFile`] and reads it as
/// [`DesignProblem::from_file`] does) and refuses a bad one by an error naming the field,
/// the value and what is expected.
///
/// ```
/// use vmitune::design::{DesignProblem, Objective, RecommendReport};
/// use vmitune::problem::Range;
///
/// // A 50 kg target at 0.05–0.15 m/s through a 5e4 N/m, 30 N·s/m contact.
/// let problem = DesignProblem::builder(50.0, 0.1, 5e4, 30.0)
///     .approach_speed_range(Range { lo: 0.05, hi: 0.15 })
///     .objective(Objective::Match)
///     .margin(0.2)
///     .grid(6)
///     .samples(20)
///     .build()?;
/// let report = RecommendReport::new(&problem)?;
/// assert!(report.found(), "{}", report.to_text());
/// let d = report.recommended.as_ref().unwrap();
/// assert!(d.worst_utilization <= 1.0 + 1e-9);
///
/// // A bad field is named with its value and what is expected.
/// let err = DesignProblem::builder(50.0, 0.1, 5e4, 30.0)
///     .margin(1.5)
///     .build()
///     .unwrap_err();
/// assert!(err.to_string().contains("margin"), "{err}");
/// # Ok::<(), vmitune::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
#[must_use = "a builder does nothing until `build` is called"]
pub struct DesignProblemBuilder {
    file: ProblemFile,
    objective: Option<Objective>,
}

impl DesignProblem {
    /// A builder of the problem of a target of mass `target_mass` (kg; with
    /// [`DesignProblemBuilder::target_geometry`] the body's mass) approaching at
    /// `approach_speed` (m/s) through the linear contact `contact_stiffness` (N/m),
    /// `contact_damping` (N·s/m); every other field takes its default (no uncertainty,
    /// no constraint, [`HandBounds::scaled_to`] the target mass, [`DesignSettings`]'s
    /// defaults).
    pub fn builder(
        target_mass: f64,
        approach_speed: f64,
        contact_stiffness: f64,
        contact_damping: f64,
    ) -> DesignProblemBuilder {
        let mut file = ProblemFile::default();
        file.target.mass = Some(target_mass);
        file.target.approach_speed = Some(approach_speed);
        file.contact.stiffness = Some(contact_stiffness);
        file.contact.damping = Some(contact_damping);
        DesignProblemBuilder {
            file,
            objective: None,
        }
    }
}

/// A range given to the builder: finite ends with `lo ≤ hi` (what a problem file's
/// `[lo, hi]` is held to when it is read).
fn ordered(field: &str, r: Option<Range>) -> Result<()> {
    match r {
        Some(r) if !(r.lo.is_finite() && r.hi.is_finite() && r.lo <= r.hi) => Err(Error::invalid(
            field,
            format!(
                "[{}, {}]",
                crate::error::number(r.lo),
                crate::error::number(r.hi)
            ),
            "a range [lo, hi] of finite numbers with lo <= hi",
        )),
        _ => Ok(()),
    }
}

impl DesignProblemBuilder {
    /// Uncertainty range of the target mass, kg (with a geometry: of the body's mass).
    pub fn target_mass_range(mut self, r: Range) -> Self {
        self.file.target.mass_range = Some(r);
        self
    }

    /// Uncertainty range of the approach speed, m/s.
    pub fn approach_speed_range(mut self, r: Range) -> Self {
        self.file.target.approach_speed_range = Some(r);
        self
    }

    /// Uncertainty range of the contact stiffness, N/m (with a contact law: of the law's
    /// stiffness `k`, N/mⁿ).
    pub fn contact_stiffness_range(mut self, r: Range) -> Self {
        self.file.contact.stiffness_range = Some(r);
        self
    }

    /// Uncertainty range of the contact damping, N·s/m (refused with a non-linear law).
    pub fn contact_damping_range(mut self, r: Range) -> Self {
        self.file.contact.damping_range = Some(r);
        self
    }

    /// The target as a rigid body: its inertia tensor, contact point and normal
    /// (`target.geometry`); the target mass is then the body's.
    pub fn target_geometry(mut self, g: TargetGeometry) -> Self {
        self.file.target.geometry = Some(g);
        self
    }

    /// A contact law of Eq. (2) in place of the linear contact given to
    /// [`DesignProblem::builder`] (whose stiffness and damping are then dropped):
    /// the design is verified by the Runge–Kutta engine ([`DesignProblem::law`]).
    pub fn contact_law(mut self, law: ContactLaw) -> Self {
        self.file.contact.law = Some(law);
        self.file.contact.stiffness = None;
        self.file.contact.damping = None;
        self
    }

    /// The end-of-contact rule (default: penetration).
    pub fn separation(mut self, rule: crate::model::SeparationRule) -> Self {
        self.file.contact.separation = Some(rule);
        self
    }

    /// A measured restitution `e` of the contact surface, replacing the computed one.
    pub fn restitution(mut self, e: f64) -> Self {
        self.file.contact.restitution = Some(e);
        self
    }

    /// The equilibrium point's velocity `u`, m/s (default 0).
    pub fn equilibrium_velocity(mut self, u: f64) -> Self {
        self.file.equilibrium_velocity = Some(u);
        self
    }

    /// Design bounds on the hand mass `m_i`, kg.
    pub fn hand_mass_range(mut self, r: Range) -> Self {
        self.file.hand.mass_range = Some(r);
        self
    }

    /// Design bounds on the hand damping `d_i`, N·s/m.
    pub fn hand_damping_range(mut self, r: Range) -> Self {
        self.file.hand.damping_range = Some(r);
        self
    }

    /// Design bounds on the hand stiffness `k_i`, N/m.
    pub fn hand_stiffness_range(mut self, r: Range) -> Self {
        self.file.hand.stiffness_range = Some(r);
        self
    }

    /// Largest stroke over the whole run, m.
    pub fn max_stroke(mut self, v: f64) -> Self {
        self.file.constraints.max_stroke = Some(v);
        self
    }

    /// Largest peak contact force, N.
    pub fn max_peak_force(mut self, v: f64) -> Self {
        self.file.constraints.max_peak_force = Some(v);
        self
    }

    /// Largest natural frequency `sqrt(k_i/m_i)`, rad/s.
    pub fn max_natural_frequency(mut self, v: f64) -> Self {
        self.file.constraints.max_natural_frequency = Some(v);
        self
    }

    /// Allowed damping ratio `d_i/(2·sqrt(k_i·m_i))`.
    pub fn damping_ratio_range(mut self, r: Range) -> Self {
        self.file.constraints.damping_ratio_range = Some(r);
        self
    }

    /// Margin `γ`, `0 ≤ γ < 1` (default [`DEFAULT_MARGIN`]).
    pub fn margin(mut self, gamma: f64) -> Self {
        self.file.design.margin = Some(gamma);
        self
    }

    /// The objective (default [`Objective::Match`]).
    pub fn objective(mut self, objective: Objective) -> Self {
        self.objective = Some(objective);
        self
    }

    /// Grid points per axis, 2 to [`MAX_GRID`] (default [`DEFAULT_GRID`]).
    pub fn grid(mut self, n: usize) -> Self {
        self.file.design.grid = Some(n);
        self
    }

    /// Monte Carlo samples, at most [`MAX_SAMPLES`] (default [`DEFAULT_SAMPLES`], whatever
    /// the contact law).
    pub fn samples(mut self, n: usize) -> Self {
        self.file.design.samples = Some(n);
        self
    }

    /// Seed of the Monte Carlo draws (default [`DEFAULT_SEED`]).
    pub fn seed(mut self, seed: u64) -> Self {
        self.file.design.seed = Some(seed);
        self
    }

    /// Time horizon of every run, s (default: 200 × the slowest time scale).
    pub fn horizon(mut self, seconds: f64) -> Self {
        self.file.simulation.horizon = Some(seconds);
        self
    }

    /// The gripper (docs/physics.md section 10): every scenario must then capture with
    /// the time margin.
    pub fn grasp(mut self, grasp: crate::grasp::Grasp) -> Self {
        self.file.grasp = Some(crate::problem::GraspSection {
            closing_time: Some(grasp.closing_time),
            capture_depth: Some(grasp.capture_depth),
            latency: Some(grasp.latency),
            max_catch_speed: grasp.max_catch_speed,
            ..self.file.grasp.take().unwrap_or_default()
        });
        self
    }

    /// The uncertainty range of the gripper's closing time, s (with [`Self::grasp`]).
    pub fn closing_time_range(mut self, r: Range) -> Self {
        self.file
            .grasp
            .get_or_insert_with(Default::default)
            .closing_time_range = Some(r);
        self
    }

    /// The time margin `μ` of the capture requirement (default 0.25).
    pub fn time_margin(mut self, margin: f64) -> Self {
        self.file
            .grasp
            .get_or_insert_with(Default::default)
            .time_margin = Some(margin);
        self
    }

    /// Bound on the number of contacts of a run.
    pub fn max_contacts(mut self, n: usize) -> Self {
        self.file.simulation.max_contacts = Some(n);
        self
    }

    /// The problem, every field validated; an error names the first bad field, its value
    /// and what is expected.
    pub fn build(self) -> Result<DesignProblem> {
        let f = &self.file;
        for (field, r) in [
            ("target_mass_range", f.target.mass_range),
            ("approach_speed_range", f.target.approach_speed_range),
            ("contact_stiffness_range", f.contact.stiffness_range),
            ("contact_damping_range", f.contact.damping_range),
            ("hand_mass_range", f.hand.mass_range),
            ("hand_damping_range", f.hand.damping_range),
            ("hand_stiffness_range", f.hand.stiffness_range),
            ("damping_ratio_range", f.constraints.damping_ratio_range),
        ] {
            ordered(field, r)?;
        }
        let o = DesignOverrides {
            objective: self.objective,
            ..DesignOverrides::default()
        };
        DesignProblem::from_file(&self.file, &ScenarioOverrides::default(), &o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_target() -> DesignProblem {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/paper-target.json");
        let file = ProblemFile::load(&path).unwrap();
        DesignProblem::from_file(
            &file,
            &ScenarioOverrides::default(),
            &DesignOverrides::default(),
        )
        .unwrap()
    }

    fn base() -> DesignProblemBuilder {
        DesignProblem::builder(50.0, 0.1, 50000.0, 30.0)
    }

    #[test]
    fn the_builder_gives_the_problem_files_problem() {
        let built = base()
            .separation(crate::model::SeparationRule::Penetration)
            .margin(0.2)
            .objective(Objective::Match)
            .grid(32)
            .samples(1000)
            .seed(1)
            .grasp(crate::grasp::Grasp::new(0.3, 0.03).latency(0.05))
            .build()
            .unwrap();
        assert_eq!(built, paper_target());
        // The defaults are the file's too (its gripper aside).
        let mut file = paper_target();
        file.nominal.grasp = None;
        file.capture = None;
        assert_eq!(base().build().unwrap(), file);
    }

    #[test]
    fn the_builder_sets_what_it_is_given() {
        let r = |lo, hi| Range { lo, hi };
        let p = base()
            .target_mass_range(r(40.0, 60.0))
            .approach_speed_range(r(0.05, 0.2))
            .contact_stiffness_range(r(4e4, 6e4))
            .contact_damping_range(r(20.0, 40.0))
            .hand_mass_range(r(1.0, 100.0))
            .hand_damping_range(r(1.0, 1000.0))
            .hand_stiffness_range(r(1.0, 1000.0))
            .max_stroke(0.5)
            .max_peak_force(100.0)
            .max_natural_frequency(10.0)
            .damping_ratio_range(r(0.1, 2.0))
            .objective(Objective::MinForce)
            .margin(0.1)
            .grid(8)
            .samples(10)
            .seed(7)
            .build()
            .unwrap();
        assert_eq!(p.uncertainty.target_mass, Some(r(40.0, 60.0)));
        assert_eq!(p.uncertainty.contact_damping, Some(r(20.0, 40.0)));
        assert_eq!(p.bounds.mass, r(1.0, 100.0));
        assert_eq!(p.constraints.max_peak_force, Some(100.0));
        assert_eq!(p.constraints.damping_ratio_range, Some(r(0.1, 2.0)));
        assert_eq!(p.settings.objective, Objective::MinForce);
        assert_eq!(
            (p.settings.grid, p.settings.samples, p.settings.seed),
            (8, 10, 7)
        );
        assert_eq!(p.settings.margin, 0.1);
    }

    #[test]
    fn the_builder_refuses_bad_fields_by_name() {
        let r = |lo, hi| Range { lo, hi };
        let cases: Vec<(DesignProblemBuilder, &str, &str)> = vec![
            (base().margin(1.0), "margin", "[0, 1)"),
            (base().margin(f64::NAN), "margin", "[0, 1)"),
            (base().grid(1), "grid", "from 2 to 100"),
            (base().samples(MAX_SAMPLES + 1), "samples", "100000"),
            (
                base().approach_speed_range(r(0.2, 0.1)),
                "approach_speed_range",
                "lo <= hi",
            ),
            (
                base().hand_mass_range(r(f64::NAN, 1.0)),
                "hand_mass_range",
                "finite",
            ),
            (
                base().target_mass_range(r(-1.0, 60.0)),
                "target_mass_range.lo",
                "kg",
            ),
            (base().max_stroke(-1.0), "max_stroke", "m"),
            (base().max_peak_force(0.0), "max_peak_force", "N"),
            (
                base().damping_ratio_range(r(0.0, 1.0)),
                "damping_ratio_range.lo",
                "",
            ),
            (
                base()
                    .contact_law(ContactLaw::Hertz {
                        stiffness: 1e8,
                        exponent: 1.5,
                    })
                    .contact_damping_range(r(1.0, 2.0)),
                "contact_damping_range",
                "no damping range",
            ),
            (
                DesignProblem::builder(-5.0, 0.1, 5e4, 30.0),
                "target_mass",
                "kg",
            ),
            (
                DesignProblem::builder(50.0, 0.0, 5e4, 30.0),
                "approach_speed",
                "m/s",
            ),
            (
                DesignProblem::builder(50.0, 0.1, -1.0, 30.0),
                "contact_stiffness",
                "N/m",
            ),
        ];
        for (b, field, expected) in cases {
            let e = b.clone().build().expect_err(field).to_string();
            assert!(
                e.contains(field) && e.contains(expected),
                "{b:?}: {e} (expected {field}, {expected})"
            );
        }
    }
}

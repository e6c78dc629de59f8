//! The realized hand through a contact law (docs/physics.md section 11, "Through a
//! non-linear law"): the sampled controller of [`super::sampled`] against a law of
//! [`crate::contact_law`].
//!
//! **In contact** the phase is not linear: the five-state system
//! `z = [x_h, δ, ẋ_h, δ̇, w]` (`w = v_c − u`, held between samples: `ẇ = 0`) with the
//! law's force is integrated by the Dormand–Prince 8(5,3) pair of
//! [`super::runge_kutta`] at its tolerance, through the same phase as the ideal hand's
//! (`law_phase`: the same signals, clamp and unclamp events, the force rule's gate, the
//! extremes on the dense output). **The samples, the phases apart and the bounds
//! apart** are the linear realized engine's ([`SampledEngine`], built on the law's
//! linear stand-in, whose contact map gives the loop's contact radius): apart no force
//! acts, and the hand's motion is linear as before (the matrix exponential). Under the
//! `force` rule with a damped law the gate apart is the law's `min(δ, F)` (a contact
//! ended by the force leaves `δ > 0`): those phases apart are integrated by the pair too.

use super::runge_kutta::{
    PENETRATION_ATOL, Plant, RELATIVE_TOLERANCE, ScanSetup, auto_horizon, check_reach, law_phase,
    scales,
};
use super::sampled::{SampledEngine, automatic_horizon};
use super::{Engine, Mode, PhaseEnd, Watch, Y};
use crate::contact_law::{ContactLaw, ForceLaw};
use crate::error::{Error, Result};
use crate::model::{Impedance, Scenario};

/// Largest number of integrator steps of one realized run through a law before it is
/// refused.
pub const MAX_STEPS_PER_RUN: usize = 5_000_000;
/// Largest state (m, m/s) a realized run takes as not diverged (as the linear engine's).
const DIVERGED: f64 = 1e12;

/// The realized hand's engine of one scenario with a controller, through a contact law.
pub struct SampledLawEngine {
    /// The controller, the phases apart and the bounds apart: the linear engine of the
    /// law's stand-in.
    hand: SampledEngine,
    /// The law and the separation rule (its impedance fields are the ideal hand's, unused
    /// here: the hand is the realized one).
    plant: Plant,
    /// The servo's `(ω_s, m_a)`; `None`: the ideal servo.
    servo: Option<(f64, f64)>,
    horizon: f64,
    /// The first step of each phase, s.
    h0: f64,
    atol: [f64; 5],
    /// The stand-in's contact stiffness `k_eq`, N/m (`None`: the law is linear, its own
    /// contact is the stand-in).
    stand_in: Option<f64>,
    steps_left: usize,
}

impl SampledLawEngine {
    /// The engine of a validated scenario with a controller through `law`, with its
    /// linear stand-in `(stand_in, k_eq)` (`crate::simulation::linear_stand_in`; for the
    /// linear law the scenario's own contact and `None`) and the run's horizon (`None`:
    /// automatic, docs/physics.md section 11). Refuses, as the ideal hand's engine does,
    /// a law that does not resolve at `v0` or a contact too over-damped to follow.
    pub fn new(
        scenario: &Scenario,
        law: &ContactLaw,
        (stand_in, k_eq): (&Scenario, Option<f64>),
        horizon: Option<f64>,
    ) -> Result<Self> {
        let controller = scenario.controller.ok_or_else(|| Error::Missing {
            field: "controller".into(),
            hint: "the realized hand needs a controller section or --control-rate".into(),
        })?;
        let v0 = scenario.target.approach_speed;
        let force_law: ForceLaw = law.resolve(v0)?;
        check_reach(law, &force_law, scenario)?;
        let horizon = horizon
            .unwrap_or_else(|| automatic_horizon(auto_horizon(scenario, &force_law), &controller));
        let hand = SampledEngine::new(stand_in, Some(horizon))?;
        let sc = scales(&force_law, scenario.reduced_mass(), v0);
        let plant = Plant::new(scenario, force_law);
        Ok(SampledLawEngine {
            hand,
            plant,
            servo: controller.servo.map(|s| (s.bandwidth, s.arm_mass)),
            horizon,
            h0: 1e-3 * sc.time,
            atol: [
                RELATIVE_TOLERANCE * sc.length,
                PENETRATION_ATOL * sc.length,
                PENETRATION_ATOL * sc.speed,
                PENETRATION_ATOL * sc.speed,
                PENETRATION_ATOL * sc.speed,
            ],
            stand_in: k_eq,
            steps_left: MAX_STEPS_PER_RUN,
        })
    }

    /// The linear engine of the stand-in: the loop's maps (docs/physics.md section 11).
    pub fn linear(&self) -> &SampledEngine {
        &self.hand
    }

    /// The stand-in's contact stiffness `k_eq` (N/m) whose map gives the contact radius;
    /// `None` for the linear law.
    pub fn stand_in_stiffness(&self) -> Option<f64> {
        self.stand_in
    }

    /// The mode a phase in `mode` starting in state `y` changes to at once: a sample
    /// (the ideal servo's jump of `δ̇`) moved the state across a boundary of the law.
    fn crossed(&self, mode: Mode, y: &Y) -> Option<Mode> {
        let p = &self.plant;
        let (delta, rate) = (y[1], y[3]);
        let raw = p.law.raw(delta, rate);
        match mode {
            Mode::Active if p.force_gated() && p.gate_at(delta, rate) < 0.0 => Some(Mode::Free),
            Mode::Active if p.clamps() && delta > 0.0 && raw <= 0.0 => Some(Mode::Clamped),
            Mode::Clamped if raw > 0.0 => Some(Mode::Active),
            Mode::Free if p.gate_at(delta, rate) > 0.0 => Some(if p.clamps() && raw <= 0.0 {
                Mode::Clamped
            } else {
                Mode::Active
            }),
            _ => None,
        }
    }
}

impl Engine for SampledLawEngine {
    const DURATION_FROM_CLOCK: bool = true;
    // A phase per control period: no closed form per segment to keep (no trace).
    const SEGMENTS: bool = false;

    fn hand(&self) -> Impedance {
        self.hand.hand()
    }

    fn horizon(&self) -> f64 {
        self.horizon
    }

    fn phase(
        &mut self,
        mode: Mode,
        t: f64,
        y: &Y,
        window: f64,
        first_contact: bool,
        gap: Option<f64>,
        watch: &mut Watch,
    ) -> Result<PhaseEnd> {
        // Apart the motion is linear and the gate is `δ`: the linear engine's phase (which
        // also refuses a capture depth: no grasp with a controller).
        if gap.is_some() || (mode == Mode::Free && !self.plant.force_gated()) {
            return self
                .hand
                .phase(mode, t, y, window, first_contact, gap, watch);
        }
        self.hand.leave_sample();
        let plant = self.plant;
        // At rest, tested at the phase's start as for the linear contact.
        let force = mode.in_contact().then(|| plant.force_at(mode, y[1], y[3]));
        if force.is_some() && self.hand.at_rest_under(y, force) {
            return Ok(PhaseEnd::AtRest { tau: 0.0, y: *y });
        }
        if let Some(next) = self.crossed(mode, y) {
            return Ok(PhaseEnd::Event {
                tau: 0.0,
                y: *y,
                next,
            });
        }
        let setup = ScanSetup {
            y0: [y[0], y[1], y[2], y[3], self.hand.command()],
            window,
            h0: self.h0,
            hmax: f64::INFINITY,
            atol: self.atol,
            // The realized hand's phases end at every sample: integrated in time.
            sqrt_time: false,
        };
        let servo = self.servo;
        // ż of docs/physics.md section 11 with the law's force acting in `mode`.
        let rhs = |z: &[f64; 5]| {
            let f = plant.force_at(mode, z[1], z[3]);
            let ah = match servo {
                Some((ws, ma)) => ws * (z[4] - z[2]) + f / ma,
                None => 0.0,
            };
            [z[2], z[3], ah, -f / plant.mt - ah, 0.0]
        };
        let mut steps = 0usize;
        let end = law_phase(&plant, mode, rhs, &setup, None, watch, &mut |_, _| {
            steps += 1;
            false
        })?;
        self.hand.note_stroke(watch.stroke);
        if steps > self.steps_left {
            return Err(Error::Numerical {
                what: "simulation",
                message: format!(
                    "the realized run through the contact law needs more than \
                     {MAX_STEPS_PER_RUN} integrator steps within its horizon of {} s; give a \
                     shorter --horizon",
                    crate::error::number(self.horizon)
                ),
            });
        }
        self.steps_left -= steps;
        if !end.y.iter().all(|v| v.is_finite() && v.abs() <= DIVERGED) {
            return Err(Error::Numerical {
                what: "realized run",
                message: format!(
                    "the sampled loop diverged at t = {} s (a state beyond {DIVERGED:e} in m \
                     or m/s) through the contact law",
                    crate::error::number(t + end.tau)
                ),
            });
        }
        Ok(end.phase_end(|z| [z[0], z[1], z[2], z[3]]))
    }

    fn contact_extremes(&self, y0: &Y, watch: &Watch) -> (f64, f64) {
        (
            watch.peak_force.max(self.plant.law.force(y0[1], y0[3])),
            watch.max_penetration.max(y0[1]),
        )
    }

    fn next_sample(&self) -> Option<f64> {
        self.hand.next_sample()
    }

    fn sample(&mut self, y: &Y, in_contact: bool) -> Y {
        // The force acting: the law's, clamped (0 while clamped).
        let f = if in_contact {
            self.plant.law.force(y[1], y[3])
        } else {
            0.0
        };
        self.hand.sample_under(y, f)
    }

    fn reach_time(&self, y: &Y) -> f64 {
        self.hand.reach_time(y)
    }

    fn free_sup(&self, y: &Y) -> Option<f64> {
        self.hand.free_sup(y)
    }
}

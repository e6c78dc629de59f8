//! The run driver (docs/physics.md section 2): one loop over a run's phases for every
//! engine (`engine/`), the contact records, stop reasons and stroke, and the
//! dispatch of a [`Scenario`] to the engine of its contact model.

use crate::contact_law::ForceLaw;
use crate::engine::exact::ExactEngine;
use crate::engine::runge_kutta::{Kept, LawEngine, TraceObserver};
pub use crate::engine::{AUTO_HORIZON_FACTOR, MAX_HORIZON, MAX_TRACE_ROWS, Segment, TraceRow};
use crate::engine::{Engine, Mode, PhaseEnd, Watch, Y, to_state};
use crate::error::{Result, check_range};
use crate::model::Scenario;
pub use crate::model::State;
use serde::Serialize;

/// Default bound on the number of contacts of one run.
pub const DEFAULT_MAX_CONTACTS: usize = 1000;
/// Largest bound on the number of contacts accepted.
pub const MAX_MAX_CONTACTS: usize = 1_000_000;
/// A final target speed (relative to the equilibrium point) at most this fraction of `v0`
/// (0.25 % of its kinetic energy)
/// counts as stopped.
pub const STOP_TOLERANCE: f64 = 0.05;
/// A first-contact `|e_R|` at most this counts as impedance matching.
pub const MATCHED_TOLERANCE: f64 = 0.01;

/// Settings of a run, with [`Default`] values; see [`SimulationSettings::validate`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SimulationSettings {
    /// Time horizon, s; `None` picks [`AUTO_HORIZON_FACTOR`] times the slowest time scale
    /// of the scenario (contact half period, hand period, `m_i/d_i`, `d_i/k_i`).
    pub horizon: Option<f64>,
    /// Bound on the number of contacts; hitting it is reported.
    pub max_contacts: usize,
}

impl Default for SimulationSettings {
    fn default() -> Self {
        SimulationSettings {
            horizon: None,
            max_contacts: DEFAULT_MAX_CONTACTS,
        }
    }
}

impl SimulationSettings {
    /// The same settings with a horizon, s.
    #[must_use]
    pub fn horizon(mut self, horizon: Option<f64>) -> Self {
        self.horizon = horizon;
        self
    }

    /// The same settings with a bound on the number of contacts.
    #[must_use]
    pub fn max_contacts(mut self, n: usize) -> Self {
        self.max_contacts = n;
        self
    }

    /// Checks the horizon (finite, in `(0, 1e7]` s) and the contact bound (1 to 1e6).
    pub fn validate(&self) -> Result<()> {
        if let Some(h) = self.horizon {
            check_range("horizon", h, 0.0, true, MAX_HORIZON, "s")?;
        }
        if self.max_contacts == 0 || self.max_contacts > MAX_MAX_CONTACTS {
            return Err(crate::Error::invalid(
                "max_contacts",
                self.max_contacts,
                format!("a whole number from 1 to {MAX_MAX_CONTACTS}"),
            ));
        }
        Ok(())
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The bodies are apart and can provably never touch again.
    Separated,
    /// Still in contact with every velocity decayed below 1e-12 of its initial scale.
    AtRest,
    /// The time horizon ended first.
    Horizon,
    /// A further contact was found but the bound on the number of contacts was reached.
    MaxContacts,
    /// A realized run ([`realize`]) whose sampled loop is unstable: followed only to the
    /// end of its first contact (docs/physics.md section 11).
    Unstable,
}

/// The outcome of a whole run (docs/physics.md section 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The target left for good, moving away from the hand.
    Bounced,
    /// The target ended (nearly) at rest relative to the equilibrium point:
    /// `|ẋ_t − u| ≤` [`STOP_TOLERANCE`]`·v0`.
    Stopped,
    /// The target keeps moving toward the hand's side but the hand can never reach it
    /// again (a hand without stiffness that moves away faster).
    Pushing,
    /// The run was cut by the horizon or the contact bound before it settled.
    Horizon,
}

/// The first-contact classification by `e_R` (Eq. 9, Fig. 11).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Classification {
    /// `e_R >` [`MATCHED_TOLERANCE`]: the target bounces off, capture fails.
    Bounce,
    /// `|e_R| ≤` [`MATCHED_TOLERANCE`]: impedance matching, the target stops.
    Matched,
    /// `e_R < −`[`MATCHED_TOLERANCE`]: the target keeps pushing, contacts repeat.
    Push,
}

impl Classification {
    /// Classifies a first-contact `e_R`.
    pub fn from_e_r(e_r: f64) -> Self {
        if e_r > MATCHED_TOLERANCE {
            Classification::Bounce
        } else if e_r < -MATCHED_TOLERANCE {
            Classification::Push
        } else {
            Classification::Matched
        }
    }
}

/// One contact of a run. Times in s, velocities in the approach frame in m/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ContactRecord {
    /// Contact start `t0`, s.
    pub start: f64,
    /// Contact end `t_e`, s; `None` if the run stopped first.
    pub end: Option<f64>,
    /// `t_e − t0`, s.
    pub duration: Option<f64>,
    /// Restitution coefficient of impedance of this contact (Eq. 9):
    /// `−(ẋ_t(t_e) − u)/(ẋ_t(t0) − u)`.
    pub e_r: Option<f64>,
    /// Target velocity at the start, m/s.
    pub target_velocity_before: f64,
    /// Target velocity at the end, m/s.
    pub target_velocity_after: Option<f64>,
    /// Hand velocity at the start, m/s.
    pub hand_velocity_before: f64,
    /// Hand velocity at the end, m/s.
    pub hand_velocity_after: Option<f64>,
    /// Largest contact force during the contact, N.
    pub peak_force: f64,
    /// Largest penetration `δ` during the contact, m.
    pub max_penetration: f64,
    /// The hand reversed (its velocity relative to `u` went from positive to negative)
    /// while still in contact: the sticky regime of docs/physics.md section 2.
    pub sticky: bool,
    /// The same velocities relative to the equilibrium point, as the engine solved them
    /// (not reported: the approach-frame fields above carry them plus `u`).
    #[serde(skip)]
    pub relative: RelativeVelocities,
}

/// A contact's velocities relative to the equilibrium point (`ẋ − u`), m/s: what the
/// engine solves, free of `u`. The approach-frame velocities of a [`ContactRecord`] add
/// `u` to them, which rounds away the digits of a slow approach (`v0 = 1e-9` beside
/// `u = 1e3` keeps 4 of them): every quantity that does not depend on `u` (`e_R`, the
/// simulated virtual mass) is computed from these.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RelativeVelocities {
    /// Hand velocity at the start, `ẋ_h(t0) − u`, m/s.
    pub hand_before: f64,
    /// Target velocity at the start, `ẋ_t(t0) − u`, m/s.
    pub target_before: f64,
    /// Target velocity at the end, `ẋ_t(t_e) − u`, m/s.
    pub target_after: Option<f64>,
    /// Hand velocity at the end, `ẋ_h(t_e) − u`, m/s.
    pub hand_after: Option<f64>,
}

impl ContactRecord {
    /// The simulated virtual mass of this contact (Eq. 11 inverted) for a target of mass
    /// `target_mass` and restitution `e`, from the velocities relative to the
    /// equilibrium point ([`RelativeVelocities`]): the same for every `u`.
    pub fn virtual_mass(&self, target_mass: f64, e: f64) -> crate::virtual_mass::Vmi {
        let r = &self.relative;
        let after = r
            .target_after
            .ok_or(crate::virtual_mass::Undefined::ContactNotEnded)?;
        crate::virtual_mass::simulated_virtual_mass(
            target_mass,
            e,
            r.hand_before,
            r.target_before,
            after,
        )
    }
}

/// The result of [`simulate`].
#[derive(Clone, Debug, PartialEq)]
pub struct Simulation {
    /// The scenario simulated.
    pub scenario: Scenario,
    /// The horizon used, s.
    pub horizon: f64,
    /// The bound on the number of contacts used.
    pub max_contacts: usize,
    /// Every contact, in order.
    pub contacts: Vec<ContactRecord>,
    /// Every phase, in order, covering `[0, final_time]`.
    pub segments: Vec<Segment>,
    /// Why the run stopped.
    pub stop_reason: StopReason,
    /// Time at which the run stopped, s.
    pub final_time: f64,
    /// State at `final_time` in the equilibrium point's frame.
    pub final_state: State,
    /// Stroke: largest hand deflection `|x_h − x_hd|` over the run, including the hand's
    /// free relaxation after a final separation, m; `None` when unbounded (a free hand
    /// that keeps drifting).
    pub stroke: Option<f64>,
    /// The capture sequence (docs/physics.md section 10), when the scenario has a grasp.
    /// The run's other fields describe the motion without the fingers: the contacts,
    /// outcome and stroke as if they never closed.
    pub capture: Option<crate::capture::Capture>,
    /// The engine's own record of the motion (traces, first-contact states, averages).
    pub(crate) detail: Detail,
}

/// Simulates every contact of a scenario until the target moves away for good, the run
/// comes to rest, the horizon ends or the contact bound is reached, through the engine of
/// its contact model ([`Scenario::law`]): the exact engine for the linear contact, the
/// Runge–Kutta engine for another law (whose `HuntCrossley`/`LankaraniNikravesh` forms
/// without a reference speed take the scenario's `v0`).
///
/// ```
/// use vmitune::{simulate, Scenario, SimulationSettings};
/// let sim = simulate(&Scenario::paper_fig5(), &SimulationSettings::default()).unwrap();
/// let first = &sim.contacts[0];
/// assert!((first.e_r.unwrap() + 0.5677).abs() < 5e-5);
/// ```
pub fn simulate(scenario: &Scenario, settings: &SimulationSettings) -> Result<Simulation> {
    simulate_with(EngineKind::of(scenario), scenario, settings)
}

/// Simulates only the first contact of a scenario (the metrics of Eq. 9 and its
/// extremes), without following the run further.
///
/// ```
/// use vmitune::{first_contact, Scenario, SimulationSettings};
/// let c = first_contact(&Scenario::paper_fig5(), &SimulationSettings::default()).unwrap();
/// assert!((c.duration.unwrap() - 0.0534).abs() < 1e-3);
/// ```
pub fn first_contact(scenario: &Scenario, settings: &SimulationSettings) -> Result<ContactRecord> {
    first_contact_with(EngineKind::of(scenario), scenario, settings)
}

/// The engines a scenario can be simulated with (`engine/`), named in reports as
/// [`EngineKind::as_str`] gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum EngineKind {
    /// The linear contact solved in closed form (`engine/exact.rs`).
    #[serde(rename = "exact")]
    Exact,
    /// The scenario's contact law integrated in contact by the adaptive Dormand–Prince
    /// 8(5,3) pair, the flights apart in closed form (`engine/runge_kutta.rs`); a scenario
    /// without a law gives the law of its linear contact.
    #[serde(rename = "runge-kutta")]
    RungeKutta,
    /// The realized hand of a sampled controller, exact between samples against the
    /// linear contact (`engine/sampled.rs`), through a non-linear law integrated in
    /// contact (`engine/sampled_law.rs`) ([`realize`]); not chosen by [`simulate`].
    #[serde(rename = "sampled")]
    Sampled,
}

named_enum!(EngineKind);

impl EngineKind {
    /// The engine's name in reports: `exact`, `runge-kutta`.
    pub fn as_str(&self) -> &'static str {
        match self {
            EngineKind::Exact => "exact",
            EngineKind::RungeKutta => "runge-kutta",
            EngineKind::Sampled => "sampled",
        }
    }

    /// The engine [`simulate`] uses for `scenario`: [`EngineKind::RungeKutta`] for a
    /// non-linear law, else [`EngineKind::Exact`].
    pub fn of(scenario: &Scenario) -> Self {
        if scenario.nonlinear_law().is_some() {
            EngineKind::RungeKutta
        } else {
            EngineKind::Exact
        }
    }
}

/// [`simulate`] through a chosen engine (e.g. the Runge–Kutta engine on a linear contact,
/// to check one engine against the other).
pub fn simulate_with(
    kind: EngineKind,
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<Simulation> {
    match kind {
        EngineKind::Exact => exact_run(scenario, settings, false),
        EngineKind::RungeKutta => {
            let (mut engine, law) = law_engine(scenario, settings)?;
            let run = drive(&mut engine, scenario, settings, false)?;
            let detail = Detail::RungeKutta(Box::new(LawDetail {
                force_law: engine.force_law(),
                first: engine.into_first_contact_steps(),
            }));
            Ok(run.into_simulation(&scenario.with_law(law), settings, detail))
        }
        EngineKind::Sampled => Ok(realize(scenario, settings)?.0),
    }
}

/// [`simulate`] for a report of how many contacts a run has, but of the first contact's
/// numbers alone: through the exact engine, the contacts after the first find no extremes
/// ([`ExactEngine::counting_later_contacts`]: their `peak_force` and `max_penetration`
/// are NaN, their `sticky` read from the samples alone, and the hand's stroke is not
/// watched in the flights after the first contact: `final.stroke` is then only the
/// largest `|x_h|` of the samples, phase ends and the first contact, which a row does not
/// print); through the other engines, the whole run. The first contact's record and its
/// averages are [`simulate`]'s, bit for bit; so is the number of contacts, except where
/// later contacts are rounding-level chatter, which the changed sampling of a later
/// contact may end differently.
pub(crate) fn simulate_counting_later_contacts(
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<Simulation> {
    match EngineKind::of(scenario) {
        EngineKind::Exact => exact_run(scenario, settings, true),
        kind => simulate_with(kind, scenario, settings),
    }
}

/// A whole run through the exact engine, keeping its contact roots for the first
/// contact's averages; the contacts after the first without their extremes if
/// `count_later` ([`ExactEngine::counting_later_contacts`]).
fn exact_run(
    scenario: &Scenario,
    settings: &SimulationSettings,
    count_later: bool,
) -> Result<Simulation> {
    let engine = exact_engine(scenario, settings)?.keeping_roots();
    let mut engine = if count_later {
        engine.counting_later_contacts()
    } else {
        engine
    };
    let run = drive(&mut engine, scenario, settings, false)?;
    let roots = engine.contact_roots();
    Ok(run.into_simulation(scenario, settings, Detail::Exact(roots)))
}

/// How the sampled loop realizes the impedance (docs/physics.md section 11), beside the
/// realized run of [`realize`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Realization {
    /// The control period `T`, s.
    pub period: f64,
    /// Spectral radius of the one-period map in contact.
    pub spectral_radius_contact: f64,
    /// Spectral radius of the one-period map apart (the hand, its command and the delay
    /// line).
    pub spectral_radius_apart: f64,
    /// The larger of the two.
    pub spectral_radius: f64,
    /// `spectral_radius ≤ 1 + 1e-9` (docs/physics.md section 11).
    pub stable: bool,
    /// The samples `t_k` in `[0, t_e)` of the realized first contact (`None` if it did
    /// not end).
    pub samples_in_first_contact: Option<u64>,
    /// Through a non-linear law: the stiffness `k_eq` (N/m, no damping) of the linear
    /// stand-in whose one-period map gives `spectral_radius_contact` (docs/physics.md
    /// section 11, "Through a non-linear law"); `None` for the linear contact.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_stand_in_stiffness: Option<f64>,
}

/// The realized run of a scenario with a controller ([`Scenario::controller`],
/// docs/physics.md section 11): the sampled impedance controller with its delay, servo
/// and the arm's mass, simulated exactly between samples by the same run driver as
/// [`simulate`] (each sample an event of it), and the loop's [`Realization`]. Through a
/// non-linear law the contact is integrated by the Runge–Kutta pair
/// ([`realize_through`]); no grasp. The run's [`Simulation::trace`] and
/// [`Simulation::first_contact_averages`] are not available (refused, or undefined).
///
/// ```
/// use vmitune::{realize, Controller, Scenario, SimulationSettings};
/// let fig5 = Scenario::paper_fig5();
/// let s = fig5.with_controller(Some(Controller::new(1e4)));
/// let (run, loop_) = realize(&s, &SimulationSettings::default()).unwrap();
/// // At 10 kHz the realized e_R is within a few 1e-3 of the ideal −0.5677.
/// assert!((run.contacts[0].e_r.unwrap() + 0.5677).abs() < 5e-3);
/// assert!(loop_.stable);
/// ```
pub fn realize(
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<(Simulation, Realization)> {
    match scenario.nonlinear_law() {
        None => {
            let engine = sampled_engine(scenario, settings)?;
            realize_with(Realization::of(&engine)?, engine, scenario, settings)
        }
        Some(law) => realize_through(law, scenario, settings),
    }
}

/// [`realize`] with the contact integrated through `law` by the Runge–Kutta pair
/// (docs/physics.md section 11, "Through a non-linear law"): a scenario's non-linear law,
/// or, to check one engine against the other, the law of its linear contact
/// ([`Scenario::contact_law`]), which [`realize`] solves by the matrix exponential.
pub fn realize_through(
    law: &crate::contact_law::ContactLaw,
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<(Simulation, Realization)> {
    let engine = sampled_law_engine(law, scenario, settings)?;
    let realization = Realization::of_law(&engine)?;
    realize_with(realization, engine, scenario, settings)
}

/// [`realize`] through a given engine, whose loop is `realization`.
fn realize_with<E: Engine>(
    mut realization: Realization,
    mut engine: E,
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<(Simulation, Realization)> {
    let sim = realized_run(&mut engine, realization.stable, scenario, settings)?.into_simulation(
        scenario,
        settings,
        Detail::Sampled,
    );
    let phase = scenario.controller.map_or(0.0, |c| c.phase);
    realization.samples_in_first_contact = sim.first_contact().end.map(|te| {
        let x = te / realization.period - phase;
        if x > 0.0 { x.ceil() as u64 } else { 0 }
    });
    Ok((sim, realization))
}

/// The realized run of `engine` (a sampled engine, or one that wraps it), whose loop is
/// `stable` or not: an unstable loop is followed to the end of its first contact only,
/// since after it the hand's motion grows without bound.
fn realized_run<E: Engine>(
    engine: &mut E,
    stable: bool,
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<Run> {
    if stable {
        return drive(engine, scenario, settings, false);
    }
    let mut run = drive(engine, scenario, settings, true)?;
    run.contacts = run.first.take().into_iter().collect();
    run.stop_reason = StopReason::Unstable;
    run.stroke = None;
    Ok(run)
}

impl Realization {
    /// The one-period maps' spectral radii of `engine`'s loop, without a run
    /// (`samples_in_first_contact` is `None`).
    fn of(engine: &crate::engine::sampled::SampledEngine) -> Result<Self> {
        let (contact, apart) = engine.realization()?;
        let radius = contact.max(apart);
        Ok(Realization {
            period: engine.period(),
            spectral_radius_contact: contact,
            spectral_radius_apart: apart,
            spectral_radius: radius,
            stable: radius <= crate::engine::sampled::STABLE_RADIUS,
            samples_in_first_contact: None,
            contact_stand_in_stiffness: None,
        })
    }

    /// [`Realization::of`] the realized hand through a law: its stand-in's maps.
    fn of_law(engine: &crate::engine::sampled_law::SampledLawEngine) -> Result<Self> {
        Ok(Realization {
            contact_stand_in_stiffness: engine.stand_in_stiffness(),
            ..Realization::of(engine.linear())?
        })
    }
}

/// The [`Realization`] of a scenario's controller without its run
/// (`samples_in_first_contact` is `None`): the one-period maps' spectral radii.
pub fn realization(scenario: &Scenario, settings: &SimulationSettings) -> Result<Realization> {
    match scenario.nonlinear_law() {
        None => Realization::of(&sampled_engine(scenario, settings)?),
        Some(law) => Realization::of_law(&sampled_law_engine(law, scenario, settings)?),
    }
}

/// The realized hand's engine of a scenario with a controller, validated.
fn sampled_engine(
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<crate::engine::sampled::SampledEngine> {
    check_realizable(scenario, settings)?;
    crate::engine::sampled::SampledEngine::new(scenario, settings.horizon)
}

/// The checks of a realized run: the scenario and the settings valid.
fn check_realizable(scenario: &Scenario, settings: &SimulationSettings) -> Result<()> {
    scenario.validate()?;
    settings.validate()?;
    Ok(())
}

/// The realized hand's engine through `law` of a scenario with a controller, validated
/// (no grasp: the realized capture sequence is the linear contact's), its stand-in the
/// scenario's [`linear_stand_in`].
fn sampled_law_engine(
    law: &crate::contact_law::ContactLaw,
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<crate::engine::sampled_law::SampledLawEngine> {
    check_realizable(scenario, settings)?;
    if scenario.grasp.is_some() {
        return Err(crate::Error::invalid(
            "grasp",
            "given",
            format!(
                "no grasp with a controller through the {} law: the capture sequence of a \
                 realized hand is modelled for the linear contact only (docs/physics.md \
                 section 11)",
                law.name()
            ),
        ));
    }
    let (stand_in, k_eq) = linear_stand_in(scenario)?;
    crate::engine::sampled_law::SampledLawEngine::new(
        scenario,
        law,
        (&stand_in, k_eq),
        settings.horizon,
    )
}

/// The horizon a run of `scenario` with `settings` has (s): the one given, or the
/// automatic one of its engine ([`AUTO_HORIZON_FACTOR`] times its slowest time scale).
pub fn run_horizon(scenario: &Scenario, settings: &SimulationSettings) -> Result<f64> {
    run_horizon_with(EngineKind::of(scenario), scenario, settings)
}

/// [`run_horizon`] through a chosen engine (as [`simulate_with`] runs it).
pub fn run_horizon_with(
    kind: EngineKind,
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<f64> {
    if let Some(h) = settings.horizon {
        return Ok(h);
    }
    Ok(match kind {
        EngineKind::Exact => exact_engine(scenario, settings)?.horizon(),
        EngineKind::RungeKutta => law_engine(scenario, settings)?.0.horizon(),
        EngineKind::Sampled => match scenario.nonlinear_law() {
            None => sampled_engine(scenario, settings)?.horizon(),
            Some(law) => sampled_law_engine(law, scenario, settings)?.horizon(),
        },
    })
}

/// [`first_contact`] through a chosen engine.
pub fn first_contact_with(
    kind: EngineKind,
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<ContactRecord> {
    let run = match kind {
        EngineKind::Exact => drive(
            &mut exact_engine(scenario, settings)?,
            scenario,
            settings,
            true,
        )?,
        EngineKind::RungeKutta => drive(
            &mut law_engine(scenario, settings)?.0,
            scenario,
            settings,
            true,
        )?,
        EngineKind::Sampled => match scenario.nonlinear_law() {
            None => drive(
                &mut sampled_engine(scenario, settings)?,
                scenario,
                settings,
                true,
            )?,
            Some(law) => drive(
                &mut sampled_law_engine(law, scenario, settings)?,
                scenario,
                settings,
                true,
            )?,
        },
    };
    Ok(run
        .first
        .expect("a first-only run returns when its first contact closes"))
}

/// The first contact alone through the Runge–Kutta engine ([`first_contact_with`]) with
/// its impulse- and energy-based averages of Eq. (14) over the simulated contact: the same,
/// to the bit, as the first contact of [`simulate_with`]'s run and its
/// [`Simulation::first_contact_averages`], without following the run further.
pub fn law_first_contact(
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<(ContactRecord, crate::virtual_mass::Averages)> {
    let mut engine = law_engine(scenario, settings)?.0;
    let horizon = engine.horizon();
    let run = drive(&mut engine, scenario, settings, true)?;
    let first = run
        .first
        .expect("a first-only run returns when its first contact closes");
    let steps = engine.into_first_contact_steps();
    let averages = law_averages(scenario, horizon, &first, &steps);
    Ok((first, averages))
}

/// The averages of Eqs. (14) and (17) over the first contact `c` of a run through the
/// Runge–Kutta engine from its steps `steps` — and, where they show the hand reversing
/// in the first step, one in `σ = sqrt(τ)`, from the first contact integrated in time
/// alone, which then decides (docs/physics.md section 8): from rest the hand's velocity
/// rises from 0 as a power of `σ` that the first step's interpolant follows only to its
/// accuracy.
/// `horizon`: the run's, s.
fn law_averages(
    scenario: &Scenario,
    horizon: f64,
    c: &ContactRecord,
    steps: &[crate::engine::runge_kutta::Kept],
) -> crate::virtual_mass::Averages {
    use crate::engine::runge_kutta::first_contact_averages;
    // The averages, and whether the hand's velocity dipped in the first step, in `σ`.
    let of = |c: &ContactRecord, steps: &[crate::engine::runge_kutta::Kept]| {
        let mut dips = false;
        let averages = averages_over(c, |duration| {
            let (averages, dip) = first_contact_averages(steps, &scenario.hand, duration);
            dips = dip;
            averages
        });
        (averages, dips)
    };
    let (averages, dips) = of(c, steps);
    if !dips {
        return averages;
    }
    let settings = SimulationSettings::default().horizon(Some(horizon));
    let in_time = law_engine(scenario, &settings).and_then(|(engine, _)| {
        let mut engine = engine.in_time_only();
        let run = drive(&mut engine, scenario, &settings, true)?;
        Ok((run.first, engine.into_first_contact_steps()))
    });
    match in_time {
        Ok((Some(first), steps)) => match of(&first, &steps).0 {
            a if a.impulse.is_ok() => a,
            _ => averages,
        },
        _ => averages,
    }
}

/// The averages of Eq. (14) over a first contact `c` by `averages(duration)`: undefined
/// when it did not end or was sticky.
fn averages_over(
    c: &ContactRecord,
    averages: impl FnOnce(f64) -> crate::virtual_mass::Averages,
) -> crate::virtual_mass::Averages {
    use crate::virtual_mass::{Averages, Undefined};
    let Some(duration) = c.duration else {
        return Averages::undefined(Undefined::ContactNotEnded);
    };
    if c.sticky {
        return Averages::undefined(Undefined::HandReverses);
    }
    averages(duration)
}

// Inlined, so that the engine (half a kilobyte: two phase matrices and the scenario) is
// built where the run uses it rather than copied there (callgrind: about 115 fewer instructions of
// a first contact's 8 400).
#[inline(always)]
fn exact_engine(scenario: &Scenario, settings: &SimulationSettings) -> Result<ExactEngine> {
    if let Some(law) = scenario.nonlinear_law() {
        return Err(crate::Error::invalid(
            "engine",
            EngineKind::Exact.as_str(),
            format!(
                "a linear contact: the exact engine cannot simulate contact law {} (use {})",
                law.name(),
                EngineKind::RungeKutta.as_str()
            ),
        ));
    }
    scenario.validate()?;
    settings.validate()?;
    Ok(ExactEngine::new(scenario, settings.horizon))
}

fn law_engine<'o>(
    scenario: &Scenario,
    settings: &SimulationSettings,
) -> Result<(LawEngine<'o>, crate::contact_law::ContactLaw)> {
    let law = scenario.contact_law();
    LawEngine::check_scenario(scenario)?;
    settings.validate()?;
    Ok((LawEngine::new(scenario, &law, settings.horizon)?, law))
}

/// The impedance-matching boundary of a scenario's contact model (Eqs. 28–29 with the
/// restitution `e` of its free collision at `v0`): the measured `e` when the contact
/// gives one; else the closed form of the linear contact
/// ([`crate::restitution::matching_boundary`]), or the fixed point of simulated free
/// collisions through a non-linear law ([`crate::engine::runge_kutta::matching_boundary`]).
pub fn boundary_of(scenario: &Scenario) -> Result<crate::restitution::Boundary> {
    let (c, mt) = (&scenario.contact, scenario.target.mass);
    match scenario.nonlinear_law() {
        Some(law) if c.restitution.is_none() => crate::engine::runge_kutta::matching_boundary(
            law,
            c.separation,
            mt,
            scenario.target.approach_speed,
        ),
        _ => Ok(crate::restitution::matching_boundary(c, mt)),
    }
}

/// The linear stand-in of a scenario's contact model, for what is linear by construction
/// (the half-sine prediction of the virtual mass, Eqs. 18–27, and the linear fields the
/// reports echo): `(stand-in, Some(k_eq))` under a non-linear law, the stand-in's `k_c`
/// the law's equivalent stiffness `k_eq` at the scenario's reduced mass and `v0`
/// ([`crate::collision::equivalent_contact_stiffness`]) and `d_c = 0`;
/// `(the scenario, None)` for the linear contact. Refused, naming `contact.law`, when
/// `k_eq` falls outside the linear stiffness range.
pub fn linear_stand_in(scenario: &Scenario) -> Result<(Scenario, Option<f64>)> {
    let Some(law) = scenario.nonlinear_law() else {
        return Ok((*scenario, None));
    };
    let k = crate::engine::runge_kutta::equivalent_contact_stiffness(
        law,
        scenario.reduced_mass(),
        scenario.target.approach_speed,
    )?;
    let mut linear = *scenario;
    linear.contact.stiffness = k;
    linear.contact.damping = 0.0;
    linear.law = None;
    Ok((linear, Some(k)))
}

/// What the driver found: everything of a [`Simulation`] but the scenario and the
/// engine's own detail.
struct Run {
    horizon: f64,
    contacts: Vec<ContactRecord>,
    /// With `first_only`: the first contact, not in `contacts`.
    first: Option<ContactRecord>,
    segments: Vec<Segment>,
    stop_reason: StopReason,
    final_time: f64,
    final_state: State,
    stroke: Option<f64>,
    grasp: Option<crate::capture::GraspRecord>,
}

impl Run {
    /// The run of a first contact alone, which closed at `t` with state `x`.
    fn first(horizon: f64, record: ContactRecord, t: f64, x: State) -> Self {
        Run {
            horizon,
            contacts: Vec::new(),
            first: Some(record),
            segments: Vec::new(),
            stop_reason: StopReason::Horizon,
            final_time: t,
            final_state: x,
            stroke: None,
            grasp: None,
        }
    }

    fn into_simulation(
        self,
        scenario: &Scenario,
        settings: &SimulationSettings,
        detail: Detail,
    ) -> Simulation {
        Simulation {
            scenario: *scenario,
            horizon: self.horizon,
            max_contacts: settings.max_contacts,
            contacts: self.contacts,
            segments: self.segments,
            stop_reason: self.stop_reason,
            final_time: self.final_time,
            final_state: self.final_state,
            stroke: self.stroke,
            capture: self.grasp.map(|g| {
                let (mt, v0) = (scenario.target.mass, scenario.target.approach_speed);
                match (&detail, scenario.controller) {
                    // The realized hand's catch and held loop (docs/physics.md section 11).
                    (Detail::Sampled, Some(c)) => crate::capture::Capture::realized(
                        &g,
                        &scenario.hand,
                        &c,
                        mt,
                        v0,
                        STOP_TOLERANCE * v0,
                    ),
                    _ => crate::capture::Capture::new(&g, &scenario.hand, mt, STOP_TOLERANCE * v0),
                }
            }),
            detail,
        }
    }
}

/// The run driver: the phases of a run through `engine`, from the first contact's start
/// (`[x_h, δ, ẋ_h, δ̇] = [0, 0, 0, v0]`, in contact) until an end of docs/physics.md
/// section 2; with `first_only`, until the first contact closes. A contact opens when a
/// phase apart ends in an event and closes when a phase in contact ends in one leading
/// apart (or the run stops in it); its record takes the extremes the engine watched over
/// all its phases.
fn drive<E: Engine>(
    engine: &mut E,
    scenario: &Scenario,
    settings: &SimulationSettings,
    first_only: bool,
) -> Result<Run> {
    let u = scenario.equilibrium_velocity;
    let v0 = scenario.target.approach_speed;
    let horizon = engine.horizon();
    let mut y: Y = [0.0, 0.0, 0.0, v0];
    let mut t = 0.0;
    let mut mode = Mode::Active;
    let mut contacts: Vec<ContactRecord> = Vec::new();
    let mut segments: Vec<Segment> = Vec::new();
    let mut stroke = 0.0f64;
    // The open contact's start time and state, its duration so far (the sum of its
    // phases' own durations, [`Engine::DURATION_FROM_CLOCK`]), and the extremes watched.
    let mut open: (f64, Y) = (0.0, y);
    let mut elapsed = 0.0;
    let mut watch = Watch::default();
    // The capture sequence (docs/physics.md section 10): the capture depth while the
    // window's end is still ahead, the closing time while it is, and what was found.
    let mut grasp = GraspWatch::new(scenario.grasp.filter(|_| !first_only));
    let stop_reason;
    loop {
        let window = horizon - t;
        let mut search = if mode == Mode::Free {
            window.min(engine.reach_time(&y))
        } else {
            window
        };
        // A sampled controller's sample (docs/physics.md section 11) ends the phase too;
        // the phase after it goes on in the same mode.
        let mut sample_at = None;
        if let Some(ts) = engine.next_sample() {
            if ts <= t {
                y = engine.sample(&y, mode.in_contact());
                continue;
            }
            if ts - t < search {
                (search, sample_at) = (ts - t, Some(ts));
            }
        }
        let before = watch;
        let end = engine.phase(mode, t, &y, search, contacts.is_empty(), None, &mut watch)?;
        let (tau, ye, next) = match end {
            PhaseEnd::Event { tau, y, next } => (tau, y, Some(next)),
            PhaseEnd::Window { y } if sample_at.is_some() => (search, y, Some(mode)),
            PhaseEnd::Window { y } => (search, y, None),
            PhaseEnd::AtRest { tau, y } => (tau, y, None),
            // Not asked for here (no capture depth); were it reported, the bodies are
            // still apart and the phase goes on.
            PhaseEnd::Gap { tau, y } => (tau, y, Some(Mode::Free)),
        };
        // The capture sequence's events in this phase come from the same phase propagated
        // again (apart with the capture depth watched; only up to the closing), so that
        // the run itself stays, to the bit, the run without fingers.
        if mode == Mode::Free
            && let Some(depth) = grasp.depth
        {
            let mut scratch = before;
            match engine.side_phase(mode, t, &y, tau, Some(depth), &mut scratch) {
                Ok(PhaseEnd::Gap { tau: tg, .. }) if tg <= tau => grasp.window_ends(t + tg),
                Ok(_) => {}
                Err(_) => grasp.unlocated(),
            }
        }
        if let Some(tc) = grasp.closing.filter(|&tc| tc <= t + tau) {
            let so_far = stroke.max(y[0].abs());
            if tc >= t + tau {
                grasp.closes(
                    &ye,
                    so_far.max(watch.stroke).max(ye[0].abs()),
                    engine.controller_state(),
                );
            } else {
                let mut cut = before;
                match engine.side_phase(mode, t, &y, tc - t, None, &mut cut) {
                    // At the closing, or at an event within rounding of it.
                    Ok(
                        PhaseEnd::Window { y: at }
                        | PhaseEnd::Event { y: at, .. }
                        | PhaseEnd::Gap { y: at, .. }
                        | PhaseEnd::AtRest { y: at, .. },
                    ) => grasp.closes(
                        &at,
                        so_far.max(cut.stroke).max(at[0].abs()),
                        engine.controller_state(),
                    ),
                    Err(_) => grasp.closing = None,
                }
            }
        }
        stroke = stroke.max(watch.stroke).max(y[0].abs());
        if mode == Mode::Free && !first_only && E::SEGMENTS {
            segments.push(Segment {
                start: t,
                end: t + tau,
                state: to_state(&y),
                in_contact: false,
            });
        }
        if mode.in_contact() {
            elapsed += tau;
        }
        if mode.in_contact() && next.is_none_or(|m| m == Mode::Free) {
            let (t0, y0) = open;
            let ended = next.is_some();
            // Target velocities relative to u before and after: ẋ_t = ẋ_h + δ̇.
            let (vt0, vt1) = (y0[2] + y0[3], ye[2] + ye[3]);
            let (peak_force, max_penetration) = engine.contact_extremes(&y0, &watch);
            let record = ContactRecord {
                start: t0,
                end: ended.then_some(t + tau),
                duration: ended.then_some(if E::DURATION_FROM_CLOCK {
                    t + tau - t0
                } else {
                    elapsed
                }),
                e_r: ended.then(|| -vt1 / vt0),
                target_velocity_before: vt0 + u,
                target_velocity_after: ended.then_some(vt1 + u),
                hand_velocity_before: y0[2] + u,
                hand_velocity_after: ended.then_some(ye[2] + u),
                peak_force,
                max_penetration,
                sticky: watch.sticky,
                relative: RelativeVelocities {
                    hand_before: y0[2],
                    target_before: vt0,
                    target_after: ended.then_some(vt1),
                    hand_after: ended.then_some(ye[2]),
                },
            };
            if first_only {
                // The first contact alone: no list (no allocation) for it.
                return Ok(Run::first(horizon, record, t + tau, to_state(&ye)));
            }
            contacts.push(record);
            if E::SEGMENTS {
                segments.push(Segment {
                    start: t0,
                    end: t + tau,
                    state: to_state(&y0),
                    in_contact: true,
                });
            }
            watch = Watch {
                stroke: watch.stroke,
                ..Watch::default()
            };
        }
        t += tau;
        y = ye;
        if let (Some(ts), PhaseEnd::Window { .. }) = (sample_at, end) {
            // On the sample's own clock, not the sum of the phases' durations.
            t = ts;
            y = engine.sample(&y, mode.in_contact());
        }
        let Some(next) = next else {
            stop_reason = match end {
                PhaseEnd::AtRest { .. } => StopReason::AtRest,
                _ if mode == Mode::Free && search < window => StopReason::Separated,
                _ => StopReason::Horizon,
            };
            break;
        };
        if mode == Mode::Free && next.in_contact() {
            if contacts.len() >= settings.max_contacts {
                stop_reason = StopReason::MaxContacts;
                break;
            }
            open = (t, y);
            elapsed = 0.0;
        }
        mode = next;
    }
    let final_state = to_state(&y);
    // The stroke of the run without fingers, before the free motion below moves a sampled
    // controller on.
    let run_stroke = stroke;
    let stroke = match stop_reason {
        StopReason::Separated => engine.free_sup(&y).map(|s| s.max(stroke)),
        _ => Some(stroke),
    };
    // Apart for good: the window's end and the closing may still be ahead, in the free
    // motion after the run (no contact can come, `reach_time`), followed past the horizon
    // as far as a design can ask: to `(1 + MAX_TIME_MARGIN)·t_c` (a window open until then
    // meets `W ≥ (1 + μ)·t_c` for every time margin accepted), at most MAX_HORIZON, and
    // no further than a time by which the gap has certainly passed the capture depth
    // (`gap_time`).
    if stop_reason == StopReason::Separated && grasp.pending() {
        let stroke = run_stroke;
        let needed = grasp.grasp.map_or(0.0, |g| {
            (1.0 + crate::grasp::MAX_TIME_MARGIN) * g.closing_end()
        });
        let gap_by = grasp
            .depth
            .and_then(|d| engine.gap_time(&y, d))
            .map_or(f64::INFINITY, |s| t + s);
        let end = horizon
            .max(needed.min(gap_by))
            .max(grasp.closing.unwrap_or(0.0))
            .min(MAX_HORIZON);
        let (mut t, mut y, mut tail) = (t, y, Watch::default());
        while grasp.pending() && t < end {
            let mut search = end - t;
            let mut closing = grasp.closing.is_some_and(|tc| tc - t <= search);
            if closing {
                search = grasp.closing.map_or(search, |tc| tc - t);
            }
            // A sampled controller keeps sampling (docs/physics.md section 11): its samples
            // end these phases too; one at the closing itself comes after the catch.
            let mut sample_at = None;
            if let Some(ts) = engine.next_sample() {
                if ts <= t {
                    y = engine.sample(&y, false);
                    continue;
                }
                if ts - t < search {
                    (search, sample_at, closing) = (ts - t, Some(ts), false);
                }
            }
            match engine.side_phase(Mode::Free, t, &y, search, grasp.depth, &mut tail) {
                Ok(PhaseEnd::Gap { tau, y: ye }) => {
                    grasp.window_ends(t + tau);
                    (t, y) = (t + tau, ye);
                }
                Ok(PhaseEnd::Window { y: ye }) if closing => {
                    grasp.closes(
                        &ye,
                        stroke.max(tail.stroke).max(ye[0].abs()),
                        engine.controller_state(),
                    );
                    (t, y) = (t + search, ye);
                }
                Ok(PhaseEnd::Window { y: ye }) if sample_at.is_some() => {
                    (t, y) = (sample_at.unwrap_or(t + search), ye);
                }
                Ok(_) => break,
                Err(_) => {
                    if grasp.depth.is_some() {
                        grasp.unlocated();
                    }
                    break;
                }
            }
        }
    }
    let grasp = grasp.record(
        stop_reason,
        &final_state,
        run_stroke,
        engine.controller_state(),
    );
    Ok(Run {
        horizon,
        contacts,
        first: None,
        segments,
        stop_reason,
        final_time: t,
        final_state,
        stroke,
        grasp,
    })
}

/// The run driver's record of the capture sequence while the run goes on.
struct GraspWatch {
    grasp: Option<crate::grasp::Grasp>,
    /// The capture depth `D`, m, while the window's end is still ahead.
    depth: Option<f64>,
    /// The closing `t_c`, s, while it is still ahead.
    closing: Option<f64>,
    window: Option<f64>,
    /// A side propagation looking for the window's end ran out of its sampling budget.
    lost: bool,
    at_closing: Option<(State, f64)>,
    /// The controller's state at the closing (a realized hand's run).
    controller: Option<crate::capture::ControllerState>,
}

impl GraspWatch {
    fn new(grasp: Option<crate::grasp::Grasp>) -> Self {
        GraspWatch {
            grasp,
            depth: grasp.map(|g| g.capture_depth),
            closing: grasp.map(|g| g.closing_end()),
            window: None,
            lost: false,
            at_closing: None,
            controller: None,
        }
    }

    /// The window's end could not be located (a side propagation's budget ran out).
    fn unlocated(&mut self) {
        self.lost = true;
        self.depth = None;
    }

    fn pending(&self) -> bool {
        self.depth.is_some() || self.closing.is_some()
    }

    /// The gap reached the capture depth at run time `t`.
    fn window_ends(&mut self, t: f64) {
        self.window = Some(t);
        self.depth = None;
    }

    /// The closing, with state `y` there, the stroke of the motion before it and the
    /// controller's state there (a realized hand's run).
    fn closes(&mut self, y: &Y, stroke: f64, controller: Option<crate::capture::ControllerState>) {
        self.at_closing = Some((to_state(y), stroke));
        self.controller = controller;
        self.closing = None;
    }

    /// What was found, once the run (and the free motion after it) stopped for
    /// `reason` with final state `x`, the run's stroke so far `stroke` (m) and the
    /// controller's state at its end.
    fn record(
        mut self,
        reason: StopReason,
        x: &State,
        stroke: f64,
        controller: Option<crate::capture::ControllerState>,
    ) -> Option<crate::capture::GraspRecord> {
        use crate::capture::OpenWindow;
        let grasp = self.grasp?;
        if self.closing.is_some() && reason == StopReason::AtRest {
            // At rest in contact (every velocity below 1e-12 of its scale): so it stays.
            self.at_closing = Some((*x, stroke.max(x[0].abs())));
            self.controller = controller;
        }
        let window = self.window.ok_or(match reason {
            _ if self.lost => OpenWindow::Unlocated,
            StopReason::AtRest => OpenWindow::HeldInContact,
            StopReason::Separated => OpenWindow::WithinDepth,
            StopReason::Horizon | StopReason::Unstable => OpenWindow::Horizon,
            StopReason::MaxContacts => OpenWindow::MaxContacts,
        });
        Some(crate::capture::GraspRecord {
            grasp,
            window,
            at_closing: self.at_closing,
            controller: self.controller,
        })
    }
}

/// What an engine keeps of a run beyond the [`Simulation`]'s common fields, for the
/// methods that re-evaluate its motion.
// The exact run is the common, hot case: boxing its roots would allocate once per run.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Detail {
    /// The exact engine: every segment's state gives the closed form; with the contact
    /// phases' roots where the run had a contact.
    Exact(Option<crate::phase::ContactRoots>),
    /// The Runge–Kutta engine.
    RungeKutta(Box<LawDetail>),
    /// The realized hand's engine ([`realize`]): no closed form per segment.
    Sampled,
}

/// The Runge–Kutta engine's run detail.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LawDetail {
    /// The law resolved at the scenario's `v0` (Eq. 2 coefficients).
    force_law: ForceLaw,
    /// The first contact's integrator steps (dense output).
    first: Vec<Kept>,
}

/// The automatic trace step of a run whose first contact lasted `first_duration` (`None`
/// if it did not end) and which ended at `final_time`, s: a fiftieth of the first
/// contact (of the run when the contact did not end), but no shorter than
/// `final_time / (MAX_TRACE_ROWS/2)`. A run has at most `2·MAX_MAX_CONTACTS + 1`
/// segments, whose ends take `2·segments < MAX_TRACE_ROWS/2` rows, so the trace stays
/// within [`MAX_TRACE_ROWS`] and [`Simulation::trace`] accepts the step whatever the run
/// (a first contact of 1e-17 s in a run of 1e-12 s asked for 1.8e7 rows). A run that
/// lasted no time at all gets the longest step accepted.
pub fn auto_trace_step(first_duration: Option<f64>, final_time: f64) -> f64 {
    let step = (first_duration.unwrap_or(final_time) / 50.0)
        .max(final_time / (MAX_TRACE_ROWS / 2) as f64)
        .min(MAX_HORIZON);
    if step > 0.0 { step } else { MAX_HORIZON }
}

impl Simulation {
    /// The first contact, which every run has.
    pub fn first_contact(&self) -> &ContactRecord {
        &self.contacts[0]
    }

    /// Final target velocity in the approach frame, m/s.
    pub fn final_target_velocity(&self) -> f64 {
        self.final_state[3] + self.scenario.equilibrium_velocity
    }

    /// Final hand velocity in the approach frame, m/s.
    pub fn final_hand_velocity(&self) -> f64 {
        self.final_state[2] + self.scenario.equilibrium_velocity
    }

    /// The outcome of the run.
    pub fn outcome(&self) -> Outcome {
        match self.stop_reason {
            StopReason::Horizon | StopReason::MaxContacts | StopReason::Unstable => {
                Outcome::Horizon
            }
            StopReason::Separated | StopReason::AtRest => {
                let w = self.final_state[3];
                let tol = STOP_TOLERANCE * self.scenario.target.approach_speed;
                if w < -tol {
                    Outcome::Bounced
                } else if w > tol {
                    Outcome::Pushing
                } else {
                    Outcome::Stopped
                }
            }
        }
    }

    /// The first contact's classification, `None` if it did not end.
    pub fn classification(&self) -> Option<Classification> {
        self.first_contact().e_r.map(Classification::from_e_r)
    }

    /// The state (equilibrium point's frame) at time `t` (s, from the run's start) of the
    /// first contact: the closed form of the exact engine, the dense output of the
    /// Runge–Kutta engine (`None` outside the first contact).
    pub fn first_contact_state(&self, t: f64) -> Option<State> {
        match &self.detail {
            Detail::Exact(_) => Some(crate::engine::exact::first_contact_state(
                &self.scenario,
                &self.segments[0],
                t,
            )),
            Detail::RungeKutta(d) => {
                let c = self.first_contact();
                let end = c.end.unwrap_or(self.final_time);
                if !(c.start..=end).contains(&t) {
                    return None;
                }
                crate::engine::runge_kutta::state_in(&d.first, t)
            }
            Detail::Sampled => None,
        }
    }

    /// The law the run went through, resolved at `v0` (Eq. 2 coefficients); `None` for
    /// the exact engine's linear contact.
    pub fn force_law(&self) -> Option<ForceLaw> {
        match &self.detail {
            Detail::Exact(_) | Detail::Sampled => None,
            Detail::RungeKutta(d) => Some(d.force_law),
        }
    }

    /// The engine that ran.
    pub fn engine(&self) -> EngineKind {
        match &self.detail {
            Detail::Exact(_) => EngineKind::Exact,
            Detail::RungeKutta(_) => EngineKind::RungeKutta,
            Detail::Sampled => EngineKind::Sampled,
        }
    }

    /// The first contact's simulated virtual mass (Eq. 11 inverted) with restitution `e`,
    /// from the velocities relative to the equilibrium point
    /// ([`ContactRecord::virtual_mass`]): the same for every `u`.
    pub fn first_contact_virtual_mass(&self, e: f64) -> crate::virtual_mass::Vmi {
        self.first_contact()
            .virtual_mass(self.scenario.target.mass, e)
    }

    /// The impulse- (Eq. 14) and energy-based (Eq. 17) virtual masses over the first
    /// contact, from its simulated motion: the exact state and force
    /// (`engine/exact.rs`), or the Runge–Kutta engine's dense output
    /// (`engine/runge_kutta.rs`).
    pub fn first_contact_averages(&self) -> crate::virtual_mass::Averages {
        let c = self.first_contact();
        match &self.detail {
            Detail::Exact(roots) => averages_over(c, |duration| {
                crate::engine::exact::first_contact_averages(
                    &self.scenario,
                    // Not if the public `scenario` was changed since the run.
                    roots.as_ref().filter(|r| r.is_of(&self.scenario)),
                    &self.segments[0].state,
                    duration,
                )
            }),
            Detail::RungeKutta(d) => law_averages(&self.scenario, self.horizon, c, &d.first),
            Detail::Sampled => {
                crate::virtual_mass::Averages::undefined(crate::virtual_mass::Undefined::NotKept)
            }
        }
    }

    /// The automatic step of [`Simulation::trace`], which it always accepts
    /// ([`auto_trace_step`]).
    pub fn auto_trace_step(&self) -> f64 {
        auto_trace_step(self.first_contact().duration, self.final_time)
    }

    /// A trace sampled every `step` seconds, with the exact event times added (a contact
    /// end appears twice: in contact, then apart): the closed form of the exact engine,
    /// or the Runge–Kutta engine's dense output (re-running the deterministic
    /// integration).
    pub fn trace(&self, step: f64) -> Result<Vec<TraceRow>> {
        check_range("trace_step", step, 0.0, true, MAX_HORIZON, "s")?;
        let rows = self.final_time / step + 2.0 * self.segments.len() as f64;
        if rows > MAX_TRACE_ROWS as f64 {
            return Err(crate::Error::invalid(
                "trace_step",
                crate::error::number(step),
                format!(
                    "at least {} s: the run lasts {} s and a trace is limited to {MAX_TRACE_ROWS} rows",
                    crate::error::number(
                        self.final_time
                            / (MAX_TRACE_ROWS as f64 - 2.0 * self.segments.len() as f64).max(1.0)
                    ),
                    crate::error::number(self.final_time)
                ),
            ));
        }
        match &self.detail {
            Detail::Exact(_) => Ok(crate::engine::exact::trace(
                &self.scenario,
                &self.segments,
                step,
            )),
            Detail::RungeKutta(d) => {
                let settings = SimulationSettings::default()
                    .horizon(Some(self.horizon))
                    .max_contacts(self.max_contacts);
                let law = self.scenario.contact_law();
                let mut out = Vec::new();
                let mut observer = TraceObserver::new(step, &self.scenario, d.force_law, &mut out);
                let mut see = |p: crate::engine::runge_kutta::Piece<'_>| observer.see(p);
                let mut engine =
                    LawEngine::new(&self.scenario, &law, settings.horizon)?.with_observer(&mut see);
                // The run without the fingers' side propagations: the same run, traced once.
                drive(
                    &mut engine,
                    &self.scenario.with_grasp(None),
                    &settings,
                    false,
                )?;
                Ok(out)
            }
            Detail::Sampled => self.realized_trace(step, self.final_time),
        }
    }

    /// The trace of a realized run ([`realize`]) every `step` seconds over `[0, until]`,
    /// with every phase's start and end and the commanded velocity `v_c`, continued past
    /// the run's end in the free motion after a final separation (docs/physics.md
    /// section 11, the realized trace), re-running the deterministic run. `until` past
    /// the end of a run that did not separate is refused.
    pub(crate) fn realized_trace(&self, step: f64, until: f64) -> Result<Vec<TraceRow>> {
        check_range("trace_step", step, 0.0, true, MAX_HORIZON, "s")?;
        let number = crate::error::number;
        let past = until > self.final_time;
        if past && self.stop_reason != StopReason::Separated {
            return Err(crate::Error::invalid(
                "until",
                number(until),
                format!(
                    "at most the realized run's end, {} s: it ended {} and only a run that \
                     separated is continued in its free motion",
                    number(self.final_time),
                    match self.stop_reason {
                        StopReason::AtRest => "at rest in contact",
                        StopReason::Horizon => "at its horizon",
                        StopReason::MaxContacts => "at the contact bound",
                        StopReason::Unstable => "after its first contact (an unstable loop)",
                        StopReason::Separated => "separated",
                    }
                ),
            ));
        }
        let Some(controller) = self.scenario.controller else {
            return Err(crate::Error::Missing {
                field: "controller".into(),
                hint: "a realized run's trace needs its controller".into(),
            });
        };
        if let Some(law) = self.scenario.nonlinear_law() {
            return Err(crate::Error::invalid(
                "trace",
                format!("of a realized run through the {} law", law.name()),
                "a realized run through the linear contact: the trace of one through a \
                 non-linear law is not drawn yet (docs/physics.md section 11)",
            ));
        }
        // Two rows per phase: a phase per period, and each contact's start and end.
        let phases = until / controller.period() + 2.0 * self.contacts.len() as f64 + 4.0;
        let max_rows = MAX_TRACE_ROWS as f64;
        if 2.0 * phases > max_rows / 2.0 {
            return Err(crate::Error::invalid(
                "until",
                number(until),
                format!(
                    "at most {} s: the realized run's trace to {} s has {} control periods, \
                     each drawn, and a trace is limited to {MAX_TRACE_ROWS} rows",
                    number(max_rows / 4.0 * controller.period()),
                    number(until),
                    number(phases.ceil())
                ),
            ));
        }
        if until / step + 2.0 * phases > max_rows {
            return Err(crate::Error::invalid(
                "trace_step",
                number(step),
                format!(
                    "at least {} s: the realized run's trace to {} s has {} phases and a \
                     trace is limited to {MAX_TRACE_ROWS} rows",
                    number(until / (max_rows - 2.0 * phases)),
                    number(until),
                    number(phases.ceil())
                ),
            ));
        }
        let scenario = self.scenario.with_grasp(None);
        let settings = SimulationSettings::default()
            .horizon(Some(self.horizon))
            .max_contacts(self.max_contacts);
        let mut engine = crate::engine::sampled::Traced::new(sampled_engine(&scenario, &settings)?);
        let stable = self.stop_reason != StopReason::Unstable;
        let run = realized_run(&mut engine, stable, &scenario, &settings)?;
        if until > run.final_time {
            engine.coast(run.final_time, until)?;
        }
        Ok(engine.rows(step, scenario.equilibrium_velocity, until))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Contact, Controller, Impedance, SeparationRule, Target};

    /// Random linear scenarios, log-uniform over wide ranges (both rules), from a fixed
    /// 64-bit linear congruential generator: the same on every run.
    fn random_scenarios(n: usize) -> Vec<Scenario> {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut u = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut log = |lo: f64, hi: f64| lo * (hi / lo).powf(u());
        (0..n)
            .map(|i| {
                let hand = Impedance::new(log(1e-2, 1e3), log(1e-2, 1e4), log(1e-2, 1e5));
                let rule = if i % 2 == 0 {
                    SeparationRule::Penetration
                } else {
                    SeparationRule::Force
                };
                Scenario::new(
                    hand,
                    Target::new(log(1e-2, 1e4), log(1e-3, 1.0)),
                    Contact::new(log(1e1, 1e7), log(1e-2, 1e4), rule),
                )
            })
            .collect()
    }

    /// A run that counts its later contacts (a sweep row's) has the full run's first
    /// contact and averages, bit for bit, with NaN for the later contacts' extremes;
    /// where no later contact is rounding-level chatter (each at least 1e-9 as deep as
    /// the first), the same number of contacts, each to 1e-9 of a contact's duration.
    #[test]
    fn counting_later_contacts_keeps_the_first_and_the_count() {
        let settings = SimulationSettings::default();
        let (mut later, mut compared) = (0, 0);
        for s in random_scenarios(400) {
            let (full, counted) = (
                simulate(&s, &settings),
                simulate_counting_later_contacts(&s, &settings),
            );
            assert_eq!(full.is_ok(), counted.is_ok(), "{s:?}");
            let (Ok(full), Ok(counted)) = (full, counted) else {
                continue;
            };
            assert_eq!(full.contacts[0], counted.contacts[0], "{s:?}");
            let bits = |v: crate::virtual_mass::Vmi| v.map(f64::to_bits);
            let (a, b) = (
                full.first_contact_averages(),
                counted.first_contact_averages(),
            );
            assert_eq!(bits(a.impulse), bits(b.impulse), "{s:?}");
            assert_eq!(bits(a.energy), bits(b.energy), "{s:?}");
            for c in &counted.contacts[1..] {
                assert!(c.peak_force.is_nan() && c.max_penetration.is_nan(), "{s:?}");
            }
            let first = full.contacts[0].max_penetration;
            if full
                .contacts
                .iter()
                .any(|c| c.max_penetration < 1e-9 * first)
            {
                continue;
            }
            compared += 1;
            assert_eq!(full.contacts.len(), counted.contacts.len(), "{s:?}");
            for (x, y) in full.contacts.iter().zip(&counted.contacts).skip(1) {
                later += 1;
                let scale = x.duration.unwrap_or(1.0).max(f64::MIN_POSITIVE);
                assert!(
                    (x.start - y.start).abs() <= 1e-9 * scale,
                    "{s:?}: {x:?} {y:?}"
                );
                if let (Some(a), Some(b)) = (x.end, y.end) {
                    assert!((a - b).abs() <= 1e-9 * scale, "{s:?}: {x:?} {y:?}");
                }
            }
        }
        assert!(
            compared >= 300 && later >= 100,
            "{compared} runs, {later} later contacts"
        );
    }

    /// A run that keeps its contact roots (`simulate`'s) is the run that solves them at
    /// every contact phase, bit for bit, and so are its first contact's averages with the
    /// kept roots and without; roots of another scenario are not used.
    #[test]
    fn kept_contact_roots_change_no_bit() {
        let settings = SimulationSettings::default();
        let mut several = 0;
        for s in random_scenarios(300) {
            let solve = |keep: bool| {
                let engine = exact_engine(&s, &settings).unwrap();
                let mut engine = if keep { engine.keeping_roots() } else { engine };
                let run = drive(&mut engine, &s, &settings, false);
                (run, engine.contact_roots())
            };
            let ((kept, roots), (again, none)) = (solve(true), solve(false));
            assert!(none.is_none());
            assert_eq!(kept.is_ok(), again.is_ok(), "{s:?}");
            let (Ok(kept), Ok(again)) = (kept, again) else {
                continue;
            };
            assert_eq!(kept.segments, again.segments, "{s:?}");
            assert_eq!(kept.contacts, again.contacts, "{s:?}");
            assert_eq!(kept.final_state, again.final_state, "{s:?}");
            several += usize::from(kept.contacts.len() >= 2);
            let roots = roots.expect("a run starts in contact");
            assert!(roots.is_of(&s));
            let sim = kept.into_simulation(&s, &settings, Detail::Exact(Some(roots)));
            let bare = Simulation {
                detail: Detail::Exact(None),
                ..sim.clone()
            };
            let (a, b) = (sim.first_contact_averages(), bare.first_contact_averages());
            let bits = |v: crate::virtual_mass::Vmi| v.map(f64::to_bits);
            assert_eq!(bits(a.impulse), bits(b.impulse), "{s:?}");
            assert_eq!(bits(a.energy), bits(b.energy), "{s:?}");
            // A simulation whose public scenario was changed does not use its roots.
            let mut moved = sim.clone();
            moved.scenario.hand.mass *= 1.5;
            let mut moved_bare = moved.clone();
            moved_bare.detail = Detail::Exact(None);
            assert!(!roots.is_of(&moved.scenario));
            let (a, b) = (
                moved.first_contact_averages(),
                moved_bare.first_contact_averages(),
            );
            assert_eq!(bits(a.impulse), bits(b.impulse), "{s:?}");
            assert_eq!(bits(a.energy), bits(b.energy), "{s:?}");
        }
        assert!(several >= 30, "{several} runs with two contacts or more");
    }

    /// The modal reach bound apart (engine/sampled.rs) ends a realized run early, never
    /// differently: the contacts, their records and the stroke are those of the run
    /// followed until the hand is at rest.
    #[test]
    fn the_reach_bound_ends_a_realized_run_as_the_run_to_rest_would() {
        let fig5 = Scenario::paper_fig5();
        let stiff = fig5.with_hand(Impedance::new(10.0, 300.0, 5000.0));
        let slow = Scenario::new(
            Impedance::new(30.0, 300.0, 20.0),
            Target::new(150.0, 0.03),
            Contact::new(3e4, 60.0, SeparationRule::Penetration),
        );
        // With the largest ratio of the bounded run's end to the run to rest's.
        let cases = [
            (fig5, Controller::new(500.0), 0.1),
            (fig5, Controller::new(200.0).delay(2).servo(100.0, 3.0), 0.1),
            (slow, Controller::new(250.0).delay(3).servo(60.0, 25.0), 0.1),
            (slow, Controller::new(100.0).phase(0.4), 0.1),
            // Long delay lines: maps of 22 and 35 states (the bound once stopped at 16),
            // a hand that settles in about a second.
            (stiff, Controller::new(2e4).delay(17), 0.3),
            (stiff, Controller::new(2e4).delay(30).servo(2e3, 4.0), 0.3),
        ];
        let settings = SimulationSettings::default();
        for (s, c, ratio) in cases {
            let s = s.with_controller(Some(c));
            let (bounded, _) = realize(&s, &settings).unwrap();
            let engine = sampled_engine(&s, &settings).unwrap().without_reach_bound();
            let loop_ = Realization::of(&engine).unwrap();
            let (to_rest, _) = realize_with(loop_, engine, &s, &settings).unwrap();
            assert_eq!(bounded.contacts, to_rest.contacts, "{:?}", s.controller);
            assert_eq!(bounded.stroke, to_rest.stroke, "{:?}", s.controller);
            assert_eq!(bounded.stop_reason, StopReason::Separated);
            assert_eq!(to_rest.stop_reason, StopReason::Separated);
            // Ended well before the hand settled to 1e-12.
            assert!(
                bounded.final_time < ratio * to_rest.final_time,
                "{c:?}: {} s against {} s",
                bounded.final_time,
                to_rest.final_time
            );
        }
    }

    /// A realized trace past the end of a run that separated continues it in its free
    /// motion by the same loop (docs/physics.md section 11, the realized trace): row for
    /// row the trace of the same run followed until the hand is at rest; past the end of
    /// an unstable run it is refused.
    #[test]
    fn the_realized_trace_continues_a_separated_run_as_the_run_to_rest_would() {
        let fig5 = Scenario::paper_fig5();
        let settings = SimulationSettings::default();
        for c in [
            Controller::new(500.0),
            Controller::new(200.0)
                .delay(2)
                .servo(100.0, 3.0)
                .phase(0.25),
        ] {
            let s = fig5.with_controller(Some(c));
            let (bounded, _) = realize(&s, &settings).unwrap();
            let engine = sampled_engine(&s, &settings).unwrap().without_reach_bound();
            let realization = Realization::of(&engine).unwrap();
            let (to_rest, _) = realize_with(realization, engine, &s, &settings).unwrap();
            let until = 0.5 * (bounded.final_time + to_rest.final_time);
            assert!(bounded.final_time < until && until < to_rest.final_time);
            // Not a divisor of the bounded run's end, where the continuation has a phase
            // end and start and the run to rest a row inside a phase.
            let step = bounded.final_time / 299.5;
            let continued = bounded.realized_trace(step, until).unwrap();
            let mut traced = crate::engine::sampled::Traced::new(
                sampled_engine(&s, &settings).unwrap().without_reach_bound(),
            );
            realized_run(&mut traced, true, &s, &settings).unwrap();
            let mut whole = traced.rows(step, s.equilibrium_velocity, f64::INFINITY);
            // Before `until`, which may be a sample time, where the continuation ends
            // and the run to rest goes on.
            whole.retain(|r| r.t < until);
            assert_eq!(continued.last().map(|r| r.t), Some(until), "{c:?}");
            // The same rows, but where a phase ends: the continuation ends its last
            // phase at `until`.
            let at =
                |rows: &[TraceRow], t: f64| rows.binary_search_by(|q| q.t.total_cmp(&t)).is_ok();
            whole.retain(|r| at(&continued, r.t));
            let mut shared = continued.clone();
            shared.retain(|r| r.t < until && at(&whole, r.t));
            assert!(shared.len() > 300, "{c:?}: {} rows", shared.len());
            assert_eq!(shared.len(), whole.len(), "{c:?}");
            // The continuation starts its free motion at the bounded run's end, inside a
            // period the run to rest crosses in one piece: the same motion, composed in
            // another order, so equal to rounding.
            // (relative, or against a millimetre, a mm/s and a mN where a value crosses 0)
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-3);
            for (q, r) in shared.iter().zip(&whole) {
                let same = q.t == r.t
                    && q.in_contact == r.in_contact
                    && [
                        (q.x_h, r.x_h),
                        (q.x_t, r.x_t),
                        (q.v_h, r.v_h),
                        (q.v_t, r.v_t),
                        (q.force, r.force),
                        (q.v_c.unwrap_or(f64::NAN), r.v_c.unwrap_or(f64::NAN)),
                    ]
                    .iter()
                    .all(|&(a, b)| close(a, b));
                assert!(same, "{c:?}: {q:?} against {r:?}");
            }
        }
        let unstable =
            fig5.with_controller(Some(Controller::new(100.0).delay(1).servo(300.0, 5.0)));
        let (run, _) = realize(&unstable, &settings).unwrap();
        assert_eq!(run.stop_reason, StopReason::Unstable);
        assert!(run.realized_trace(1e-4, run.final_time).is_ok());
        let err = run.realized_trace(1e-4, 2.0 * run.final_time).unwrap_err();
        assert!(err.to_string().contains("unstable"), "{err}");
    }
}

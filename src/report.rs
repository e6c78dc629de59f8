//! Reports: the JSON objects and text summaries that the commands print.
//!
//! Units: s, m, m/s, N, kg. Velocities are in the approach frame (+ toward the hand).
//! A value that is not defined is `null`, and its reason is in the enclosing object's
//! `undefined` map under the value's key.

use crate::contact_law::{ContactLaw, ForceLaw};
use crate::error::Result;
use crate::geometry::{RigidTarget, TargetGeometry};
use crate::model::Scenario;
use crate::restitution::{Boundary, RestitutionSource};
use crate::simulation::{
    Classification, ContactRecord, Outcome, Simulation, SimulationSettings, StopReason,
    boundary_of, linear_stand_in, simulate,
};
use crate::virtual_mass::{Averages, Prediction, Undefined, Vmi, predict};
use serde::Serialize;
use std::collections::BTreeMap;

/// Schema name of the `simulate` report.
pub const SIMULATE_SCHEMA: &str = "vmitune.simulate/1";

/// Reasons for `null` values, keyed by the value's name.
pub type UndefinedMap = BTreeMap<&'static str, &'static str>;

/// A virtual mass as a JSON number, recording its reason in `undefined` when it is none.
pub fn vmi_value(v: &Vmi, key: &'static str, undefined: &mut UndefinedMap) -> Option<f64> {
    match v {
        Ok(m) => Some(*m),
        Err(u) => {
            undefined.insert(key, u.reason());
            None
        }
    }
}

/// The scenario as echoed in reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScenarioEcho {
    /// `m_i`, kg.
    pub hand_mass: f64,
    /// `d_i`, N·s/m.
    pub hand_damping: f64,
    /// `k_i`, N/m.
    pub hand_stiffness: f64,
    /// `m_t`, kg.
    pub target_mass: f64,
    /// `v0`, m/s.
    pub approach_speed: f64,
    /// `k_c`, N/m.
    pub contact_stiffness: f64,
    /// `d_c`, N·s/m.
    pub contact_damping: f64,
    /// End-of-contact rule.
    pub separation: &'static str,
    /// Measured restitution `e`, if given.
    pub restitution: Option<f64>,
    /// `u`, m/s.
    pub equilibrium_velocity: f64,
}

impl From<&Scenario> for ScenarioEcho {
    fn from(s: &Scenario) -> Self {
        ScenarioEcho {
            hand_mass: s.hand.mass,
            hand_damping: s.hand.damping,
            hand_stiffness: s.hand.stiffness,
            target_mass: s.target.mass,
            approach_speed: s.target.approach_speed,
            contact_stiffness: s.contact.stiffness,
            contact_damping: s.contact.damping,
            separation: s.contact.separation.as_str(),
            restitution: s.contact.restitution,
            equilibrium_velocity: s.equilibrium_velocity,
        }
    }
}

/// The first contact's metrics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FirstContactJson {
    /// Start, s.
    pub start: f64,
    /// End `t_e`, s.
    pub end: Option<f64>,
    /// Duration, s.
    pub duration: Option<f64>,
    /// Restitution coefficient of impedance `e_R` (Eq. 9).
    pub e_r: Option<f64>,
    /// Target velocity after the contact, m/s.
    pub target_velocity: Option<f64>,
    /// Hand velocity after the contact, m/s.
    pub hand_velocity: Option<f64>,
    /// Peak contact force, N.
    pub peak_force: f64,
    /// Largest penetration, m.
    pub max_penetration: f64,
    /// The hand reversed while still in contact.
    pub sticky: bool,
}

impl From<&ContactRecord> for FirstContactJson {
    fn from(c: &ContactRecord) -> Self {
        FirstContactJson {
            start: c.start,
            end: c.end,
            duration: c.duration,
            e_r: c.e_r,
            target_velocity: c.target_velocity_after,
            hand_velocity: c.hand_velocity_after,
            peak_force: c.peak_force,
            max_penetration: c.max_penetration,
            sticky: c.sticky,
        }
    }
}

/// The matching boundary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoundaryJson {
    /// Contact restitution `e` at the boundary.
    pub restitution: f64,
    /// Where `e` comes from: `penetration`, `force` (closed forms) or `measured`.
    pub restitution_source: RestitutionSource,
    /// Reduced mass of the boundary collision `m_t/(1 + e)`, kg.
    pub reduced_mass: f64,
    /// `m_v* = m_t/e`, kg (`null` when `e = 0`: no bound).
    pub virtual_mass_limit: Option<f64>,
}

impl From<&Boundary> for BoundaryJson {
    fn from(b: &Boundary) -> Self {
        BoundaryJson {
            restitution: b.restitution,
            restitution_source: b.source,
            reduced_mass: b.reduced_mass,
            virtual_mass_limit: b.virtual_mass_limit,
        }
    }
}

/// The simulated virtual masses of the first contact.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VirtualMassJson {
    /// Eq. (11) inverted with the boundary's `e`, kg.
    pub simulated: Option<f64>,
    /// Impulse-based average (Eq. 14) of the simulated contact, kg.
    pub impulse: Option<f64>,
    /// Energy-based average (Eq. 17) of the simulated contact, kg.
    pub energy: Option<f64>,
    /// Reasons for `null` values.
    pub undefined: UndefinedMap,
}

impl VirtualMassJson {
    /// From the simulated `m_v` and the averages.
    pub fn new(simulated: &Vmi, averages: &Averages) -> Self {
        let mut undefined = UndefinedMap::new();
        VirtualMassJson {
            simulated: vmi_value(simulated, "simulated", &mut undefined),
            impulse: vmi_value(&averages.impulse, "impulse", &mut undefined),
            energy: vmi_value(&averages.energy, "energy", &mut undefined),
            undefined,
        }
    }
}

/// The half-sine prediction.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PredictionJson {
    /// `ω` of Eq. (24), rad/s.
    pub omega: f64,
    /// `ω'` of Eq. (26), rad/s.
    pub omega_free_end: f64,
    /// Predicted contact duration `π/ω`, s.
    pub duration: f64,
    /// Impulse-based prediction, kg.
    pub impulse: Option<f64>,
    /// Energy-based prediction, kg.
    pub energy: Option<f64>,
    /// Reasons for `null` values.
    pub undefined: UndefinedMap,
}

impl From<&Prediction> for PredictionJson {
    fn from(p: &Prediction) -> Self {
        let mut undefined = UndefinedMap::new();
        PredictionJson {
            omega: p.omega,
            omega_free_end: p.omega_free_end,
            duration: p.duration,
            impulse: vmi_value(&p.impulse, "impulse", &mut undefined),
            energy: vmi_value(&p.energy, "energy", &mut undefined),
            undefined,
        }
    }
}

/// The whole run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FinalJson {
    /// Time at which the run stopped, s.
    pub time: f64,
    /// Target velocity then, m/s.
    pub target_velocity: f64,
    /// Hand velocity then, m/s.
    pub hand_velocity: f64,
    /// `(ẋ_t − u)/v0` then: the fraction of the approach speed the target keeps.
    pub relative_target_velocity: f64,
    /// Number of contacts.
    pub contacts: usize,
    /// Largest `|x_h − x_hd|` over the run, m (`null`: unbounded).
    pub stroke: Option<f64>,
    /// `bounced`, `stopped`, `pushing` or `horizon`.
    pub outcome: Outcome,
    /// `separated`, `at_rest`, `horizon` or `max_contacts`.
    pub stop_reason: StopReason,
    /// Horizon used, s.
    pub horizon: f64,
    /// Contact bound used.
    pub max_contacts: usize,
}

/// The contact law of a run, when one is given (`contact.law`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactLawJson {
    /// `linear`, `hertz`, `hunt_crossley`, `lankarani_nikravesh` or `general`.
    pub name: &'static str,
    /// The law as given (the problem file's form).
    pub law: ContactLaw,
    /// The law in the general form of Eq. (2), `F = d·δ^p·δ̇^q + k·δ^n` (N/mⁿ, N·s^q/m^(p+q)),
    /// with a hysteresis law's damping `d = α·k` resolved.
    pub resolved: ForceLaw,
    /// For a non-linear law: the linear stiffness (N/m) in `scenario.contact_stiffness`,
    /// whose undamped contact lasts as long as the free collision through the law at `v0`;
    /// the half-sine prediction uses it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub equivalent_stiffness: Option<f64>,
}

/// A rigid target's effective mass and the motion its first contact imparts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TargetGeometryJson {
    /// The body's mass `m`, kg.
    pub body_mass: f64,
    /// `m_eff = 1/(1/m + (r×n)ᵀ·J⁻¹·(r×n))`, kg: `scenario.target_mass`.
    pub effective_mass: f64,
    /// Inertia tensor (kg·m²), contact point (m) and normal as given.
    pub geometry: TargetGeometry,
    /// Normal impulse of the first contact on the target `P = m_eff·(v_t − v_t')`, N·s.
    pub impulse: Option<f64>,
    /// Change of the centre of mass velocity `P·n/m`, m/s, in the frame of the geometry.
    pub velocity_change: Option<[f64; 3]>,
    /// Change of the angular velocity `J⁻¹·(r×n)·P`, rad/s, in the frame of the geometry.
    pub spin_imparted: Option<[f64; 3]>,
    /// `|Δω|`, rad/s.
    pub spin_rate: Option<f64>,
    /// Reasons for `null` values.
    pub undefined: UndefinedMap,
}

impl TargetGeometryJson {
    /// From a rigid target and its first contact.
    pub fn new(target: &RigidTarget, first: &ContactRecord) -> Result<Self> {
        let body_mass = target.mass;
        let effective_mass = target.effective_mass()?;
        let mut undefined = UndefinedMap::new();
        // The impulse from the velocities relative to u: the same for every u.
        let imparted = match first.relative.target_after {
            Some(after) => Some(target.imparted(first.relative.target_before, after)?),
            None => {
                let reason = Undefined::ContactNotEnded.reason();
                for key in ["impulse", "velocity_change", "spin_imparted", "spin_rate"] {
                    undefined.insert(key, reason);
                }
                None
            }
        };
        Ok(TargetGeometryJson {
            body_mass,
            effective_mass,
            geometry: target.geometry,
            impulse: imparted.map(|i| i.impulse),
            velocity_change: imparted.map(|i| i.velocity_change),
            spin_imparted: imparted.map(|i| i.spin),
            spin_rate: imparted.map(|i| i.spin_rate),
            undefined,
        })
    }
}

/// The held phase of a capture (docs/physics.md section 10).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeldJson {
    /// Velocity of the caught pair right after the catch, approach frame, m/s.
    pub velocity: f64,
    /// `sup |x_h − x_hd|` after the catch, m.
    pub stroke: Option<f64>,
    /// Time after `t_c` until `|ẋ − u|` stays at most `STOP_TOLERANCE·v0`, s.
    pub settling_time: Option<f64>,
    /// `sup m_t·|ẍ|` over the held phase, N.
    pub peak_load: Option<f64>,
    /// The realized hand's held loop (docs/physics.md section 11), in `realized.capture`
    /// only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held_loop: Option<HeldLoopJson>,
    /// Reasons for `null` values.
    pub undefined: UndefinedMap,
}

/// The realized hand's held loop (docs/physics.md section 11, "The realized capture
/// sequence").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeldLoopJson {
    /// Spectral radius of the held loop's one-period map.
    pub spectral_radius: f64,
    /// `spectral_radius ≤ 1 + 1e-9`.
    pub stable: bool,
    /// Control periods followed after `t_c`.
    pub periods: u64,
    /// How the following ended: `at_rest`, `drifting`, `unstable` or `budget`.
    pub end: crate::capture::HeldEnd,
    /// Velocity of the pair where the following ended, approach frame, m/s.
    pub final_velocity: f64,
}

/// The capture sequence of a run (docs/physics.md section 10).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaptureJson {
    /// Closing time `t_g`, s.
    pub closing_time: f64,
    /// Capture depth `D`, m.
    pub capture_depth: f64,
    /// Largest relative speed at the closing, m/s (`null`: no limit).
    pub max_catch_speed: Option<f64>,
    /// `W`, s: the first time after the first contact at which the gap exceeds `D`
    /// (`null` with the reason: not within the run, unbounded).
    pub window: Option<f64>,
    /// `t_l`, s: the closing starts.
    pub closing_start: f64,
    /// `t_c = t_l + t_g`, s: the fingers lock.
    pub closing_end: f64,
    /// Whether the fingers hold the target at `t_c`.
    pub captured: bool,
    /// Why it is or is not captured, one sentence.
    pub reason: String,
    /// Time margin `μ` of the requirement `W ≥ (1 + μ)·t_c`.
    pub time_margin: f64,
    /// `(1 + μ)·t_c/W` (0 for an unbounded window): at most 1 meets the requirement.
    pub utilization: f64,
    /// Gap `max(−δ, 0)` at `t_c` (of the motion without the fingers), m.
    pub gap_at_closure: Option<f64>,
    /// `|δ̇(t_c)|`, m/s.
    pub relative_speed_at_closure: Option<f64>,
    /// `|J| = m_t·|v_p − ẋ_t(t_c⁻)|`, N·s.
    pub catch_impulse: Option<f64>,
    /// The held phase (`null` when not captured).
    pub held: Option<HeldJson>,
    /// Largest `|x_h − x_hd|` over the whole sequence, contacts and held phase, m.
    pub total_stroke: Option<f64>,
    /// Reasons for `null` values.
    pub undefined: UndefinedMap,
}

impl CaptureJson {
    /// The report of a capture with time margin `μ`, the equilibrium point moving at `u`.
    pub fn new(c: &crate::capture::Capture, time_margin: f64, u: f64) -> Self {
        use crate::capture::Miss;
        let g = &c.grasp;
        let tc = g.closing_end();
        let mut undefined = UndefinedMap::new();
        if let Err(open) = c.window {
            undefined.insert("window", open.reason());
        }
        let ended = "the run stopped (horizon or contact bound) before the gripper closed";
        let not_caught = "not captured";
        let reason = match c.miss {
            None => format!(
                "the gripper closes at t_c = {} s with the target {} m from the hand, within capture_depth {} m{}",
                fmt_sig(tc, 6),
                c.gap_at_closure.map_or("?".into(), |x| fmt_sig(x, 6)),
                fmt_sig(g.capture_depth, 6),
                match c.window {
                    Ok(w) => format!(" (window W = {} s)", fmt_sig(w, 6)),
                    Err(_) => " (the window stays open)".into(),
                }
            ),
            Some(Miss::Escaped) => format!(
                "the gap exceeds capture_depth {} m at W = {} s, before the gripper closes at t_c = {} s",
                fmt_sig(g.capture_depth, 6),
                fmt_sig(c.window_or_infinite(), 6),
                fmt_sig(tc, 6)
            ),
            Some(Miss::TooFast) => format!(
                "the relative speed at the closing, {} m/s, exceeds max_catch_speed {} m/s",
                c.relative_speed_at_closure
                    .map_or("?".into(), |v| fmt_sig(v, 6)),
                g.max_catch_speed.map_or("?".into(), |v| fmt_sig(v, 6))
            ),
            Some(Miss::RunEnded) => ended.to_string(),
        };
        if c.gap_at_closure.is_none() {
            let why = if c.miss == Some(Miss::RunEnded) {
                ended
            } else {
                "the gripper closes after the motion followed (at most the largest horizon, 1e7 s)"
            };
            for key in ["gap_at_closure", "relative_speed_at_closure"] {
                undefined.insert(key, why);
            }
        }
        // The realized held loop's reason, when it was not followed to its end.
        let unfollowed = c
            .held_loop
            .map(|l| l.end.reason())
            .filter(|r| !r.is_empty());
        let held = c.held.map(|h| {
            let mut u2 = UndefinedMap::new();
            if h.stroke.is_none() {
                u2.insert(
                    "stroke",
                    unfollowed
                        .unwrap_or("a hand without stiffness or damping drifts on with the target"),
                );
            }
            if h.settling_time.is_none() {
                u2.insert(
                    "settling_time",
                    unfollowed.unwrap_or(
                        "the pair never settles: undamped, or drifting faster than the stop tolerance",
                    ),
                );
            }
            if h.peak_load.is_none() {
                u2.insert(
                    "peak_load",
                    match c.held_loop {
                        Some(l) if l.ideal_servo => {
                            "the ideal servo moves the held pair by jumps of its velocity at the \
                             samples: the load is a train of impulses m_t·T·|q|, not a finite force"
                        }
                        _ => unfollowed.unwrap_or("not a finite force"),
                    },
                );
            }
            HeldJson {
                velocity: h.velocity + u,
                stroke: h.stroke,
                settling_time: h.settling_time,
                peak_load: h.peak_load,
                held_loop: c.held_loop.map(|l| HeldLoopJson {
                    spectral_radius: l.spectral_radius,
                    stable: l.stable,
                    periods: l.periods,
                    end: l.end,
                    final_velocity: l.final_velocity + u,
                }),
                undefined: u2,
            }
        });
        if held.is_none() {
            undefined.insert("catch_impulse", not_caught);
            undefined.insert("held", not_caught);
        }
        let total_stroke = c.total_stroke();
        if total_stroke.is_none() {
            undefined.insert(
                "total_stroke",
                match (&held, unfollowed) {
                    (None, _) => not_caught,
                    (Some(_), Some(why)) => why,
                    (Some(_), None) => "the held stroke is unbounded",
                },
            );
        }
        CaptureJson {
            closing_time: g.closing_time,
            capture_depth: g.capture_depth,
            max_catch_speed: g.max_catch_speed,
            window: c.window.ok(),
            closing_start: g.latency,
            closing_end: tc,
            captured: c.captured(),
            reason,
            time_margin,
            utilization: c.utilization(time_margin),
            gap_at_closure: c.gap_at_closure,
            relative_speed_at_closure: c.relative_speed_at_closure,
            catch_impulse: c.catch_impulse,
            held,
            total_stroke,
            undefined,
        }
    }
}

/// The reason a run has no `capture`.
pub const NO_GRASP: &str = "no grasp given: give grasp.closing_time and grasp.capture_depth in the problem file, or --closing-time and --capture-depth";

/// The `simulate` report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimulateReport {
    /// [`SIMULATE_SCHEMA`].
    pub schema: &'static str,
    /// The inputs.
    pub scenario: ScenarioEcho,
    /// The contact law, when one is given (absent: the linear law of the scenario's
    /// `contact_stiffness`, `contact_damping`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_law: Option<ContactLawJson>,
    /// The rigid target, when a geometry is given (absent: a point mass `target_mass`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_geometry: Option<TargetGeometryJson>,
    /// First contact.
    pub first_contact: FirstContactJson,
    /// Matching boundary.
    pub boundary: BoundaryJson,
    /// Simulated virtual masses.
    pub virtual_mass: VirtualMassJson,
    /// Predicted virtual masses.
    pub prediction: PredictionJson,
    /// Every contact.
    pub contacts: Vec<ContactRecord>,
    /// The whole run (without the fingers: the contacts and outcome as if they never
    /// closed).
    #[serde(rename = "final")]
    pub final_: FinalJson,
    /// The capture sequence (`null` without a grasp, the reason in `undefined`).
    pub capture: Option<CaptureJson>,
    /// `bounce`, `matched` or `push` by the first contact's `e_R` (`null` if it did not end).
    pub classification: Option<Classification>,
    /// Things a careful reader should know.
    pub warnings: Vec<String>,
    /// Reasons for `null` values.
    pub undefined: UndefinedMap,
    /// The realized hand's run (docs/physics.md section 11), with a controller only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub realized: Option<RealizedJson>,
    /// How the sampled loop realizes the impedance, with a controller only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub realization: Option<RealizationJson>,
}

/// Why a realized run with a grasp has no `capture`: its loop is unstable.
pub const UNSTABLE_REALIZED_CAPTURE: &str = "the sampled loop is unstable: the realized run is followed to the end of its first contact only, without its capture sequence";

/// The realized hand's run beside the ideal one (docs/physics.md section 11).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RealizedJson {
    /// The realized first contact's `e_R` (Eq. 9).
    pub e_r: Option<f64>,
    /// Its simulated virtual mass (Eq. 11 inverted, with the boundary's `e`), kg.
    pub virtual_mass: Option<f64>,
    /// The realized first contact.
    pub first_contact: FirstContactJson,
    /// Every contact of the realized run.
    pub contacts: Vec<ContactRecord>,
    /// The whole realized run.
    #[serde(rename = "final")]
    pub final_: FinalJson,
    /// The realized capture sequence (docs/physics.md section 11): as the top-level
    /// `capture`, its `held` with the held loop (`null` with the reason in `undefined`:
    /// no grasp, or an unstable loop).
    pub capture: Option<CaptureJson>,
    /// Reasons for `null` values.
    pub undefined: UndefinedMap,
}

/// The sampled loop of a realized run (docs/physics.md section 11).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RealizationJson {
    /// Control rate `f_c`, Hz.
    pub rate: f64,
    /// Control period `T`, s.
    pub period: f64,
    /// Delay `n_d`, periods.
    pub delay: u32,
    /// Servo bandwidth `ω_s`, rad/s (`null`: the ideal servo).
    pub servo_bandwidth: Option<f64>,
    /// The arm's mass `m_a`, kg (`null`: the ideal servo).
    pub arm_mass: Option<f64>,
    /// Clock phase `φ`, periods.
    pub phase: f64,
    /// `spectral_radius ≤ 1 + 1e-9`.
    pub stable: bool,
    /// The larger of the one-period maps' spectral radii.
    pub spectral_radius: f64,
    /// In contact.
    pub spectral_radius_contact: f64,
    /// Apart (the hand, its command and the delay line).
    pub spectral_radius_apart: f64,
    /// Samples in the realized first contact, `[0, t_e)`.
    pub samples_in_first_contact: Option<u64>,
    /// The realization gap: realized minus ideal simulated virtual mass, kg.
    pub virtual_mass_gap: Option<f64>,
    /// Through a non-linear law: the stiffness `k_eq` (N/m, no damping) of the linear
    /// stand-in whose one-period map gives `spectral_radius_contact` (docs/physics.md
    /// section 11); absent for the linear contact.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_stand_in_stiffness: Option<f64>,
}

impl FinalJson {
    /// The whole run of `sim`.
    fn of(sim: &Simulation) -> Self {
        FinalJson {
            time: sim.final_time,
            target_velocity: sim.final_target_velocity(),
            hand_velocity: sim.final_hand_velocity(),
            relative_target_velocity: sim.final_state[3] / sim.scenario.target.approach_speed,
            contacts: sim.contacts.len(),
            stroke: sim.stroke,
            outcome: sim.outcome(),
            stop_reason: sim.stop_reason,
            horizon: sim.horizon,
            max_contacts: sim.max_contacts,
        }
    }
}

/// Warnings every report about a run carries.
pub fn run_warnings(sim: &Simulation) -> Vec<String> {
    let mut w = Vec::new();
    match sim.stop_reason {
        StopReason::Horizon => w.push(format!(
            "the run reached the horizon ({:.6e} s) before the target left for good; the outcome is undetermined",
            sim.horizon
        )),
        StopReason::Unstable => w.push(
            "the sampled loop is unstable (spectral radius of its one-period map above 1): the \
             realized run is followed to the end of its first contact only"
                .into(),
        ),
        StopReason::MaxContacts => w.push(format!(
            "the run stopped at the contact bound ({} contacts) with a further contact ahead",
            sim.max_contacts
        )),
        _ => {}
    }
    // Every contact, not only the first (the Fig. 5 case's second contact is sticky).
    let sticky: Vec<usize> = (sim.contacts.iter().enumerate())
        .filter(|(_, c)| c.sticky)
        .map(|(i, _)| i + 1)
        .collect();
    match sticky.as_slice() {
        [] => {}
        [1] => w.push("sticky regime: the hand reversed while still in the first contact".into()),
        list => {
            let names: Vec<String> = list.iter().map(|i| i.to_string()).collect();
            let which = match names.split_last() {
                Some((last, [])) => format!("contact {last}"),
                Some((last, rest)) => format!("contacts {} and {last}", rest.join(", ")),
                None => String::new(),
            };
            w.push(format!(
                "sticky regime: the hand reversed while still in {which} (of {})",
                sim.contacts.len()
            ));
        }
    }
    if sim.first_contact().end.is_none() {
        w.push("the first contact did not end within the run; e_R is undefined".into());
    }
    w
}

impl SimulateReport {
    /// Simulates a scenario and builds its report.
    pub fn new(scenario: &Scenario, settings: &SimulationSettings) -> Result<Self> {
        Self::from_simulation(&simulate(scenario, settings)?)
    }

    /// The report of a finished simulation, whatever its contact model.
    ///
    /// The boundary is the contact model's ([`crate::simulation::boundary_of`]: through a
    /// non-linear law the fixed point at the scenario's `v0`, or the measured `e` when
    /// the contact gives one), the averages the simulated motion's
    /// ([`Simulation::first_contact_averages`]). The half-sine prediction (linear by
    /// construction) uses, for a non-linear law, its equivalent stiffness
    /// ([`crate::simulation::linear_stand_in`], for the hand and target at `v0`), which the
    /// echoed scenario shows as `contact_stiffness` (with `contact_damping` 0), and a
    /// warning says so. A law given (the linear one included) is echoed in
    /// `contact_law`.
    pub fn from_simulation(sim: &Simulation) -> Result<Self> {
        let given = &sim.scenario;
        let (linear, k_eq) = linear_stand_in(given)?;
        let boundary = boundary_of(given)?;
        let averages = sim.first_contact_averages();
        let prediction = predict(&linear);
        let mut report = Self::assemble(sim, &linear, &boundary, &averages, &prediction);
        let Some(law) = given.law else {
            return Ok(report);
        };
        let v0 = given.target.approach_speed;
        if let Some(k) = k_eq {
            report.warnings.push(format!(
                "contact law {}: the half-sine prediction uses its equivalent linear stiffness \
                 k_c = {} N/m (the undamped linear contact lasting as long as the law's free \
                 collision at v0 = {} m/s); through a non-linear law the boundary's e depends \
                 on the approach speed",
                law.name(),
                fmt_sig(k, 6),
                fmt_sig(v0, 6)
            ));
        }
        report.contact_law = Some(ContactLawJson {
            name: law.name(),
            law,
            resolved: match sim.force_law() {
                Some(resolved) => resolved,
                None => law.resolve(v0)?,
            },
            equivalent_stiffness: k_eq,
        });
        Ok(report)
    }

    /// Adds the `target_geometry` of a rigid target (whose effective mass is the run's
    /// `m_t`): the spin and velocity change its first contact imparts.
    pub fn with_target_geometry(mut self, target: &RigidTarget) -> Result<Self> {
        let first = self
            .contacts
            .first()
            .ok_or_else(|| crate::Error::Numerical {
                what: "simulate report",
                message: "the run has no contact".into(),
            })?;
        self.target_geometry = Some(TargetGeometryJson::new(target, first)?);
        Ok(self)
    }

    fn assemble(
        sim: &Simulation,
        scenario: &Scenario,
        boundary: &Boundary,
        averages: &Averages,
        prediction: &Prediction,
    ) -> Self {
        let vm = sim.first_contact_virtual_mass(boundary.restitution);
        let mut warnings = run_warnings(sim);
        if let (Ok(s), Ok(p)) = (vm, prediction.impulse) {
            let dev = (p - s).abs() / s;
            if dev > 0.2 {
                warnings.push(format!(
                    "the impulse-based prediction differs from the simulated virtual mass by {:.0} %",
                    100.0 * dev
                ));
            }
        }
        SimulateReport {
            schema: SIMULATE_SCHEMA,
            scenario: scenario.into(),
            contact_law: None,
            target_geometry: None,
            first_contact: sim.first_contact().into(),
            boundary: boundary.into(),
            virtual_mass: VirtualMassJson::new(&vm, averages),
            prediction: prediction.into(),
            contacts: sim.contacts.clone(),
            final_: FinalJson::of(sim),
            capture: sim.capture.as_ref().map(|c| {
                CaptureJson::new(
                    c,
                    crate::grasp::DEFAULT_TIME_MARGIN,
                    scenario.equilibrium_velocity,
                )
            }),
            classification: sim.classification(),
            warnings,
            undefined: match sim.capture {
                Some(_) => UndefinedMap::new(),
                None => UndefinedMap::from([("capture", NO_GRASP)]),
            },
            realized: None,
            realization: None,
        }
    }

    /// The same report with the realized hand's run `run` and its loop `loop_`
    /// ([`crate::simulation::realize`]), the realized virtual mass with the report's
    /// boundary `e`; a warning when the loop is unstable, and the realized run's own
    /// warnings prefixed `realized: `.
    #[must_use]
    pub fn with_realization(
        mut self,
        run: &Simulation,
        loop_: &crate::simulation::Realization,
    ) -> Self {
        let e = self.boundary.restitution;
        let mut undefined = UndefinedMap::new();
        let capture = run.capture.as_ref().map(|c| {
            let margin = self
                .capture
                .as_ref()
                .map_or(crate::grasp::DEFAULT_TIME_MARGIN, |c| c.time_margin);
            CaptureJson::new(c, margin, run.scenario.equilibrium_velocity)
        });
        if capture.is_none() {
            undefined.insert(
                "capture",
                if run.scenario.grasp.is_some() {
                    UNSTABLE_REALIZED_CAPTURE
                } else {
                    NO_GRASP
                },
            );
        }
        if let Some(l) = run.capture.as_ref().and_then(|c| c.held_loop)
            && !l.stable
        {
            self.warnings.push(format!(
                "realized: the held loop is unstable: the spectral radius of its one-period map \
                 holding the target is {} (the loop in contact and apart: {}); the held stroke, \
                 settling time and peak load are not bounded",
                fmt_sig(l.spectral_radius, 6),
                fmt_sig(loop_.spectral_radius, 6)
            ));
        }
        let vm = run.first_contact_virtual_mass(e);
        let realized_vm = vmi_value(&vm, "virtual_mass", &mut undefined);
        let c = run.scenario.controller;
        self.realization = Some(RealizationJson {
            rate: c.map_or(f64::NAN, |c| c.rate),
            period: loop_.period,
            delay: c.map_or(0, |c| c.delay),
            servo_bandwidth: c.and_then(|c| c.servo).map(|s| s.bandwidth),
            arm_mass: c.and_then(|c| c.servo).map(|s| s.arm_mass),
            phase: c.map_or(0.0, |c| c.phase),
            stable: loop_.stable,
            spectral_radius: loop_.spectral_radius,
            spectral_radius_contact: loop_.spectral_radius_contact,
            spectral_radius_apart: loop_.spectral_radius_apart,
            samples_in_first_contact: loop_.samples_in_first_contact,
            virtual_mass_gap: match (realized_vm, self.virtual_mass.simulated) {
                (Some(r), Some(i)) => Some(r - i),
                _ => None,
            },
            contact_stand_in_stiffness: loop_.contact_stand_in_stiffness,
        });
        if let Some(k) = loop_.contact_stand_in_stiffness {
            self.warnings.push(format!(
                "realized through contact law {}: the spectral radius in contact ({}) is that \
                 of the one-period map of its linear stand-in (k_c = {} N/m, no damping), an \
                 indicator of the non-linear loop's stability, not a proof; the realized run \
                 itself is integrated through the law",
                run.scenario.nonlinear_law().map_or("-", |l| l.name()),
                fmt_sig(loop_.spectral_radius_contact, 6),
                fmt_sig(k, 6)
            ));
        }
        if !loop_.stable {
            self.warnings.push(format!(
                "the sampled loop is unstable at {} Hz: the spectral radius of its one-period map \
                 is {} (in contact {}, apart {}); above 1 it chatters or diverges, and the \
                 realized run is followed to the end of its first contact only",
                fmt_sig(c.map_or(f64::NAN, |c| c.rate), 6),
                fmt_sig(loop_.spectral_radius, 6),
                fmt_sig(loop_.spectral_radius_contact, 6),
                fmt_sig(loop_.spectral_radius_apart, 6)
            ));
        }
        for w in run_warnings(run) {
            // The loop's instability is said above, with its radii.
            if run.stop_reason == StopReason::Unstable && w.starts_with("the sampled loop") {
                continue;
            }
            self.warnings.push(format!("realized: {w}"));
        }
        let first = run.first_contact();
        self.realized = Some(RealizedJson {
            e_r: first.e_r,
            virtual_mass: realized_vm,
            first_contact: first.into(),
            contacts: run.contacts.clone(),
            final_: FinalJson::of(run),
            capture,
            undefined,
        });
        self
    }

    /// The same report with the capture requirement's time margin `μ` (the capture's
    /// `time_margin` and `utilization`).
    #[must_use]
    pub fn with_time_margin(mut self, time_margin: f64) -> Self {
        let realized = self.realized.as_mut().and_then(|r| r.capture.as_mut());
        for c in self.capture.as_mut().into_iter().chain(realized) {
            c.utilization = crate::capture::utilization(c.closing_end, c.window, time_margin);
            c.time_margin = time_margin;
        }
        self
    }

    /// A summary a person reads in a few seconds.
    pub fn to_text(&self) -> String {
        let n = sig6;
        let sg = |x: f64| fmt_sig(x, 6);
        let s = &self.scenario;
        let fc = &self.first_contact;
        let mut out = String::new();
        use std::fmt::Write;
        // The names of the JSON output (`final.outcome`, `boundary.restitution_source`).
        let name = |v: serde_json::Result<serde_json::Value>| {
            v.ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default()
        };
        let _ = writeln!(
            out,
            "scenario   m_i = {} kg, d_i = {} N·s/m, k_i = {} N/m; m_t = {} kg, v0 = {} m/s; k_c = {} N/m, d_c = {} N·s/m ({})",
            sg(s.hand_mass),
            sg(s.hand_damping),
            sg(s.hand_stiffness),
            sg(s.target_mass),
            sg(s.approach_speed),
            sg(s.contact_stiffness),
            sg(s.contact_damping),
            s.separation
        );
        if let Some(l) = &self.contact_law {
            let r = &l.resolved;
            let _ = writeln!(
                out,
                "law        {}: F = d·δ^p·δ̇^q + k·δ^n with k = {}, n = {}, d = {}, p = {}, q = {}{}",
                l.name,
                sg(r.stiffness),
                sg(r.exponent),
                sg(r.damping),
                sg(r.penetration_exponent),
                sg(r.rate_exponent),
                match l.equivalent_stiffness {
                    Some(k) => format!(" (k_c above: its equivalent stiffness {} N/m)", sg(k)),
                    None => String::new(),
                }
            );
        }
        if let Some(g) = &self.target_geometry {
            let spin = match (g.spin_imparted, g.spin_rate, g.impulse) {
                (Some(w), Some(rate), Some(p)) => format!(
                    "first contact imparts P = {} N·s, Δω = [{}, {}, {}] rad/s (|Δω| = {} rad/s)",
                    sg(p),
                    sg(w[0]),
                    sg(w[1]),
                    sg(w[2]),
                    sg(rate)
                ),
                _ => "the first contact did not end: no imparted spin".into(),
            };
            let _ = writeln!(
                out,
                "target     rigid body of {} kg, effective mass {} kg along the normal; {spin}",
                fmt_sig(g.body_mass, 6),
                fmt_sig(g.effective_mass, 6)
            );
        }
        let _ = writeln!(
            out,
            "first      e_R = {}  duration = {} s  peak force = {} N  max penetration = {} m{}",
            n(fc.e_r),
            n(fc.duration),
            sg(fc.peak_force),
            sg(fc.max_penetration),
            if fc.sticky { "  (sticky)" } else { "" }
        );
        let class = self.classification.map_or("undetermined", |c| match c {
            Classification::Bounce => "bounce (capture fails)",
            Classification::Matched => "matched (target stops)",
            Classification::Push => "push (contact kept, contacts repeat)",
        });
        let _ = writeln!(out, "class      {class}");
        let _ = writeln!(
            out,
            "boundary   e = {} ({}), m_t/e = {} kg",
            sg(self.boundary.restitution),
            name(serde_json::to_value(self.boundary.restitution_source)),
            n(self.boundary.virtual_mass_limit)
        );
        let _ = writeln!(
            out,
            "VMI        simulated = {} kg, impulse = {} kg, energy = {} kg",
            n(self.virtual_mass.simulated),
            n(self.virtual_mass.impulse),
            n(self.virtual_mass.energy)
        );
        let _ = writeln!(
            out,
            "predicted  impulse = {} kg, energy = {} kg (ω = {} rad/s)",
            n(self.prediction.impulse),
            n(self.prediction.energy),
            sg(self.prediction.omega)
        );
        let f = &self.final_;
        let outcome = match f.outcome {
            Outcome::Horizon => "undetermined (cut short)".to_string(),
            o => name(serde_json::to_value(o)),
        };
        let stroke = match f.stroke {
            Some(s) => format!("{} m", sg(s)),
            None => "unbounded (the free hand drifts on)".to_string(),
        };
        let _ = writeln!(
            out,
            "run        {} until t = {} s (stop: {}), outcome {outcome}, target velocity {} m/s, stroke {stroke}",
            count(f.contacts, "contact", "contacts"),
            sg(f.time),
            name(serde_json::to_value(f.stop_reason)),
            sg(f.target_velocity),
        );
        if let Some(c) = &self.capture {
            let _ = writeln!(out, "capture    {}", capture_text(c));
        }
        if let (Some(r), Some(l)) = (&self.realized, &self.realization) {
            let servo = match (l.servo_bandwidth, l.arm_mass) {
                (Some(b), Some(m)) => format!("servo ω_s = {} rad/s, m_a = {} kg", sg(b), sg(m)),
                _ => "ideal servo".to_string(),
            };
            let _ = writeln!(
                out,
                "control    {} Hz, delay {}, phase {}, {servo}: {} (spectral radius {}), {} in the first contact",
                sg(l.rate),
                count(l.delay as usize, "period", "periods"),
                sg(l.phase),
                if l.stable { "stable" } else { "UNSTABLE" },
                sg(l.spectral_radius),
                l.samples_in_first_contact
                    .map_or("- samples".to_string(), |n| count(
                        n as usize, "sample", "samples"
                    )),
            );
            let _ = writeln!(
                out,
                "realized   e_R = {}  duration = {} s  peak force = {} N  m_v = {} kg (gap {} kg); {}, outcome {}",
                n(r.e_r),
                n(r.first_contact.duration),
                sg(r.first_contact.peak_force),
                n(r.virtual_mass),
                n(l.virtual_mass_gap),
                count(r.final_.contacts, "contact", "contacts"),
                match r.final_.outcome {
                    Outcome::Horizon => "undetermined (cut short)".to_string(),
                    o => name(serde_json::to_value(o)),
                }
            );
            if let Some(c) = &r.capture {
                let _ = writeln!(out, "realized   capture {}", capture_text(c));
            }
        }
        for w in &self.warnings {
            let _ = writeln!(out, "warning    {w}");
        }
        out
    }
}

/// `x` to `sig` significant digits for text reports (JSON keeps every digit): fixed
/// point from 1e-3 to below 1e6, scientific (`1.2345e-5`) outside, trailing zeros
/// dropped (`10`, not `10.0000`). `fmt_sig(144.81800124180072, 6)` is `144.818`.
pub fn fmt_sig(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let sig = sig.max(1);
    // The exponent after rounding to `sig` digits (9.9999996 is 10.0000).
    let sci = format!("{:.*e}", sig - 1, x);
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let trim = |t: &str| -> String {
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t.to_string()
        }
    };
    if (-3..6).contains(&exp) {
        let decimals = (sig as i32 - 1 - exp).max(0) as usize;
        trim(&format!("{x:.decimals$}"))
    } else {
        format!("{}e{exp}", trim(mantissa))
    }
}

/// `n` and the noun, singular for 1: `1 contact`, `3 contacts`.
pub fn count(n: usize, singular: &str, plural: &str) -> String {
    format!("{n} {}", if n == 1 { singular } else { plural })
}

/// A capture sequence's text line after its label: captured or not, the window, the
/// closing, the utilization and the reason, then the held phase (with a realized hand,
/// its held loop).
fn capture_text(c: &CaptureJson) -> String {
    let sg = |x: f64| fmt_sig(x, 6);
    // A realized held loop not followed to its end bounds nothing: "not bounded", not
    // the ideal pair's "unbounded" or "never".
    let held = match &c.held {
        Some(h) => {
            let unfollowed = h
                .held_loop
                .as_ref()
                .is_some_and(|l| !l.end.reason().is_empty());
            // A stroke, or why there is none.
            let metres = |x: Option<f64>| match x {
                Some(x) => format!("{} m", sg(x)),
                None if unfollowed => "not bounded".into(),
                None => "unbounded".into(),
            };
            format!(
                "; held: stroke {}, settling time {}, peak load {}, catch impulse {} N·s; total stroke {}{}",
                metres(h.stroke),
                h.settling_time.map_or(
                    if unfollowed {
                        "not found"
                    } else {
                        "never (it does not settle)"
                    }
                    .into(),
                    |x| format!("{} s", sg(x))
                ),
                h.peak_load.map_or_else(
                    || {
                        // Followed to its end without a number: the ideal servo's impulses.
                        let followed = h.held_loop.as_ref().is_some_and(|l| {
                            matches!(
                                l.end,
                                crate::capture::HeldEnd::AtRest | crate::capture::HeldEnd::Drifting
                            )
                        });
                        if followed {
                            "undefined (impulsive)"
                        } else {
                            "undefined"
                        }
                        .to_string()
                    },
                    |x| format!("{} N", sg(x))
                ),
                sig6(c.catch_impulse),
                metres(c.total_stroke),
                h.held_loop.as_ref().map_or(String::new(), |l| format!(
                    "; held loop {} (spectral radius {}), {} after t_c",
                    if l.stable { "stable" } else { "UNSTABLE" },
                    sg(l.spectral_radius),
                    match l.end {
                        crate::capture::HeldEnd::AtRest => "at rest",
                        crate::capture::HeldEnd::Drifting => "drifting",
                        crate::capture::HeldEnd::Unstable => "not followed",
                        crate::capture::HeldEnd::Budget => "not at rest within 1e7 periods",
                        crate::capture::HeldEnd::Diverged => "diverged (past 1e12)",
                    }
                )),
            )
        }
        None => String::new(),
    };
    format!(
        "{}: window W = {}, closing t_c = {} s, utilization {} (μ = {}): {}{held}",
        if c.captured {
            "captured"
        } else {
            "NOT captured"
        },
        c.window.map_or_else(
            || format!(
                "unbounded ({})",
                c.undefined.get("window").unwrap_or(&"open")
            ),
            |w| format!("{} s", sg(w))
        ),
        sg(c.closing_end),
        sg(c.utilization),
        sg(c.time_margin),
        c.reason
    )
}

/// [`fmt_sig`] to 6 digits, `undefined` for `None`.
fn sig6(v: Option<f64>) -> String {
    v.map_or("undefined".to_string(), |x| fmt_sig(x, 6))
}

//! The `recommend` report (schema `vmitune.recommend/1`).

use super::evaluate::Engine;
use super::evaluate::{CaseResult, Evaluation};
use super::problem::DesignProblem;
use super::search::{SearchOutcome, SearchResult, SearchStats, linear_search};
use crate::error::Result;
use crate::restitution::matching_boundary;
use crate::simulation::Outcome;
use serde::Serialize;

/// Schema name of the `recommend` report.
pub const RECOMMEND_SCHEMA: &str = "vmitune.recommend/1";

/// The search of `recommend`: through the problem's contact law ([`super::law::search`])
/// when it has one, else by the exact linear engine ([`linear_search`]); its stages are
/// reported to `progress`, on which the result does not depend.
pub fn search(
    problem: &DesignProblem,
    progress: Option<&dyn crate::progress::Progress>,
) -> Result<SearchResult> {
    match problem.law {
        Some(_) => super::law::search(problem, progress),
        None => linear_search(problem, progress),
    }
}

/// What `recommend` concluded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum RecommendStatus {
    /// A design meets the margin and every constraint over the whole uncertainty set.
    #[serde(rename = "recommended")]
    Recommended,
    /// No design does; the closest one is reported with how far it misses.
    #[serde(rename = "no_design")]
    NoDesign,
    /// The linear constraints conflict; the conflicting ones are named.
    #[serde(rename = "infeasible")]
    Infeasible,
}

impl RecommendStatus {
    /// The status as the JSON report writes it.
    pub fn as_str(&self) -> &'static str {
        match self {
            RecommendStatus::Recommended => "recommended",
            RecommendStatus::NoDesign => "no_design",
            RecommendStatus::Infeasible => "infeasible",
        }
    }
}

named_enum!(RecommendStatus);

/// Where the boundary restitution `e` of a design through a contact law comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum LawRestitutionSource {
    /// Given by the problem (`contact.restitution`), the same in every scenario.
    #[serde(rename = "measured")]
    Measured,
    /// The fixed point of simulated free collisions, in each scenario at its own speed.
    #[serde(rename = "simulated free collision per scenario")]
    SimulatedPerScenario,
}

/// The nominal boundary and the margin.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RecommendBoundary {
    /// Contact restitution `e` (nominal).
    pub restitution: f64,
    /// `m_t/e`, kg.
    pub virtual_mass_limit: Option<f64>,
    /// Margin `γ`.
    pub margin: f64,
    /// `(1 − γ)·m_t/e`, kg.
    pub virtual_mass_target: Option<f64>,
    /// `−γ·e/(1 − γ + e)`: the largest first-contact `e_R` allowed.
    pub e_r_limit: f64,
}

/// The boundary of a non-linear law at one approach speed (nominal `m_t` and `k`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpeedBoundaryJson {
    /// Approach (impact) speed, m/s.
    pub approach_speed: f64,
    /// `e(v)`.
    pub restitution: f64,
    /// `m_t/e(v)`, kg.
    pub virtual_mass_limit: Option<f64>,
}

/// The contact law of a design problem simulated by the Runge–Kutta engine.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignLawJson {
    /// The law's name.
    pub name: &'static str,
    /// The law (nominal stiffness, reference speed fixed at the nominal `v0`).
    pub law: crate::contact_law::ContactLaw,
    /// The engine of every verification, refinement and validation run: `runge-kutta`.
    pub engine: Engine,
    /// How `e` was obtained: `simulated free collision per scenario` or `measured`.
    pub restitution_source: LawRestitutionSource,
    /// `e(v)` and `m_t/e(v)` at the ends and middle of the approach-speed range.
    pub boundary_by_speed: Vec<SpeedBoundaryJson>,
}

impl DesignLawJson {
    /// The law echo of a problem (`None` for the exact linear engine).
    pub fn of(problem: &DesignProblem) -> Result<Option<Self>> {
        let Some(law) = problem.law else {
            return Ok(None);
        };
        let n = &problem.nominal;
        let v0 = n.target.approach_speed;
        let mut speeds = vec![v0];
        if let Some(r) = problem.uncertainty.approach_speed {
            speeds = vec![r.lo, v0, r.hi];
            speeds.dedup();
        }
        let boundary_by_speed = speeds
            .into_iter()
            .map(|v| {
                let mut s = *n;
                s.target.approach_speed = v;
                let l = super::law::case_law(problem, &s)?;
                let b = super::law::case_boundary(&l, &s)?;
                Ok(SpeedBoundaryJson {
                    approach_speed: v,
                    restitution: b.restitution,
                    virtual_mass_limit: b.virtual_mass_limit,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Some(DesignLawJson {
            name: law.name(),
            law,
            // With a controller every case is the realized hand's through the law.
            engine: match n.controller {
                Some(_) => crate::simulation::EngineKind::Sampled,
                None => super::law::ENGINE,
            },
            restitution_source: if n.contact.restitution.is_some() {
                LawRestitutionSource::Measured
            } else {
                LawRestitutionSource::SimulatedPerScenario
            },
            boundary_by_speed,
        }))
    }
}

/// Virtual masses of a design at the nominal scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignVirtualMass {
    /// Simulated `m_v` (Eq. 11 inverted), kg.
    pub simulated: Option<f64>,
    /// Impulse-based prediction (Eq. 14), kg: the one held to the margin.
    pub predicted: Option<f64>,
    /// Energy-based prediction (Eq. 17), kg.
    pub predicted_energy: Option<f64>,
}

/// A design and its evidence.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignJson {
    /// `m_i`, kg.
    pub hand_mass: f64,
    /// `d_i`, N·s/m.
    pub hand_damping: f64,
    /// `k_i`, N/m.
    pub hand_stiffness: f64,
    /// `sqrt(k_i/m_i)`, rad/s.
    pub natural_frequency: f64,
    /// `d_i/(2·sqrt(k_i·m_i))`.
    pub damping_ratio: f64,
    /// First-contact `e_R` at the nominal scenario.
    pub e_r: Option<f64>,
    /// Virtual masses at the nominal scenario.
    pub virtual_mass: DesignVirtualMass,
    /// Largest peak contact force over the cases evaluated, N.
    pub peak_force: f64,
    /// Largest stroke over the cases evaluated, m (`null`: unbounded).
    pub stroke: Option<f64>,
    /// Contacts of the nominal run.
    pub contacts: usize,
    /// Outcome of the nominal run.
    pub outcome: Outcome,
    /// Largest `m_v·e/((1−γ)·m_t)` over the cases evaluated (at most 1 passes).
    pub worst_utilization: f64,
    /// Number of scenarios it was evaluated over.
    pub cases: usize,
    /// What fails (empty when it passes).
    pub failures: Vec<String>,
    /// With a grasp: the largest capture utilization `(1 + μ)·(t_l + t_g)/W` over the
    /// cases evaluated (at most 1 passes), beside the virtual-mass `worst_utilization`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capture_utilization: Option<f64>,
    /// With a grasp: the shortest capture window over the cases evaluated, s (`null`
    /// with a grasp: every window open).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shortest_window: Option<Option<f64>>,
}

impl DesignJson {
    /// From an evaluation.
    pub fn new(e: &Evaluation) -> Self {
        let n = &e.nominal;
        DesignJson {
            hand_mass: e.hand.mass,
            hand_damping: e.hand.damping,
            hand_stiffness: e.hand.stiffness,
            natural_frequency: e.hand.natural_frequency(),
            damping_ratio: e.hand.damping_ratio(),
            e_r: n.e_r,
            virtual_mass: DesignVirtualMass {
                simulated: n.simulated,
                predicted: n.predicted,
                predicted_energy: n.predicted_energy,
            },
            peak_force: e.max_peak_force,
            stroke: e.max_stroke.is_finite().then_some(e.max_stroke),
            contacts: n.contacts,
            outcome: n.outcome,
            worst_utilization: e.worst_utilization,
            cases: e.cases,
            failures: e.failures.clone(),
            capture_utilization: e.capture.map(|c| c.worst_utilization),
            shortest_window: e.capture.map(|c| c.shortest_window),
        }
    }
}

/// The robust validation of the recommended (or closest) design.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobustJson {
    /// Monte Carlo samples drawn.
    pub samples: usize,
    /// Scenarios evaluated in all (nominal, corners, samples).
    pub cases: usize,
    /// The largest first-contact `e_R` relative to its limit: `e_R` of the worst case.
    pub worst_e_r: Option<f64>,
    /// The inputs and results of the worst case.
    pub worst_case: CaseResult,
    /// Its utilization.
    pub worst_utilization: f64,
    /// The margin actually kept at the worst case: `1 − m_v·e/m_t`.
    pub margin_held: Option<f64>,
    /// Whether every case meets the margin and every constraint.
    pub pass: bool,
    /// With a grasp: the scenario whose capture window is the shortest against its own
    /// closing (the largest capture utilization).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub worst_capture: Option<CaseResult>,
    /// With a grasp: its largest capture utilization over the set.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub worst_capture_utilization: Option<f64>,
}

impl RobustJson {
    /// From an evaluation over the whole set.
    pub fn new(e: &Evaluation, samples: usize, margin: f64) -> Self {
        RobustJson {
            samples,
            cases: e.cases,
            worst_e_r: e.worst.e_r,
            worst_case: e.worst,
            worst_utilization: e.worst_utilization,
            margin_held: e
                .worst_utilization
                .is_finite()
                .then_some(1.0 - e.worst_utilization * (1.0 - margin)),
            pass: e.pass(),
            worst_capture: e.capture.map(|c| c.worst),
            worst_capture_utilization: e.capture.map(|c| c.worst_utilization),
        }
    }
}

/// The `recommend` report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RecommendReport {
    /// [`RECOMMEND_SCHEMA`].
    pub schema: &'static str,
    /// `recommended`, `no_design` or `infeasible`.
    pub status: RecommendStatus,
    /// The inputs, as a fully resolved problem file (`validate --report` reads it back).
    pub inputs: crate::problem::ProblemFile,
    /// The nominal boundary.
    pub boundary: RecommendBoundary,
    /// The recommended design (`null` unless `status` is `recommended`).
    pub recommended: Option<DesignJson>,
    /// With no design: the closest one, with its failures.
    pub closest: Option<DesignJson>,
    /// How far the closest design misses: its largest relative excess over a limit.
    pub miss: Option<f64>,
    /// With infeasible constraints: the conflicting ones.
    pub conflicting: Vec<String>,
    /// Robust validation of the recommended (or closest) design.
    pub robust: Option<RobustJson>,
    /// The next best passing designs.
    pub alternatives: Vec<DesignJson>,
    /// Search statistics and the Clarabel log.
    pub search: SearchStats,
    /// Things a planner should know.
    pub warnings: Vec<String>,
    /// With a non-linear contact law: the law, the engine and `e(v)` across the speed
    /// range (absent for the linear law).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_law: Option<DesignLawJson>,
    /// With a controller: the recommended (or closest) design's realization and its
    /// minimum control rate (`RecommendReport::with_realization` of [`super::rate`];
    /// docs/physics.md section 11).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub realization: Option<super::realized::DesignRealization>,
}

fn design_warnings(problem: &DesignProblem, e: &Evaluation) -> Vec<String> {
    let mut w = Vec::new();
    let n = &e.nominal;
    if let (Some(s), Some(p)) = (n.simulated, n.predicted) {
        let dev = (p - s).abs() / s;
        if dev > problem.settings.margin {
            w.push(format!(
                "the VMI prediction ({p:.4} kg) differs from the simulated m_v ({s:.4} kg) by {:.1} %, more than the margin",
                100.0 * dev
            ));
        }
    }
    if e.nominal.sticky || e.worst.sticky {
        w.push("sticky regime: the hand reverses while still in the first contact".into());
    }
    let b = problem.bounds;
    let at = |v: f64, r: crate::problem::Range| {
        (v / r.lo).ln().abs() < 1e-6 || (v / r.hi).ln().abs() < 1e-6
    };
    for (name, v, r) in [
        ("hand_mass_range", e.hand.mass, b.mass),
        ("hand_damping_range", e.hand.damping, b.damping),
        ("hand_stiffness_range", e.hand.stiffness, b.stiffness),
    ] {
        if at(v, r) {
            w.push(format!(
                "bound active: {name} [{}, {}] holds the design at {v}",
                r.lo, r.hi
            ));
        }
    }
    if e.nominal.outcome == Outcome::Bounced && problem.capture.is_none() {
        let hint = "give a grasp section, or --closing-time and --capture-depth, to design for the capture";
        w.push(format!(
            "the first contact keeps the target (e_R = {}), but after {} contacts, at t = {} s, the hand's stiffness pushes it away at {:.1} % of v0: the grasp must close before then ({hint})",
            e.nominal.e_r.map_or("undefined".into(), |v| format!("{v:.4}")),
            e.nominal.contacts,
            e.nominal
                .last_contact_end
                .map_or("?".into(), |t| crate::report::fmt_sig(t, 6)),
            -100.0 * e.nominal.final_relative_velocity
        ));
    }
    if e.nominal.outcome == Outcome::Horizon {
        w.push("the nominal run reached its horizon or contact bound before settling".into());
    }
    w
}

impl RecommendReport {
    /// Runs the search and builds the report.
    pub fn new(problem: &DesignProblem) -> Result<Self> {
        Self::with_progress(problem, None)
    }

    /// [`RecommendReport::new`], reporting the search's stages to `progress`; the report
    /// does not depend on `progress`.
    pub fn with_progress(
        problem: &DesignProblem,
        progress: Option<&dyn crate::progress::Progress>,
    ) -> Result<Self> {
        let result = search(problem, progress)?;
        let nominal = &problem.nominal;
        let b = match problem.law {
            Some(_) => {
                super::law::case_boundary(&super::law::case_law(problem, nominal)?, nominal)?
            }
            None => matching_boundary(&nominal.contact, nominal.target.mass),
        };
        let margin = problem.settings.margin;
        let mut report = RecommendReport {
            schema: RECOMMEND_SCHEMA,
            status: RecommendStatus::Recommended,
            inputs: problem.to_problem_file(),
            boundary: RecommendBoundary {
                restitution: b.restitution,
                virtual_mass_limit: b.virtual_mass_limit,
                margin,
                virtual_mass_target: b.virtual_mass_target(margin),
                e_r_limit: b.e_r_limit(margin),
            },
            recommended: None,
            closest: None,
            miss: None,
            conflicting: Vec::new(),
            robust: None,
            alternatives: Vec::new(),
            search: result.stats,
            warnings: Vec::new(),
            contact_law: DesignLawJson::of(problem)?,
            realization: None,
        };
        let samples = result
            .validation_cases
            .saturating_sub(super::evaluate::corner_set(problem).len());
        match result.outcome {
            SearchOutcome::Recommended { best, alternatives } => {
                report.warnings = design_warnings(problem, &best);
                report.recommended = Some(DesignJson::new(&best));
                report.robust = Some(RobustJson::new(&best, samples, margin));
                report.alternatives = alternatives.iter().map(DesignJson::new).collect();
            }
            SearchOutcome::NoDesign { closest } => {
                report.status = RecommendStatus::NoDesign;
                if let Some(c) = closest {
                    report.warnings = design_warnings(problem, &c);
                    report.miss = Some(c.excess(&problem.constraints));
                    report.robust = Some(RobustJson::new(
                        &c,
                        if c.cases > samples { samples } else { 0 },
                        margin,
                    ));
                    report.closest = Some(DesignJson::new(&c));
                }
                report.warnings.push(
                    "no design meets the margin and every constraint over the uncertainty set"
                        .into(),
                );
            }
            SearchOutcome::Infeasible { conflicting } => {
                report.status = RecommendStatus::Infeasible;
                report.warnings.push(format!(
                    "the constraints conflict: {}",
                    conflicting.join(", ")
                ));
                report.conflicting = conflicting;
            }
        }
        Ok(report)
    }

    /// Whether a design was recommended.
    pub fn found(&self) -> bool {
        self.recommended.is_some()
    }

    /// A short table a person reads in ten seconds.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let b = &self.boundary;
        let g = |x: f64| crate::report::fmt_sig(x, 6);
        let opt = |v: Option<f64>| v.map_or("-".to_string(), g);
        let _ = writeln!(
            out,
            "boundary  e = {}   m_t/e = {} kg   margin γ = {}   target m_v ≤ {} kg   e_R ≤ {}{}",
            g(b.restitution),
            opt(b.virtual_mass_limit),
            g(b.margin),
            opt(b.virtual_mass_target),
            g(b.e_r_limit),
            if self.contact_law.is_some() {
                "   (nominal v0)"
            } else {
                ""
            }
        );
        if let Some(l) = &self.contact_law {
            let by_speed: Vec<String> = l
                .boundary_by_speed
                .iter()
                .map(|b| {
                    format!(
                        "e({} m/s) = {}, m_t/e = {} kg",
                        g(b.approach_speed),
                        g(b.restitution),
                        opt(b.virtual_mass_limit)
                    )
                })
                .collect();
            let _ = writeln!(
                out,
                "law       {} through the {} engine; {}",
                l.name,
                l.engine,
                by_speed.join("; ")
            );
        }
        let row = |label: &str, d: &DesignJson| {
            format!(
                "{label:<12} {:>11} {:>11} {:>11} {:>9} {:>10} {:>11} {:>11} {:>7.4}\n",
                g(d.hand_mass),
                g(d.hand_damping),
                g(d.hand_stiffness),
                opt(d.e_r),
                opt(d.virtual_mass.simulated),
                g(d.peak_force),
                d.stroke.map_or("unbounded".into(), g),
                d.worst_utilization
            )
        };
        let header = format!(
            "{:<12} {:>11} {:>11} {:>11} {:>9} {:>10} {:>11} {:>11} {:>7}\n",
            "",
            "m_i [kg]",
            "d_i [Ns/m]",
            "k_i [N/m]",
            "e_R",
            "m_v [kg]",
            "F_max [N]",
            "stroke [m]",
            "util"
        );
        match self.status {
            RecommendStatus::Recommended => {
                out.push_str(&header);
                if let Some(d) = &self.recommended {
                    out.push_str(&row("recommended", d));
                }
                for (i, a) in self.alternatives.iter().enumerate() {
                    out.push_str(&row(&format!("alt {}", i + 1), a));
                }
            }
            RecommendStatus::NoDesign => {
                out.push_str(
                    "NO DESIGN meets the margin and constraints over the uncertainty set\n",
                );
                if let Some(d) = &self.closest {
                    out.push_str(&header);
                    out.push_str(&row("closest", d));
                    for f in &d.failures {
                        let _ = writeln!(out, "  fails: {f}");
                    }
                }
                match self.miss {
                    Some(m) if m.is_finite() => {
                        let _ = writeln!(out, "  misses by {:.2} %", 100.0 * m);
                    }
                    // As the JSON's `miss: null`: a requirement missed without bound.
                    Some(_) => out.push_str(
                        "  misses without bound (see its failures)
",
                    ),
                    None => {}
                }
            }
            RecommendStatus::Infeasible => {
                let _ = writeln!(
                    out,
                    "INFEASIBLE: the constraints conflict: {}",
                    self.conflicting.join(", ")
                );
            }
        }
        if let Some(r) = &self.robust {
            let _ = writeln!(
                out,
                "robust    {} ({}): worst e_R = {}, margin held = {}, {}",
                crate::report::count(r.cases, "case", "cases"),
                crate::report::count(r.samples, "sample", "samples"),
                opt(r.worst_e_r),
                opt(r.margin_held),
                if r.pass { "PASS" } else { "FAIL" }
            );
            if let (Some(w), Some(u)) = (&r.worst_capture, r.worst_capture_utilization) {
                let c = w.capture.as_ref();
                let _ = writeln!(
                    out,
                    "capture   worst window W = {} at m_t = {} kg, v0 = {} m/s, k_c = {} N/m, t_c = {} s; capture utilization {} (≤ 1 passes)",
                    c.and_then(|c| c.window).map_or(
                        "unbounded (every window open)".into(),
                        |w| format!("{} s", g(w))
                    ),
                    g(w.target_mass),
                    g(w.approach_speed),
                    g(w.contact_stiffness),
                    c.map_or("-".into(), |c| g(c.closing_end)),
                    g(u)
                );
            }
        }
        let s = &self.search;
        let _ = writeln!(
            out,
            "search    {} grid points, {} feasible, {} screened, {} verified, {} passing, {} refined steps",
            s.grid_points, s.feasible, s.screened, s.verified, s.passing, s.refined
        );
        if let Some(n) = &s.nonlinear {
            let _ = writeln!(
                out,
                "verified  by the {} engine: every screened candidate over {} scenarios (the nominal one and the corners), {} scenario boundaries e(v) simulated",
                n.engine, s.corner_cases, n.boundary_cases
            );
        }
        if let Some(r) = &self.realization {
            let _ = writeln!(
                out,
                "verified  by the realized hand (docs/physics.md section 11): every screened candidate over {}",
                crate::report::count(s.corner_cases, "scenario", "scenarios")
            );
            out.push_str(&r.to_text());
        }
        for w in &self.warnings {
            let _ = writeln!(out, "warning   {w}");
        }
        out
    }
}

//! `validate`: re-verifies one design over a problem's uncertainty set — every corner,
//! seeded Monte Carlo draws and a one-parameter sweep across each uncertain range — with
//! the full simulation, for planners' sign-off and CI.

use super::evaluate::{
    CaseResult, Evaluation, UTILIZATION_TOLERANCE, corner_set, evaluate_cases, monte_carlo_set,
    summarize, sweep_set,
};
use super::problem::DesignProblem;
use crate::error::{Error, Result};
use crate::model::Impedance;
use crate::restitution::matching_boundary;
use serde::Serialize;
use std::path::Path;

/// Schema name of the `validate` report.
pub const VALIDATE_SCHEMA: &str = "vmitune.validate/1";
/// Default points of the one-parameter sweep across each uncertain range.
pub const DEFAULT_SWEEP_POINTS: usize = 11;
/// Largest number of sweep points accepted.
pub const MAX_SWEEP_POINTS: usize = 10_000;
/// Failing cases listed in full (the count of all is always given).
pub const LISTED_FAILURES: usize = 20;

/// What to validate against besides the corners.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ValidationSettings {
    /// Monte Carlo samples.
    pub samples: usize,
    /// Seed of the draws.
    pub seed: u64,
    /// Points of the sweep across each uncertain range.
    pub sweep_points: usize,
}

impl ValidationSettings {
    /// Checks the numbers of samples and sweep points.
    pub fn validate(&self) -> Result<()> {
        if self.samples > super::problem::MAX_SAMPLES {
            return Err(Error::invalid(
                "samples",
                self.samples,
                format!("a whole number from 0 to {}", super::problem::MAX_SAMPLES),
            ));
        }
        if self.sweep_points > MAX_SWEEP_POINTS {
            return Err(Error::invalid(
                "sweep_points",
                self.sweep_points,
                format!("a whole number from 0 to {MAX_SWEEP_POINTS}"),
            ));
        }
        Ok(())
    }
}

/// Which part of the validation set a scenario belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum CaseKind {
    /// The nominal scenario (the first).
    #[serde(rename = "nominal")]
    Nominal,
    /// A corner of the uncertainty box.
    #[serde(rename = "corner")]
    Corner,
    /// A seeded Monte Carlo draw.
    #[serde(rename = "sample")]
    Sample,
    /// A point of a one-parameter sweep across an uncertain range.
    #[serde(rename = "sweep")]
    Sweep,
}

impl CaseKind {
    /// The kind as the JSON report and the cases CSV write it.
    pub fn as_str(&self) -> &'static str {
        match self {
            CaseKind::Nominal => "nominal",
            CaseKind::Corner => "corner",
            CaseKind::Sample => "sample",
            CaseKind::Sweep => "sweep",
        }
    }
}

named_enum!(CaseKind);

/// One failing scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Failure {
    /// `corner`, `nominal`, `sample` or `sweep`.
    pub kind: CaseKind,
    /// Its inputs and results.
    pub case: CaseResult,
    /// What fails.
    pub reasons: Vec<String>,
}

/// One scenario checked by `validate`, pass or fail (for `validate --cases-csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct CheckedCase {
    /// `nominal`, `corner`, `sample` or `sweep`.
    pub kind: CaseKind,
    /// Its inputs and results.
    pub case: CaseResult,
    /// What fails (empty: it passes).
    pub reasons: Vec<String>,
}

/// The `validate` report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ValidationReport {
    /// [`VALIDATE_SCHEMA`].
    pub schema: &'static str,
    /// Whether every scenario meets the margin and every constraint.
    pub pass: bool,
    /// The design, kg, N·s/m, N/m.
    pub design: Impedance,
    /// Margin `γ` required.
    pub margin: f64,
    /// First-contact `e_R` at the worst case.
    pub worst_e_r: Option<f64>,
    /// The inputs and results of the worst case (largest utilization).
    pub worst_case: CaseResult,
    /// Its utilization `m_v·e/((1−γ)·m_t)`.
    pub worst_utilization: f64,
    /// The margin the design actually keeps at its worst case, `1 − m_v·e/m_t`
    /// (`null` when its `m_v` is undefined).
    pub margin_held: Option<f64>,
    /// Largest peak force over the set, N.
    pub max_peak_force: f64,
    /// Largest stroke over the set, m (`null`: unbounded).
    pub max_stroke: Option<f64>,
    /// Monte Carlo samples drawn.
    pub samples: usize,
    /// Corners (with the nominal scenario).
    pub corners: usize,
    /// Sweep points across all uncertain ranges.
    pub sweep_points: usize,
    /// Scenarios evaluated in all.
    pub cases: usize,
    /// Number of failing scenarios.
    pub failure_count: usize,
    /// The first [`LISTED_FAILURES`] failing scenarios, in evaluation order.
    pub failures: Vec<Failure>,
    /// The summary of what fails at the worst case (empty when it passes).
    pub summary: Vec<String>,
    /// With a non-linear contact law: the law and the engine of every case (absent for
    /// the linear law, whose cases the exact engine simulates).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_law: Option<super::report::DesignLawJson>,
    /// With a grasp: the capture requirement over the set (docs/physics.md section
    /// 10), its largest capture utilization beside the virtual-mass `worst_utilization`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capture: Option<super::evaluate::CaptureSummary>,
    /// With a controller: the realization of the design and its minimum control rate
    /// (`ValidationReport::with_realization` of [`super::rate`]; docs/physics.md
    /// section 11).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub realization: Option<super::realized::DesignRealization>,
    /// Every scenario checked, in evaluation order (not in the JSON, whose `failures`
    /// lists the first failing ones; [`ValidationReport::cases_csv`] writes them all).
    #[serde(skip)]
    pub checked: Vec<CheckedCase>,
}

/// What one case fails, against the problem's margin and constraints.
fn case_failures(problem: &DesignProblem, c: &CaseResult) -> Vec<String> {
    let mut out = Vec::new();
    let tol = 1.0 + UTILIZATION_TOLERANCE;
    if c.utilization > tol {
        out.push(match c.e_r {
            Some(e_r) if c.simulated.is_some() => format!(
                "simulated m_v exceeds the margin target by {:.3} % (e_R = {e_r:.6} > {:.6})",
                100.0 * (c.utilization - 1.0),
                c.e_r_limit
            ),
            Some(_) => "e_R ≥ e: no virtual mass explains the rebound".into(),
            None => "the first contact did not end".into(),
        });
    }
    if c.loop_unstable() {
        out.push(format!(
            "the sampled loop is unstable (spectral radius {:.6} > 1)",
            c.spectral_radius.unwrap_or(f64::NAN)
        ));
    }
    if c.held_loop_unstable() {
        out.push(format!(
            "the held loop is unstable (spectral radius {:.6} > 1)",
            c.held_spectral_radius.unwrap_or(f64::NAN)
        ));
    }
    if c.predicted_utilization > tol {
        out.push(format!(
            "predicted m_v exceeds the margin target (utilization {:.4})",
            c.predicted_utilization
        ));
    }
    if let Some(s) = problem.constraints.max_stroke
        && c.stroke > s
    {
        out.push(if c.stroke.is_finite() {
            format!("stroke {:.6e} m > max_stroke {s:e} m", c.stroke)
        } else {
            // Unbounded, or not bounded: a realized held pair not at rest within its
            // budget claims no bound (docs/physics.md section 11).
            format!("stroke not bounded, against max_stroke {s:e} m")
        });
    }
    if let Some(f) = problem.constraints.max_peak_force
        && c.peak_force > f
    {
        out.push(format!(
            "peak force {:.6e} N > max_peak_force {f:e} N",
            c.peak_force
        ));
    }
    if let (Some(req), Some(k)) = (problem.capture, c.capture) {
        let mu = req.time_margin;
        if k.utilization(mu) > tol {
            out.push(format!(
                "capture window W = {:.6e} s < (1 + μ)·(t_l + t_g) = {:.6e} s (μ = {mu})",
                k.window.unwrap_or(f64::INFINITY),
                (1.0 + mu) * k.closing_end
            ));
        }
        if k.window_open == Some(crate::capture::OpenWindow::Unlocated) {
            // The summary's failure, on the case it comes from.
            out.push(
                "the capture window's end was not located within the engine's sampling budget"
                    .into(),
            );
        }
        let speed = k.speed_excess();
        if speed > UTILIZATION_TOLERANCE {
            out.push(match k.relative_speed_at_closure {
                Some(v) => format!(
                    "relative speed at the closing {v:.6e} m/s > max_catch_speed {} m/s",
                    k.max_catch_speed.unwrap_or(f64::NAN)
                ),
                None => "the run stopped before the gripper closed".into(),
            });
        }
    }
    out
}

/// Validates `hand` over the problem's corners, `settings.samples` draws and the sweeps.
///
/// ```
/// use vmitune::design::{DesignProblem, ValidationSettings, validate_design};
/// use vmitune::problem::Range;
/// use vmitune::Impedance;
///
/// // The paper's 50 kg target at 0.05–0.15 m/s, checked with margin γ = 0.2.
/// let problem = DesignProblem::builder(50.0, 0.1, 5e4, 30.0)
///     .approach_speed_range(Range { lo: 0.05, hi: 0.15 })
///     .margin(0.2)
///     .build()?;
/// let settings = ValidationSettings { samples: 20, seed: 1, sweep_points: 3 };
/// // The paper's Fig. 5 hand keeps contact: its virtual mass is well below m_t/e.
/// let light = validate_design(&problem, Impedance::new(10.0, 300.0, 50.0), &settings)?;
/// assert!(light.pass && light.worst_utilization < 1.0);
/// // Eight times heavier and stiffer, the target bounces off (Fig. 5 at A = 8).
/// let heavy = validate_design(&problem, Impedance::new(80.0, 2400.0, 400.0), &settings)?;
/// assert!(!heavy.pass && heavy.worst_e_r.unwrap() > 0.0);
/// # Ok::<(), vmitune::Error>(())
/// ```
pub fn validate_design(
    problem: &DesignProblem,
    hand: Impedance,
    settings: &ValidationSettings,
) -> Result<ValidationReport> {
    validate_design_with_progress(problem, hand, settings, None)
}

/// Scenarios simulated between two progress reports of [`validate_design_with_progress`].
const PROGRESS_CHUNK: usize = 64;

/// [`validate_design`], reporting the scenarios done to `progress` (one stage,
/// `validating`); the report does not depend on `progress`.
pub fn validate_design_with_progress(
    problem: &DesignProblem,
    hand: Impedance,
    settings: &ValidationSettings,
    progress: Option<&dyn crate::progress::Progress>,
) -> Result<ValidationReport> {
    settings.validate()?;
    hand.validate()?;
    let corners = corner_set(problem);
    let samples = monte_carlo_set(problem, settings.samples, settings.seed);
    let sweeps = sweep_set(problem, settings.sweep_points);
    let kinds: Vec<CaseKind> = std::iter::once(CaseKind::Nominal)
        .chain(std::iter::repeat_n(CaseKind::Corner, corners.len() - 1))
        .chain(std::iter::repeat_n(CaseKind::Sample, samples.len()))
        .chain(std::iter::repeat_n(CaseKind::Sweep, sweeps.len()))
        .collect();
    let mut set = corners.clone();
    set.extend(samples.iter().copied());
    set.extend(sweeps.iter().copied());
    // The same cases in the same order, in chunks between progress reports.
    let chunked =
        |cases_of: &dyn Fn(&[crate::model::Scenario]) -> Result<Vec<CaseResult>>| match progress {
            None => cases_of(&set),
            Some(p) => {
                p.stage("validating", set.len() as u64);
                let mut cases = Vec::with_capacity(set.len());
                for chunk in set.chunks(PROGRESS_CHUNK) {
                    cases.extend(cases_of(chunk)?);
                    p.advance(chunk.len() as u64);
                }
                Ok(cases)
            }
        };
    let cases = match (problem.law, problem.nominal.controller) {
        (Some(_), _) => validate_law_cases(problem, hand, &set, progress)?,
        // The realized hand (docs/physics.md section 11).
        (None, Some(_)) => {
            use super::evaluate::CaseEvaluator;
            chunked(&|chunk| super::realized::RealizedCases(problem).cases(hand, chunk))?
        }
        (None, None) => chunked(&|chunk| evaluate_cases(problem, hand, chunk))?,
    };
    let ev: Evaluation = summarize(problem, hand, &cases);
    let margin = problem.settings.margin;
    let mut failures = Vec::new();
    let mut failure_count = 0;
    let mut checked = Vec::with_capacity(cases.len());
    for (c, kind) in cases.iter().zip(&kinds) {
        let reasons = case_failures(problem, c);
        if !reasons.is_empty() {
            failure_count += 1;
            if failures.len() < LISTED_FAILURES {
                failures.push(Failure {
                    kind: *kind,
                    case: *c,
                    reasons: reasons.clone(),
                });
            }
        }
        checked.push(CheckedCase {
            kind: *kind,
            case: *c,
            reasons,
        });
    }
    let w = &ev.worst;
    let e = match problem.law {
        // The worst case's own e(v).
        Some(_) => w.restitution,
        None => {
            matching_boundary(
                &crate::model::Contact {
                    stiffness: w.contact_stiffness,
                    damping: w.contact_damping,
                    ..problem.nominal.contact
                },
                w.target_mass,
            )
            .restitution
        }
    };
    let margin_held = w.simulated.map(|m| 1.0 - m * e / w.target_mass);
    Ok(ValidationReport {
        schema: VALIDATE_SCHEMA,
        pass: ev.pass() && failure_count == 0,
        design: hand,
        margin,
        worst_e_r: w.e_r,
        worst_case: *w,
        worst_utilization: ev.worst_utilization,
        margin_held,
        max_peak_force: ev.max_peak_force,
        max_stroke: ev.max_stroke.is_finite().then_some(ev.max_stroke),
        samples: samples.len(),
        corners: corners.len(),
        sweep_points: sweeps.len(),
        cases: set.len(),
        failure_count,
        failures,
        summary: ev.failures,
        contact_law: super::report::DesignLawJson::of(problem)?,
        capture: ev.capture,
        realization: None,
        checked,
    })
}

/// The cases of a problem with a contact law, by the Runge–Kutta engine (with a
/// controller the realized hand through the law, [`super::law::LawCases`]): every
/// scenario's boundary `e(v)` first (one stage, `boundaries`), then the runs
/// (`validating`, in chunks between reports); the same results with or without
/// `progress`.
fn validate_law_cases(
    problem: &DesignProblem,
    hand: Impedance,
    set: &[crate::model::Scenario],
    progress: Option<&dyn crate::progress::Progress>,
) -> Result<Vec<CaseResult>> {
    use super::law::{evaluate_law_cases, prepare};
    crate::progress::stage(progress, "boundaries", set.len() as u64);
    let mut prepared = Vec::with_capacity(set.len());
    for chunk in set.chunks(PROGRESS_CHUNK) {
        prepared.extend(prepare(problem, chunk)?);
        crate::progress::advance(progress, chunk.len() as u64);
    }
    crate::progress::stage(progress, "validating", set.len() as u64);
    let mut cases = Vec::with_capacity(set.len());
    for chunk in prepared.chunks(PROGRESS_CHUNK) {
        cases.extend(evaluate_law_cases(problem, hand, chunk)?);
        crate::progress::advance(progress, chunk.len() as u64);
    }
    Ok(cases)
}

/// Parses `MI,DI,KI` (kg, N·s/m, N/m).
pub fn parse_design(s: &str) -> Result<Impedance> {
    let expected = "MI,DI,KI: three finite numbers (kg, N·s/m, N/m), e.g. 40,40,1000";
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(Error::invalid("design", s, expected));
    }
    let v: Vec<f64> = parts
        .iter()
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .map_err(|_| Error::invalid("design", s, expected))
        })
        .collect::<Result<_>>()?;
    let h = Impedance::new(v[0], v[1], v[2]);
    h.validate()?;
    Ok(h)
}

/// Reads a `recommend` report back: its problem (the `inputs` key) and its recommended
/// design.
pub fn read_report(path: &Path) -> Result<(crate::problem::ProblemFile, Impedance)> {
    let text = crate::problem::read_bounded(path)?;
    let parse = |message: String| Error::Parse {
        path: path.to_path_buf(),
        message,
    };
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| parse(e.to_string()))?;
    if v.get("schema").and_then(|s| s.as_str()) != Some(super::report::RECOMMEND_SCHEMA) {
        return Err(parse(format!(
            "not a recommend report: expected \"schema\": \"{}\"",
            super::report::RECOMMEND_SCHEMA
        )));
    }
    let inputs = v
        .get("inputs")
        .ok_or_else(|| parse("missing \"inputs\"".into()))?;
    let problem: crate::problem::ProblemFile = serde_path_to_error::deserialize(inputs.clone())
        .map_err(|e: serde_path_to_error::Error<serde_json::Error>| {
            parse(format!("inputs.{}", crate::problem::json_error_message(&e)))
        })?;
    let rec = v.get("recommended").filter(|r| !r.is_null()).ok_or_else(|| {
        parse("\"recommended\" is null: the report has no design (status no_design or infeasible)".into())
    })?;
    let get = |k: &str| {
        rec.get(k)
            .and_then(|x| x.as_f64())
            .ok_or_else(|| parse(format!("recommended.{k}: expected a number")))
    };
    let hand = Impedance::new(
        get("hand_mass")?,
        get("hand_damping")?,
        get("hand_stiffness")?,
    );
    hand.validate()?;
    Ok((problem, hand))
}

/// The header of [`ValidationReport::cases_csv`], units in brackets.
pub const CASES_CSV_HEADER: [&str; 17] = [
    "kind",
    "target_mass [kg]",
    "approach_speed [m/s]",
    "contact_stiffness [N/m; N/m^n with a contact law]",
    "contact_damping [N·s/m]",
    "restitution e [-]",
    "e_R [-]",
    "e_R limit [-]",
    "m_v simulated [kg]",
    "m_v predicted [kg]",
    "utilization [-]",
    "predicted utilization [-]",
    "stroke [m]",
    "peak force [N]",
    "contacts",
    "pass",
    "reasons",
];

/// The columns [`ValidationReport::cases_csv`] appends with a controller.
pub const CONTROLLER_CSV_HEADER: [&str; 2] = ["control_phase [periods]", "spectral_radius [-]"];

/// The columns [`ValidationReport::cases_csv`] appends with a grasp.
pub const CAPTURE_CSV_HEADER: [&str; 4] = [
    "window W [s]",
    "closing end t_c [s]",
    "capture utilization [-]",
    "captured",
];

impl ValidationReport {
    /// Every scenario checked as CSV (RFC 4180 quoting by the `csv` crate), one row
    /// each in evaluation order under [`CASES_CSV_HEADER`]: full precision, an
    /// undefined or unbounded value (e_R of a contact that did not end, an unbounded
    /// stroke) an empty cell, `pass` `true`/`false`, `reasons` joined by `; `.
    pub fn cases_csv(&self) -> Result<String> {
        let err = |e: csv::Error| crate::Error::Numerical {
            what: "validate --cases-csv",
            message: e.to_string(),
        };
        let num = |x: f64| {
            if x.is_finite() {
                format!("{x}")
            } else {
                String::new()
            }
        };
        let opt = |x: Option<f64>| x.map_or(String::new(), num);
        let mut w = csv::Writer::from_writer(Vec::new());
        let grasp = self.capture.is_some();
        let controlled = self.checked.iter().any(|c| c.case.control_phase.is_some());
        let mut header: Vec<&str> = CASES_CSV_HEADER.to_vec();
        if controlled {
            header.extend(CONTROLLER_CSV_HEADER);
        }
        if grasp {
            header.extend(CAPTURE_CSV_HEADER);
        }
        w.write_record(&header).map_err(err)?;
        let mu = self.capture.map_or(0.0, |c| c.time_margin);
        for c in &self.checked {
            let k = &c.case;
            let capture: Vec<String> = match (grasp, k.capture) {
                (true, Some(cc)) => vec![
                    opt(cc.window),
                    num(cc.closing_end),
                    num(cc.utilization(mu)),
                    cc.captured.to_string(),
                ],
                _ => Vec::new(),
            };
            let row = [
                c.kind.to_string(),
                num(k.target_mass),
                num(k.approach_speed),
                num(k.contact_stiffness),
                num(k.contact_damping),
                num(k.restitution),
                opt(k.e_r),
                num(k.e_r_limit),
                opt(k.simulated),
                opt(k.predicted),
                num(k.utilization),
                num(k.predicted_utilization),
                num(k.stroke),
                num(k.peak_force),
                k.contacts.to_string(),
                c.reasons.is_empty().to_string(),
                c.reasons.join("; "),
            ];
            let controller: Vec<String> = if controlled {
                vec![opt(k.control_phase), opt(k.spectral_radius)]
            } else {
                Vec::new()
            };
            w.write_record(row.iter().chain(&controller).chain(&capture))
                .map_err(err)?;
        }
        let bytes = w.into_inner().map_err(|e| crate::Error::Numerical {
            what: "validate --cases-csv",
            message: e.to_string(),
        })?;
        String::from_utf8(bytes).map_err(|e| crate::Error::Numerical {
            what: "validate --cases-csv",
            message: e.to_string(),
        })
    }

    /// A short summary for people.
    pub fn to_text(&self) -> String {
        let g = |x: f64| crate::report::fmt_sig(x, 6);
        let opt = |v: Option<f64>| v.map_or("-".to_string(), g);
        let mut out = format!(
            "{}  design m_i = {} kg, d_i = {} N·s/m, k_i = {} N/m, margin γ = {}\n",
            if self.pass { "PASS" } else { "FAIL" },
            g(self.design.mass),
            g(self.design.damping),
            g(self.design.stiffness),
            g(self.margin)
        );
        out.push_str(&format!(
            "cases {} ({} with nominal, {}, {}); {} fail\n",
            self.cases,
            crate::report::count(self.corners, "corner", "corners"),
            crate::report::count(self.samples, "sample", "samples"),
            crate::report::count(self.sweep_points, "sweep point", "sweep points"),
            self.failure_count
        ));
        let w = &self.worst_case;
        let contact = match &w.law {
            Some(l) => format!(
                "law k = {} {}, e(v) = {}, m_t/e(v) = {} kg",
                g(w.contact_stiffness),
                self.contact_law
                    .as_ref()
                    .map_or("N/m^n".to_string(), |c| c.law.stiffness_unit()),
                g(l.restitution),
                opt(l.virtual_mass_limit)
            ),
            None => format!(
                "k_c = {} N/m, d_c = {} N·s/m",
                g(w.contact_stiffness),
                g(w.contact_damping)
            ),
        };
        out.push_str(&format!(
            "worst e_R = {}, utilization = {}, margin held = {}, at m_t = {} kg, v0 = {} m/s, {contact}{}\n",
            opt(self.worst_e_r),
            g(self.worst_utilization),
            opt(self.margin_held),
            g(w.target_mass),
            g(w.approach_speed),
            w.control_phase
                .map_or(String::new(), |p| format!(", clock phase {} periods", g(p))),
        ));
        if let Some(l) = &self.contact_law {
            out.push_str(&format!(
                "law {} through the {} engine: each case held to m_t/e(v) at its own impact speed\n",
                l.name, l.engine
            ));
        }
        if let Some(c) = &self.capture {
            let k = c.worst.capture;
            out.push_str(&format!(
                "capture utilization = {} (μ = {}), worst window W = {} at m_t = {} kg, v0 = {} m/s, t_c = {} s; {} not held at the closing\n",
                g(c.worst_utilization),
                g(c.time_margin),
                k.and_then(|k| k.window)
                    .map_or("unbounded (every window open)".into(), |w| format!("{} s", g(w))),
                g(c.worst.target_mass),
                g(c.worst.approach_speed),
                k.map_or("-".into(), |k| g(k.closing_end)),
                crate::report::count(c.missed, "case", "cases")
            ));
        }
        if let Some(r) = &self.realization {
            out.push_str(&r.to_text());
        }
        for s in &self.summary {
            out.push_str(&format!("fails: {s}\n"));
        }
        out
    }
}

//! Problem files: JSON descriptions of a scenario (and, for `recommend`, of a design
//! problem), with every field optional so that command-line flags can fill or override
//! them. Unknown fields are rejected with a message naming them.
//!
//! ```json
//! {
//!   "description": "The paper's Fig. 5 case",
//!   "hand":    { "mass": 10, "damping": 300, "stiffness": 50 },
//!   "target":  { "mass": 50, "approach_speed": 0.1 },
//!   "contact": { "stiffness": 50000, "damping": 30, "separation": "penetration" }
//! }
//! ```
//!
//! Two optional keys go beyond the paper's 1-D linear contact:
//! - `contact.law` ([`ContactLaw`], e.g. `{"hertz": {"stiffness": 2e8}}`): the contact
//!   force law of Eq. (2). The `linear` law is the same as `contact.stiffness`/`damping`
//!   (giving both with different values is refused). Any other law replaces them: giving
//!   `contact.stiffness` or `contact.damping` beside it is refused; the scenario carries
//!   the law ([`Scenario::law`]), and its linear stand-in for the half-sine prediction is
//!   worked out by the reports ([`crate::simulation::linear_stand_in`]), not here:
//!   parsing does not simulate. `simulate`, `sweep`, `recommend`,
//!   `validate` and `plot trace` run non-linear laws; the paper's figures and the design
//!   map refuse them ([`ProblemFile::require_linear_law`]).
//! - `target.geometry` ([`TargetGeometry`]: inertia tensor, contact point, normal): the
//!   target is a rigid body of mass `target.mass` (and `--target-mass`, and the ends of
//!   `target.mass_range`), reduced to its effective mass along the normal
//!   ([`RigidTarget::effective_mass`]), which becomes the scenario's `m_t`.

use crate::contact_law::ContactLaw;
use crate::error::{Error, Result, check_range, interval, limit, number};
use crate::geometry::{RigidTarget, TargetGeometry};
use crate::model::{Contact, Impedance, MAX_MASS, MIN_MASS, Scenario, SeparationRule, Target};
use crate::simulation::SimulationSettings;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest problem or report file read, bytes.
pub const MAX_FILE_BYTES: u64 = 4 << 20;

/// A closed interval `[lo, hi]`, written `[lo, hi]` in files and `LO:HI` on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<f64>", into = "[f64; 2]")]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl TryFrom<Vec<f64>> for Range {
    type Error = String;
    /// Read as a list of any length, so that `[1, 2, 3]` is named as such, not as
    /// "trailing characters".
    fn try_from(v: Vec<f64>) -> std::result::Result<Self, String> {
        if v.len() != 2 {
            return Err(format!(
                "invalid length {}, expected an array of length 2",
                v.len()
            ));
        }
        if !(v[0].is_finite() && v[1].is_finite()) {
            return Err(format!(
                "range [{}, {}]: expected two finite numbers",
                v[0], v[1]
            ));
        }
        if v[0] > v[1] {
            return Err(format!("range [{}, {}]: expected lo <= hi", v[0], v[1]));
        }
        Ok(Range { lo: v[0], hi: v[1] })
    }
}

impl From<Range> for [f64; 2] {
    fn from(r: Range) -> Self {
        [r.lo, r.hi]
    }
}

impl Range {
    /// Parses `LO:HI` for the flag or field `field`.
    pub fn parse(field: &str, s: &str) -> Result<Self> {
        let expected = "LO:HI with two finite numbers and LO <= HI, e.g. 40:60";
        let (lo, hi) = s
            .split_once(':')
            .ok_or_else(|| Error::invalid(field, s, expected))?;
        let num = |t: &str| t.trim().parse::<f64>().ok().filter(|v| v.is_finite());
        match (num(lo), num(hi)) {
            (Some(lo), Some(hi)) if lo <= hi => Ok(Range { lo, hi }),
            _ => Err(Error::invalid(field, s, expected)),
        }
    }

    /// Whether `v` lies in the range.
    pub fn contains(&self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }
}

/// The `hand` section.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandSection {
    /// `m_i`, kg.
    pub mass: Option<f64>,
    /// `d_i`, N·s/m.
    pub damping: Option<f64>,
    /// `k_i`, N/m.
    pub stiffness: Option<f64>,
    /// Design bounds on `m_i`, kg.
    pub mass_range: Option<Range>,
    /// Design bounds on `d_i`, N·s/m.
    pub damping_range: Option<Range>,
    /// Design bounds on `k_i`, N/m.
    pub stiffness_range: Option<Range>,
}

/// The `target` section.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSection {
    /// `m_t`, kg (with `geometry`: the body's mass `m`, not `m_t`).
    pub mass: Option<f64>,
    /// Uncertainty range of `m_t`, kg (with `geometry`: of the body's mass).
    pub mass_range: Option<Range>,
    /// `v0`, m/s.
    pub approach_speed: Option<f64>,
    /// Uncertainty range of `v0`, m/s.
    pub approach_speed_range: Option<Range>,
    /// Inertia tensor, contact point and normal: the target is then a rigid body of mass
    /// `mass`, reduced to its effective mass along the normal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geometry: Option<TargetGeometry>,
}

/// The `contact` section.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSection {
    /// `k_c`, N/m.
    pub stiffness: Option<f64>,
    /// Uncertainty range of `k_c`, N/m.
    pub stiffness_range: Option<Range>,
    /// `d_c`, N·s/m (default 0).
    pub damping: Option<f64>,
    /// Uncertainty range of `d_c`, N·s/m.
    pub damping_range: Option<Range>,
    /// End-of-contact rule (default `penetration`).
    pub separation: Option<SeparationRule>,
    /// Measured restitution `e` replacing the computed one for the boundary.
    pub restitution: Option<f64>,
    /// The contact force law (Eq. 2); absent: the linear law of `stiffness`, `damping`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub law: Option<ContactLaw>,
}

/// The `simulation` section.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSection {
    /// Horizon, s (default automatic).
    pub horizon: Option<f64>,
    /// Bound on the number of contacts.
    pub max_contacts: Option<usize>,
}

/// The `constraints` section of a design problem.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsSection {
    /// Largest stroke `max |x_h − x_hd|` over the whole run, m.
    pub max_stroke: Option<f64>,
    /// Largest peak contact force, N.
    pub max_peak_force: Option<f64>,
    /// Largest natural frequency `sqrt(k_i/m_i)` (controller bandwidth), rad/s.
    pub max_natural_frequency: Option<f64>,
    /// Allowed damping ratio `d_i/(2·sqrt(k_i·m_i))`.
    pub damping_ratio_range: Option<Range>,
}

/// The `design` section of a design problem.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSection {
    /// Margin `γ`, `0 ≤ γ < 1`.
    pub margin: Option<f64>,
    /// Objective: `match`, `min-force`, `min-stroke` or `max-window`.
    pub objective: Option<String>,
    /// Grid points per axis.
    pub grid: Option<usize>,
    /// Monte Carlo samples over the uncertainty set.
    pub samples: Option<usize>,
    /// Seed of the Monte Carlo draws.
    pub seed: Option<u64>,
}

/// The `grasp` section: the gripper of docs/physics.md section 10.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspSection {
    /// Closing time `t_g`, s.
    pub closing_time: Option<f64>,
    /// Capture depth `D`, m.
    pub capture_depth: Option<f64>,
    /// Latency `t_l` from the first contact to the closing's start, s (default 0).
    pub latency: Option<f64>,
    /// Largest relative speed at the closing, m/s (default: no limit).
    pub max_catch_speed: Option<f64>,
    /// Uncertainty range of the closing time, s.
    pub closing_time_range: Option<Range>,
    /// Time margin `μ` of `W ≥ (1 + μ)·(t_l + t_g)` (default 0.25).
    pub time_margin: Option<f64>,
}

/// Grasp values given on the command line; each overrides the problem file's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GraspOverrides {
    /// `--closing-time`, s.
    pub closing_time: Option<f64>,
    /// `--capture-depth`, m.
    pub capture_depth: Option<f64>,
    /// `--grasp-latency`, s.
    pub latency: Option<f64>,
    /// `--max-catch-speed`, m/s.
    pub max_catch_speed: Option<f64>,
    /// `--closing-time-range`, s.
    pub closing_time_range: Option<Range>,
    /// `--time-margin`.
    pub time_margin: Option<f64>,
}

/// The `controller` section: the flight computer realizing the impedance
/// (docs/physics.md section 11).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Control rate `f_c`, Hz.
    pub rate: Option<f64>,
    /// Delay `n_d` of the readings, whole periods (default 0).
    pub delay: Option<u32>,
    /// Velocity servo bandwidth `ω_s`, rad/s (with `arm_mass`; neither: an ideal servo).
    pub servo_bandwidth: Option<f64>,
    /// The arm's apparent mass at the hand along the normal `m_a`, kg (with
    /// `servo_bandwidth`).
    pub arm_mass: Option<f64>,
    /// Phase `φ` of the sampling clock, periods in `[0, 1)` (default 0, or the middle of
    /// `phase_range`).
    pub phase: Option<f64>,
    /// Uncertainty range of the phase, periods within `[0, 1)`.
    pub phase_range: Option<Range>,
}

/// Controller values given on the command line; each overrides the problem file's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ControllerOverrides {
    /// `--control-rate`, Hz.
    pub rate: Option<f64>,
    /// `--control-delay`, periods.
    pub delay: Option<u32>,
    /// `--servo-bandwidth`, rad/s.
    pub servo_bandwidth: Option<f64>,
    /// `--arm-mass`, kg.
    pub arm_mass: Option<f64>,
    /// `--control-phase`, periods.
    pub phase: Option<f64>,
}

/// A problem file. Every field is optional; commands say which they need.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemFile {
    /// Free text.
    pub description: Option<String>,
    /// The hand.
    #[serde(default)]
    pub hand: HandSection,
    /// The target.
    #[serde(default)]
    pub target: TargetSection,
    /// The contact.
    #[serde(default)]
    pub contact: ContactSection,
    /// Equilibrium point velocity `u`, m/s (default 0).
    pub equilibrium_velocity: Option<f64>,
    /// Simulation settings.
    #[serde(default)]
    pub simulation: SimulationSection,
    /// Design constraints.
    #[serde(default)]
    pub constraints: ConstraintsSection,
    /// Design settings.
    #[serde(default)]
    pub design: DesignSection,
    /// The gripper (absent: the capture sequence is not modelled).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grasp: Option<GraspSection>,
    /// The flight computer realizing the impedance (absent: the ideal impedance hand).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerSection>,
}

/// A JSON error as one line naming the key it happened at (`hand.mass: invalid type …`),
/// with control characters of the input escaped so that it stays one line.
pub fn json_error_message(e: &serde_path_to_error::Error<serde_json::Error>) -> String {
    let path = e.path().to_string();
    let inner = plain_type_names(&e.inner().to_string());
    let message = if path.is_empty() || path == "." {
        inner
    } else {
        format!("{path}: {inner}")
    };
    message
        .chars()
        .flat_map(|c| {
            if c.is_control() {
                c.escape_default().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect()
}

/// A string of the input shown in a one-line message: at most 64 characters, control
/// characters escaped.
fn shown_string(s: &str) -> String {
    let mut out: String = s.chars().take(64).flat_map(char::escape_default).collect();
    if s.chars().count() > 64 {
        out.push('…');
    }
    out
}

/// serde's words for what it expected, with Rust's type names (`struct ProblemFile`,
/// `struct HandSection with 6 elements`, `f64`, `usize`) replaced by what a person writes
/// in a JSON file. An array read into an object ("invalid length 3, expected struct …")
/// is named as an array.
fn plain_type_names(message: &str) -> String {
    const OBJECT: &str = "an object of named keys";
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(i) = rest.find("expected struct ") {
        let mut head = &rest[..i];
        // "invalid length 3, " before it: an array was given.
        if let Some(j) = head.rfind("invalid length ")
            && head[j..].ends_with(", ")
            && head[j + "invalid length ".len()..head.len() - 2]
                .chars()
                .all(|c| c.is_ascii_digit())
        {
            out.push_str(&head[..j]);
            out.push_str("invalid type: sequence (an array), ");
            head = "";
        }
        out.push_str(head);
        out.push_str("expected ");
        out.push_str(OBJECT);
        let after = &rest[i + "expected struct ".len()..];
        let name_end = after
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(after.len());
        let mut after = &after[name_end..];
        // " with 6 elements" / " with 1 element".
        if let Some(w) = after.strip_prefix(" with ") {
            let digits = w.find(|c: char| !c.is_ascii_digit()).unwrap_or(w.len());
            let w = &w[digits..];
            if digits > 0 {
                if let Some(w) = w.strip_prefix(" elements") {
                    after = w;
                } else if let Some(w) = w.strip_prefix(" element") {
                    after = w;
                }
            }
        }
        rest = after;
    }
    out.push_str(rest);
    out.replace("invalid type: unit variant", "invalid type: a bare name")
        .replace("expected f64", "expected a number")
        .replace("expected usize", "expected a whole number")
        .replace("expected u64", "expected a whole number")
        .replace("expected u32", "expected a whole number")
}

/// The number literal a "number out of range" error of serde_json points at (`1e999`):
/// the run of number characters ending at the error's line and column.
fn out_of_range_literal(text: &str, e: &serde_json::Error) -> Option<String> {
    if !e.to_string().starts_with("number out of range") {
        return None;
    }
    let line = text.lines().nth(e.line().checked_sub(1)?)?;
    let is_number = |c: char| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-');
    // The column counts bytes up to the last one read, which lies inside the literal or
    // just past it; take the whole run of number characters around it.
    let end = e.column().min(line.len());
    let end = line.get(..end)?.rfind(is_number)? + 1;
    let start = line[..end]
        .rfind(|c: char| !is_number(c))
        .map_or(0, |i| i + 1);
    let literal = &line[start..end];
    (!literal.is_empty() && literal.len() <= 64).then(|| literal.to_string())
}

/// Reads a whole file of at most [`MAX_FILE_BYTES`], refusing directories and larger files.
pub fn read_bounded(path: &Path) -> Result<String> {
    let file_err = |message: String| Error::File {
        path: path.to_path_buf(),
        message,
    };
    let meta = std::fs::metadata(path).map_err(|e| file_err(e.to_string()))?;
    if meta.is_dir() {
        return Err(file_err("is a directory; expected a JSON file".into()));
    }
    use std::io::Read;
    let f = std::fs::File::open(path).map_err(|e| file_err(e.to_string()))?;
    let mut text = String::new();
    f.take(MAX_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| file_err(format!("cannot read as UTF-8 text: {e}")))?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(file_err(format!(
            "larger than {MAX_FILE_BYTES} bytes; expected a small JSON file"
        )));
    }
    // A byte order mark is not JSON: skip it (Windows editors write one).
    if text.starts_with(BOM) {
        text.drain(..BOM.len_utf8());
    }
    Ok(text)
}

/// The byte order mark some editors put before UTF-8 text; it is not part of the JSON.
const BOM: char = '\u{feff}';

/// The keys of a problem file whose values are objects of named keys (`""`: the file
/// itself; `contact.law.*`: the parameters of whichever law is named).
const OBJECT_KEYS: &[&str] = &[
    "",
    "hand",
    "target",
    "target.geometry",
    "contact",
    "contact.law",
    "contact.law.*",
    "simulation",
    "constraints",
    "design",
];

/// The first key of [`OBJECT_KEYS`] that holds an array, and the array as text (at most
/// 60 characters). Serde would take an array for a struct, its elements as the fields
/// in order (`"hand": [10, 300, 50]`, `{"hertz": [2e8, 1.5]}`): a file that means an
/// object must say which value is which.
fn array_for_object(v: &serde_json::Value) -> Option<(String, String)> {
    let shown = |a: &serde_json::Value| {
        let t = a.to_string();
        match t.char_indices().nth(57) {
            Some((i, _)) => format!("{}...", &t[..i]),
            None => t,
        }
    };
    for key in OBJECT_KEYS {
        let (path, wild) = match key.strip_suffix(".*") {
            Some(p) => (p, true),
            None => (*key, false),
        };
        let mut at = Some(v);
        for part in path.split('.').filter(|p| !p.is_empty()) {
            at = at.and_then(|x| x.get(part));
        }
        let Some(at) = at else { continue };
        let found: Vec<(String, &serde_json::Value)> = match (wild, at) {
            (false, a) => vec![(path.to_string(), a)],
            (true, serde_json::Value::Object(m)) => {
                m.iter().map(|(k, a)| (format!("{path}.{k}"), a)).collect()
            }
            (true, _) => Vec::new(),
        };
        for (name, a) in found {
            if a.is_array() {
                return Some((name, shown(a)));
            }
        }
    }
    None
}

impl ProblemFile {
    /// Parses a problem from JSON text; `origin` names it in errors. A leading byte order
    /// mark is skipped.
    pub fn from_json(text: &str, origin: &Path) -> Result<Self> {
        let text = text.strip_prefix(BOM).unwrap_or(text);
        if text.trim().is_empty() {
            return Err(Error::Parse {
                path: origin.to_path_buf(),
                message: "empty file; expected a JSON object".into(),
            });
        }
        let err = |message: String| Error::Parse {
            path: origin.to_path_buf(),
            message,
        };
        // An array where an object belongs, named before serde reads it field by field.
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(text)
            && let Some((key, array)) = array_for_object(&v)
        {
            let place = if key.is_empty() {
                "the problem".to_string()
            } else {
                key
            };
            return Err(err(format!(
                "{place} = {array}: expected an object of named keys ({{\"key\": value, …}}), \
                 not an array"
            )));
        }
        // A report of this tool (`"schema": "vmitune.recommend/1"`) given as a problem.
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(text)
            && let Some(schema) = v.get("schema").and_then(|s| s.as_str())
            && schema.starts_with("vmitune.")
        {
            let hint = if schema.starts_with("vmitune.recommend/") {
                "; give a recommend report as --report REPORT.json (simulate, validate, plot \
                 trace)"
            } else {
                ""
            };
            return Err(err(format!(
                "schema = {}: expected a problem file, not a report of vmitune{hint}",
                shown_string(schema)
            )));
        }
        // An array too deep for the JSON reader is still an array: serde would read the
        // problem from it element by element and name its first element instead.
        if text.trim_start().starts_with('[') {
            return Err(err(
                "the problem is an array; expected an object of named keys \
                 ({\"key\": value, …})"
                    .into(),
            ));
        }
        let mut de = serde_json::Deserializer::from_str(text);
        let parsed: Self = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let mut message = json_error_message(&e);
            if let Some(literal) = out_of_range_literal(text, e.inner()) {
                // serde_json names the place, not the number: quote it.
                message = message.replacen(
                    "number out of range",
                    &format!("{literal} is out of range (expected a finite number)"),
                    1,
                );
            }
            err(message)
        })?;
        // Nothing but white space may follow the object.
        de.end().map_err(|e| err(e.to_string()))?;
        Ok(parsed)
    }

    /// Reads and parses a problem file.
    pub fn load(path: &Path) -> Result<Self> {
        Self::from_json(&read_bounded(path)?, path)
    }
}

/// Scenario values given on the command line; each overrides the problem file's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScenarioOverrides {
    /// `m_i`, kg.
    pub hand_mass: Option<f64>,
    /// `d_i`, N·s/m.
    pub hand_damping: Option<f64>,
    /// `k_i`, N/m.
    pub hand_stiffness: Option<f64>,
    /// `m_t`, kg.
    pub target_mass: Option<f64>,
    /// `v0`, m/s.
    pub approach_speed: Option<f64>,
    /// `k_c`, N/m.
    pub contact_stiffness: Option<f64>,
    /// `d_c`, N·s/m.
    pub contact_damping: Option<f64>,
    /// The contact law (`--contact-law`): replaces the problem file's whole contact model
    /// (its `contact.law`, `contact.stiffness` and `contact.damping`).
    pub contact_law: Option<ContactLaw>,
    /// End-of-contact rule.
    pub separation: Option<SeparationRule>,
    /// Measured restitution `e`.
    pub restitution: Option<f64>,
    /// `u`, m/s.
    pub equilibrium_velocity: Option<f64>,
    /// Horizon, s.
    pub horizon: Option<f64>,
    /// Bound on the number of contacts.
    pub max_contacts: Option<usize>,
    /// The gripper's values.
    pub grasp: GraspOverrides,
    /// The controller's values.
    pub controller: ControllerOverrides,
}

/// The one rule for a value that also has a range (`target.mass` and `mass_range`,
/// `approach_speed` and `approach_speed_range`, `contact.stiffness` and `stiffness_range`,
/// `contact.damping` and `damping_range`), followed by every command: the value given,
/// refused (naming `field`) when it lies outside its range; else the middle of the range;
/// `None` when neither is given.
pub fn nominal_value(field: &str, value: Option<f64>, range: Option<Range>) -> Result<Option<f64>> {
    match (value, range) {
        (Some(v), Some(r)) if !r.contains(v) => Err(Error::invalid(
            field,
            number(v),
            format!("a value inside its range {}", interval(r.lo, false, r.hi)),
        )),
        (Some(v), _) => Ok(Some(v)),
        (None, Some(r)) => Ok(Some(0.5 * (r.lo + r.hi))),
        (None, None) => Ok(None),
    }
}

/// A range whose ends `{field}.lo` and `{field}.hi` must both lie in `(0, max]` (`unit`).
pub(crate) fn positive_range(field: &str, r: Range, max: f64, unit: &str) -> Result<Range> {
    check_range(&format!("{field}.lo"), r.lo, 0.0, true, max, unit)?;
    check_range(&format!("{field}.hi"), r.hi, 0.0, true, max, unit)?;
    Ok(r)
}

/// Largest approach speed (m/s) not warned about: faster is unusual for a capture and
/// more likely a value in cm/s.
pub const PLAUSIBLE_APPROACH_SPEED: f64 = 1.0;
/// Largest stroke limit (m) not warned about: longer is unusual for a hand and more
/// likely a value in cm.
pub const PLAUSIBLE_STROKE: f64 = 1.0;

/// Warnings (one line each, without a prefix) for values that are valid but implausible
/// in SI units and likely meant in others (issue 15: `--max-stroke 5` meant 5 cm): an
/// approach speed (or the top of its range) over [`PLAUSIBLE_APPROACH_SPEED`], a stroke
/// limit over [`PLAUSIBLE_STROKE`]. They are not refusals: the values are used as given.
pub fn unit_warnings(
    approach_speed: Option<f64>,
    approach_speed_range: Option<Range>,
    max_stroke: Option<f64>,
) -> Vec<String> {
    const SI: &str = "values are SI: m, m/s";
    let mut w = Vec::new();
    match (approach_speed_range, approach_speed) {
        (Some(r), _) if r.hi > PLAUSIBLE_APPROACH_SPEED => w.push(format!(
            "approach_speed_range = [{}, {}] m/s reaches over {} m/s, unusual for a capture; \
             {SI} ({} cm/s is {} m/s)",
            number(r.lo),
            number(r.hi),
            limit(PLAUSIBLE_APPROACH_SPEED),
            number(r.hi),
            number(r.hi / 100.0)
        )),
        (_, Some(v)) if v > PLAUSIBLE_APPROACH_SPEED => w.push(format!(
            "approach_speed = {} m/s is over {} m/s, unusual for a capture; {SI} ({} cm/s is \
             {} m/s)",
            number(v),
            limit(PLAUSIBLE_APPROACH_SPEED),
            number(v),
            number(v / 100.0)
        )),
        _ => {}
    }
    if let Some(s) = max_stroke
        && s > PLAUSIBLE_STROKE
    {
        w.push(format!(
            "max_stroke = {} m is over {} m, unusual for a hand's stroke; {SI} ({} cm is {} m)",
            number(s),
            limit(PLAUSIBLE_STROKE),
            number(s),
            number(s / 100.0)
        ));
    }
    w
}

fn required(v: Option<f64>, field: &str, flag: &str, key: &str) -> Result<f64> {
    v.ok_or_else(|| Error::Missing {
        field: field.into(),
        hint: format!("give {flag} or \"{key}\" in the problem file"),
    })
}

/// The contact model of a problem: the linear law's values as given, or another law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactModel {
    /// The linear spring–dashpot of Eq. (3), `k_c` and `d_c` as given (each may be absent).
    Linear {
        /// `k_c`, N/m.
        stiffness: Option<f64>,
        /// `d_c`, N·s/m.
        damping: Option<f64>,
    },
    /// A law other than [`ContactLaw::Linear`], validated.
    Law(ContactLaw),
}

impl ProblemFile {
    /// The contact law given (`--contact-law`, else `contact.law`), without checks; `None`
    /// when the contact is given by `k_c`, `d_c` only (the linear law).
    pub fn contact_law(&self, o: &ScenarioOverrides) -> Option<ContactLaw> {
        o.contact_law.or(self.contact.law)
    }

    /// The contact law given, when it is not the linear one.
    pub fn nonlinear_law(&self, o: &ScenarioOverrides) -> Option<ContactLaw> {
        self.contact_law(o).filter(|l| !l.is_linear())
    }

    /// Refuses a non-linear contact law for `command`, which is defined for the linear
    /// law only: `contact.law = <name>: expected the linear law for <command>: <why>`.
    pub fn require_linear_law(
        &self,
        o: &ScenarioOverrides,
        command: &str,
        why: &str,
    ) -> Result<()> {
        match self.nonlinear_law(o) {
            Some(law) => Err(Error::invalid(
                "contact.law",
                law.name(),
                format!("the linear law for {command}: {why}"),
            )),
            None => Ok(()),
        }
    }

    /// The contact model with the overrides applied. `--contact-law` replaces the file's
    /// whole contact model; a law beside `k_c`/`d_c` (from the same level, or `--contact-
    /// stiffness`/`--contact-damping` beside the file's law) is refused unless it is the
    /// linear law with the same values. The law is validated.
    pub fn contact_model(&self, o: &ScenarioOverrides) -> Result<ContactModel> {
        let (law, law_key) = match (o.contact_law, self.contact.law) {
            (Some(l), _) => (Some(l), "--contact-law"),
            (None, Some(l)) => (Some(l), "contact.law"),
            (None, None) => (None, ""),
        };
        let file = o.contact_law.is_none();
        let given = |flag: Option<f64>, key: &'static str, file_value: Option<f64>, flag_name| {
            flag.map(|v| (v, flag_name))
                .or(file_value.filter(|_| file).map(|v| (v, key)))
        };
        let k = given(
            o.contact_stiffness,
            "contact.stiffness",
            self.contact.stiffness,
            "--contact-stiffness",
        );
        let d = given(
            o.contact_damping,
            "contact.damping",
            self.contact.damping,
            "--contact-damping",
        );
        let Some(law) = law else {
            return Ok(ContactModel::Linear {
                stiffness: k.map(|(v, _)| v),
                damping: d.map(|(v, _)| v),
            });
        };
        law.validate()?;
        let name = law.name();
        match law {
            ContactLaw::Linear { stiffness, damping } => {
                for (given, value, field, unit) in [
                    (k, stiffness, "stiffness", "N/m"),
                    (d, damping, "damping", "N·s/m"),
                ] {
                    if let Some((v, key)) = given
                        && v != value
                    {
                        return Err(Error::invalid(
                            key,
                            number(v),
                            format!(
                                "the linear law's {field} in {law_key} ({} {unit}) when both \
                                 are given; give only one of them",
                                number(value)
                            ),
                        ));
                    }
                }
                Ok(ContactModel::Linear {
                    stiffness: Some(stiffness),
                    damping: Some(damping),
                })
            }
            _ => {
                if let Some((v, key)) = k.or(d) {
                    return Err(Error::invalid(
                        key,
                        number(v),
                        format!(
                            "no {key} beside {law_key} = {name}: the law gives the whole \
                             contact force (with its own stiffness, in {}); give only one of \
                             them",
                            law.stiffness_unit()
                        ),
                    ));
                }
                Ok(ContactModel::Law(law))
            }
        }
    }

    /// The target's geometry (`target.geometry`), if given.
    pub fn target_geometry(&self) -> Option<TargetGeometry> {
        self.target.geometry
    }

    /// The rigid target (body mass from `--target-mass`, else `target.mass`) when a
    /// geometry is given, validated.
    pub fn rigid_target(&self, o: &ScenarioOverrides) -> Result<Option<RigidTarget>> {
        let Some(g) = self.target.geometry else {
            return Ok(None);
        };
        let mass = self.body_mass(o)?;
        check_range("target_mass", mass, MIN_MASS, false, MAX_MASS, "kg")?;
        RigidTarget::new(mass, g).map(Some)
    }

    /// The target's body mass, kg: `--target-mass`, else `target.mass`, else the middle
    /// of `target.mass_range` ([`nominal_value`]); required.
    fn body_mass(&self, o: &ScenarioOverrides) -> Result<f64> {
        required(
            nominal_value(
                "target_mass",
                o.target_mass.or(self.target.mass),
                self.target.mass_range,
            )?,
            "target_mass",
            "--target-mass",
            "target.mass",
        )
    }

    /// The mass along the contact normal (kg) of a body of mass `mass` (kg): the effective
    /// mass when the problem gives a geometry, else `mass` itself.
    pub fn target_mass_along_normal(&self, mass: f64) -> Result<f64> {
        match self.target.geometry {
            Some(g) => {
                check_range("target_mass", mass, MIN_MASS, false, MAX_MASS, "kg")?;
                RigidTarget::new(mass, g)?.effective_mass()
            }
            None => Ok(mass),
        }
    }

    /// The target and contact of the problem with the overrides applied, the hand left
    /// to the caller (`hand` may be any impedance, e.g. a design candidate).
    ///
    /// With `target.geometry`, `m_t` is the effective mass of the body of mass
    /// `target.mass` (or `--target-mass`). The scenario carries the contact law given
    /// ([`ProblemFile::contact_law`]); under a non-linear law the contact's `k_c` and
    /// `d_c` are the law's spring coefficient `k` and 0, which no engine uses (the
    /// Runge–Kutta engine takes only the contact's separation rule and restitution).
    pub fn scenario_with_hand(&self, o: &ScenarioOverrides, hand: Impedance) -> Result<Scenario> {
        let mass = self.target_mass_along_normal(self.body_mass(o)?)?;
        let target = Target::new(
            mass,
            required(
                nominal_value(
                    "approach_speed",
                    o.approach_speed.or(self.target.approach_speed),
                    self.target.approach_speed_range,
                )?,
                "approach_speed",
                "--approach-speed",
                "target.approach_speed",
            )?,
        );
        let separation = o.separation.or(self.contact.separation).unwrap_or_default();
        let (stiffness, damping) = match self.contact_model(o)? {
            ContactModel::Linear { stiffness, damping } => (
                nominal_value("contact_stiffness", stiffness, self.contact.stiffness_range)?
                    .ok_or_else(|| Error::Missing {
                        field: "contact_stiffness".into(),
                        hint:
                            "give --contact-stiffness or \"contact.stiffness\" in the problem file \
                           (or a contact law: --contact-law or \"contact.law\")"
                                .into(),
                    })?,
                nominal_value("contact_damping", damping, self.contact.damping_range)?
                    .unwrap_or(0.0),
            ),
            ContactModel::Law(law) => {
                // The law's k must lie in `contact.stiffness_range`, as `recommend` holds it.
                nominal_value(
                    &format!("contact.law.{}.stiffness", law.name()),
                    Some(law.spring().0),
                    self.contact.stiffness_range,
                )?;
                hand.validate()?;
                target.validate()?;
                (law.spring().0, 0.0)
            }
        };
        let contact = Contact::new(stiffness, damping, separation)
            .with_restitution(o.restitution.or(self.contact.restitution));
        let mut scenario = Scenario::new(hand, target, contact).with_equilibrium_velocity(
            o.equilibrium_velocity
                .or(self.equilibrium_velocity)
                .unwrap_or(0.0),
        );
        scenario.law = self.contact_law(o);
        scenario.grasp = self.grasp(o)?;
        scenario.controller = self.controller(o)?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// The controller with the overrides applied (`--control-rate` over
    /// `controller.rate`, …), validated; `None` when neither the file nor the flags give
    /// one. A controller needs its rate; the servo needs both its bandwidth and the arm's
    /// mass (neither: the ideal servo); the phase defaults to the middle of
    /// `controller.phase_range`, else 0.
    pub fn controller(&self, o: &ScenarioOverrides) -> Result<Option<crate::Controller>> {
        let f = self.controller.clone().unwrap_or_default();
        let c = &o.controller;
        let rate = c.rate.or(f.rate);
        let delay = c.delay.or(f.delay);
        let bandwidth = c.servo_bandwidth.or(f.servo_bandwidth);
        let arm_mass = c.arm_mass.or(f.arm_mass);
        let range = f.phase_range;
        if let Some(r) = range {
            crate::controller::check_phase("controller.phase_range.lo", r.lo)?;
            crate::controller::check_phase("controller.phase_range.hi", r.hi)?;
        }
        // A phase on the command line fixes it (the range is then not swept).
        let phase = match c.phase {
            Some(p) => Some(p),
            None => nominal_value("controller.phase", f.phase, range)?,
        };
        let any = self.controller.is_some()
            || rate.is_some()
            || delay.is_some()
            || bandwidth.is_some()
            || arm_mass.is_some()
            || phase.is_some();
        if !any {
            return Ok(None);
        }
        let mut controller = crate::Controller::new(required(
            rate,
            "controller.rate",
            "--control-rate",
            "controller.rate",
        )?)
        .delay(delay.unwrap_or(0))
        .phase(phase.unwrap_or(0.0));
        match (bandwidth, arm_mass) {
            (Some(b), Some(m)) => controller = controller.servo(b, m),
            (None, None) => {}
            (Some(_), None) => {
                return Err(Error::Missing {
                    field: "controller.arm_mass".into(),
                    hint: "a servo bandwidth needs the arm's mass it drives: give --arm-mass or \
                           \"controller.arm_mass\" in the problem file (neither: an ideal servo)"
                        .into(),
                });
            }
            (None, Some(_)) => {
                return Err(Error::Missing {
                    field: "controller.servo_bandwidth".into(),
                    hint: "the arm's mass acts through a servo of finite bandwidth: give \
                           --servo-bandwidth or \"controller.servo_bandwidth\" in the problem \
                           file (neither: an ideal servo, where the arm's mass does not act)"
                        .into(),
                });
            }
        }
        controller.validate()?;
        Ok(Some(controller))
    }

    /// The gripper with the overrides applied (`--closing-time` over `grasp.closing_time`,
    /// else the middle of `grasp.closing_time_range`, …), validated; `None` when neither
    /// the file nor the flags give one. A gripper needs its closing time and capture
    /// depth; `latency` defaults to 0.
    pub fn grasp(&self, o: &ScenarioOverrides) -> Result<Option<crate::grasp::Grasp>> {
        let f = self.grasp.clone().unwrap_or_default();
        let g = &o.grasp;
        let range = g.closing_time_range.or(f.closing_time_range);
        // The range's ends first: its middle is the nominal closing time.
        if let Some(r) = range {
            positive_range(
                "grasp.closing_time_range",
                r,
                crate::grasp::MAX_GRASP_TIME,
                "s",
            )?;
        }
        let closing = nominal_value(
            "grasp.closing_time",
            g.closing_time.or(f.closing_time),
            range,
        )?;
        let depth = g.capture_depth.or(f.capture_depth);
        let latency = g.latency.or(f.latency);
        let speed = g.max_catch_speed.or(f.max_catch_speed);
        let margin = g.time_margin.or(f.time_margin);
        let any = self.grasp.is_some()
            || [closing, depth, latency, speed, margin]
                .iter()
                .any(Option::is_some);
        if !any {
            return Ok(None);
        }
        let grasp = crate::grasp::Grasp::new(
            required(
                closing,
                "grasp.closing_time",
                "--closing-time",
                "grasp.closing_time",
            )?,
            required(
                depth,
                "grasp.capture_depth",
                "--capture-depth",
                "grasp.capture_depth",
            )?,
        )
        .latency(latency.unwrap_or(0.0))
        .max_catch_speed(speed);
        grasp.validate()?;
        self.time_margin(o)?;
        Ok(Some(grasp))
    }

    /// The time margin `μ` of the capture requirement (`--time-margin`, else
    /// `grasp.time_margin`, else 0.25), validated: in `[0, 100]`.
    pub fn time_margin(&self, o: &ScenarioOverrides) -> Result<f64> {
        let m = o
            .grasp
            .time_margin
            .or(self.grasp.as_ref().and_then(|g| g.time_margin))
            .unwrap_or(crate::grasp::DEFAULT_TIME_MARGIN);
        check_range(
            "grasp.time_margin",
            m,
            0.0,
            false,
            crate::grasp::MAX_TIME_MARGIN,
            "(dimensionless)",
        )?;
        Ok(m)
    }

    /// The closing-time range (`--closing-time-range`, else `grasp.closing_time_range`).
    pub fn closing_time_range(&self, o: &ScenarioOverrides) -> Option<Range> {
        o.grasp
            .closing_time_range
            .or(self.grasp.as_ref().and_then(|g| g.closing_time_range))
    }

    /// The full scenario (hand included) with the overrides applied, validated.
    pub fn scenario(&self, o: &ScenarioOverrides) -> Result<Scenario> {
        let hand = Impedance::new(
            required(
                o.hand_mass.or(self.hand.mass),
                "hand_mass",
                "--hand-mass",
                "hand.mass",
            )?,
            required(
                o.hand_damping.or(self.hand.damping),
                "hand_damping",
                "--hand-damping",
                "hand.damping",
            )?,
            required(
                o.hand_stiffness.or(self.hand.stiffness),
                "hand_stiffness",
                "--hand-stiffness",
                "hand.stiffness",
            )?,
        );
        self.scenario_with_hand(o, hand)
    }

    /// The [`unit_warnings`] of the scenario with the overrides applied (its approach
    /// speed, as [`ProblemFile::scenario`] resolves it, and the file's range of it), for
    /// `simulate`, `sweep` and `plot`; empty when the speed cannot be resolved (the
    /// scenario's refusal says why).
    pub fn unit_warnings(&self, o: &ScenarioOverrides) -> Vec<String> {
        let v = nominal_value(
            "approach_speed",
            o.approach_speed.or(self.target.approach_speed),
            self.target.approach_speed_range,
        );
        unit_warnings(v.ok().flatten(), self.target.approach_speed_range, None)
    }

    /// The simulation settings with the overrides applied, validated.
    pub fn settings(&self, o: &ScenarioOverrides) -> Result<SimulationSettings> {
        let s = SimulationSettings::default()
            .horizon(o.horizon.or(self.simulation.horizon))
            .max_contacts(
                o.max_contacts
                    .or(self.simulation.max_contacts)
                    .unwrap_or(crate::simulation::DEFAULT_MAX_CONTACTS),
            );
        s.validate()?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_fields_are_named() {
        let err =
            ProblemFile::from_json(r#"{"hand": {"mass": 1, "massx": 2}}"#, Path::new("p.json"))
                .unwrap_err();
        assert!(err.to_string().contains("massx"), "{err}");
    }

    #[test]
    fn ranges_parse_and_refuse() {
        assert_eq!(
            Range::parse("r", "1:2").unwrap(),
            Range { lo: 1.0, hi: 2.0 }
        );
        for bad in ["2:1", ":1", "1:", "1", "a:b", "nan:1", "1:inf"] {
            assert!(Range::parse("r", bad).is_err(), "{bad}");
        }
        assert!(
            ProblemFile::from_json(r#"{"target": {"mass_range": [3, 1]}}"#, Path::new("p"))
                .is_err()
        );
    }

    #[test]
    fn flags_override_file() {
        let p = ProblemFile::from_json(
            r#"{"hand": {"mass": 10, "damping": 300, "stiffness": 50},
                "target": {"mass": 50, "approach_speed": 0.1},
                "contact": {"stiffness": 50000, "damping": 30}}"#,
            Path::new("p"),
        )
        .unwrap();
        let o = ScenarioOverrides {
            hand_mass: Some(20.0),
            ..Default::default()
        };
        let s = p.scenario(&o).unwrap();
        assert_eq!(s.hand.mass, 20.0);
        assert_eq!(s.hand.damping, 300.0);
        let missing = ProblemFile::default().scenario(&o).unwrap_err();
        assert!(missing.to_string().contains("hand_damping"), "{missing}");
    }
}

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

use crate::error::{Error, Result};
use crate::model::{Contact, Impedance, Scenario, SeparationRule, Target};
use crate::simulation::SimulationSettings;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest problem or report file read, bytes.
pub const MAX_FILE_BYTES: u64 = 4 << 20;

/// A closed interval `[lo, hi]`, written `[lo, hi]` in files and `LO:HI` on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "[f64; 2]", into = "[f64; 2]")]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl TryFrom<[f64; 2]> for Range {
    type Error = String;
    fn try_from(v: [f64; 2]) -> std::result::Result<Self, String> {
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
    /// `m_t`, kg.
    pub mass: Option<f64>,
    /// Uncertainty range of `m_t`, kg.
    pub mass_range: Option<Range>,
    /// `v0`, m/s.
    pub approach_speed: Option<f64>,
    /// Uncertainty range of `v0`, m/s.
    pub approach_speed_range: Option<Range>,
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
    /// Objective: `match`, `min-force` or `min-stroke`.
    pub objective: Option<String>,
    /// Grid points per axis.
    pub grid: Option<usize>,
    /// Monte Carlo samples over the uncertainty set.
    pub samples: Option<usize>,
    /// Seed of the Monte Carlo draws.
    pub seed: Option<u64>,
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
}

/// A JSON error as one line naming the key it happened at (`hand.mass: invalid type …`),
/// with control characters of the input escaped so that it stays one line.
pub fn json_error_message(e: &serde_path_to_error::Error<serde_json::Error>) -> String {
    let path = e.path().to_string();
    let inner = e.inner().to_string();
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
    Ok(text)
}

impl ProblemFile {
    /// Parses a problem from JSON text; `origin` names it in errors.
    pub fn from_json(text: &str, origin: &Path) -> Result<Self> {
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
        let mut de = serde_json::Deserializer::from_str(text);
        let parsed: Self =
            serde_path_to_error::deserialize(&mut de).map_err(|e| err(json_error_message(&e)))?;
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
}

fn required(v: Option<f64>, field: &str, flag: &str, key: &str) -> Result<f64> {
    v.ok_or_else(|| Error::Missing {
        field: field.into(),
        hint: format!("give {flag} or \"{key}\" in the problem file"),
    })
}

impl ProblemFile {
    /// The target and contact of the problem with the overrides applied, the hand left
    /// to the caller (`hand` may be any impedance, e.g. a design candidate).
    pub fn scenario_with_hand(&self, o: &ScenarioOverrides, hand: Impedance) -> Result<Scenario> {
        let target = Target::new(
            required(
                o.target_mass.or(self.target.mass),
                "target_mass",
                "--target-mass",
                "target.mass",
            )?,
            required(
                o.approach_speed.or(self.target.approach_speed),
                "approach_speed",
                "--approach-speed",
                "target.approach_speed",
            )?,
        );
        let contact = Contact::new(
            required(
                o.contact_stiffness.or(self.contact.stiffness),
                "contact_stiffness",
                "--contact-stiffness",
                "contact.stiffness",
            )?,
            o.contact_damping.or(self.contact.damping).unwrap_or(0.0),
            o.separation.or(self.contact.separation).unwrap_or_default(),
        )
        .with_restitution(o.restitution.or(self.contact.restitution));
        let scenario = Scenario::new(hand, target, contact).with_equilibrium_velocity(
            o.equilibrium_velocity
                .or(self.equilibrium_velocity)
                .unwrap_or(0.0),
        );
        scenario.validate()?;
        Ok(scenario)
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

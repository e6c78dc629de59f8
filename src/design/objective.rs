//! What `recommend` optimises, as data: for each [`Objective`] its name (in problem files
//! and on the command line), the worst-case [`Quantity`] it ranks candidates by, whether
//! that is minimised or maximised ([`Aim`]), its tie-break and the utilization its
//! trust-region steps aim at ([`Objective::spec`], the one place that defines them).
//!
//! Adding an objective is a variant of [`Objective`] and its arm in [`Objective::spec`].
//! This module uses no other module of the design search; [`Quantity`]'s values are read
//! from an evaluation by `Evaluation::quantity` ([`super::evaluate`]).

use crate::error::{Error, Result};
use serde::Serialize;

/// A worst-case quantity of a candidate over a scenario set, each a field of
/// `Evaluation`. Their order is that of [`Quantity::ALL`] and of [`Quantity::index`],
/// the row of each in the trust region's finite-difference gradients.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// The largest utilization of the simulated `m_v`, `m_v·e/((1 − γ)·m_t)`.
    Utilization,
    /// The largest utilization of the predicted (impulse-based) `m_v`.
    PredictedUtilization,
    /// The largest stroke, m.
    Stroke,
    /// The largest peak contact force, N.
    PeakForce,
    /// The largest capture utilization `(1 + μ)·(t_l + t_g)/W` (0 without a grasp or
    /// with every window open).
    CaptureUtilization,
    /// The shortest capture window `W`, s (infinite when every window is open).
    Window,
}

impl Quantity {
    /// Every quantity, in [`Quantity::index`] order.
    pub const ALL: [Quantity; 6] = [
        Quantity::Utilization,
        Quantity::PredictedUtilization,
        Quantity::Stroke,
        Quantity::PeakForce,
        Quantity::CaptureUtilization,
        Quantity::Window,
    ];

    /// The position of the quantity in [`Quantity::ALL`] (and in gradient arrays).
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// Whether an objective's quantity is to be made small or large.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aim {
    /// The smaller, the better.
    Minimise,
    /// The larger, the better.
    Maximise,
}

impl Aim {
    /// The quantity `value` as a cost to minimise: itself, or its negation.
    pub fn cost(self, value: f64) -> f64 {
        match self {
            Aim::Minimise => value,
            Aim::Maximise => -value,
        }
    }
}

/// How near-ties of an objective are broken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TieBreak {
    /// Candidates whose objective quantity is within this of the best one's count as
    /// equal (in the quantity's own unit).
    pub within: f64,
    /// Among those, the best by this quantity wins ...
    pub by: Quantity,
    /// ... in this direction.
    pub aim: Aim,
}

/// Everything an objective is ([`Objective::spec`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectiveSpec {
    /// The name in problem files (`design.objective`) and on the command line.
    pub name: &'static str,
    /// The worst-case quantity ranked.
    pub quantity: Quantity,
    /// Its direction.
    pub aim: Aim,
    /// The tie-break of near-equal candidates, if any.
    pub tie_break: Option<TieBreak>,
    /// The worst-case utilization that the linearised trust-region step keeps below
    /// (1 is the margin itself).
    pub utilization_aim: f64,
}

/// `match` aims the linearised worst-case utilization at this value (just inside 1).
const MATCH_AIM: f64 = 0.997;
/// Near-ties of `match`: utilizations within this of the best count as equal, and the
/// lower peak force wins.
pub const MATCH_TIE: f64 = 0.005;

/// What `recommend` optimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Objective {
    /// Closest to the margin boundary from below: the largest worst-case simulated `m_v`
    /// with `m_v ≤ (1−γ)·m_t/e`; near-ties (within 0.5 % of the boundary) go to the lower
    /// peak force.
    Match,
    /// The lowest worst-case peak contact force.
    MinForce,
    /// The lowest worst-case stroke.
    MinStroke,
    /// The longest worst-case capture window `W` (a problem with a grasp only).
    MaxWindow,
}

impl Objective {
    /// Every objective, in the order their names are listed.
    pub const ALL: [Objective; 4] = [
        Objective::Match,
        Objective::MinForce,
        Objective::MinStroke,
        Objective::MaxWindow,
    ];

    /// The definition of the objective: its name, quantity, aim and tie-break.
    pub const fn spec(self) -> ObjectiveSpec {
        match self {
            Objective::Match => ObjectiveSpec {
                name: "match",
                quantity: Quantity::Utilization,
                aim: Aim::Maximise,
                tie_break: Some(TieBreak {
                    within: MATCH_TIE,
                    by: Quantity::PeakForce,
                    aim: Aim::Minimise,
                }),
                utilization_aim: MATCH_AIM,
            },
            Objective::MinForce => ObjectiveSpec {
                name: "min-force",
                quantity: Quantity::PeakForce,
                aim: Aim::Minimise,
                tie_break: None,
                utilization_aim: 1.0,
            },
            Objective::MinStroke => ObjectiveSpec {
                name: "min-stroke",
                quantity: Quantity::Stroke,
                aim: Aim::Minimise,
                tie_break: None,
                utilization_aim: 1.0,
            },
            Objective::MaxWindow => ObjectiveSpec {
                name: "max-window",
                quantity: Quantity::Window,
                aim: Aim::Maximise,
                tie_break: None,
                utilization_aim: 1.0,
            },
        }
    }

    /// The objective's name on the command line and in files.
    pub fn as_str(&self) -> &'static str {
        self.spec().name
    }
}

named_enum!(Objective);

impl std::str::FromStr for Objective {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        if let Some(o) = Objective::ALL.into_iter().find(|o| o.as_str() == s) {
            return Ok(o);
        }
        let names: Vec<&str> = Objective::ALL.iter().map(|o| o.as_str()).collect();
        let expected = match names.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
            _ => names.join(""),
        };
        Err(Error::invalid("objective", s, expected))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_others_are_refused_by_the_list() {
        for o in Objective::ALL {
            assert_eq!(o.as_str().parse::<Objective>().unwrap(), o);
            let json = serde_json::to_string(&o).unwrap();
            assert_eq!(json, format!("\"{}\"", o.as_str()));
        }
        let e = "fast".parse::<Objective>().unwrap_err().to_string();
        assert!(
            e.contains("match, min-force, min-stroke or max-window"),
            "{e}"
        );
    }

    #[test]
    fn quantity_indices_are_their_positions() {
        for (i, q) in Quantity::ALL.into_iter().enumerate() {
            assert_eq!(q.index(), i);
        }
    }
}

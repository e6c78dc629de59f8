//! The gripper of docs/physics.md section 10 (its closing time, capture depth, latency
//! and largest catch speed), as a scenario carries it ([`crate::Scenario::grasp`]); the
//! capture sequence it starts is [`crate::capture`].

use crate::error::{Result, check_range};
use crate::limits::{MAX_HORIZON, MAX_SPEED};
use serde::{Deserialize, Serialize};

/// Largest closing time or latency accepted, s (the largest horizon).
pub const MAX_GRASP_TIME: f64 = MAX_HORIZON;
/// Largest capture depth accepted, m.
pub const MAX_CAPTURE_DEPTH: f64 = 1e3;
/// Largest time margin `μ` accepted.
pub const MAX_TIME_MARGIN: f64 = 100.0;
/// Default time margin `μ` of the design requirement `W ≥ (1 + μ)·(t_l + t_g)`.
pub const DEFAULT_TIME_MARGIN: f64 = 0.25;

/// The gripper of docs/physics.md section 10. Time counts from the first contact.
///
/// ```
/// use vmitune::Grasp;
/// let g = Grasp::new(0.4, 0.02).latency(0.1);
/// assert_eq!(g.closing_end(), 0.5);
/// assert!(g.validate().is_ok());
/// assert!(Grasp::new(-1.0, 0.02).validate().is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grasp {
    /// Closing time `t_g`, s: from the start of the closing to the fingers locked.
    pub closing_time: f64,
    /// Capture depth `D`, m: the largest gap between the hand's face and the target at
    /// which the closing fingers still catch it.
    pub capture_depth: f64,
    /// Latency `t_l`, s: from the first contact to the start of the closing (default 0).
    pub latency: f64,
    /// Largest relative speed `|δ̇|` at the closing at which the fingers hold, m/s
    /// (`None`: no limit).
    pub max_catch_speed: Option<f64>,
}

impl Grasp {
    /// A gripper closing in `closing_time` s with capture depth `capture_depth` m, no
    /// latency and no speed limit.
    pub fn new(closing_time: f64, capture_depth: f64) -> Self {
        Grasp {
            closing_time,
            capture_depth,
            latency: 0.0,
            max_catch_speed: None,
        }
    }

    /// The same gripper with latency `t_l`, s.
    #[must_use]
    pub fn latency(mut self, latency: f64) -> Self {
        self.latency = latency;
        self
    }

    /// The same gripper with a largest catch speed, m/s.
    #[must_use]
    pub fn max_catch_speed(mut self, speed: Option<f64>) -> Self {
        self.max_catch_speed = speed;
        self
    }

    /// The same gripper with another closing time, s.
    #[must_use]
    pub fn with_closing_time(mut self, closing_time: f64) -> Self {
        self.closing_time = closing_time;
        self
    }

    /// `t_c = t_l + t_g`, s: when the fingers lock.
    pub fn closing_end(&self) -> f64 {
        self.latency + self.closing_time
    }

    /// Checks every field: `t_g` in `(0, 1e7]` s, `D` in `(0, 1e3]` m, `t_l` in
    /// `[0, 1e7]` s, `max_catch_speed` in `(0, 1e3]` m/s.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "grasp.closing_time",
            self.closing_time,
            0.0,
            true,
            MAX_GRASP_TIME,
            "s",
        )?;
        check_range(
            "grasp.capture_depth",
            self.capture_depth,
            0.0,
            true,
            MAX_CAPTURE_DEPTH,
            "m",
        )?;
        check_range(
            "grasp.latency",
            self.latency,
            0.0,
            false,
            MAX_GRASP_TIME,
            "s",
        )?;
        if let Some(v) = self.max_catch_speed {
            check_range("grasp.max_catch_speed", v, 0.0, true, MAX_SPEED, "m/s")?;
        }
        Ok(())
    }
}

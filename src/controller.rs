//! The flight computer that realizes the impedance (docs/physics.md section 11): its
//! control rate, delay, clock phase and the velocity servo with the arm's inertia, as a
//! scenario carries it ([`crate::Scenario::controller`]). The realized run it drives is
//! [`crate::realize`]'s; the one-period maps' spectral radii are
//! [`crate::simulation::realization`]'s.

use crate::error::{Error, Result, check_range};
use crate::limits::{MAX_MASS, MIN_MASS};
use serde::{Deserialize, Serialize};

/// Largest control rate accepted, Hz.
pub const MAX_RATE: f64 = 1e6;
/// Smallest control rate accepted, Hz.
pub const MIN_RATE: f64 = 1e-3;
/// Largest delay accepted, periods (its one-period map is `5 + n_d` square, whose
/// eigenvalues every run computes).
pub const MAX_DELAY: u32 = 100;
/// Largest servo bandwidth accepted, rad/s.
pub const MAX_SERVO_BANDWIDTH: f64 = 1e9;

/// The velocity servo of the physical hand: `m_a·ẍ_h = m_a·ω_s·(v_c − ẋ_h) + F`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Servo {
    /// Bandwidth `ω_s`, rad/s.
    pub bandwidth: f64,
    /// The arm's apparent inertia at the hand along the normal, `m_a`, kg.
    pub arm_mass: f64,
}

/// The sampled impedance controller of docs/physics.md section 11 (Eq. 5 in 1-D, forward
/// Euler, zero-order hold).
///
/// ```
/// use vmitune::Controller;
/// let c = Controller::new(500.0).delay(1);
/// assert_eq!(c.period(), 0.002);
/// assert!(c.validate().is_ok());
/// assert!(Controller::new(0.0).validate().is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Controller {
    /// Control rate `f_c`, Hz (period `T = 1/f_c`).
    pub rate: f64,
    /// Delay `n_d` of the readings, whole periods.
    pub delay: u32,
    /// The velocity servo; `None`: ideal (`ẋ_h = v_c`, the limit `ω_s → ∞`).
    pub servo: Option<Servo>,
    /// Phase `φ` of the sampling clock, periods in `[0, 1)`: samples at `(k + φ)·T` after
    /// the first contact's start.
    pub phase: f64,
}

impl Controller {
    /// A controller at `rate` Hz, no delay, an ideal servo, phase 0.
    pub fn new(rate: f64) -> Self {
        Controller {
            rate,
            delay: 0,
            servo: None,
            phase: 0.0,
        }
    }

    /// The same controller with a delay of `periods`.
    #[must_use]
    pub fn delay(mut self, periods: u32) -> Self {
        self.delay = periods;
        self
    }

    /// The same controller with a velocity servo of bandwidth `bandwidth` rad/s driving
    /// an arm of apparent mass `arm_mass` kg.
    #[must_use]
    pub fn servo(mut self, bandwidth: f64, arm_mass: f64) -> Self {
        self.servo = Some(Servo {
            bandwidth,
            arm_mass,
        });
        self
    }

    /// The same controller with clock phase `phase`, periods.
    #[must_use]
    pub fn phase(mut self, phase: f64) -> Self {
        self.phase = phase;
        self
    }

    /// The same controller at another rate, Hz.
    #[must_use]
    pub fn with_rate(mut self, rate: f64) -> Self {
        self.rate = rate;
        self
    }

    /// The control period `T = 1/f_c`, s.
    pub fn period(&self) -> f64 {
        1.0 / self.rate
    }

    /// Checks every field: `rate` in `[1e-3, 1e6]` Hz, `delay` at most 100 periods,
    /// `servo_bandwidth` in `(0, 1e9]` rad/s, `arm_mass` in `[1e-6, 1e8]` kg, `phase` in
    /// `[0, 1)`.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "controller.rate",
            self.rate,
            MIN_RATE,
            false,
            MAX_RATE,
            "Hz",
        )?;
        if self.delay > MAX_DELAY {
            return Err(Error::invalid(
                "controller.delay",
                self.delay,
                format!("a whole number of periods in [0, {MAX_DELAY}]"),
            ));
        }
        if let Some(s) = &self.servo {
            check_range(
                "controller.servo_bandwidth",
                s.bandwidth,
                0.0,
                true,
                MAX_SERVO_BANDWIDTH,
                "rad/s",
            )?;
            check_range(
                "controller.arm_mass",
                s.arm_mass,
                MIN_MASS,
                false,
                MAX_MASS,
                "kg",
            )?;
        }
        check_phase("controller.phase", self.phase)
    }
}

/// Checks a clock phase: finite, in `[0, 1)` periods.
pub(crate) fn check_phase(field: &str, phase: f64) -> Result<()> {
    if phase.is_finite() && (0.0..1.0).contains(&phase) {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            crate::error::number(phase),
            "a finite number in [0, 1) periods",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_field_is_checked_by_name() {
        let ok = Controller::new(100.0).delay(2).servo(50.0, 4.0).phase(0.5);
        assert!(ok.validate().is_ok());
        let cases = [
            (Controller::new(f64::NAN), "controller.rate"),
            (Controller::new(2e6), "controller.rate"),
            (Controller::new(100.0).delay(101), "controller.delay"),
            (
                Controller::new(100.0).servo(0.0, 1.0),
                "controller.servo_bandwidth",
            ),
            (
                Controller::new(100.0).servo(10.0, 0.0),
                "controller.arm_mass",
            ),
            (Controller::new(100.0).phase(1.0), "controller.phase"),
            (Controller::new(100.0).phase(-0.1), "controller.phase"),
        ];
        for (c, field) in cases {
            let e = c.validate().unwrap_err().to_string();
            assert!(e.starts_with(field), "{e}");
        }
    }
}

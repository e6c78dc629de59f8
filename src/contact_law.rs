//! The paper's general contact law (Eq. 2) and its named presets.
//!
//! ```text
//! F = d·δ^p·δ̇^q + k·δ^n        (δ > 0 the penetration, δ̇ its rate)
//! ```
//!
//! `δ̇^q` is read as `sgn(δ̇)·|δ̇|^q` (its odd extension), so the damping term opposes the
//! motion in both directions for every `q > 0`.
//!
//! Presets ([`ContactLaw`]):
//! - [`ContactLaw::Linear`]: `n = 1, p = 0, q = 1`, the spring–dashpot of Eq. (3), the model
//!   of the exact engine ([`crate::simulation`]). It is the only *adhesive* law: its force
//!   is not clamped, so under the `penetration` rule the Kelvin–Voigt pull before `δ = 0`
//!   is kept exactly as the paper (and the exact engine) has it.
//! - [`ContactLaw::Hertz`]: `F = k·δ^n`, `n = 1.5` by default, undamped.
//! - [`ContactLaw::HuntCrossley`] and [`ContactLaw::LankaraniNikravesh`]: the Hertz spring
//!   with the hysteresis damping `d = α·k`, `p = n`, `q = 1`,
//!   i.e. `F = k·δ^n·(1 + α·δ̇)`, with `α` derived from a restitution `e` given at an
//!   impact speed `v_ref`:
//!   - Hunt & Crossley, "Coefficient of restitution interpreted as damping in
//!     vibroimpact", ASME J. Appl. Mech. 42:440–445 (1975), in the form in which it is
//!     usually written since Marhefka & Orin, "A compliant contact model with nonlinear
//!     damping for simulation of robotic systems", IEEE Trans. SMC-A 29(6):566–572 (1999):
//!     `α = 3(1 − e)/(2·v_ref)`, i.e. `F = k·δ^n·(1 + (3(1 − e)/2)·δ̇/v_ref)`;
//!   - Lankarani & Nikravesh, "A contact force model with hysteresis damping for impact
//!     analysis of multibody systems", ASME J. Mech. Des. 112:369–376 (1990):
//!     `α = 3(1 − e²)/(4·v_ref)`, i.e. `F = k·δ^n·(1 + (3(1 − e²)/4)·δ̇/v_ref)`.
//!
//!   Both derivations assume `e` close to 1 (the energy lost is small and the hysteresis
//!   loop is estimated along the undamped trajectory): the restitution a free collision
//!   through them actually has, `e*`, is close to `e` only for small `1 − e`. Exactly
//!   (from the phase-plane integral `∫ v dv/(1 + αv) = 0` between `v_ref` and `−e*·v_ref`,
//!   independent of `k`, `n` and the masses), `ln((1 + a)/(1 − a·e*)) = a·(1 + e*)` with
//!   `a = α·v_ref`. For `e ≥ 0.7`, Hunt–Crossley gives `e* − e ≈ (0.76…1.0)·(1 − e)²`
//!   (`e = 0.95 → 0.952`, `0.9 → 0.909`, `0.7 → 0.768`; `0.5 → 0.663`) and
//!   Lankarani–Nikravesh `e* − e ≈ (1.07…1.5)·(1 − e)²` (`0.95 → 0.954`, `0.9 → 0.913`,
//!   `0.7 → 0.796`; `0.5 → 0.725`);
//!   [`crate::collision::restitution_at_speed`] gives it by simulation.
//!   `v_ref` is `reference_speed` when given, else the approach speed `v0` of the scenario
//!   (the first impact's relative speed). `α` is a property of the material, fixed once
//!   resolved: at another impact speed `v` the restitution differs (to first order
//!   `1 − e(v) ∝ α·v`), which is why a nonlinear law's `e` depends on the impact speed.
//! - [`ContactLaw::General`]: every coefficient and exponent of Eq. (2) given.
//!
//! **No adhesion.** Every law but `Linear` is clamped: the force is `max(0, F)`, and only
//! `δ > 0` counts (`δ^x` is evaluated at `max(δ, 0)`). Under the `penetration` rule a
//! contact lasts while `δ > 0`, with zero force wherever the raw law would pull; under
//! the `force` rule it ends where the raw force falls to 0 (both rules give the same
//! free two-body collision for a clamped law: after the force vanishes the bodies fly
//! apart uniformly).
//!
//! In problem files (`contact.law`), externally tagged, snake case:
//!
//! ```json
//! {"linear": {"stiffness": 50000, "damping": 30}}
//! {"hertz": {"stiffness": 2.0e8, "exponent": 1.5}}
//! {"hunt_crossley": {"stiffness": 2.0e8, "exponent": 1.5, "restitution": 0.8}}
//! {"lankarani_nikravesh": {"stiffness": 2.0e8, "restitution": 0.8, "reference_speed": 0.05}}
//! {"general": {"stiffness": 2.0e8, "exponent": 1.5, "damping": 1e8,
//!              "penetration_exponent": 1.5, "rate_exponent": 1}}
//! ```

use crate::error::{Error, Result, check_range};
use crate::limits::{MAX_SPEED, MIN_APPROACH_SPEED};
use serde::{Deserialize, Serialize};

/// When a contact ends (docs/physics.md section 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SeparationRule {
    /// The paper's definition: the contact ends when the penetration `δ` returns to 0.
    #[default]
    Penetration,
    /// No adhesion: the contact ends when the Kelvin–Voigt force `k_c·δ + d_c·δ̇` would
    /// become negative, and resumes only where that force is positive with `δ > 0`.
    Force,
}

impl SeparationRule {
    /// The rule's name as used on the command line and in files.
    pub fn as_str(&self) -> &'static str {
        match self {
            SeparationRule::Penetration => "penetration",
            SeparationRule::Force => "force",
        }
    }
}

impl std::str::FromStr for SeparationRule {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "penetration" => Ok(SeparationRule::Penetration),
            "force" => Ok(SeparationRule::Force),
            other => Err(Error::invalid("separation", other, "penetration or force")),
        }
    }
}

/// Largest coefficient (`k`, `d`) of a law accepted, in its own units (N/mⁿ, N·s^q/m^(p+q)).
pub const MAX_LAW_COEFFICIENT: f64 = 1e16;
/// Smallest stiffness `k` accepted, N/mⁿ.
pub const MIN_LAW_STIFFNESS: f64 = 1e-6;
/// Accepted range of the stiffness exponent `n`.
pub const EXPONENT_RANGE: (f64, f64) = (1.0, 3.0);
/// Accepted range of the penetration exponent `p` of the damping term.
pub const PENETRATION_EXPONENT_RANGE: (f64, f64) = (0.0, 3.0);
/// Accepted range of the rate exponent `q` of the damping term (lower end excluded).
pub const RATE_EXPONENT_RANGE: (f64, f64) = (0.0, 2.0);

fn hertz_exponent() -> f64 {
    1.5
}

/// A contact law of the family of Eq. (2); see the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ContactLaw {
    /// `F = k_c·δ + d_c·δ̇` (Eq. 3), adhesive (not clamped): the exact engine's model.
    Linear {
        /// `k_c`, N/m.
        stiffness: f64,
        /// `d_c`, N·s/m.
        damping: f64,
    },
    /// `F = k·δ^n`, undamped (Hertz: `n = 1.5`).
    Hertz {
        /// `k`, N/mⁿ (for two spheres `(4/3)·E*·sqrt(R*)`).
        stiffness: f64,
        /// `n` (default 1.5).
        #[serde(default = "hertz_exponent")]
        exponent: f64,
    },
    /// `F = k·δ^n·(1 + (3(1 − e)/2)·δ̇/v_ref)` (Hunt & Crossley 1975 as written by
    /// Marhefka & Orin 1999), clamped at 0.
    HuntCrossley {
        /// `k`, N/mⁿ.
        stiffness: f64,
        /// `n` (default 1.5).
        #[serde(default = "hertz_exponent")]
        exponent: f64,
        /// The restitution `e` the damping is built from, in `(0, 1]`.
        restitution: f64,
        /// `v_ref`, m/s: the impact speed at which `e` holds; default the scenario's `v0`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        reference_speed: Option<f64>,
    },
    /// `F = k·δ^n·(1 + (3(1 − e²)/4)·δ̇/v_ref)` (Lankarani & Nikravesh 1990), clamped at 0.
    LankaraniNikravesh {
        /// `k`, N/mⁿ.
        stiffness: f64,
        /// `n` (default 1.5).
        #[serde(default = "hertz_exponent")]
        exponent: f64,
        /// The restitution `e` the damping is built from, in `(0, 1]`.
        restitution: f64,
        /// `v_ref`, m/s: the impact speed at which `e` holds; default the scenario's `v0`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        reference_speed: Option<f64>,
    },
    /// `F = d·δ^p·δ̇^q + k·δ^n`, every parameter given, clamped at 0.
    General {
        /// `k`, N/mⁿ.
        stiffness: f64,
        /// `n`.
        exponent: f64,
        /// `d`, N·s^q/m^(p+q).
        damping: f64,
        /// `p`.
        penetration_exponent: f64,
        /// `q`.
        rate_exponent: f64,
    },
}

/// `{numerator}/m^e` (`{numerator}/m` for `e = 1`, `{numerator}` for `e = 0`), with `e`
/// written `symbol` while it is not a valid exponent (not finite or outside [0, 5]).
fn per_metre_to_the(numerator: &str, e: f64, symbol: &str) -> String {
    if !(e.is_finite() && (0.0..=5.0).contains(&e)) {
        return format!("{numerator}/m^{symbol}");
    }
    match e {
        0.0 => numerator.to_string(),
        1.0 => format!("{numerator}/m"),
        e => format!("{numerator}/m^{e}"),
    }
}

/// A contact law resolved to the general form of Eq. (2), ready to evaluate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ForceLaw {
    /// `k`, N/mⁿ.
    pub stiffness: f64,
    /// `n`.
    pub exponent: f64,
    /// `d`, N·s^q/m^(p+q).
    pub damping: f64,
    /// `p`.
    pub penetration_exponent: f64,
    /// `q`.
    pub rate_exponent: f64,
    /// Whether the force may pull (`Linear` only); otherwise it is clamped at 0.
    pub adhesive: bool,
}

/// `sgn(v)·|v|^q`, exact for `q = 1`.
fn signed_pow(v: f64, q: f64) -> f64 {
    if q == 1.0 {
        v
    } else {
        v.signum() * v.abs().powf(q)
    }
}

/// `x^e` for `x ≥ 0`, exact for `e = 0` and `e = 1`.
fn pow(x: f64, e: f64) -> f64 {
    if e == 0.0 {
        1.0
    } else if e == 1.0 {
        x
    } else if e == 2.0 {
        x * x
    } else if e == 1.5 {
        x * x.sqrt()
    } else {
        x.powf(e)
    }
}

impl ForceLaw {
    /// Whether this is the linear spring–dashpot of Eq. (3), `n = 1, p = 0, q = 1`.
    pub fn is_linear(&self) -> bool {
        self.exponent == 1.0 && self.penetration_exponent == 0.0 && self.rate_exponent == 1.0
    }

    /// The raw law `d·δ^p·δ̇^q + k·δ^n` (N), before clamping; for a clamped law `δ` is
    /// taken as `max(δ, 0)`.
    pub fn raw(&self, delta: f64, rate: f64) -> f64 {
        if self.adhesive {
            // Linear: analytic in δ (the exact engine's contact matrix).
            return self.stiffness * delta + self.damping * rate;
        }
        let x = delta.max(0.0);
        if self.damping == 0.0 {
            self.stiffness * pow(x, self.exponent)
        } else if self.penetration_exponent == self.exponent {
            // Hunt–Crossley and Lankarani–Nikravesh have p = n: `δ^n·(k + d·δ̇^q)`, one
            // power for both terms, the factor in brackets computed beside it (the
            // integrator evaluates this law at every stage, one after another: what
            // waits for the power is one multiplication).
            let g = self.stiffness + self.damping * signed_pow(rate, self.rate_exponent);
            if self.exponent == 1.5 {
                x.sqrt() * (x * g)
            } else {
                pow(x, self.exponent) * g
            }
        } else {
            self.stiffness * pow(x, self.exponent)
                + self.damping
                    * pow(x, self.penetration_exponent)
                    * signed_pow(rate, self.rate_exponent)
        }
    }

    /// The contact force `F` (N): [`ForceLaw::raw`], clamped at 0 unless adhesive.
    pub fn force(&self, delta: f64, rate: f64) -> f64 {
        let f = self.raw(delta, rate);
        if self.adhesive { f } else { f.max(0.0) }
    }

    /// Energy stored in the spring term at penetration `δ`, `k·δ^(n+1)/(n+1)`, J.
    pub fn potential(&self, delta: f64) -> f64 {
        let x = if self.adhesive { delta } else { delta.max(0.0) };
        if self.exponent == 1.0 {
            0.5 * self.stiffness * x * x
        } else {
            self.stiffness * pow(x, self.exponent + 1.0) / (self.exponent + 1.0)
        }
    }

    /// Whether a contact's start is integrated in `σ = sqrt(τ)` (docs/physics.md section
    /// 8): a clamped law not smooth in `δ` at `δ = 0` — a power `n`, or with damping
    /// `p`, that is not an integer — but smooth in `σ`, where `δ ≈ v·σ²`: `2n` and `2p`
    /// integers (the Hertz exponent 3/2). Other powers (`n = 1.3`) stay rough in `σ`:
    /// the first step in `σ` is long, and its interpolant can dip below the hand's
    /// vanishing velocity near the start, which the averages read as a reversal.
    pub fn rough_at_contact(&self) -> bool {
        let damped = self.damping != 0.0;
        let half_integer = |x: f64| (2.0 * x).fract() == 0.0;
        !self.adhesive
            && (self.exponent.fract() != 0.0
                || (damped && self.penetration_exponent.fract() != 0.0))
            && half_integer(self.exponent)
            && (!damped || half_integer(self.penetration_exponent))
    }

    /// Whether the damping term acts (a nonzero `d`).
    pub fn is_damped(&self) -> bool {
        self.damping > 0.0
    }
}

impl ContactLaw {
    /// The law's name as in files: `linear`, `hertz`, `hunt_crossley`,
    /// `lankarani_nikravesh`, `general`.
    pub fn name(&self) -> &'static str {
        match self {
            ContactLaw::Linear { .. } => "linear",
            ContactLaw::Hertz { .. } => "hertz",
            ContactLaw::HuntCrossley { .. } => "hunt_crossley",
            ContactLaw::LankaraniNikravesh { .. } => "lankarani_nikravesh",
            ContactLaw::General { .. } => "general",
        }
    }

    /// Whether this is the `Linear` preset (which the exact engine simulates).
    pub fn is_linear(&self) -> bool {
        matches!(self, ContactLaw::Linear { .. })
    }

    /// The stiffness `k` (N/mⁿ) and exponent `n` of the spring term.
    pub fn spring(&self) -> (f64, f64) {
        match *self {
            ContactLaw::Linear { stiffness, .. } => (stiffness, 1.0),
            ContactLaw::Hertz {
                stiffness,
                exponent,
            }
            | ContactLaw::HuntCrossley {
                stiffness,
                exponent,
                ..
            }
            | ContactLaw::LankaraniNikravesh {
                stiffness,
                exponent,
                ..
            }
            | ContactLaw::General {
                stiffness,
                exponent,
                ..
            } => (stiffness, exponent),
        }
    }

    /// Parses a law from JSON as in problem files' `contact.law` (`--contact-law`'s JSON
    /// form), refusing an array where the law's parameters belong (`{"hertz": [2e8, 1.5]}`,
    /// which serde would read as the fields in order) with a message naming the key.
    pub fn from_json_text(text: &str) -> std::result::Result<Self, String> {
        if let Ok(serde_json::Value::Object(m)) = serde_json::from_str::<serde_json::Value>(text)
            && let Some((name, a)) = m.iter().find(|(_, v)| v.is_array())
        {
            return Err(format!(
                "contact.law.{name} = {a}: expected an object of named keys \
                 ({{\"key\": value, …}}), not an array"
            ));
        }
        serde_json::from_str::<Self>(text).map_err(|e| e.to_string())
    }

    /// The unit of the stiffness `k` with the law's own exponent `n`, as messages give it:
    /// `N/m` for `n = 1` (and the linear law), `N/m^1.5` for a Hertzian `n = 1.5`; `N/m^n`
    /// while `n` is not a valid exponent.
    pub fn stiffness_unit(&self) -> String {
        let (_, n) = self.spring();
        per_metre_to_the("N", n, "n")
    }

    /// The unit of the damping `d` of the general law, `N·s^q/m^(p+q)` with its own `p` and
    /// `q` (`N·s/m^2.5` for `p = 1.5`, `q = 1`); `None` for the other laws, whose damping
    /// is built from their restitution.
    pub fn damping_unit(&self) -> Option<String> {
        match *self {
            ContactLaw::General {
                penetration_exponent: p,
                rate_exponent: q,
                ..
            } => {
                let valid = |x: f64, r: (f64, f64)| x.is_finite() && x >= r.0 && x <= r.1;
                if !(valid(p, PENETRATION_EXPONENT_RANGE) && valid(q, RATE_EXPONENT_RANGE)) {
                    return Some("N·s^q/m^(p+q)".into());
                }
                let seconds = match q {
                    0.0 => "N".to_string(),
                    1.0 => "N·s".to_string(),
                    q => format!("N·s^{q}"),
                };
                Some(per_metre_to_the(&seconds, p + q, "(p+q)"))
            }
            ContactLaw::Linear { .. } => Some("N·s/m".into()),
            _ => None,
        }
    }

    /// The same law with the stiffness `k` of its spring term (N/mⁿ; `k_c` in N/m for
    /// `Linear`) replaced by `stiffness`; every other parameter unchanged (so the
    /// hysteresis laws keep their `α`, and their damping `d = α·k` follows `k`). This is
    /// how `recommend` and `validate` apply a `contact.stiffness_range` to a law.
    #[must_use]
    pub fn with_stiffness(self, stiffness: f64) -> Self {
        let mut law = self;
        match &mut law {
            ContactLaw::Linear { stiffness: k, .. }
            | ContactLaw::Hertz { stiffness: k, .. }
            | ContactLaw::HuntCrossley { stiffness: k, .. }
            | ContactLaw::LankaraniNikravesh { stiffness: k, .. }
            | ContactLaw::General { stiffness: k, .. } => *k = stiffness,
        }
        law
    }

    /// The impact speed (m/s) at which a `HuntCrossley` or `LankaraniNikravesh` law's
    /// damping is derived, when given; `None` for the other laws or when it defaults.
    pub fn reference_speed(&self) -> Option<f64> {
        match *self {
            ContactLaw::HuntCrossley {
                reference_speed, ..
            }
            | ContactLaw::LankaraniNikravesh {
                reference_speed, ..
            } => reference_speed,
            _ => None,
        }
    }

    /// The same law with its reference speed fixed at `v_ref` where it defaults (so that
    /// its damping no longer follows the scenario's approach speed). Other laws unchanged.
    #[must_use]
    pub fn with_default_reference_speed(self, v_ref: f64) -> Self {
        match self {
            ContactLaw::HuntCrossley {
                stiffness,
                exponent,
                restitution,
                reference_speed,
            } => ContactLaw::HuntCrossley {
                stiffness,
                exponent,
                restitution,
                reference_speed: reference_speed.or(Some(v_ref)),
            },
            ContactLaw::LankaraniNikravesh {
                stiffness,
                exponent,
                restitution,
                reference_speed,
            } => ContactLaw::LankaraniNikravesh {
                stiffness,
                exponent,
                restitution,
                reference_speed: reference_speed.or(Some(v_ref)),
            },
            other => other,
        }
    }

    /// Checks every parameter: finite and in its range, naming the problem-file key
    /// (`contact.law.<name>.<field>`) otherwise.
    pub fn validate(&self) -> Result<()> {
        let name = self.name();
        let field = |f: &str| format!("contact.law.{name}.{f}");
        let valid_exponent =
            |n: f64| n.is_finite() && n >= EXPONENT_RANGE.0 && n <= EXPONENT_RANGE.1;
        let stiffness_unit = if valid_exponent(self.spring().1) {
            self.stiffness_unit()
        } else {
            "N/m^n".to_string()
        };
        let stiffness = |k: f64| {
            check_range(
                &field("stiffness"),
                k,
                MIN_LAW_STIFFNESS,
                false,
                MAX_LAW_COEFFICIENT,
                &stiffness_unit,
            )
        };
        let exponent = |n: f64| {
            check_range(
                &field("exponent"),
                n,
                EXPONENT_RANGE.0,
                false,
                EXPONENT_RANGE.1,
                "(dimensionless)",
            )
        };
        let restitution =
            |e: f64| check_range(&field("restitution"), e, 0.0, true, 1.0, "(dimensionless)");
        let speed = |v: Option<f64>| match v {
            Some(v) => check_range(
                &field("reference_speed"),
                v,
                MIN_APPROACH_SPEED,
                false,
                MAX_SPEED,
                "m/s",
            ),
            None => Ok(()),
        };
        match *self {
            ContactLaw::Linear { stiffness, damping } => {
                check_range(
                    &field("stiffness"),
                    stiffness,
                    crate::limits::MIN_CONTACT_STIFFNESS,
                    false,
                    crate::limits::MAX_COEFFICIENT,
                    "N/m",
                )?;
                check_range(
                    &field("damping"),
                    damping,
                    0.0,
                    false,
                    crate::limits::MAX_COEFFICIENT,
                    "N·s/m",
                )
            }
            ContactLaw::Hertz {
                stiffness: k,
                exponent: n,
            } => {
                stiffness(k)?;
                exponent(n)
            }
            ContactLaw::HuntCrossley {
                stiffness: k,
                exponent: n,
                restitution: e,
                reference_speed: v,
            }
            | ContactLaw::LankaraniNikravesh {
                stiffness: k,
                exponent: n,
                restitution: e,
                reference_speed: v,
            } => {
                stiffness(k)?;
                exponent(n)?;
                restitution(e)?;
                speed(v)
            }
            ContactLaw::General {
                stiffness: k,
                exponent: n,
                damping,
                penetration_exponent,
                rate_exponent,
            } => {
                stiffness(k)?;
                exponent(n)?;
                check_range(
                    &field("damping"),
                    damping,
                    0.0,
                    false,
                    MAX_LAW_COEFFICIENT,
                    &self.damping_unit().unwrap_or_default(),
                )?;
                check_range(
                    &field("penetration_exponent"),
                    penetration_exponent,
                    PENETRATION_EXPONENT_RANGE.0,
                    false,
                    PENETRATION_EXPONENT_RANGE.1,
                    "(dimensionless)",
                )?;
                check_range(
                    &field("rate_exponent"),
                    rate_exponent,
                    RATE_EXPONENT_RANGE.0,
                    true,
                    RATE_EXPONENT_RANGE.1,
                    "(dimensionless)",
                )?;
                Ok(())
            }
        }
    }

    /// The hysteresis factor `α` (s/m) of `F = k·δ^n·(1 + α·δ̇)` for `HuntCrossley`
    /// (`3(1 − e)/(2·v_ref)`) and `LankaraniNikravesh` (`3(1 − e²)/(4·v_ref)`), with
    /// `v_ref` the law's reference speed or else `default_speed`; `None` for other laws.
    pub fn hysteresis_factor(&self, default_speed: f64) -> Option<f64> {
        match *self {
            ContactLaw::HuntCrossley {
                restitution: e,
                reference_speed,
                ..
            } => Some(1.5 * (1.0 - e) / reference_speed.unwrap_or(default_speed)),
            ContactLaw::LankaraniNikravesh {
                restitution: e,
                reference_speed,
                ..
            } => Some(0.75 * (1.0 - e * e) / reference_speed.unwrap_or(default_speed)),
            _ => None,
        }
    }

    /// The law in the general form of Eq. (2). `default_speed` (m/s) is the reference
    /// speed of `HuntCrossley` and `LankaraniNikravesh` laws that give none (the scenario's
    /// approach speed); ignored by the other laws. Validates the law and the speed.
    pub fn resolve(&self, default_speed: f64) -> Result<ForceLaw> {
        self.validate()?;
        let (stiffness, exponent) = self.spring();
        Ok(match *self {
            ContactLaw::Linear { damping, .. } => ForceLaw {
                stiffness,
                exponent: 1.0,
                damping,
                penetration_exponent: 0.0,
                rate_exponent: 1.0,
                adhesive: true,
            },
            ContactLaw::Hertz { .. } => ForceLaw {
                stiffness,
                exponent,
                damping: 0.0,
                penetration_exponent: exponent,
                rate_exponent: 1.0,
                adhesive: false,
            },
            ContactLaw::HuntCrossley { .. } | ContactLaw::LankaraniNikravesh { .. } => {
                if self.reference_speed().is_none() {
                    check_range(
                        "approach_speed",
                        default_speed,
                        MIN_APPROACH_SPEED,
                        false,
                        MAX_SPEED,
                        "m/s (the default reference speed of the contact law)",
                    )?;
                }
                let alpha = self
                    .hysteresis_factor(default_speed)
                    .expect("a hysteresis law");
                ForceLaw {
                    stiffness,
                    exponent,
                    damping: alpha * stiffness,
                    penetration_exponent: exponent,
                    rate_exponent: 1.0,
                    adhesive: false,
                }
            }
            ContactLaw::General {
                damping,
                penetration_exponent,
                rate_exponent,
                ..
            } => ForceLaw {
                stiffness,
                exponent,
                damping,
                penetration_exponent,
                rate_exponent,
                adhesive: false,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_presets_and_refuses_unknown_fields() {
        let l: ContactLaw = serde_json::from_str(r#"{"hertz": {"stiffness": 1e8}}"#).unwrap();
        assert_eq!(
            l,
            ContactLaw::Hertz {
                stiffness: 1e8,
                exponent: 1.5
            }
        );
        let hc: ContactLaw =
            serde_json::from_str(r#"{"hunt_crossley": {"stiffness": 1e8, "restitution": 0.8}}"#)
                .unwrap();
        let alpha = hc.hysteresis_factor(0.1).unwrap();
        assert!((alpha - 3.0).abs() < 1e-14, "{alpha}");
        // Resolved: d = α·k, p = n, q = 1, clamped.
        let f = hc.resolve(0.1).unwrap();
        assert!((f.damping - 3e8).abs() < 1e-6 && f.penetration_exponent == 1.5 && !f.adhesive);
        let ln: ContactLaw = serde_json::from_str(
            r#"{"lankarani_nikravesh": {"stiffness": 1e8, "restitution": 0.8, "reference_speed": 0.2}}"#,
        )
        .unwrap();
        // α = 3(1 − 0.64)/(4·0.2) = 1.35 s/m, whatever the default speed.
        assert!((ln.hysteresis_factor(7.0).unwrap() - 1.35).abs() < 1e-14);
        let err =
            serde_json::from_str::<ContactLaw>(r#"{"hertz": {"stiffness": 1, "stifness": 2}}"#)
                .unwrap_err();
        assert!(err.to_string().contains("stifness"), "{err}");
        assert!(serde_json::from_str::<ContactLaw>(r#"{"hooke": {"stiffness": 1}}"#).is_err());
    }

    #[test]
    fn validation_names_the_field() {
        let bad = ContactLaw::HuntCrossley {
            stiffness: 1e8,
            exponent: 1.5,
            restitution: 1.2,
            reference_speed: None,
        };
        let msg = bad.validate().unwrap_err().to_string();
        assert!(
            msg.contains("contact.law.hunt_crossley.restitution"),
            "{msg}"
        );
        assert!(msg.contains("1.2"), "{msg}");
        let bad = ContactLaw::General {
            stiffness: 1e8,
            exponent: 1.5,
            damping: 1.0,
            penetration_exponent: 0.0,
            rate_exponent: 0.0,
        };
        let msg = bad.validate().unwrap_err().to_string();
        assert!(msg.contains("rate_exponent"), "{msg}");
        let bad = ContactLaw::Hertz {
            stiffness: f64::NAN,
            exponent: 1.5,
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("stiffness")
        );
    }

    #[test]
    fn force_is_clamped_except_linear() {
        let lin = ContactLaw::Linear {
            stiffness: 100.0,
            damping: 10.0,
        }
        .resolve(1.0)
        .unwrap();
        assert_eq!(lin.force(0.01, -1.0), 100.0 * 0.01 - 10.0);
        let hc = ContactLaw::HuntCrossley {
            stiffness: 100.0,
            exponent: 1.5,
            restitution: 0.5,
            reference_speed: Some(0.1),
        }
        .resolve(1.0)
        .unwrap();
        // α = 3·0.5/(2·0.1) = 7.5 s/m: F = kδ^1.5 (1 + 7.5 δ̇).
        let f = hc.raw(0.04, -1.0);
        assert!((f - 100.0 * 0.008 * (1.0 - 7.5)).abs() < 1e-12, "{f}");
        assert_eq!(hc.force(0.04, -1.0), 0.0);
        assert_eq!(hc.force(-0.04, 1.0), 0.0);
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn units_carry_the_law_s_exponents() {
        let hertz = |n: f64| ContactLaw::Hertz {
            stiffness: 1.0,
            exponent: n,
        };
        assert_eq!(hertz(1.5).stiffness_unit(), "N/m^1.5");
        assert_eq!(hertz(1.0).stiffness_unit(), "N/m");
        assert_eq!(hertz(f64::NAN).stiffness_unit(), "N/m^n");
        let linear = ContactLaw::Linear {
            stiffness: 1.0,
            damping: 0.0,
        };
        assert_eq!(linear.stiffness_unit(), "N/m");
        assert_eq!(linear.damping_unit().as_deref(), Some("N·s/m"));
        let general = |p: f64, q: f64| ContactLaw::General {
            stiffness: 1.0,
            exponent: 1.5,
            damping: 1.0,
            penetration_exponent: p,
            rate_exponent: q,
        };
        assert_eq!(
            general(1.5, 1.0).damping_unit().as_deref(),
            Some("N·s/m^2.5")
        );
        assert_eq!(general(0.0, 1.0).damping_unit().as_deref(), Some("N·s/m"));
        assert_eq!(
            general(1.0, 0.5).damping_unit().as_deref(),
            Some("N·s^0.5/m^1.5")
        );
        assert_eq!(
            general(f64::NAN, 1.0).damping_unit().as_deref(),
            Some("N·s^q/m^(p+q)")
        );
        assert_eq!(hertz(1.5).damping_unit(), None);
    }

    #[test]
    fn a_law_s_parameters_must_be_an_object() {
        assert_eq!(
            ContactLaw::from_json_text(r#"{"hertz": [2e8, 1.5]}"#).unwrap_err(),
            "contact.law.hertz = [200000000.0,1.5]: expected an object of named keys \
             ({\"key\": value, …}), not an array"
        );
        assert_eq!(
            ContactLaw::from_json_text(r#"{"hertz": {"stiffness": 2e8}}"#).unwrap(),
            ContactLaw::Hertz {
                stiffness: 2e8,
                exponent: 1.5
            }
        );
        assert!(ContactLaw::from_json_text(r#"{"hertz": {"stifness": 2e8}}"#).is_err());
    }
}

//! The model of docs/physics.md section 1: hand impedance, target, contact and scenario.
//!
//! All quantities are SI: kg, N·s/m, N/m, m/s, s. The frame is the *approach frame*:
//! +x is the direction in which the target moves toward the hand.

use crate::contact_law::ContactLaw;
use crate::error::{Error, Result, check_range};
use crate::grasp::Grasp;
use serde::{Deserialize, Serialize};

pub use crate::contact_law::SeparationRule;
pub use crate::limits::{
    MAX_COEFFICIENT, MAX_MASS, MAX_SPEED, MIN_APPROACH_SPEED, MIN_CONTACT_STIFFNESS, MIN_MASS,
};

/// State `X = [x_h, x_t, ẋ_h, ẋ_t]` in the equilibrium point's frame (docs/physics.md
/// section 1): positions in m, velocities in m/s.
pub type State = nalgebra::Vector4<f64>;

/// The hand's impedance `(m_i, d_i, k_i)` of Eq. (4), in 1-D along the contact normal.
///
/// `d_i = k_i = 0` is a free (pure-mass) hand.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Impedance {
    /// Impedance mass `m_i`, kg.
    pub mass: f64,
    /// Impedance damping `d_i`, N·s/m.
    pub damping: f64,
    /// Impedance stiffness `k_i`, N/m.
    pub stiffness: f64,
}

impl Impedance {
    /// A hand impedance; call [`Impedance::validate`] before use.
    pub fn new(mass: f64, damping: f64, stiffness: f64) -> Self {
        Impedance {
            mass,
            damping,
            stiffness,
        }
    }

    /// Checks every field: finite, `m_i > 0`, `d_i, k_i >= 0`, none absurd.
    pub fn validate(&self) -> Result<()> {
        check_range("hand_mass", self.mass, MIN_MASS, false, MAX_MASS, "kg")?;
        check_range(
            "hand_damping",
            self.damping,
            0.0,
            false,
            MAX_COEFFICIENT,
            "N·s/m",
        )?;
        check_range(
            "hand_stiffness",
            self.stiffness,
            0.0,
            false,
            MAX_COEFFICIENT,
            "N/m",
        )
    }

    /// Undamped natural frequency `ω1 = sqrt(k_i/m_i)` of Eq. (25), rad/s.
    pub fn natural_frequency(&self) -> f64 {
        (self.stiffness / self.mass).sqrt()
    }

    /// Damping ratio `ζ = d_i / (2·sqrt(k_i·m_i))`; infinite for `k_i = 0 < d_i`.
    pub fn damping_ratio(&self) -> f64 {
        if self.damping == 0.0 {
            0.0
        } else {
            self.damping / (2.0 * (self.stiffness * self.mass).sqrt())
        }
    }

    /// All three parameters multiplied by `a` (the paper's Eq. 8).
    #[must_use]
    pub fn scaled(&self, a: f64) -> Self {
        Impedance::new(a * self.mass, a * self.damping, a * self.stiffness)
    }
}

/// The free-flying target, reduced to its mass along the contact normal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Target mass `m_t` (its generalised inertia at the contact point), kg.
    pub mass: f64,
    /// Approach speed `v0 > 0` relative to the hand's equilibrium point, m/s.
    pub approach_speed: f64,
}

impl Target {
    /// A target; call [`Target::validate`] before use.
    pub fn new(mass: f64, approach_speed: f64) -> Self {
        Target {
            mass,
            approach_speed,
        }
    }

    /// Checks every field: finite, positive, none absurd.
    pub fn validate(&self) -> Result<()> {
        check_range("target_mass", self.mass, MIN_MASS, false, MAX_MASS, "kg")?;
        check_range(
            "approach_speed",
            self.approach_speed,
            MIN_APPROACH_SPEED,
            false,
            MAX_SPEED,
            "m/s",
        )
    }
}

/// The linear spring–dashpot contact of Eq. (3), `F = k_c·δ + d_c·δ̇`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Contact stiffness `k_c`, N/m.
    pub stiffness: f64,
    /// Contact damping `d_c`, N·s/m.
    pub damping: f64,
    /// End-of-contact rule.
    pub separation: SeparationRule,
    /// A measured restitution coefficient `e` that replaces the computed one for the
    /// matching boundary (docs/physics.md section 4); the simulation still uses `k_c, d_c`.
    pub restitution: Option<f64>,
}

impl Contact {
    /// A contact with the computed restitution; call [`Contact::validate`] before use.
    pub fn new(stiffness: f64, damping: f64, separation: SeparationRule) -> Self {
        Contact {
            stiffness,
            damping,
            separation,
            restitution: None,
        }
    }

    /// The same contact with a measured restitution `e`.
    #[must_use]
    pub fn with_restitution(mut self, e: Option<f64>) -> Self {
        self.restitution = e;
        self
    }

    /// Checks every field: finite, `k_c > 0`, `d_c >= 0`, `0 < e <= 1` when given.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "contact_stiffness",
            self.stiffness,
            MIN_CONTACT_STIFFNESS,
            false,
            MAX_COEFFICIENT,
            "N/m",
        )?;
        check_range(
            "contact_damping",
            self.damping,
            0.0,
            false,
            MAX_COEFFICIENT,
            "N·s/m",
        )?;
        if let Some(e) = self.restitution {
            check_range("restitution", e, 0.0, true, 1.0, "(dimensionless)")?;
        }
        Ok(())
    }
}

/// One contact scenario: a hand, a target, a contact and the equilibrium point's motion.
///
/// Initially `x_h = x_hd = 0`, the hand moving with its equilibrium point (`ẋ_h = u`),
/// the target touching (`δ = 0`) and approaching at `ẋ_t = u + v0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// The hand impedance.
    pub hand: Impedance,
    /// The target.
    pub target: Target,
    /// The contact surface.
    pub contact: Contact,
    /// Equilibrium point velocity `u = ẋ_hd`, m/s.
    pub equilibrium_velocity: f64,
    /// The contact model: `None`, or a [`ContactLaw::Linear`], for the linear contact of
    /// [`Scenario::contact`] (the exact engine); any other law for that law, integrated
    /// by the Runge–Kutta engine, of `contact` then only `separation` and `restitution`
    /// counting ([`crate::simulation::EngineKind::of`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub law: Option<ContactLaw>,
    /// The gripper (docs/physics.md section 10): with one, a run also locates the capture
    /// window and follows the catch and the held target ([`crate::Simulation::capture`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grasp: Option<Grasp>,
    /// The flight computer realizing the impedance (docs/physics.md section 11): with
    /// one, [`crate::simulation::realize`] runs the realized hand; every other run is the
    /// ideal impedance's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<crate::controller::Controller>,
}

impl Scenario {
    /// A scenario with the equilibrium point at rest.
    pub fn new(hand: Impedance, target: Target, contact: Contact) -> Self {
        Scenario {
            hand,
            target,
            contact,
            equilibrium_velocity: 0.0,
            law: None,
            grasp: None,
            controller: None,
        }
    }

    /// The same scenario through contact law `law` ([`Scenario::law`]).
    #[must_use]
    pub fn with_law(mut self, law: ContactLaw) -> Self {
        self.law = Some(law);
        self
    }

    /// The law the contact force follows when it is not the linear contact of
    /// [`Scenario::contact`]: `Some` for a law other than [`ContactLaw::Linear`].
    pub fn nonlinear_law(&self) -> Option<&ContactLaw> {
        self.law.as_ref().filter(|l| !l.is_linear())
    }

    /// The law the contact force follows: the non-linear law, else the linear contact of
    /// [`Scenario::contact`] as a [`ContactLaw::Linear`] (which [`Scenario::validate`]
    /// holds equal to a linear law given).
    pub fn contact_law(&self) -> ContactLaw {
        self.nonlinear_law()
            .copied()
            .unwrap_or_else(|| ContactLaw::from_contact(&self.contact))
    }

    /// The same scenario with a gripper ([`Scenario::grasp`]).
    #[must_use]
    pub fn with_grasp(mut self, grasp: Option<Grasp>) -> Self {
        self.grasp = grasp;
        self
    }

    /// The same scenario with a controller ([`Scenario::controller`]).
    #[must_use]
    pub fn with_controller(mut self, controller: Option<crate::controller::Controller>) -> Self {
        self.controller = controller;
        self
    }

    /// The same scenario with another hand.
    #[must_use]
    pub fn with_hand(mut self, hand: Impedance) -> Self {
        self.hand = hand;
        self
    }

    /// The same scenario with equilibrium point velocity `u`, m/s.
    #[must_use]
    pub fn with_equilibrium_velocity(mut self, u: f64) -> Self {
        self.equilibrium_velocity = u;
        self
    }

    /// Checks every part: under a non-linear law ([`Scenario::nonlinear_law`]) the law's
    /// parameters and the contact's restitution instead of its `k_c` and `d_c`, which the
    /// law replaces.
    pub fn validate(&self) -> Result<()> {
        self.hand.validate()?;
        self.target.validate()?;
        match self.nonlinear_law() {
            Some(law) => {
                law.validate()?;
                if let Some(e) = self.contact.restitution {
                    check_range("restitution", e, 0.0, true, 1.0, "(dimensionless)")?;
                }
            }
            None => {
                self.contact.validate()?;
                if let Some(law) = &self.law
                    && ContactLaw::from_contact(&self.contact) != *law
                {
                    return Err(Error::invalid(
                        "contact.law",
                        law.name(),
                        format!(
                            "the linear contact's own k_c = {} N/m, d_c = {} N·s/m (a linear law \
                             is the linear contact)",
                            crate::error::number(self.contact.stiffness),
                            crate::error::number(self.contact.damping)
                        ),
                    ));
                }
            }
        }
        if let Some(g) = &self.grasp {
            g.validate()?;
        }
        if let Some(c) = &self.controller {
            c.validate()?;
        }
        check_range(
            "equilibrium_velocity",
            self.equilibrium_velocity,
            -MAX_SPEED,
            false,
            MAX_SPEED,
            "m/s",
        )
    }

    /// Reduced mass of hand and target, `m̃ = m_i·m_t/(m_i + m_t)` (Eq. 27), kg.
    pub fn reduced_mass(&self) -> f64 {
        let (mi, mt) = (self.hand.mass, self.target.mass);
        mi * mt / (mi + mt)
    }

    /// The paper's case of Figs. 5 and 6: `[m_i d_i k_i] = [10 300 50]`, `m_t = 50`,
    /// `k_c = 50000`, `d_c = 30`, `v0 = 0.1`, penetration rule.
    pub fn paper_fig5() -> Self {
        Scenario::new(
            Impedance::new(10.0, 300.0, 50.0),
            Target::new(50.0, 0.1),
            Contact::new(50_000.0, 30.0, SeparationRule::Penetration),
        )
    }
}

impl ContactLaw {
    /// The linear law of an existing contact (its `k_c`, `d_c`).
    pub fn from_contact(contact: &Contact) -> Self {
        ContactLaw::Linear {
            stiffness: contact.stiffness,
            damping: contact.damping,
        }
    }

    /// The linear contact this law is, with the separation rule `rule`; `None` unless
    /// `Linear`.
    pub fn as_linear_contact(&self, rule: SeparationRule) -> Option<Contact> {
        match *self {
            ContactLaw::Linear { stiffness, damping } => {
                Some(Contact::new(stiffness, damping, rule))
            }
            _ => None,
        }
    }
}

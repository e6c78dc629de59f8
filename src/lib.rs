//! # vmitune: impedance design for free-flying target capture
//!
//! A free-flying robot's hand, under impedance control `(m_i, d_i, k_i)` with respect to
//! the inertial frame, touches a free-flying target of mass `m_t` approaching at `v0`
//! through a spring–dashpot contact `(k_c, d_c)`. In 1-D along the contact normal
//! (docs/physics.md section 1; the paper's Eqs. 3, 4, 6 and the corrected Eq. 7):
//!
//! ```text
//! m_i·ẍ_h + d_i·(ẋ_h − u) + k_i·(x_h − x_hd) = F,    m_t·ẍ_t = −F,
//! F = k_c·δ + d_c·δ̇ in contact (δ = x_t − x_h > 0), else 0.
//! ```
//!
//! Each phase of the linear contact is linear and time-invariant, `Ẋ = A·X`, and is
//! solved exactly in closed form; a non-linear contact law `F = d·δ^p·δ̇^q + k·δ^n`
//! (Eq. 2, [`ContactLaw`], given by [`Scenario::with_law`]) is integrated in contact by an
//! adaptive Dormand–Prince 8(5,3) pair (apart, where no law acts, in closed form).
//! [`simulate`] runs the engine of the scenario's contact model through one run driver
//! ([`simulation`]). The first contact gives the restitution coefficient of
//! impedance (Eq. 9) `e_R = −(ẋ_t(t_e) − u)/(ẋ_t(t0) − u)`; the contact surface alone
//! gives the conventional restitution `e` ([`restitution`]); the hand reduces to a
//! virtual mass `m_v` ([`virtual_mass`], Eqs. 11, 14, 17 and the half-sine prediction of
//! Eqs. 18–27). The target keeps contact when `−1 < e_R ≤ 0`, i.e. `m_v ≤ m_t/e`
//! (impedance matching, Eqs. 28–29), and a design with margin `γ` needs
//! `m_v ≤ (1 − γ)·m_t/e`.
//!
//! ```
//! use vmitune::{matching_boundary, simulate, Scenario, SimulationSettings};
//! let scenario = Scenario::paper_fig5();
//! let sim = simulate(&scenario, &SimulationSettings::default())?;
//! let boundary = matching_boundary(&scenario.contact, scenario.target.mass);
//! let e_r = sim.first_contact().e_r.unwrap();
//! assert!(e_r < 0.0); // the target pushes on: contact kept
//! assert!(boundary.virtual_mass_limit.unwrap() > scenario.target.mass);
//! # Ok::<(), vmitune::Error>(())
//! ```
//!
//! Where to start:
//!
//! - one run: [`simulate`] → [`Simulation`] (its [`ContactRecord`]s, [`Outcome`],
//!   [`Simulation::trace`]), or the JSON-ready [`SimulateReport`];
//! - the paper's figures: [`sweep()`] of one impedance parameter ([`SweepSpec`]);
//! - the boundary of impedance matching: [`boundary_of`] a scenario, and through a law
//!   its free collisions' `e(v)` ([`collision`]);
//! - a design: [`design::DesignProblem::builder`] (or a problem file, [`problem`]), then
//!   [`design::RecommendReport::new`] and [`design::validate_design`];
//! - pictures and the HTML report (feature `plot`): the `plot` and `html` modules.
//!
//! Units are SI (kg, N·s/m, N/m, m/s, s, N) everywhere.
#![warn(missing_docs)]

/// `Display` of an enum that reports name by its `as_str` (the same string as its serde
/// name), and its comparison with such a string.
macro_rules! named_enum {
    ($t:ty) => {
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl PartialEq<&str> for $t {
            fn eq(&self, other: &&str) -> bool {
                self.as_str() == *other
            }
        }
    };
}

pub mod capture;
pub mod collision;
pub mod contact_law;
pub mod controller;
pub mod design;
pub(crate) mod engine;
pub mod error;
pub mod geometry;
pub mod grasp;
#[cfg(feature = "plot")]
pub mod html;
pub(crate) mod limits;
pub mod model;
pub(crate) mod numerics;
pub mod output;
pub(crate) mod phase;
#[cfg(feature = "plot")]
pub mod plot;
pub mod problem;
pub mod progress;
pub mod report;
pub mod restitution;
pub mod simulation;
pub mod sweep;
pub mod virtual_mass;

pub use capture::{Capture, Held};
pub use contact_law::{ContactLaw, ForceLaw};
pub use controller::{Controller, Servo};
pub use error::{Error, Result};
pub use grasp::Grasp;
pub use model::{Contact, Impedance, Scenario, SeparationRule, State, Target};
pub use report::SimulateReport;
pub use restitution::{Boundary, RestitutionSource, contact_restitution, matching_boundary};
pub use simulation::{
    Classification, ContactRecord, EngineKind, Outcome, Realization, Segment, Simulation,
    SimulationSettings, StopReason, TraceRow, boundary_of, first_contact, first_contact_with,
    realize, realize_through, simulate, simulate_with,
};
pub use sweep::{SweepParam, SweepReport, SweepSpec, sweep, sweep_with_progress};
pub use virtual_mass::{Averages, Prediction, Undefined, Vmi, predict};

/// Not part of the API: the engine's internals, for the crate's own integration tests
/// and profiling benches (which check the closed-form phase solution directly).
#[doc(hidden)]
pub mod internals {
    pub use crate::engine::exact::Dynamics;
    pub use crate::phase::{PhaseSolution, RelativeState};
}

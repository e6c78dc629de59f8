//! vmitune: impedance design for free-flying target capture.
pub mod error;
pub mod model;
pub mod numerics;
pub mod restitution;
pub mod simulation;

pub use error::{Error, Result};
pub use model::{Contact, Impedance, Scenario, SeparationRule, Target};
pub use restitution::{contact_restitution, matching_boundary, Boundary};
pub use simulation::{simulate, Simulation, SimulationSettings};
pub mod virtual_mass;
pub use virtual_mass::{predict, Prediction};

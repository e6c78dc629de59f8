//! Free collisions through a contact law (docs/physics.md sections 4 and 8): two bodies
//! of reduced mass `m̃` meeting at speed `v` through a [`crate::ContactLaw`], with no hand
//! impedance. Their restitution `e(v)` sets the impedance-matching boundary `m_t/e(v)`
//! of a non-linear law, and their duration the law's equivalent linear stiffness (the
//! stand-in of the half-sine prediction). Each collision is integrated by the
//! Runge–Kutta engine's Dormand–Prince pair; for the linear law the closed form is
//! [`crate::contact_restitution`].
//!
//! ```
//! use vmitune::collision::restitution_at_speed;
//! use vmitune::ContactLaw;
//! // Hertz's undamped law returns all the energy: e = 1.
//! let hertz = ContactLaw::Hertz { stiffness: 2e8, exponent: 1.5 };
//! let e = restitution_at_speed(&hertz, 10.0, 0.1)?;
//! assert!((e - 1.0).abs() < 1e-9);
//! // Hunt–Crossley's damping is built from a restitution `e` at its reference speed, by
//! // a relation exact only for light damping: the simulated e(v_ref) is 0.833 for 0.8.
//! let hc = ContactLaw::HuntCrossley {
//!     stiffness: 2e8,
//!     exponent: 1.5,
//!     restitution: 0.8,
//!     reference_speed: Some(0.1),
//! };
//! let e = restitution_at_speed(&hc, 10.0, 0.1)?;
//! assert!((e - 0.8329).abs() < 1e-3);
//! // A faster impact meets more damping: e(v) falls.
//! assert!(restitution_at_speed(&hc, 10.0, 0.2)? < e);
//! # Ok::<(), vmitune::Error>(())
//! ```

pub use crate::engine::runge_kutta::{
    FreeCollision, equivalent_contact_stiffness, equivalent_stiffness, free_collision,
    matching_boundary, restitution_at_speed, restitution_at_speed_under,
};

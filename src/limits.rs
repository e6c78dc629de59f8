//! The valid ranges of the model's quantities (docs/physics.md section 1): anything
//! outside is refused as a typo or as beyond what the engines are built for.

/// Largest mass accepted, kg (anything above is treated as a typo).
pub const MAX_MASS: f64 = 1e8;
/// Smallest mass accepted, kg.
pub const MIN_MASS: f64 = 1e-6;
/// Largest stiffness or damping accepted, N/m or N·s/m.
pub const MAX_COEFFICIENT: f64 = 1e12;
/// Smallest contact stiffness accepted, N/m.
pub const MIN_CONTACT_STIFFNESS: f64 = 1e-6;
/// Largest speed accepted, m/s.
pub const MAX_SPEED: f64 = 1e3;
/// Smallest approach speed accepted, m/s.
pub const MIN_APPROACH_SPEED: f64 = 1e-9;
/// Largest horizon accepted, s.
pub const MAX_HORIZON: f64 = 1e7;

//! The impedance design search of `recommend` (PHYSICS.md section 6).

pub mod linear;

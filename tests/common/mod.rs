//! Helpers shared by the integration tests.
pub mod capture_reference;
pub mod cli;
pub mod reference;
pub mod sampled_reference;
pub mod tempdir;

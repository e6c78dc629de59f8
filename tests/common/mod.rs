//! Helpers shared by the integration tests.
pub mod cli;
pub mod reference;
pub mod tempdir;

//! The impedance design search of `recommend` (docs/physics.md section 6).
//!
//! A candidate `(m_i, d_i, k_i)` keeps contact with margin `γ` when, for every scenario
//! of the uncertainty set, the simulated and the predicted virtual mass satisfy
//! `m_v ≤ (1 − γ)·m_t/e`, i.e. the *utilization* `m_v·e/((1 − γ)·m_t)` is at most 1,
//! and the stroke and peak-force limits hold. The search:
//! 1. checks the linear constraints in `z = (ln m_i, ln d_i, ln k_i)` with Clarabel and
//!    names a conflicting subset when they are infeasible ([`constraints`]);
//! 2. screens a log-spaced grid by the nominal VMI prediction with the margin;
//! 3. verifies every survivor over the nominal scenario and every corner of the
//!    uncertainty box, with the verdict of the full simulation of each, reached by the
//!    first contacts and predictions alone where they settle it ([`evaluate::Verifier`]);
//! 4. refines the best few by trust-region steps whose convex subproblems Clarabel
//!    solves, keeping a step only when the full simulation confirms it ([`search`]);
//! 5. validates the finalists over the corners plus seeded Monte Carlo draws and
//!    recommends the best that passes ([`report`]).
//!
//! With a non-linear contact law ([`DesignProblem::law`]) every scenario has its own
//! boundary `m_t/e(v)` and every verification is a Runge–Kutta run ([`law`]).

pub mod constraints;
pub mod evaluate;
pub mod law;
pub mod problem;
pub mod report;
pub mod search;
pub mod validate;

pub use problem::{DesignOverrides, DesignProblem, Objective};
pub use report::RecommendReport;
pub use validate::{ValidationReport, ValidationSettings, validate_design};

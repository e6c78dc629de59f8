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
//! boundary `m_t/e(v)` and every verification, of every screened candidate as here, is by
//! Runge–Kutta runs ([`law`]).
//!
//! # Layering
//!
//! Each module uses only those listed below it (and modules outside `design`); none
//! uses one that uses it back:
//!
//! | module | holds | uses (in `design`) |
//! | --- | --- | --- |
//! | [`rate`] | the minimum control rate of a design with a controller, by bisection on validations; the realization in both reports | `validate`, `report`, `realized`, `problem` |
//! | [`validate`] | `validate`: one design over the whole uncertainty set | `law`, `report`, `realized`, `evaluate`, `problem` |
//! | [`report`] | the `recommend` report; [`report::search`] picks the search | `law`, `search`, `realized`, `evaluate`, `problem` |
//! | [`law`] | the search through a contact law: its [`law::LawCases`] evaluator plugged into the search's stages | `search`, `evaluate`, `constraints`, `problem` |
//! | [`search`] | the search, generic over a [`evaluate::CaseEvaluator`]: feasibility and grid, linear screening, verification and ranking, refinement, validation | `realized`, `evaluate`, `constraints`, `objective`, `problem` |
//! | [`realized`] | the realized hand (a controller, docs/physics.md section 11) as a case evaluator, and its report's data | `evaluate`, `problem` |
//! | [`evaluate`] | one candidate over a scenario set: [`evaluate::CaseEvaluator`], [`evaluate::LinearCases`], the verdicts, the uncertainty set | `objective`, `problem` |
//! | [`constraints`] | the linear constraints in log space and their Clarabel solves | — |
//! | [`problem`] | the validated [`DesignProblem`], from a problem file or [`DesignProblem::builder`] | `objective` |
//! | [`objective`] | each [`Objective`]'s name, quantity, aim and tie-break | — |
//!
//! `crate::problem` (parsing problem files) uses no module of `design`.

pub mod constraints;
pub mod evaluate;
pub mod law;
pub mod objective;
pub mod problem;
pub mod rate;
pub mod realized;
pub mod report;
pub mod search;
pub mod validate;

pub use problem::{DesignOverrides, DesignProblem, DesignProblemBuilder, Objective};
pub use report::{RecommendReport, RecommendStatus};
pub use validate::{CaseKind, ValidationReport, ValidationSettings, validate_design};

#[cfg(test)]
mod tests {
    use super::search::SolveStage;
    use super::*;
    use crate::simulation::EngineKind as Engine;

    /// Every status enum's JSON string is its text (`Display`) string.
    #[test]
    fn status_enums_serialise_to_their_display_strings() {
        fn check<T: serde::Serialize + std::fmt::Display>(all: &[T], names: &[&str]) {
            for (v, name) in all.iter().zip(names) {
                assert_eq!(serde_json::to_string(v).unwrap(), format!("\"{name}\""));
                assert_eq!(v.to_string(), *name);
            }
        }
        use RecommendStatus::*;
        check(
            &[Recommended, NoDesign, Infeasible],
            &["recommended", "no_design", "infeasible"],
        );
        use CaseKind::*;
        check(
            &[Nominal, Corner, Sample, Sweep],
            &["nominal", "corner", "sample", "sweep"],
        );
        check(
            &[SolveStage::Feasibility, SolveStage::TrustRegion],
            &["feasibility", "trust_region"],
        );
        check(
            &[Engine::Exact, Engine::RungeKutta],
            &["exact", "runge-kutta"],
        );
        check(&Objective::ALL, &["match", "min-force", "min-stroke"]);
        use report::LawRestitutionSource::*;
        assert_eq!(serde_json::to_string(&Measured).unwrap(), "\"measured\"");
        assert_eq!(
            serde_json::to_string(&SimulatedPerScenario).unwrap(),
            "\"simulated free collision per scenario\""
        );
    }
}

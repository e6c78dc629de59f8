//! Log-space linear constraints on the design vector `z = (ln m, ln d, ln k)`
//! (hand mass, damping, stiffness) and the convex sub-problems solved on them
//! with Clarabel: a feasibility check that explains infeasibility by an
//! irreducible infeasible subset, and a second-order-cone trust-region step.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// Number of design variables.
const N: usize = 3;

/// One linear inequality a·z <= b in log space, with a name used in error messages.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearConstraint {
    /// Human-readable name, e.g. `"hand_mass_range.lo"`.
    pub name: String,
    /// Coefficients on `(ln m, ln d, ln k)` (or on the step `s`).
    pub a: [f64; 3],
    /// Right-hand side.
    pub b: f64,
}

impl LinearConstraint {
    /// Builds the constraint `a·z <= b` called `name`.
    pub fn new(name: impl Into<String>, a: [f64; 3], b: f64) -> Self {
        Self {
            name: name.into(),
            a,
            b,
        }
    }

    /// Returns `a·z - b`: non-positive when `z` satisfies the constraint.
    pub fn residual(&self, z: &[f64; 3]) -> f64 {
        dot(&self.a, z) - self.b
    }
}

/// Clarabel's termination status, mirrored so reports can print it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SolveStatus {
    /// Solved to full accuracy.
    Solved,
    /// Solved to reduced accuracy.
    AlmostSolved,
    /// Certificate of primal infeasibility found.
    PrimalInfeasible,
    /// Certificate of dual infeasibility (unboundedness) found.
    DualInfeasible,
    /// Primal infeasibility certificate at reduced accuracy.
    AlmostPrimalInfeasible,
    /// Iteration cap reached.
    MaxIterations,
    /// Time limit reached.
    MaxTime,
    /// Numerical failure inside the solver.
    NumericalError,
    /// The solver stopped making progress.
    InsufficientProgress,
    /// Any other status, by its snake_case name.
    Other(String),
}

impl SolveStatus {
    /// Returns the snake_case name, e.g. `"solved"` or `"primal_infeasible"`.
    pub fn as_str(&self) -> &str {
        match self {
            Self::Solved => "solved",
            Self::AlmostSolved => "almost_solved",
            Self::PrimalInfeasible => "primal_infeasible",
            Self::DualInfeasible => "dual_infeasible",
            Self::AlmostPrimalInfeasible => "almost_primal_infeasible",
            Self::MaxIterations => "max_iterations",
            Self::MaxTime => "max_time",
            Self::NumericalError => "numerical_error",
            Self::InsufficientProgress => "insufficient_progress",
            Self::Other(name) => name,
        }
    }

    /// True for `Solved` and `AlmostSolved`.
    pub fn is_solved(&self) -> bool {
        matches!(self, Self::Solved | Self::AlmostSolved)
    }

    /// True for `PrimalInfeasible` and `AlmostPrimalInfeasible`.
    pub fn is_primal_infeasible(&self) -> bool {
        matches!(self, Self::PrimalInfeasible | Self::AlmostPrimalInfeasible)
    }

    fn from_clarabel(status: SolverStatus) -> Self {
        match status {
            SolverStatus::Solved => Self::Solved,
            SolverStatus::AlmostSolved => Self::AlmostSolved,
            SolverStatus::PrimalInfeasible => Self::PrimalInfeasible,
            SolverStatus::DualInfeasible => Self::DualInfeasible,
            SolverStatus::AlmostPrimalInfeasible => Self::AlmostPrimalInfeasible,
            SolverStatus::MaxIterations => Self::MaxIterations,
            SolverStatus::MaxTime => Self::MaxTime,
            SolverStatus::NumericalError => Self::NumericalError,
            SolverStatus::InsufficientProgress => Self::InsufficientProgress,
            SolverStatus::AlmostDualInfeasible => Self::Other("almost_dual_infeasible".into()),
            SolverStatus::Unsolved => Self::Other("unsolved".into()),
            SolverStatus::CallbackTerminated => Self::Other("callback_terminated".into()),
        }
    }
}

impl std::fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Result of the feasibility check.
#[derive(Clone, Debug, PartialEq)]
pub enum Feasibility {
    /// All constraints hold at `point`.
    Feasible {
        /// A point satisfying every constraint (to solver tolerance).
        point: [f64; 3],
        /// Clarabel's status for the full problem.
        status: SolveStatus,
    },
    /// The constraints cannot hold together.
    Infeasible {
        /// Names of an irreducible infeasible subset, in input order.
        conflicting: Vec<String>,
        /// Clarabel's status for the full problem.
        status: SolveStatus,
    },
}

/// A trust-region step computed by [`trust_region_step`].
#[derive(Clone, Debug, PartialEq)]
pub struct TrustRegionStep {
    /// The step `s`; all zeros unless `status.is_solved()`.
    pub step: [f64; 3],
    /// Clarabel's termination status.
    pub status: SolveStatus,
    /// Interior-point iterations used.
    pub iterations: u32,
}

/// Errors from the log-space linear sub-problems.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum LinearError {
    /// The solver could not be constructed (e.g. non-finite data).
    #[error("solver setup failed: {0}")]
    Setup(String),
    /// A constraint has non-finite data.
    #[error("constraint `{name}` is invalid: {reason}")]
    InvalidConstraint {
        /// Name of the offending constraint.
        name: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// An argument other than a constraint (`z0`, `c`, `radius`) is invalid.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A solve neither found a solution nor proved infeasibility.
    #[error("feasibility check inconclusive: solver status {0}")]
    Inconclusive(SolveStatus),
}

/// Checks whether all `constraints` can hold at once.
///
/// Solves `min 0.5 |z - c|^2` subject to every constraint, where `c` is the
/// centre of the box formed by the single-variable constraints (bounds), so a
/// feasible answer is the feasible point closest to that centre. When the
/// problem is infeasible, an irreducible infeasible subset is found by a
/// deletion filter (drop one constraint at a time, re-solve, keep it dropped
/// if still infeasible) and its names are returned in input order.
///
/// Errors on non-finite data, or with [`LinearError::Inconclusive`] if any
/// solve neither solves nor proves infeasibility.
pub fn check_feasibility(constraints: &[LinearConstraint]) -> Result<Feasibility, LinearError> {
    validate(constraints)?;
    let mut active: Vec<&LinearConstraint> = constraints.iter().collect();
    let (x, status) = feasibility_solve(&active)?;
    if status.is_solved() {
        let point = [x[0], x[1], x[2]];
        return Ok(Feasibility::Feasible { point, status });
    }
    let mut i = 0;
    while i < active.len() {
        let mut trial = active.clone();
        trial.remove(i);
        if feasibility_solve(&trial)?.1.is_solved() {
            i += 1; // constraint i is needed for the conflict
        } else {
            active = trial;
        }
    }
    let conflicting = active.iter().map(|k| k.name.clone()).collect();
    Ok(Feasibility::Infeasible {
        conflicting,
        status,
    })
}

/// Computes a trust-region step from `z0`: minimise `c·s` subject to
/// `a_k·(z0 + s) <= b_k` for every entry of `constraints`, `l_j·s <= r_j` for
/// every entry of `linearised` (constraints on the step itself), and
/// `||s||_2 <= radius` (a second-order cone).
///
/// The step is Clarabel's solution when the status is solved (or almost
/// solved) and zero otherwise, e.g. when the constraints miss the ball
/// (`primal_infeasible`). Errors on non-finite data or `radius <= 0`.
pub fn trust_region_step(
    z0: [f64; 3],
    c: [f64; 3],
    constraints: &[LinearConstraint],
    linearised: &[LinearConstraint],
    radius: f64,
) -> Result<TrustRegionStep, LinearError> {
    if !(z0.iter().chain(&c).all(|v| v.is_finite()) && radius.is_finite() && radius > 0.0) {
        let msg = format!("need finite z0, c and radius > 0, got {z0:?}, {c:?}, radius {radius}");
        return Err(LinearError::InvalidInput(msg));
    }
    validate(constraints)?;
    validate(linearised)?;
    let mut rows: Vec<([f64; 3], f64)> = constraints
        .iter()
        .map(|k| (k.a, k.b - dot(&k.a, &z0)))
        .chain(linearised.iter().map(|l| (l.a, l.b)))
        .collect();
    let m = rows.len();
    // Cone rows [0; -I] give the slack s = (radius, step).
    rows.push(([0.0; N], radius));
    rows.extend([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]].map(|e| (e, 0.0)));
    let cones = [
        SupportedConeT::NonnegativeConeT(m),
        SupportedConeT::SecondOrderConeT(N + 1),
    ];
    let (x, status, iterations) = solve(&CscMatrix::zeros((N, N)), &c, &rows, &cones)?;
    let step = if status.is_solved() {
        [x[0], x[1], x[2]]
    } else {
        [0.0; N]
    };
    Ok(TrustRegionStep {
        step,
        status,
        iterations,
    })
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn validate(constraints: &[LinearConstraint]) -> Result<(), LinearError> {
    for k in constraints {
        let reason = if k.a.iter().any(|v| !v.is_finite()) {
            "coefficients must be finite"
        } else if !k.b.is_finite() {
            "right-hand side must be finite"
        } else {
            continue;
        };
        let name = k.name.clone();
        return Err(LinearError::InvalidConstraint { name, reason });
    }
    Ok(())
}

/// Centre of the box formed by the single-variable constraints; a coordinate
/// bounded on one side only takes that bound, an unbounded one takes 0.
fn box_centre(constraints: &[&LinearConstraint]) -> [f64; 3] {
    let mut lo = [f64::NEG_INFINITY; N];
    let mut hi = [f64::INFINITY; N];
    for k in constraints {
        let mut nonzero = (0..N).filter(|&j| k.a[j] != 0.0);
        if let (Some(j), None) = (nonzero.next(), nonzero.next()) {
            let bound = k.b / k.a[j];
            if k.a[j] > 0.0 {
                hi[j] = hi[j].min(bound);
            } else {
                lo[j] = lo[j].max(bound);
            }
        }
    }
    std::array::from_fn(|j| match (lo[j].is_finite(), hi[j].is_finite()) {
        (true, true) => 0.5 * (lo[j] + hi[j]),
        (true, false) => lo[j],
        (false, true) => hi[j],
        (false, false) => 0.0,
    })
}

/// Solves `min 0.5 |z - centre|^2` subject to `constraints`; errors unless the
/// status is solved or primal infeasible.
fn feasibility_solve(
    constraints: &[&LinearConstraint],
) -> Result<(Vec<f64>, SolveStatus), LinearError> {
    let q: Vec<f64> = box_centre(constraints).iter().map(|v| -v).collect();
    let rows: Vec<([f64; 3], f64)> = constraints.iter().map(|k| (k.a, k.b)).collect();
    let cones = [SupportedConeT::NonnegativeConeT(rows.len())];
    let (x, status, _) = solve(&CscMatrix::identity(N), &q, &rows, &cones)?;
    if status.is_solved() || status.is_primal_infeasible() {
        Ok((x, status))
    } else {
        Err(LinearError::Inconclusive(status))
    }
}

/// Solves `min 0.5 x'Px + q'x` subject to `a·x + s = b`, `s` in `cones`, for
/// the `(a, b)` rows; returns `x`, the status and the iteration count.
fn solve(
    p: &CscMatrix<f64>,
    q: &[f64],
    rows: &[([f64; 3], f64)],
    cones: &[SupportedConeT<f64>],
) -> Result<(Vec<f64>, SolveStatus, u32), LinearError> {
    let a = if rows.is_empty() {
        CscMatrix::zeros((0, N))
    } else {
        CscMatrix::from(rows.iter().map(|(a, _)| a))
    };
    let b: Vec<f64> = rows.iter().map(|(_, b)| *b).collect();
    // Fixed iteration cap, no time limit and the sequential QDLDL solver keep
    // results deterministic.
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 200,
        tol_gap_abs: 1e-9,
        tol_gap_rel: 1e-9,
        tol_feas: 1e-9,
        direct_solve_method: "qdldl".to_string(),
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(p, q, &a, &b, cones, settings)
        .map_err(|e| LinearError::Setup(e.to_string()))?;
    solver.solve();
    let status = SolveStatus::from_clarabel(solver.solution.status);
    Ok((solver.solution.x, status, solver.solution.iterations))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lc(name: &str, a: [f64; 3], b: f64) -> LinearConstraint {
        LinearConstraint::new(name, a, b)
    }

    /// Bound, damping-ratio and bandwidth constraints from ranges of m, d, k, zeta.
    fn design(r: [(f64, f64); 4], omega_max: f64) -> Vec<LinearConstraint> {
        let [m, d, k, zeta] = r;
        vec![
            lc("hand_mass_range.lo", [-1.0, 0.0, 0.0], -m.0.ln()),
            lc("hand_mass_range.hi", [1.0, 0.0, 0.0], m.1.ln()),
            lc("hand_damping_range.lo", [0.0, -1.0, 0.0], -d.0.ln()),
            lc("hand_damping_range.hi", [0.0, 1.0, 0.0], d.1.ln()),
            lc("hand_stiffness_range.lo", [0.0, 0.0, -1.0], -k.0.ln()),
            lc("hand_stiffness_range.hi", [0.0, 0.0, 1.0], k.1.ln()),
            lc(
                "damping_ratio_range.lo",
                [0.5, -1.0, 0.5],
                -(2.0 * zeta.0).ln(),
            ),
            lc(
                "damping_ratio_range.hi",
                [-0.5, 1.0, -0.5],
                (2.0 * zeta.1).ln(),
            ),
            lc("max_natural_frequency", [-0.5, 0.0, 0.5], omega_max.ln()),
        ]
    }

    fn assert_close(got: [f64; 3], want: [f64; 3]) {
        let close = got.iter().zip(&want).all(|(g, w)| (g - w).abs() < 1e-6);
        assert!(close, "{got:?} != {want:?}");
    }

    fn feasible_point(cons: &[LinearConstraint]) -> [f64; 3] {
        match check_feasibility(cons).unwrap() {
            Feasibility::Feasible { point, status } if status.is_solved() => point,
            other => panic!("expected feasible, got {other:?}"),
        }
    }

    fn conflict(cons: &[LinearConstraint]) -> Vec<String> {
        match check_feasibility(cons).unwrap() {
            Feasibility::Infeasible { conflicting, .. } => conflicting,
            other => panic!("expected infeasible, got {other:?}"),
        }
    }

    #[test]
    fn feasible_box_returns_point_inside_all_constraints() {
        let cons = design([(1.0, 10.0), (1.0, 1e3), (10.0, 1e3), (0.5, 1.5)], 5.0);
        let point = feasible_point(&cons);
        for k in &cons {
            assert!(k.residual(&point) <= 1e-7, "{} violated", k.name);
        }
        // With loose coupling constraints the box centre itself is returned.
        let cons = design([(1.0, 4.0), (1.0, 16.0), (1.0, 64.0), (1e-3, 1e3)], 1e3);
        assert_close(feasible_point(&cons), [2f64.ln(), 4f64.ln(), 8f64.ln()]);
        assert_close(feasible_point(&[]), [0.0; 3]);
    }

    #[test]
    fn bandwidth_conflict_names_irreducible_subset() {
        // m <= 10 and k >= 100 force sqrt(k/m) >= sqrt(10) > omega_max = 0.5.
        let cons = design([(1.0, 10.0), (1.0, 1e4), (100.0, 1e3), (0.1, 2.0)], 0.5);
        let Feasibility::Infeasible { status, .. } = check_feasibility(&cons).unwrap() else {
            panic!("expected infeasible");
        };
        assert!(status.is_primal_infeasible(), "{status}");
        let want = [
            "hand_mass_range.hi",
            "hand_stiffness_range.lo",
            "max_natural_frequency",
        ];
        assert_eq!(conflict(&cons), want);
        assert_eq!(
            conflict(&[cons[0].clone(), lc("never", [0.0; 3], -1.0)]),
            ["never"]
        );
    }

    #[test]
    fn unconstrained_step_goes_against_cost_to_radius() {
        let tr = trust_region_step([0.3, -1.0, 2.0], [1.0, 0.0, 0.0], &[], &[], 0.5).unwrap();
        assert_eq!(tr.status, SolveStatus::Solved);
        assert_close(tr.step, [-0.5, 0.0, 0.0]);
        assert!(tr.iterations > 0);
    }

    #[test]
    fn step_respects_active_bound_and_linearised_limit() {
        // Mass must stay above ln 1 = 0 and z0 = 0.2, so s_0 >= -0.2.
        let bound = [lc("hand_mass_range.lo", [-1.0, 0.0, 0.0], 0.0)];
        let (z0, c) = ([0.2, 0.0, 0.0], [1.0, 1.0, 0.0]);
        let tr = trust_region_step(z0, c, &bound, &[], 0.5).unwrap();
        assert!(tr.status.is_solved());
        assert_close(tr.step, [-0.2, -(0.21f64.sqrt()), 0.0]);
        assert!(bound[0].residual(&[z0[0] + tr.step[0], 0.0, 0.0]) <= 1e-8);
        let limit = [lc("stroke_limit", [0.0, -1.0, 0.0], 0.1)];
        let tr = trust_region_step(z0, c, &bound, &limit, 0.5).unwrap();
        assert_close(tr.step, [-0.2, -0.1, 0.0]);
        // Constraints that miss the ball: infeasible status and a zero step.
        let far = [lc("far", [-1.0, 0.0, 0.0], -1.0)];
        let tr = trust_region_step([0.0; 3], c, &far, &[], 0.5).unwrap();
        assert!(tr.status.is_primal_infeasible(), "{}", tr.status);
        assert_eq!(tr.step, [0.0; 3]);
    }

    #[test]
    fn invalid_inputs_are_rejected_by_name() {
        let bad = [lc("damping_ratio_range.lo", [f64::NAN, 0.0, 0.0], 0.0)];
        let err = check_feasibility(&bad).unwrap_err();
        assert!(
            matches!(&err, LinearError::InvalidConstraint { name, .. } if name == &bad[0].name)
        );
        let inf = [lc("max_natural_frequency", [1.0; 3], f64::INFINITY)];
        let err = trust_region_step([0.0; 3], [1.0; 3], &[], &inf, 1.0).unwrap_err();
        assert!(err.to_string().contains("`max_natural_frequency`"), "{err}");
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let err = trust_region_step([0.0; 3], [1.0; 3], &[], &[], r).unwrap_err();
            assert!(err.to_string().contains("radius"), "{err}");
        }
        let err = trust_region_step([f64::NAN; 3], [1.0; 3], &[], &[], 1.0).unwrap_err();
        assert!(matches!(err, LinearError::InvalidInput(_)));
    }

    #[test]
    fn results_are_deterministic_and_statuses_print() {
        let cons = design([(1.0, 10.0), (1.0, 1e4), (100.0, 1e3), (0.1, 2.0)], 0.5);
        let check = || check_feasibility(&cons).unwrap();
        assert_eq!(check(), check());
        let ok = design([(1.0, 10.0), (1.0, 1e3), (10.0, 1e3), (0.5, 1.5)], 5.0);
        let step = || trust_region_step([1.0, 3.0, 4.0], [0.3, -1.0, 0.2], &ok, &[], 0.7).unwrap();
        assert_eq!(step(), step());
        assert_eq!(SolveStatus::PrimalInfeasible.as_str(), "primal_infeasible");
        let other = SolveStatus::from_clarabel(SolverStatus::AlmostDualInfeasible);
        assert_eq!(other.to_string(), "almost_dual_infeasible");
    }
}

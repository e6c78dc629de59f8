//! The search of `recommend`: Clarabel feasibility, log-grid with VMI screening,
//! verification over the corners, trust-region refinement and robust validation.
//!
//! Every grid survivor's pass or fail over the corners is what the full simulation of
//! each corner gives, but it is decided by the cheapest evidence that settles it
//! ([`Verifier`]: first contacts, impulse predictions, energy bounds, then full runs);
//! the candidates that the ranking reads whole-run quantities of (and the finalists)
//! are evaluated in full, by decreasing utilization until the ranking is settled.
//!
//! The stages shared with the search through a contact law ([`super::law`]) — the
//! feasibility check and grid ([`start`]), the verification of every screened candidate
//! and the ranking ([`verify`]), the refinement and the validation ([`finish`]) — are
//! generic over the [`CaseEvaluator`] that simulates each scenario; this module knows
//! nothing of contact laws.

use super::constraints::{Feasibility, LinearConstraint, check_feasibility, trust_region_step};
use super::evaluate::{
    CaseEvaluator, Engine, Evaluation, LinearCases, Verdict, Verifier, corner_set, monte_carlo_set,
};
use super::objective::{Aim, Objective, Quantity};
use super::problem::DesignProblem;
use crate::error::{Error, Result};
use crate::model::Impedance;
use crate::progress::{self, Progress};
use crate::virtual_mass::{Vmi, predict_impulse};
use rayon::prelude::*;
use serde::Serialize;

/// Finalists refined by the trust region.
pub(crate) const REFINED: usize = 4;
/// Trust-region iterations per finalist.
const TR_ITERATIONS: usize = 8;
/// Finite-difference step in log space.
const FD_STEP: f64 = 1e-3;
/// Candidates validated over the whole uncertainty set.
pub(crate) const VALIDATED: usize = 8;
/// Alternatives reported.
const ALTERNATIVES: usize = 3;

/// The linear constraints of the problem in `z = (ln m_i, ln d_i, ln k_i)`: the bounds,
/// the damping-ratio range (`ln d − ½ln k − ½ln m − ln 2 ∈ [ln ζ_lo, ln ζ_hi]`) and the
/// bandwidth (`½(ln k − ln m) ≤ ln ω_max`).
pub fn linear_constraints(problem: &DesignProblem) -> Vec<LinearConstraint> {
    let b = problem.bounds.log_box();
    let names = [
        "hand_mass_range",
        "hand_damping_range",
        "hand_stiffness_range",
    ];
    let mut out = Vec::new();
    for j in 0..3 {
        let mut e = [0.0; 3];
        e[j] = -1.0;
        out.push(LinearConstraint::new(
            format!("{}.lo", names[j]),
            e,
            -b[j].0,
        ));
        e[j] = 1.0;
        out.push(LinearConstraint::new(format!("{}.hi", names[j]), e, b[j].1));
    }
    let c = &problem.constraints;
    if let Some(r) = c.damping_ratio_range {
        let ln2 = std::f64::consts::LN_2;
        out.push(LinearConstraint::new(
            "damping_ratio_range.lo",
            [0.5, -1.0, 0.5],
            -ln2 - r.lo.ln(),
        ));
        out.push(LinearConstraint::new(
            "damping_ratio_range.hi",
            [-0.5, 1.0, -0.5],
            ln2 + r.hi.ln(),
        ));
    }
    if let Some(w) = c.max_natural_frequency {
        out.push(LinearConstraint::new(
            "max_natural_frequency",
            [-0.5, 0.0, 0.5],
            w.ln(),
        ));
    }
    out
}

pub(crate) fn hand_of(z: [f64; 3]) -> Impedance {
    Impedance::new(z[0].exp(), z[1].exp(), z[2].exp())
}

pub(crate) fn z_of(h: &Impedance) -> [f64; 3] {
    [h.mass.ln(), h.damping.ln(), h.stiffness.ln()]
}

pub(crate) fn satisfies(constraints: &[LinearConstraint], z: &[f64; 3]) -> bool {
    constraints.iter().all(|c| c.residual(z) <= 1e-9)
}

/// The stage of the search a Clarabel solve belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum SolveStage {
    /// The feasibility check of the linear constraints.
    #[serde(rename = "feasibility")]
    Feasibility,
    /// A trust-region step of the refinement.
    #[serde(rename = "trust_region")]
    TrustRegion,
}

impl SolveStage {
    /// The stage as the report writes it.
    pub fn as_str(&self) -> &'static str {
        match self {
            SolveStage::Feasibility => "feasibility",
            SolveStage::TrustRegion => "trust_region",
        }
    }
}

named_enum!(SolveStage);

/// One Clarabel solve, for the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolveRecord {
    /// `feasibility` or `trust_region`.
    pub stage: SolveStage,
    /// Finalist index for trust-region solves.
    pub finalist: Option<usize>,
    /// Clarabel's status.
    pub status: String,
    /// Interior-point iterations (trust-region solves).
    pub iterations: Option<u32>,
    /// Whether the full simulation confirmed the step (trust-region solves).
    pub accepted: Option<bool>,
}

/// Counts and solver log of the search.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SearchStats {
    /// Grid points (`grid³`).
    pub grid_points: usize,
    /// Grid points meeting the linear constraints.
    pub feasible: usize,
    /// Of those, meeting the margin with the nominal VMI prediction (screened in).
    pub screened: usize,
    /// Candidates verified over the corner set (each verdict the full simulation's).
    pub verified: usize,
    /// Of those, passing over the corner set.
    pub passing: usize,
    /// Trust-region steps confirmed by the full simulation.
    pub refined: usize,
    /// Scenarios per verification: the nominal one and the corners.
    pub corner_cases: usize,
    /// Candidates validated over the whole uncertainty set.
    pub validated: usize,
    /// Every Clarabel solve.
    pub clarabel: Vec<SolveRecord>,
    /// With a non-linear contact law: the engine and law of every verification (absent
    /// for the linear law).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nonlinear: Option<NonlinearSearchStats>,
}

/// What the Runge–Kutta verification of a `recommend` through a contact law ran on
/// (filled by [`super::law`]): every screened candidate is verified by it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NonlinearSearchStats {
    /// The engine of every verification, refinement and validation run (`runge-kutta`).
    pub engine: Engine,
    /// The law's name.
    pub law: &'static str,
    /// Scenarios whose boundary `e(v)` was computed by simulated free collisions.
    pub boundary_cases: usize,
}

/// The outcome of the search.
#[derive(Clone, Debug, PartialEq)]
pub enum SearchOutcome {
    /// A design that meets the margin and every constraint over the whole uncertainty set.
    Recommended {
        /// The recommended design over the whole set.
        best: Evaluation,
        /// The next best passing designs.
        alternatives: Vec<Evaluation>,
    },
    /// No design passes; the closest one and how far it misses.
    NoDesign {
        /// The closest design, evaluated over the whole set (or the nominal one).
        closest: Option<Evaluation>,
    },
    /// The linear constraints conflict.
    Infeasible {
        /// The names of an irreducible conflicting subset.
        conflicting: Vec<String>,
    },
}

/// Everything the search found.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchResult {
    /// The outcome.
    pub outcome: SearchOutcome,
    /// Statistics and the solver log.
    pub stats: SearchStats,
    /// Size of the whole validation set (corners plus samples).
    pub validation_cases: usize,
}

/// Picks the best of `evals` by the objective (the lowest [`Evaluation::cost`], then, with
/// a tie-break, the best by its quantity among those within its reach of that one;
/// `match`: the largest worst-case utilization, near-ties to the lower peak force),
/// returning its index.
fn best_index<E: std::borrow::Borrow<Evaluation>>(
    evals: &[E],
    objective: Objective,
) -> Option<usize> {
    if evals.is_empty() {
        return None;
    }
    let ev = |i: usize| evals[i].borrow();
    let by_cost = |a: &usize, b: &usize| {
        ev(*a)
            .cost(objective)
            .total_cmp(&ev(*b).cost(objective))
            .then(a.cmp(b))
    };
    let first = (0..evals.len()).min_by(by_cost)?;
    let spec = objective.spec();
    let Some(tie) = spec.tie_break else {
        return Some(first);
    };
    let top = ev(first).quantity(spec.quantity);
    let near = |v: f64| match spec.aim {
        Aim::Maximise => v >= top - tie.within,
        Aim::Minimise => v <= top + tie.within,
    };
    (0..evals.len())
        .filter(|&i| near(ev(i).quantity(spec.quantity)))
        .min_by(|a, b| {
            let cost = |i: usize| tie.aim.cost(ev(i).quantity(tie.by));
            cost(*a).total_cmp(&cost(*b)).then(a.cmp(b))
        })
}

/// Orders evaluations best first by repeated [`best_index`].
pub(crate) fn ranked(mut evals: Vec<Evaluation>, objective: Objective) -> Vec<Evaluation> {
    let mut out = Vec::with_capacity(evals.len());
    while let Some(i) = best_index(&evals, objective) {
        out.push(evals.remove(i));
    }
    out
}

/// Candidates fully evaluated at a time while [`top_ranked`] looks for the top of the
/// ranking (enough to keep two threads busy).
const RANK_BATCH: usize = 16;
/// Largest gap allowed between a passing candidate's worst utilization from its first
/// contacts ([`Verdict::Pass`]) and from its full evaluation (the same engine code, so
/// they agree to rounding).
const RANK_SLACK: f64 = 1e-12;

/// The first `k` of [`ranked`] over the full evaluations of the `passing` candidates
/// (`(z, worst utilization)` in grid order) over `corners`, evaluating only the
/// candidates that decide them, `batch` at a time (in parallel).
///
/// An objective that maximises the worst-case utilization (`match`) ranks by a number
/// known for every candidate from its verdict, and, among those within its tie-break's
/// reach of the best remaining ([`super::objective::MATCH_TIE`] for `match`), by the
/// tie-break's whole-run quantity (the peak force): so the candidates are evaluated by
/// decreasing utilization until the next one is further than that below the best
/// remaining evaluated one, before each pick. The other objectives rank by whole-run
/// quantities: every candidate is evaluated.
fn top_ranked<E: CaseEvaluator>(
    ev: &E,
    passing: &[([f64; 3], f64)],
    corners: &[E::Case],
    k: usize,
    batch: usize,
) -> Result<Vec<Evaluation>> {
    let objective = ev.problem().settings.objective;
    let spec = objective.spec();
    let full = |i: usize| ev.evaluate_seq(hand_of(passing[i].0), corners);
    if !(spec.quantity == Quantity::Utilization && spec.aim == Aim::Maximise) {
        let evals = (0..passing.len())
            .into_par_iter()
            .map(full)
            .collect::<Result<Vec<_>>>()?;
        let mut out = ranked(evals, objective);
        out.truncate(k);
        return Ok(out);
    }
    let tie = spec.tie_break.map_or(0.0, |t| t.within);
    let n = passing.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| passing[b].1.total_cmp(&passing[a].1).then(a.cmp(&b)));
    let mut evals: Vec<Option<Evaluation>> = vec![None; n];
    let mut removed = vec![false; n];
    let mut frontier = 0;
    let mut out = Vec::with_capacity(k);
    while out.len() < k {
        loop {
            let top = (0..n)
                .filter(|&i| !removed[i])
                .filter_map(|i| evals[i].as_ref())
                .map(|e| e.worst_utilization)
                .fold(f64::NEG_INFINITY, f64::max);
            match order.get(frontier) {
                Some(&next) if passing[next].1 >= top - tie - RANK_SLACK => {}
                _ => break,
            }
            let batch = &order[frontier..(frontier + batch.max(1)).min(n)];
            let done = batch
                .par_iter()
                .map(|&i| full(i))
                .collect::<Result<Vec<_>>>()?;
            for (&i, e) in batch.iter().zip(done) {
                debug_assert!(e.pass(), "a passing verdict's evaluation fails: {e:?}");
                // Only passing evaluations are ranked.
                removed[i] = !e.pass();
                evals[i] = Some(e);
            }
            frontier += batch.len();
        }
        let remaining: Vec<usize> = (0..n)
            .filter(|&i| !removed[i] && evals[i].is_some())
            .collect();
        let view: Vec<&Evaluation> = remaining
            .iter()
            .filter_map(|&i| evals[i].as_ref())
            .collect();
        let Some(j) = best_index(&view, objective) else {
            break;
        };
        let i = remaining[j];
        removed[i] = true;
        out.extend(evals[i].take());
    }
    Ok(out)
}

/// The closest of the `screened` candidates when none passes: the one whose full
/// evaluation over `corners` has the smallest [`Evaluation::excess`], the first in grid
/// order of equals — the same as fully evaluating every candidate, with the full
/// evaluations limited to the candidates that could be it.
///
/// `bounds[i]` is a lower bound on candidate `i`'s excess from its verdict
/// ([`Verifier::verdict_bound`]: its first contacts and the runs it made). The candidates
/// are taken by increasing bound, `batch` at a time (in parallel), until the next bound
/// exceeds the smallest excess found; each is first bounded again over every case
/// ([`Verifier::excess_exceeds`]: its first contacts and short runs), and evaluated in
/// full only if that bound does not exceed the smallest excess either. A candidate skipped
/// either way has an excess above the closest's.
fn closest<E: CaseEvaluator>(
    ev: &E,
    verifier: &Verifier<'_, E>,
    screened: &[([f64; 3], Option<Vmi>)],
    bounds: &[f64],
    corners: &[E::Case],
    batch: usize,
) -> Result<Option<Evaluation>> {
    let c = &ev.problem().constraints;
    let mut order: Vec<usize> = (0..screened.len()).collect();
    order.sort_by(|&a, &b| bounds[a].total_cmp(&bounds[b]).then(a.cmp(&b)));
    // The smallest (excess, grid index) so far.
    let mut best: Option<(f64, usize, Evaluation)> = None;
    let mut frontier = 0;
    while frontier < order.len() {
        let top = best.as_ref().map_or(f64::INFINITY, |b| b.0);
        // No bound is NaN ([`Verifier::verdict_bound`]): the one ahead either exceeds `top`
        // or joins the batch.
        if bounds[order[frontier]] > top {
            break;
        }
        let end = (frontier + batch.max(1)).min(order.len());
        let chunk: Vec<usize> = order[frontier..end]
            .iter()
            .copied()
            .take_while(|&i| bounds[i] <= top)
            .collect();
        let done = chunk
            .par_iter()
            .map(|&i| {
                let hand = hand_of(screened[i].0);
                if best.is_some() && verifier.excess_exceeds(hand, top)? {
                    return Ok(None);
                }
                ev.evaluate_seq(hand, corners).map(Some)
            })
            .collect::<Result<Vec<_>>>()?;
        for (&i, e) in chunk.iter().zip(done) {
            let Some(e) = e else { continue };
            let x = e.excess(c);
            let better = best
                .as_ref()
                .is_none_or(|b| x.total_cmp(&b.0).then(i.cmp(&b.1)).is_lt());
            if better {
                best = Some((x, i, e));
            }
        }
        frontier += chunk.len();
    }
    Ok(best.map(|b| b.2))
}

/// Refines one finalist by trust-region steps whose subproblem Clarabel solves, every
/// finite-difference probe (in parallel, so each sequential inside) and every step
/// (parallel inside) verified by `ev` over `corners`.
fn refine<E: CaseEvaluator>(
    ev: &E,
    lin: &[LinearConstraint],
    corners: &[E::Case],
    start: Evaluation,
    finalist: usize,
    log: &mut Vec<SolveRecord>,
) -> Result<(Evaluation, usize)> {
    let problem = ev.problem();
    let objective = problem.settings.objective;
    let spec = objective.spec();
    let c = problem.constraints;
    let mut cur = start;
    let mut radius: f64 = 0.25;
    let mut accepted = 0;
    let ln = |x: f64| x.max(1e-300).ln();
    for _ in 0..TR_ITERATIONS {
        if radius < 1e-3 {
            break;
        }
        let z0 = z_of(&cur.hand);
        // Forward differences of the logs of the worst-case quantities, one row each
        // (in `Quantity::index` order).
        let mut grads = [[0.0; 3]; Quantity::ALL.len()];
        let base = Quantity::ALL.map(|q| ln(cur.quantity(q)));
        let probes = (0..3)
            .into_par_iter()
            .map(|j| {
                let mut z = z0;
                z[j] += FD_STEP;
                ev.evaluate_seq(hand_of(z), corners)
            })
            .collect::<Result<Vec<_>>>()?;
        // The capture quantities are 0 or infinite where every window is open: no slope.
        let capture_rows = [Quantity::CaptureUtilization, Quantity::Window];
        for (j, e) in probes.iter().enumerate() {
            for q in Quantity::ALL {
                let g = (ln(e.quantity(q)) - base[q.index()]) / FD_STEP;
                grads[q.index()][j] = if capture_rows.contains(&q) && !g.is_finite() {
                    0.0
                } else {
                    g
                };
            }
        }
        if grads.iter().flatten().any(|g| !g.is_finite()) {
            break;
        }
        let aim = |q: Quantity, limit: f64| {
            let k = q.index();
            LinearConstraint::new(format!("linearised_{k}"), grads[k], ln(limit) - base[k])
        };
        let mut linearised = vec![aim(Quantity::PredictedUtilization, 1.0)];
        let cost = match spec.aim {
            Aim::Minimise => grads[spec.quantity.index()],
            Aim::Maximise => grads[spec.quantity.index()].map(|g| -g),
        };
        linearised.push(aim(Quantity::Utilization, spec.utilization_aim));
        if let Some(s) = c.max_stroke {
            linearised.push(aim(Quantity::Stroke, s));
        }
        if let Some(f) = c.max_peak_force {
            linearised.push(aim(Quantity::PeakForce, f));
        }
        if cur.capture.is_some_and(|k| k.worst_utilization > 0.0) {
            linearised.push(aim(Quantity::CaptureUtilization, 1.0));
        }
        let step = match trust_region_step(z0, cost, lin, &linearised, radius) {
            Ok(s) => s,
            Err(e) => {
                log.push(SolveRecord {
                    stage: SolveStage::TrustRegion,
                    finalist: Some(finalist),
                    status: format!("error: {e}"),
                    iterations: None,
                    accepted: Some(false),
                });
                break;
            }
        };
        let mut record = SolveRecord {
            stage: SolveStage::TrustRegion,
            finalist: Some(finalist),
            status: step.status.as_str().to_string(),
            iterations: Some(step.iterations),
            accepted: Some(false),
        };
        if !step.status.is_solved() || step.step.iter().all(|s| s.abs() < 1e-9) {
            log.push(record);
            radius *= 0.25;
            continue;
        }
        let z1 = [
            z0[0] + step.step[0],
            z0[1] + step.step[1],
            z0[2] + step.step[2],
        ];
        if !satisfies(lin, &z1) {
            log.push(record);
            radius *= 0.25;
            continue;
        }
        let trial = ev.evaluate(hand_of(z1), corners)?;
        let better = trial.pass() && trial.cost(objective) < cur.cost(objective);
        if better {
            record.accepted = Some(true);
            accepted += 1;
            cur = trial;
            radius = (radius * 2.0).min(1.0);
        } else {
            radius *= 0.25;
        }
        log.push(record);
    }
    Ok((cur, accepted))
}

/// The start of every search: the linear constraints, their Clarabel feasibility check
/// and the grid points that meet them.
pub enum Start {
    /// The constraints admit designs.
    Grid {
        /// The linear constraints ([`linear_constraints`]).
        lin: Vec<LinearConstraint>,
        /// The grid points (log-spaced per axis over the box) that meet them.
        feasible: Vec<[f64; 3]>,
        /// The statistics so far (grid counts, the feasibility solve).
        stats: SearchStats,
    },
    /// The constraints conflict: the whole result.
    Infeasible(Box<SearchResult>),
}

/// Validates the settings, checks the linear constraints' feasibility with Clarabel and
/// lays the grid.
pub fn start(problem: &DesignProblem) -> Result<Start> {
    problem.settings.validate()?;
    let lin = linear_constraints(problem);
    let mut stats = SearchStats {
        grid_points: 0,
        feasible: 0,
        screened: 0,
        verified: 0,
        passing: 0,
        refined: 0,
        corner_cases: 0,
        validated: 0,
        clarabel: Vec::new(),
        nonlinear: None,
    };
    let feas = check_feasibility(&lin).map_err(|e| Error::Numerical {
        what: "feasibility check",
        message: e.to_string(),
    })?;
    let status = match &feas {
        Feasibility::Infeasible { status, .. } | Feasibility::Feasible { status, .. } => status,
    };
    stats.clarabel.push(SolveRecord {
        stage: SolveStage::Feasibility,
        finalist: None,
        status: status.as_str().into(),
        iterations: None,
        accepted: None,
    });
    if let Feasibility::Infeasible { conflicting, .. } = feas {
        return Ok(Start::Infeasible(Box::new(SearchResult {
            outcome: SearchOutcome::Infeasible { conflicting },
            stats,
            validation_cases: 0,
        })));
    }

    // Grid, log-spaced per axis over the box; linear constraints exactly.
    let n = problem.settings.grid;
    let bx = problem.bounds.log_box();
    let axis = |j: usize, i: usize| bx[j].0 + (bx[j].1 - bx[j].0) * i as f64 / (n - 1) as f64;
    stats.grid_points = n * n * n;
    let feasible: Vec<[f64; 3]> = (0..n * n * n)
        .map(|idx| {
            [
                axis(0, idx / (n * n)),
                axis(1, (idx / n) % n),
                axis(2, idx % n),
            ]
        })
        .filter(|z| satisfies(&lin, z))
        .collect();
    stats.feasible = feasible.len();
    Ok(Start::Grid {
        lin,
        feasible,
        stats,
    })
}

/// The whole search of `recommend` by the exact linear engine, reporting its stages
/// (`screening`, `verifying`, `refining`, `validating`) to `progress`; the result does not
/// depend on `progress`. The problem's contact law, if any, is not used here: the search
/// through a law is [`super::law::search`], and [`super::report::search`] picks the one
/// that applies.
pub fn linear_search(
    problem: &DesignProblem,
    progress: Option<&dyn Progress>,
) -> Result<SearchResult> {
    let (lin, feasible, mut stats) = match start(problem)? {
        Start::Grid {
            lin,
            feasible,
            stats,
        } => (lin, feasible, stats),
        Start::Infeasible(result) => return Ok(*result),
    };

    // Screen by the nominal VMI prediction with the margin.
    let margin = problem.settings.margin;
    let boundary = crate::restitution::matching_boundary(
        &problem.nominal.contact,
        problem.nominal.target.mass,
    );
    let target = boundary
        .virtual_mass_target(margin)
        .unwrap_or(f64::INFINITY);
    progress::stage(progress, "screening", feasible.len() as u64);
    let screened: Vec<([f64; 3], Option<Vmi>)> = feasible
        .par_iter()
        .filter_map(|z| {
            let m = predict_impulse(&problem.with_hand(hand_of(*z)));
            progress::advance(progress, 1);
            m.is_ok_and(|m| m <= target).then_some((*z, Some(m)))
        })
        .collect();
    stats.screened = screened.len();

    let corners = corner_set(problem);
    match problem.nominal.controller {
        // The realized hand verifies (docs/physics.md section 11); the ideal screened.
        Some(_) => verify(
            &super::realized::RealizedCases(problem),
            &lin,
            &screened,
            corners,
            stats,
            progress,
        ),
        None => verify(
            &LinearCases(problem),
            &lin,
            &screened,
            corners,
            stats,
            progress,
        ),
    }
}

/// The stages of every search after the screening: every `screened` candidate (`(z, its
/// nominal impulse-based prediction if known)`) verified over `corners` (the nominal case
/// first) by `ev`, a verdict for each as the full simulation of every corner would give it
/// ([`Verifier`]); then the full evaluations that the ranking needs and [`finish`]; or,
/// when none passes, the closest (the smallest excess of every candidate's
/// full evaluation, reached by evaluating only those that lower bounds do not rule out).
pub fn verify<E: CaseEvaluator>(
    ev: &E,
    lin: &[LinearConstraint],
    screened: &[([f64; 3], Option<Vmi>)],
    corners: Vec<E::Case>,
    mut stats: SearchStats,
    progress: Option<&dyn Progress>,
) -> Result<SearchResult> {
    stats.corner_cases = corners.len();
    progress::stage(progress, "verifying", screened.len() as u64);
    let verifier = Verifier::new(ev, &corners);
    let (verdicts, bounds): (Vec<Verdict>, Vec<f64>) = screened
        .par_iter()
        .map(|(z, m)| {
            let v = verifier.verdict_bound(hand_of(*z), *m);
            progress::advance(progress, 1);
            v
        })
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .unzip();
    stats.verified = verdicts.len();
    let passing: Vec<([f64; 3], f64)> = screened
        .iter()
        .zip(&verdicts)
        .filter_map(|((z, _), v)| match v {
            Verdict::Pass { worst_utilization } => Some((*z, *worst_utilization)),
            Verdict::Fail => None,
        })
        .collect();
    stats.passing = passing.len();
    if passing.is_empty() {
        let closest = closest(ev, &verifier, screened, &bounds, &corners, RANK_BATCH)?;
        return Ok(SearchResult {
            outcome: SearchOutcome::NoDesign { closest },
            stats,
            validation_cases: corners.len(),
        });
    }
    let finalists = top_ranked(ev, &passing, &corners, VALIDATED, RANK_BATCH)?;
    finish(ev, lin, corners, finalists, stats, progress)
}

/// The last stages of every search: the best few `finalists` (`REFINED`) refined by
/// trust-region steps verified by `ev` over `corners`, then they and every finalist
/// validated by `ev` over the whole uncertainty set (`corners` plus the seeded Monte
/// Carlo draws, made ready by `ev`), and the outcome: the best that passes, or the
/// closest.
pub fn finish<E: CaseEvaluator>(
    ev: &E,
    lin: &[LinearConstraint],
    corners: Vec<E::Case>,
    finalists: Vec<Evaluation>,
    mut stats: SearchStats,
    progress: Option<&dyn Progress>,
) -> Result<SearchResult> {
    let problem = ev.problem();
    let mut candidates = Vec::new();
    progress::stage(progress, "refining", finalists.len().min(REFINED) as u64);
    for (i, f) in finalists.iter().take(REFINED).enumerate() {
        let (r, accepted) = refine(ev, lin, &corners, f.clone(), i, &mut stats.clarabel)?;
        progress::advance(progress, 1);
        stats.refined += accepted;
        if accepted > 0 {
            candidates.push(r);
        }
    }
    candidates.extend(finalists);

    let draws = monte_carlo_set(problem, problem.settings.samples, problem.settings.seed);
    let mut set = corners;
    set.extend(ev.prepare(&draws)?);
    progress::stage(progress, "validating", candidates.len() as u64);
    let validated = candidates
        .iter()
        .map(|c| {
            let e = ev.evaluate(c.hand, &set);
            progress::advance(progress, 1);
            e
        })
        .collect::<Result<Vec<_>>>()?;
    stats.validated = validated.len();
    Ok(SearchResult {
        outcome: conclude(problem, validated),
        stats,
        validation_cases: set.len(),
    })
}

/// The outcome from the candidates validated over the whole set: the best that passes
/// and the next best as alternatives, or the closest when none passes.
fn conclude(problem: &DesignProblem, validated: Vec<Evaluation>) -> SearchOutcome {
    let objective = problem.settings.objective;
    let (good, bad): (Vec<_>, Vec<_>) = validated.into_iter().partition(|e| e.pass());
    let mut good = ranked(good, objective);
    if good.is_empty() {
        let closest = bad.into_iter().min_by(|a, b| {
            a.excess(&problem.constraints)
                .total_cmp(&b.excess(&problem.constraints))
        });
        SearchOutcome::NoDesign { closest }
    } else {
        let best = good.remove(0);
        good.retain(|e| e.hand != best.hand);
        good.dedup_by(|a, b| a.hand == b.hand);
        good.truncate(ALTERNATIVES);
        SearchOutcome::Recommended {
            best,
            alternatives: good,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::DesignOverrides;
    use crate::problem::{ProblemFile, ScenarioOverrides};

    fn problem(file: &str, o: &DesignOverrides) -> DesignProblem {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("problems")
            .join(file);
        let f = ProblemFile::load(&path).unwrap();
        DesignProblem::from_file(&f, &ScenarioOverrides::default(), o).unwrap()
    }

    /// [`closest`] against the closest of every candidate's full evaluation on problems
    /// where no design passes: the same evaluation, every verdict's bound below its
    /// candidate's excess, and some candidates not evaluated.
    fn check_closest<E: CaseEvaluator>(ev: &E, corners: &[E::Case], n: usize, what: &str) {
        let p = ev.problem();
        let b = p.bounds.log_box();
        let at = |j: usize, i: usize| b[j].0 + (b[j].1 - b[j].0) * i as f64 / (n - 1) as f64;
        let screened: Vec<([f64; 3], Option<Vmi>)> = (0..n * n * n)
            .map(|i| ([at(0, i / (n * n)), at(1, (i / n) % n), at(2, i % n)], None))
            .collect();
        let verifier = Verifier::new(ev, corners);
        let (full, bounds): (Vec<Evaluation>, Vec<f64>) = screened
            .par_iter()
            .map(|(z, _)| {
                let (v, bound) = verifier.verdict_bound(hand_of(*z), None).unwrap();
                assert_eq!(v, Verdict::Fail, "{what}: {z:?}");
                (ev.evaluate_seq(hand_of(*z), corners).unwrap(), bound)
            })
            .unzip();
        let c = &p.constraints;
        for (e, bound) in full.iter().zip(&bounds) {
            assert!(*bound <= e.excess(c), "{what}: {bound} > {}", e.excess(c));
        }
        let expected = full
            .iter()
            .min_by(|a, b| a.excess(c).total_cmp(&b.excess(c)))
            .cloned();
        // The bounds rule some out.
        let top = expected.as_ref().unwrap().excess(c);
        assert!(
            bounds.iter().any(|b| *b > top),
            "{what}: no bound above {top}"
        );
        for batch in [1, 3, RANK_BATCH] {
            let got = closest(ev, &verifier, &screened, &bounds, corners, batch).unwrap();
            assert_eq!(got, expected, "{what}, batch {batch}");
        }
    }

    #[test]
    fn the_closest_is_that_of_every_full_evaluation() {
        let tight =
            |stroke: Option<f64>, force: Option<f64>, margin: Option<f64>| DesignOverrides {
                max_stroke: stroke,
                max_peak_force: force,
                margin,
                ..DesignOverrides::default()
            };
        for (file, o) in [
            ("upper-stage-1500kg.json", tight(Some(0.002), None, None)),
            ("upper-stage-1500kg.json", tight(None, Some(50.0), None)),
            ("cubesat-12kg.json", tight(Some(0.001), Some(5.0), None)),
            (
                "upper-stage-1500kg.json",
                tight(Some(0.01), Some(200.0), Some(0.3)),
            ),
        ] {
            let p = problem(file, &o);
            let corners = corner_set(&p);
            check_closest(&LinearCases(&p), &corners, 8, &format!("{file} {o:?}"));
        }
        let p = problem("hertz-geometry.json", &tight(Some(0.001), None, None));
        let ev = super::super::law::LawCases(&p);
        let corners = super::super::law::prepare(&p, &corner_set(&p)).unwrap();
        check_closest(&ev, &corners, 4, "hertz-geometry.json, max stroke 1 mm");
    }

    #[test]
    fn the_top_of_the_ranking_is_that_of_every_full_evaluation() {
        for (file, margin) in [
            ("upper-stage-1500kg.json", None),
            ("upper-stage-1500kg.json", Some(0.05)),
            ("paper-target.json", None),
        ] {
            let o = DesignOverrides {
                margin,
                ..DesignOverrides::default()
            };
            let p = problem(file, &o);
            let corners = corner_set(&p);
            let n = 10;
            let b = p.bounds.log_box();
            let at = |j: usize, i: usize| b[j].0 + (b[j].1 - b[j].0) * i as f64 / (n - 1) as f64;
            let (passing, all): (Vec<([f64; 3], f64)>, Vec<Evaluation>) = (0..n * n * n)
                .map(|i| [at(0, i / (n * n)), at(1, (i / n) % n), at(2, i % n)])
                .map(|z| {
                    (
                        z,
                        LinearCases(&p).evaluate_seq(hand_of(z), &corners).unwrap(),
                    )
                })
                .filter(|(_, e)| e.pass())
                .map(|(z, e)| ((z, e.worst_utilization), e))
                .unzip();
            assert!(all.len() > 2 * VALIDATED, "{file}: {} pass", all.len());
            let mut expected = ranked(all, Objective::Match);
            expected.truncate(VALIDATED);
            for batch in [1, 3, RANK_BATCH] {
                let got =
                    top_ranked(&LinearCases(&p), &passing, &corners, VALIDATED, batch).unwrap();
                assert_eq!(got, expected, "{file} {margin:?}, batch {batch}");
            }
        }
    }
}

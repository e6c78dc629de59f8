//! The margin-validation suite (issue 4):
//! - for every problem in problems/, `recommend` then `validate` on its report passes, and
//!   the same design with `m_i` raised until the simulated `m_v` exceeds `m_t/e` fails;
//! - a design exactly on the margin boundary passes, one 1 % beyond it fails;
//! - property tests over random physical scenarios: `e_R ≤ 0` exactly when the simulated
//!   `m_v ≤ m_t/e`, `−1 < e_R ≤ 1`, energy never grows in the first contact, the pure-mass
//!   hand matches its closed form, and no report field is NaN or infinite.

mod common;
use common::cli::{root, run_with_timeout};
use common::tempdir::TempDir;

use proptest::prelude::*;
use serde_json::Value;
use std::path::PathBuf;
use std::time::Duration;
use vmitune::design::DesignProblem;
use vmitune::internals::Dynamics;
use vmitune::problem::ProblemFile;
use vmitune::report::SimulateReport;
use vmitune::virtual_mass::Undefined;
use vmitune::{
    Contact, Impedance, Scenario, SeparationRule, SimulationSettings, StopReason, Target,
    contact_restitution, matching_boundary, simulate,
};

const TIMEOUT: Duration = Duration::from_secs(120);

/// Runs the binary from the crate root under [`TIMEOUT`]: (exit code, stdout, stderr).
fn run(args: &[&str]) -> (Option<i32>, String, String) {
    let r = run_with_timeout(args, TIMEOUT);
    (r.code, r.stdout, r.stderr)
}

fn parse(args: &[&str], stdout: &str) -> Value {
    serde_json::from_str(stdout).unwrap_or_else(|e| panic!("{args:?}: {e}\n{stdout}"))
}

/// The shipped problem with a non-linear contact law (`contact.law`).
const LAW_PROBLEM: &str = "hertz-geometry.json";

fn problems() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("problems"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    v.sort();
    assert!(!v.is_empty());
    v
}

/// Whether the simulated first-contact `m_v` of `scenario` exceeds `m_t/e` (an undefined
/// `m_v` because `e_R ≥ e` exceeds every virtual mass).
fn beyond_matching(scenario: &Scenario, settings: &SimulationSettings) -> bool {
    let sim = simulate(scenario, settings).unwrap();
    let b = matching_boundary(&scenario.contact, scenario.target.mass);
    match (
        sim.first_contact_virtual_mass(b.restitution),
        b.virtual_mass_limit,
    ) {
        (Ok(m), Some(limit)) => m > limit,
        (Ok(_), None) => false,
        (Err(Undefined::BeyondRigid), _) => true,
        (Err(u), _) => panic!("{scenario:?}: m_v undefined: {u}"),
    }
}

#[test]
fn recommend_then_validate_every_problem() {
    let dir = TempDir::new("recommend");
    let mut skipped = false;
    for p in problems() {
        let name = p.file_name().unwrap().to_str().unwrap().to_string();
        // The raised-m_i half below locates the boundary with the exact linear engine and
        // the linear boundary `e`; the non-linear law problem's boundary is `e(v)` through
        // the Runge–Kutta engine, and tests/nonlinear_design.rs runs its recommend and
        // validate.
        if name == LAW_PROBLEM {
            skipped = true;
            continue;
        }
        let ps = p.to_str().unwrap();
        let report = dir.0.join(format!("{name}.report.json"));
        let rs = report.to_str().unwrap();
        let a = [
            "recommend",
            "--problem",
            ps,
            "--grid",
            "10",
            "--samples",
            "32",
            "--output",
            rs,
        ];
        let (code, _, err) = run(&a);
        assert_eq!(code, Some(0), "{a:?}: {err}");
        let rec: Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        assert_eq!(rec["status"], "recommended", "{name}: {rec}");

        // The report read back passes.
        let a = ["validate", "--report", rs, "--samples", "64", "--json"];
        let (code, out, err) = run(&a);
        let v = parse(&a, &out);
        assert_eq!(code, Some(0), "{a:?}: {err}\n{out}");
        assert_eq!(v["pass"], true, "{name}: {v}");
        assert_eq!(v["failure_count"], 0, "{name}: {v}");
        let util = v["worst_utilization"].as_f64().unwrap();
        assert!(util <= 1.0 + 1e-9, "{name}: utilization {util}");
        let held = v["margin_held"].as_f64().unwrap();
        assert!(held >= v["margin"].as_f64().unwrap() - 1e-9, "{name}: {v}");

        // The same design with m_i raised until the nominal simulated m_v exceeds m_t/e:
        // the ideal impedance's m_v, which a controller's realized hand does not have
        // (tests/realized.rs checks its design at a rate below the minimum instead).
        if ProblemFile::load(&p).unwrap().controller.is_some() {
            continue;
        }
        let rd = &rec["recommended"];
        let (mut mi, di, ki) = (
            rd["hand_mass"].as_f64().unwrap(),
            rd["hand_damping"].as_f64().unwrap(),
            rd["hand_stiffness"].as_f64().unwrap(),
        );
        let file = ProblemFile::load(&p).unwrap();
        let problem =
            DesignProblem::from_file(&file, &Default::default(), &Default::default()).unwrap();
        let nominal = |mi: f64| problem.with_hand(Impedance::new(mi, di, ki));
        assert!(
            !beyond_matching(&nominal(mi), &problem.simulation),
            "{name}"
        );
        let mut raised = 0;
        while !beyond_matching(&nominal(mi), &problem.simulation) {
            raised += 1;
            assert!(raised <= 40, "{name}: m_v still below m_t/e at m_i = {mi}");
            mi *= 1.05;
        }
        let design = format!("{mi:?},{di:?},{ki:?}");
        let a = [
            "validate",
            "--problem",
            ps,
            "--design",
            &design,
            "--samples",
            "64",
            "--json",
        ];
        let (code, out, err) = run(&a);
        assert_eq!(code, Some(1), "{a:?}: {err}\n{out}");
        let v = parse(&a, &out);
        assert_eq!(v["pass"], false, "{name}: {v}");
        assert!(v["failure_count"].as_u64().unwrap() >= 1, "{name}: {v}");
        assert!(!v["failures"].as_array().unwrap().is_empty(), "{name}: {v}");
        // The failure is the margin, not something else: the margin held is negative.
        let gamma = v["margin"].as_f64().unwrap();
        let util = v["worst_utilization"].as_f64().unwrap();
        assert!(util > 1.0 / (1.0 - gamma), "{name}: {v}");
        assert!(
            v["margin_held"].as_f64().is_none_or(|h| h < 0.0),
            "{name}: {v}"
        );
        println!("{name}: m_i raised {raised} times to {mi:.6}: utilization {util:.6}");
    }
    assert!(
        skipped,
        "problems/{LAW_PROBLEM} is shipped: update the skip"
    );
}

/// The paper's target: `m_t = 50`, `v0 = 0.1`, `k_c = 50000`, `d_c = 30`, penetration.
fn paper_target(mi: f64) -> Scenario {
    Scenario::new(
        Impedance::new(mi, 300.0, 50.0),
        Target::new(50.0, 0.1),
        Contact::new(50_000.0, 30.0, SeparationRule::Penetration),
    )
}

/// `m_v·e/((1 − γ)·m_t)` of the first contact.
fn utilization(s: &Scenario, margin: f64) -> f64 {
    let sim = simulate(s, &SimulationSettings::default()).unwrap();
    let e = matching_boundary(&s.contact, s.target.mass).restitution;
    let mv = sim.first_contact_virtual_mass(e).unwrap();
    mv * e / ((1.0 - margin) * s.target.mass)
}

#[test]
fn design_on_the_margin_boundary_passes_and_one_percent_beyond_fails() {
    let margin = 0.2;
    let u = |mi: f64| utilization(&paper_target(mi), margin);
    // Below m_i ≈ 5 the hand is so over-damped that the contact turns sticky and the
    // target bounces slowly (e_R > 0): bracket the boundary above that regime.
    let (mut lo, mut hi) = (10.0, 100.0);
    assert!(u(lo) < 1.0 && u(hi) > 1.0, "{} {}", u(lo), u(hi));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if u(mid) <= 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let mi = if (u(lo) - 1.0).abs() <= (u(hi) - 1.0).abs() {
        lo
    } else {
        hi
    };
    let util = u(mi);
    assert!(
        (util - 1.0).abs() <= 1e-12,
        "m_i = {mi:?}: utilization {util:?}"
    );
    println!("boundary m_i = {mi:?}, utilization - 1 = {:e}", util - 1.0);

    let check = |mi: f64, code: i32, pass: bool| -> Value {
        let design = format!("{mi:?},300,50");
        let a = [
            "validate",
            "--mt",
            "50",
            "--v0",
            "0.1",
            "--kc",
            "50000",
            "--dc",
            "30",
            "--design",
            &design,
            "--samples",
            "0",
            "--json",
        ];
        let (c, out, err) = run(&a);
        assert_eq!(c, Some(code), "{a:?}: {err}\n{out}");
        let v = parse(&a, &out);
        assert_eq!(v["pass"], pass, "{a:?}: {v}");
        v
    };
    let v = check(mi, 0, true);
    let wu = v["worst_utilization"].as_f64().unwrap();
    assert!((wu - 1.0).abs() <= 1e-12, "{v}");
    let held = v["margin_held"].as_f64().unwrap();
    assert!((held - margin).abs() <= 1e-12, "{v}");
    assert_eq!(v["margin"].as_f64(), Some(margin));
    assert_eq!(v["failure_count"], 0);

    let v = check(mi * 1.01, 1, false);
    assert!(v["worst_utilization"].as_f64().unwrap() > 1.0 + 1e-4, "{v}");
    assert!(v["margin_held"].as_f64().unwrap() < margin, "{v}");
    assert!(v["failure_count"].as_u64().unwrap() >= 1, "{v}");
}

// ---------------------------------------------------------------------------------------
// Property tests.

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (0.0..=1.0f64).prop_map(move |u| (lo.ln() + u * (hi.ln() - lo.ln())).exp().clamp(lo, hi))
}

/// 0 (one time in five) or log-uniform in `[lo, hi]`.
fn zero_or_log(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 4 => log_uniform(lo, hi)]
}

fn rule() -> impl Strategy<Value = SeparationRule> {
    prop_oneof![
        Just(SeparationRule::Penetration),
        Just(SeparationRule::Force)
    ]
}

/// A contact damping ratio in `[0, 1]` at the hand–target reduced mass, with the ends
/// themselves drawn often.
fn contact_zeta() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 1 => Just(1.0), 6 => 0.0..=1.0f64]
}

fn scenario_from(
    (mi, mt, di, ki, kc, zc, v0, rule): (f64, f64, f64, f64, f64, f64, f64, SeparationRule),
) -> Scenario {
    let reduced = mi * mt / (mi + mt);
    let dc = zc * 2.0 * (kc * reduced).sqrt();
    Scenario::new(
        Impedance::new(mi, di, ki),
        Target::new(mt, v0),
        Contact::new(kc, dc, rule),
    )
}

/// Random physical scenarios: log-uniform masses in `[0.1, 1e4]` kg, `d_i ∈ [0, 1e4]`,
/// `k_i ∈ [0, 1e5]`, `k_c ∈ [1e2, 1e7]`, contact damping ratio in `[0, 1]`,
/// `v0 ∈ [1e-3, 1]`, both separation rules.
fn scenarios() -> impl Strategy<Value = Scenario> {
    (
        log_uniform(0.1, 1e4),
        log_uniform(0.1, 1e4),
        zero_or_log(1e-2, 1e4),
        zero_or_log(1e-2, 1e5),
        log_uniform(1e2, 1e7),
        contact_zeta(),
        log_uniform(1e-3, 1.0),
        rule(),
    )
        .prop_map(scenario_from)
}

/// Pure-mass hands (`d_i = k_i = 0`).
fn pure_mass_scenarios() -> impl Strategy<Value = Scenario> {
    (
        log_uniform(0.1, 1e4),
        log_uniform(0.1, 1e4),
        Just(0.0),
        Just(0.0),
        log_uniform(1e2, 1e7),
        contact_zeta(),
        log_uniform(1e-3, 1.0),
        rule(),
    )
        .prop_map(scenario_from)
}

/// A whole run with the default settings, or `None` when it is refused clearly: a
/// numerical error whose message is one line and says what to change.
fn full_run(s: &Scenario) -> Result<Option<vmitune::Simulation>, TestCaseError> {
    match simulate(s, &SimulationSettings::default()) {
        Ok(sim) => Ok(Some(sim)),
        Err(e @ vmitune::Error::Numerical { .. }) => {
            let m = e.to_string();
            prop_assert!(!m.contains('\n') && m.contains("--"), "{s:?}: {m}");
            Ok(None)
        }
        Err(e) => Err(TestCaseError::fail(format!(
            "{s:?}: refused as bad input: {e}"
        ))),
    }
}

/// Settings for properties of the first contact: the run stops at the second contact.
fn first_contact_only() -> SimulationSettings {
    SimulationSettings::default().max_contacts(1)
}

/// The first contact's `e_R`, or `None` when it did not end within the run, which must
/// then be reported: the run stopped at its horizon (or at rest) with `e_R` and the
/// simulated `m_v` undefined.
fn ended(s: &Scenario, sim: &vmitune::Simulation) -> Result<Option<f64>, TestCaseError> {
    let c = sim.first_contact();
    match c.e_r {
        Some(e_r) => {
            prop_assert!(c.end.is_some() && e_r.is_finite(), "{s:?}: {c:?}");
            Ok(Some(e_r))
        }
        None => {
            prop_assert!(c.end.is_none(), "{s:?}: {c:?}");
            prop_assert!(
                matches!(
                    sim.stop_reason,
                    vmitune::StopReason::Horizon | vmitune::StopReason::AtRest
                ),
                "{s:?}: {:?}",
                sim.stop_reason
            );
            prop_assert_eq!(sim.contacts.len(), 1);
            let e = matching_boundary(&s.contact, s.target.mass).restitution;
            prop_assert_eq!(
                sim.first_contact_virtual_mass(e),
                Err(Undefined::ContactNotEnded)
            );
            Ok(None)
        }
    }
}

/// 64 cases, each in a subprocess killed (and failed) after 20 s; a fixed seed so that
/// runs are reproducible (`PROPTEST_RNG_SEED=N` explores others).
fn config() -> ProptestConfig {
    let seed = std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x766d_6974_756e_6534);
    ProptestConfig {
        cases: 64,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        timeout: 20_000,
        max_shrink_iters: 64,
        max_shrink_time: 60_000,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// `e_R ≤ 0` exactly when the simulated `m_v ≤ m_t/e` (boundary `e`), for the first
    /// contact. Where `e_R` is within rounding of 0 the two sides must agree to rounding.
    #[test]
    fn e_r_nonpositive_iff_virtual_mass_within_boundary(s in scenarios()) {
        let sim = simulate(&s, &first_contact_only()).unwrap();
        let b = matching_boundary(&s.contact, s.target.mass);
        let Some(e_r) = ended(&s, &sim)? else { return Ok(()) };
        let mv = sim.first_contact_virtual_mass(b.restitution);
        let within = match (mv, b.virtual_mass_limit) {
            (Ok(m), Some(limit)) => m <= limit,
            (Ok(_), None) => true,
            (Err(Undefined::BeyondRigid), _) => false,
            (Err(u), _) => return Err(TestCaseError::fail(format!("{s:?}: m_v undefined: {u}"))),
        };
        if e_r.abs() > 1e-12 {
            prop_assert_eq!(e_r <= 0.0, within, "{:?}: e_R = {:e}, m_v = {:?}, limit = {:?}",
                s, e_r, mv, b.virtual_mass_limit);
        } else if let (Ok(m), Some(limit)) = (mv, b.virtual_mass_limit) {
            prop_assert!((m - limit).abs() <= 1e-9 * limit, "{s:?}: e_R = {e_r:e}, {m} vs {limit}");
        }
        // The closed relation m_v = m_t·(1 + e_R)/(e − e_R) (hand at rest before).
        if let Ok(m) = mv {
            let e = b.restitution;
            let expect = s.target.mass * (1.0 + e_r) / (e - e_r);
            prop_assert!((m - expect).abs() <= 1e-9 * expect.abs(), "{s:?}: {m} vs {expect}");
        }
    }

    /// `−1 < e_R ≤ 1` for the first contact (the hand at rest at its equilibrium point,
    /// so by energy); every later contact's `e_R` is at least finite.
    #[test]
    fn e_r_is_bounded(s in scenarios()) {
        let sim = simulate(&s, &first_contact_only()).unwrap();
        for (i, c) in sim.contacts.iter().enumerate() {
            if let Some(e_r) = c.e_r {
                prop_assert!(e_r.is_finite(), "{s:?}: contact {i}: e_R = {e_r}");
            }
        }
        let Some(e_r) = ended(&s, &sim)? else { return Ok(()) };
        prop_assert!(-1.0 < e_r && e_r <= 1.0, "{s:?}: e_R = {e_r}");
    }

    /// The mechanical energy (kinetic, `k_i`, and `k_c` while in contact) never grows in
    /// the first contact, and at its end
    /// `½m_i·v_h² + ½m_t·v_t² + ½k_i·x_h² ≤ ½m_t·v0²·(1 + 1e-9)`.
    #[test]
    fn energy_never_grows(s in scenarios()) {
        let sim = simulate(&s, &first_contact_only()).unwrap();
        let d = Dynamics::new(&s);
        let seg = sim.segments[0];
        prop_assert!(seg.in_contact);
        let e0 = 0.5 * s.target.mass * s.target.approach_speed.powi(2);
        prop_assert!((d.energy(&seg.state, true) - e0).abs() <= 1e-12 * e0);
        let tol = 1e-9 * e0;
        let n = 64;
        let mut prev = e0;
        for k in 1..=n {
            let t = seg.start + (seg.end - seg.start) * k as f64 / n as f64;
            let x = sim.first_contact_state(t).unwrap();
            let e = d.energy(&x, true);
            prop_assert!(e.is_finite(), "{s:?}: t = {t}: energy {e}");
            prop_assert!(e <= prev + tol, "{s:?}: t = {t}: energy {e} > {prev}");
            prev = e;
        }
        let end = sim.first_contact_state(seg.end).unwrap();
        let e_end = d.energy(&end, false);
        prop_assert!(e_end <= e0 * (1.0 + 1e-9), "{s:?}: {e_end} > {e0}");
        // With no damping at all the first contact conserves energy.
        if s.hand.damping == 0.0 && s.contact.damping == 0.0 {
            prop_assert!((e_end - e0).abs() <= 1e-9 * e0, "{s:?}: {e_end} vs {e0}");
        }
    }

    /// At the end of the whole run the state is finite and the energy has not grown.
    #[test]
    fn energy_never_grows_over_the_run(s in scenarios()) {
        let Some(sim) = full_run(&s)? else { return Ok(()) };
        let d = Dynamics::new(&s);
        let e0 = 0.5 * s.target.mass * s.target.approach_speed.powi(2);
        for (i, seg) in sim.segments.iter().enumerate() {
            let e = d.energy(&seg.state, seg.in_contact);
            prop_assert!(e.is_finite() && e <= e0 * (1.0 + 1e-9), "{s:?}: segment {i}: {e} vs {e0}");
        }
        let last = sim.segments.last().unwrap();
        prop_assert!(sim.final_state.iter().all(|v| v.is_finite()), "{s:?}: {:?}", sim.final_state);
        let e_final = d.energy(&sim.final_state, last.in_contact);
        prop_assert!(e_final <= e0 * (1.0 + 1e-9), "{s:?}: final {e_final} > {e0}");
    }

    /// A pure-mass hand is a free body: `e_R = (e·m_i − m_t)/(m_i + m_t)` with `e` taken at
    /// `m̃ = m_i·m_t/(m_i + m_t)`, and the simulated `m_v` with that `e` equals `m_i`.
    #[test]
    fn pure_mass_matches_closed_form(s in pure_mass_scenarios()) {
        let sim = simulate(&s, &first_contact_only()).unwrap();
        let (mi, mt) = (s.hand.mass, s.target.mass);
        let e = contact_restitution(&s.contact, mi * mt / (mi + mt));
        let expect = (e * mi - mt) / (mi + mt);
        let Some(e_r) = ended(&s, &sim)? else { return Ok(()) };
        prop_assert!((e_r - expect).abs() <= 1e-9, "{s:?}: e_R = {e_r:?}, closed form {expect:?}");
        if e > 0.0 {
            let mv = sim.first_contact_virtual_mass(e);
            prop_assert!(mv.is_ok(), "{s:?}: {mv:?}");
            let mv = mv.unwrap();
            prop_assert!((mv - mi).abs() <= 1e-7 * mi, "{s:?}: m_v = {mv} vs m_i = {mi}");
        }
    }

    /// No number in a simulate report is NaN or infinite, and every null has a reason.
    #[test]
    fn simulate_report_has_no_nan(s in scenarios(), u in prop_oneof![Just(0.0), -1.0..1.0f64]) {
        let s = s.with_equilibrium_velocity(u);
        let Some(sim) = full_run(&s)? else { return Ok(()) };
        let r = SimulateReport::from_simulation(&sim).unwrap();
        let fin = |name: &str, v: f64| -> Result<(), TestCaseError> {
            prop_assert!(v.is_finite(), "{:?}: {} = {}", s, name, v);
            Ok(())
        };
        let opt = |name: &str, v: Option<f64>| -> Result<(), TestCaseError> {
            if let Some(v) = v { fin(name, v)?; }
            Ok(())
        };
        let fc = &r.first_contact;
        fin("first_contact.start", fc.start)?;
        opt("first_contact.end", fc.end)?;
        opt("first_contact.duration", fc.duration)?;
        opt("first_contact.e_r", fc.e_r)?;
        opt("first_contact.target_velocity", fc.target_velocity)?;
        opt("first_contact.hand_velocity", fc.hand_velocity)?;
        fin("first_contact.peak_force", fc.peak_force)?;
        fin("first_contact.max_penetration", fc.max_penetration)?;
        if fc.end.is_none() {
            prop_assert!(r.warnings.iter().any(|w| w.contains("did not end")), "{s:?}: {:?}", r.warnings);
            prop_assert!(r.virtual_mass.undefined.contains_key("simulated"));
        }
        let f = &r.final_;
        fin("final.time", f.time)?;
        fin("final.target_velocity", f.target_velocity)?;
        fin("final.hand_velocity", f.hand_velocity)?;
        fin("final.relative_target_velocity", f.relative_target_velocity)?;
        opt("final.stroke", f.stroke)?;
        fin("final.horizon", f.horizon)?;
        prop_assert!(f.time <= f.horizon * (1.0 + 1e-12), "{s:?}: {} > {}", f.time, f.horizon);
        let b = &r.boundary;
        fin("boundary.restitution", b.restitution)?;
        fin("boundary.reduced_mass", b.reduced_mass)?;
        opt("boundary.virtual_mass_limit", b.virtual_mass_limit)?;
        prop_assert!((0.0..=1.0).contains(&b.restitution));
        let vm = &r.virtual_mass;
        for (k, v) in [("simulated", vm.simulated), ("impulse", vm.impulse), ("energy", vm.energy)] {
            opt(k, v)?;
            prop_assert!(v.is_some() || vm.undefined.contains_key(k), "{s:?}: {k} null without a reason");
        }
        let p = &r.prediction;
        fin("prediction.omega", p.omega)?;
        fin("prediction.omega_free_end", p.omega_free_end)?;
        fin("prediction.duration", p.duration)?;
        for (k, v) in [("impulse", p.impulse), ("energy", p.energy)] {
            opt(k, v)?;
            prop_assert!(v.is_some() || p.undefined.contains_key(k), "{s:?}: prediction {k} null without a reason");
        }
        prop_assert_eq!(r.contacts.len(), f.contacts);
        for (i, c) in r.contacts.iter().enumerate() {
            fin(&format!("contacts[{i}].start"), c.start)?;
            opt(&format!("contacts[{i}].end"), c.end)?;
            opt(&format!("contacts[{i}].e_r"), c.e_r)?;
            fin(&format!("contacts[{i}].target_velocity_before"), c.target_velocity_before)?;
            opt(&format!("contacts[{i}].target_velocity_after"), c.target_velocity_after)?;
            fin(&format!("contacts[{i}].hand_velocity_before"), c.hand_velocity_before)?;
            opt(&format!("contacts[{i}].hand_velocity_after"), c.hand_velocity_after)?;
            fin(&format!("contacts[{i}].peak_force"), c.peak_force)?;
            fin(&format!("contacts[{i}].max_penetration"), c.max_penetration)?;
        }
        prop_assert!(serde_json::to_string(&r).is_ok());
    }

    /// A valid scenario is simulated with the default settings, not refused.
    #[test]
    fn valid_scenarios_are_not_refused(s in scenarios()) {
        let r = simulate(&s, &SimulationSettings::default());
        prop_assert!(r.is_ok(), "{:?}: {}", s, r.unwrap_err());
    }

    /// A first contact that ends at all ends within the automatic horizon (which is meant
    /// to be 200 times the scenario's slowest time scale), checked up to 10 times it.
    /// (Passes with the fixed seed; other seeds find the bug of
    /// `first_contact_of_a_heavy_target_on_a_damper_hand_ends`.)
    #[test]
    fn first_contact_ends_within_the_automatic_horizon(s in scenarios()) {
        let sim = simulate(&s, &first_contact_only()).unwrap();
        if sim.first_contact().end.is_none() {
            let horizon = (10.0 * sim.horizon).min(1e7);
            let long = simulate(&s, &first_contact_only().horizon(Some(horizon))).unwrap();
            prop_assert!(
                long.first_contact().end.is_none(),
                "{:?}: the first contact ends at t = {:?} s, after the automatic horizon {} s",
                s, long.first_contact().end, sim.horizon
            );
        }
    }
}

/// Regression: a light, strongly over-damped hand (`d_i/m_i ≈ 2.7e4 s⁻¹`) flying free for
/// about 10 s after the first contact. `numerics::oscillator_propagator`'s over-damped
/// branch once computed `exp((σ−δ)t)·exp_m1(2δt)`, which is `0·∞ = NaN` there, and made
/// the final hand position and velocity NaN.
#[test]
fn final_state_of_an_overdamped_free_hand_is_finite() {
    let s = Scenario::new(
        Impedance::new(0.1, 2714.784014929761, 0.01),
        Target::new(5134.19047141146, 0.001),
        Contact::new(100.0, 0.0, SeparationRule::Penetration),
    );
    let sim = simulate(&s, &SimulationSettings::default()).unwrap();
    assert!(
        sim.final_state.iter().all(|v| v.is_finite()),
        "final state {:?}",
        sim.final_state
    );
    let r = SimulateReport::from_simulation(&sim).unwrap();
    assert!(r.final_.hand_velocity.is_finite(), "{:?}", r.final_);
    // The same with a pure damper (k_i = 0).
    let s = s.with_hand(Impedance::new(0.1, 2714.784014929761, 0.0));
    let sim = simulate(&s, &SimulationSettings::default()).unwrap();
    assert!(
        sim.final_state.iter().all(|v| v.is_finite()),
        "final state {:?}",
        sim.final_state
    );
}

/// Regression: a 4668 kg target on a 0.1 kg hand held by a 1686 N·s/m damper, through a
/// 100 N/m contact: the target rides the contact spring for about 22 s and bounces
/// (`e_R ≈ 0.52`); the automatic horizon was once 19.9 s (200 × π·sqrt(m̃/k_c) with the
/// reduced mass ≈ m_i), so the first contact was reported as not ended and `e_R` as null.
#[test]
fn first_contact_of_a_heavy_target_on_a_damper_hand_ends() {
    let s = Scenario::new(
        Impedance::new(0.1, 1685.8057999603345, 0.0),
        Target::new(4668.246677576783, 0.001),
        Contact::new(100.0, 0.0, SeparationRule::Penetration),
    );
    let long = simulate(&s, &SimulationSettings::default().horizon(Some(1e4))).unwrap();
    let end = long.first_contact().end.expect("ends with a long horizon");
    let sim = simulate(&s, &SimulationSettings::default()).unwrap();
    assert!(
        sim.first_contact().end.is_some(),
        "the first contact ends at {end} s but the automatic horizon is {} s",
        sim.horizon
    );
    assert!((sim.first_contact().e_r.unwrap() - long.first_contact().e_r.unwrap()).abs() < 1e-12);
}

/// Regression: a 127 kg target pushing a 0.1 kg, nearly free hand (`d_i = 0.01`, `k_i = 0`)
/// through an undamped 100 N/m contact. The hand bounces ahead, its damper slows it, the
/// target catches up, until the pair moves on together and the hand's damper brings it
/// to rest. It was once refused after ~27 s with "the run needs more than 5000000
/// sampling steps": the step stayed at the contact oscillation's scale after it had died.
#[test]
fn light_free_hand_pushed_by_a_heavy_target_is_simulated() {
    let s = Scenario::new(
        Impedance::new(0.1, 0.01, 0.0),
        Target::new(127.19247559518138, 0.001),
        Contact::new(100.0, 0.0, SeparationRule::Penetration),
    );
    let sim = simulate(&s, &SimulationSettings::default()).unwrap();
    assert_eq!(sim.stop_reason, StopReason::AtRest);
    // The energy at the start of each phase never grows (only d_i dissipates).
    let d = Dynamics::new(&s);
    let energies: Vec<f64> = sim
        .segments
        .iter()
        .map(|g| d.energy(&g.state, g.in_contact))
        .collect();
    let e0 = energies[0];
    for w in energies.windows(2) {
        assert!(w[1] <= w[0] + 1e-12 * e0, "{} > {}", w[1], w[0]);
    }
}

//! `recommend`, `validate`, `sweep` and `plot trace` through a non-linear contact law
//! (issue 7): the recommendation of the shipped Hunt–Crossley problem re-verified here by
//! our own Runge–Kutta runs (`vmitune::collision` directly) over our own corners and
//! draws, each scenario held to its own `e(v)`; `validate` on the report and on a hand
//! made too heavy; the linear law through the Runge–Kutta path against the exact path;
//! and the speed dependence of the Hunt–Crossley restitution.

mod common;
use common::cli::{root, vmitune};

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use vmitune::collision;
use vmitune::contact_law::ContactLaw;
use vmitune::design::{DesignOverrides, DesignProblem, RecommendReport, ValidationSettings};
use vmitune::problem::{ProblemFile, ScenarioOverrides};
use vmitune::{Contact, Impedance, Scenario, SeparationRule, SimulationSettings, Target};

const PROBLEM: &str = "problems/hertz-geometry.json";
/// The margin and the stroke limit of [`PROBLEM`].
const MARGIN: f64 = 0.2;
const MAX_STROKE: f64 = 0.1;

fn f(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for k in path {
        x = &x[*k];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{}: not a number: {x}", path.join(".")))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// The effective mass along the normal of the problem's box, by hand:
/// `r×n = (0, −0.1, 0.2)`, `J` block-diagonal in (x, z) and y.
fn effective_mass() -> f64 {
    let (jxx, jxz, jyy, jzz) = (16.67, 0.4, 22.67, 27.33);
    let det = jxx * jzz - jxz * jxz;
    // (r×n)ᵀ·J⁻¹·(r×n) with (r×n)_x = 0: only J⁻¹_yy and J⁻¹_zz = jxx/det.
    let q = 0.1f64.powi(2) / jyy + 0.2f64.powi(2) * jxx / det;
    1.0 / (1.0 / 200.0 + q)
}

fn law(k: f64) -> ContactLaw {
    ContactLaw::HuntCrossley {
        stiffness: k,
        exponent: 1.5,
        restitution: 0.8,
        reference_speed: Some(0.05),
    }
}

/// The recommend report of [`PROBLEM`] on a coarser grid and fewer samples than its own
/// (`--grid 8 --samples 40`: every screened candidate is verified by the Runge–Kutta
/// engine, so the default 32³ grid and 1000 samples take minutes with today's engine),
/// run once for every test of this file, and the file it was written to.
fn report() -> &'static (Value, PathBuf) {
    static REPORT: OnceLock<(Value, PathBuf)> = OnceLock::new();
    REPORT.get_or_init(|| {
        let out =
            std::env::temp_dir().join(format!("vmitune-nl-report-{}.json", std::process::id()));
        let o = out.to_str().unwrap();
        let (code, stdout, err) = vmitune(&[
            "recommend",
            "--problem",
            PROBLEM,
            "--grid",
            "8",
            "--samples",
            "40",
            "--json",
            "--output",
            o,
        ]);
        assert_eq!(code, 0, "{err}");
        let v: Value = serde_json::from_str(&stdout).unwrap();
        let written: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(v, written);
        (v, out)
    })
}

/// One scenario re-verified by our own calls: `(utilization of the simulated m_v,
/// utilization of the Eq. 14 average, stroke, e_R)`, each against the scenario's own
/// boundary `e(v)`.
fn own_check(hand: Impedance, mt: f64, v0: f64, k: f64) -> (f64, Option<f64>, Option<f64>, f64) {
    let law = law(k);
    let e = collision::matching_boundary(&law, SeparationRule::Penetration, mt, v0)
        .unwrap()
        .restitution;
    let s = Scenario::new(
        hand,
        Target::new(mt, v0),
        // Only the rule is read by the Runge–Kutta engine.
        Contact::new(1.0, 0.0, SeparationRule::Penetration),
    );
    let nl = vmitune::simulate_with(
        vmitune::EngineKind::RungeKutta,
        &s.with_law(law),
        &SimulationSettings::default(),
    )
    .unwrap();
    let c = nl.first_contact();
    let (vh, vt, vt_after) = (
        c.hand_velocity_before,
        c.target_velocity_before,
        c.target_velocity_after.expect("the first contact ends"),
    );
    // Eq. 11 inverted, written out here.
    let mv = mt * (vt - vt_after) / (vt_after - vh + e * (vt - vh));
    assert!(mv > 0.0 && mv.is_finite(), "m_v = {mv}");
    let bound = (1.0 - MARGIN) * mt / e;
    let impulse = nl.first_contact_averages().impulse.ok();
    (
        mv / bound,
        impulse.map(|m| m / bound),
        nl.stroke,
        c.e_r.unwrap(),
    )
}

/// A small deterministic generator of our own (not the crate's ChaCha draws).
fn xorshift(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn the_recommendation_holds_in_our_own_runge_kutta_runs() {
    let (r, _) = report();
    assert_eq!(r["status"], "recommended");
    // The report says what verified it, with what law and how many samples.
    assert_eq!(r["contact_law"]["name"], "hunt_crossley");
    assert_eq!(r["contact_law"]["engine"], "runge-kutta");
    assert_eq!(r["search"]["nonlinear"]["engine"], "runge-kutta");
    assert_eq!(r["robust"]["samples"], 40);
    assert_eq!(r["robust"]["cases"], 45); // nominal, 4 corners of (v0, k), 40 draws
    // Every screened candidate was verified by it, over the nominal scenario and the
    // corners; some of them fail, and no round or budget is reported any more.
    let s = &r["search"];
    assert_eq!(s["verified"], s["screened"]);
    assert_eq!(s["corner_cases"], 5);
    assert!(s["passing"].as_u64().unwrap() < s["verified"].as_u64().unwrap());
    let nl = s["nonlinear"].as_object().unwrap();
    let keys: Vec<&str> = nl.keys().map(|k| k.as_str()).collect();
    assert_eq!(keys, ["boundary_cases", "engine", "law"]);
    assert_eq!(s["nonlinear"]["boundary_cases"], 45);
    assert_eq!(r["robust"]["pass"], true);
    // e(v) across the range falls with the speed, so the boundary m_t/e(v) rises.
    let by_speed = r["contact_law"]["boundary_by_speed"].as_array().unwrap();
    assert_eq!(by_speed.len(), 3);
    for w in by_speed.windows(2) {
        assert!(f(&w[0], &["approach_speed"]) < f(&w[1], &["approach_speed"]));
        assert!(f(&w[0], &["restitution"]) > f(&w[1], &["restitution"]));
    }
    let mt = effective_mass();
    let worst = &r["robust"]["worst_case"];
    assert!(rel(f(worst, &["target_mass"]), mt) < 1e-12);
    // The worst case names its impact speed and e(v), which our own boundary reproduces.
    let v_worst = f(worst, &["law", "impact_speed"]);
    assert_eq!(v_worst, f(worst, &["approach_speed"]));
    let k_worst = f(worst, &["law", "law_stiffness"]);
    let e_worst =
        collision::matching_boundary(&law(k_worst), SeparationRule::Penetration, mt, v_worst)
            .unwrap()
            .restitution;
    assert!(rel(f(worst, &["law", "restitution"]), e_worst) < 1e-12);
    assert_eq!(
        f(worst, &["restitution"]),
        f(worst, &["law", "restitution"])
    );

    let d = &r["recommended"];
    let hand = Impedance::new(
        f(d, &["hand_mass"]),
        f(d, &["hand_damping"]),
        f(d, &["hand_stiffness"]),
    );
    // Nominal: the report's e_R is the Runge–Kutta one.
    let (_, _, _, e_r) = own_check(hand, mt, 0.05, 2e7);
    assert!((e_r - f(d, &["e_r"])).abs() < 1e-9, "{e_r}");
    // Our corners and 40 draws of our own over v0 ∈ [0.03, 0.07], k ∈ [1.5e7, 3e7].
    let mut cases = vec![(0.05, 2e7)];
    for v in [0.03, 0.07] {
        for k in [1.5e7, 3e7] {
            cases.push((v, k));
        }
    }
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    for _ in 0..40 {
        let v = 0.03 + 0.04 * xorshift(&mut state);
        let k = 1.5e7 + 1.5e7 * xorshift(&mut state);
        cases.push((v, k));
    }
    let mut worst_corner = 0.0f64;
    for (i, &(v, k)) in cases.iter().enumerate() {
        let (u_sim, u_avg, stroke, e_r) = own_check(hand, mt, v, k);
        let u_avg = u_avg.expect("Eq. 14 defined: the hand does not reverse");
        let stroke = stroke.expect("a bounded stroke");
        assert!(
            u_sim <= 1.0 + 1e-9,
            "v0 = {v}, k = {k}: simulated utilization {u_sim}"
        );
        assert!(
            u_avg <= 1.0 + 1e-9,
            "v0 = {v}, k = {k}: Eq. 14 utilization {u_avg}"
        );
        assert!(stroke <= MAX_STROKE, "v0 = {v}, k = {k}: stroke {stroke}");
        assert!(e_r > -1.0 && e_r < 0.0, "v0 = {v}, k = {k}: e_R = {e_r}");
        if i < 5 {
            worst_corner = worst_corner.max(u_sim);
        }
    }
    // `match` lands close to the margin boundary (within 3 %) at the worst corner, and the
    // report's worst utilization is what we find there.
    assert!(worst_corner > 0.97, "{worst_corner}");
    assert!(
        (worst_corner - f(&r["robust"], &["worst_utilization"])).abs() < 1e-6,
        "{worst_corner}"
    );
}

#[test]
fn validate_passes_on_the_report_and_fails_a_hand_beyond_the_boundary() {
    let (r, path) = report();
    let p = path.to_str().unwrap();
    let (code, out, err) = vmitune(&["validate", "--report", p, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["pass"], true);
    assert_eq!(v["failure_count"], 0);
    assert_eq!(v["contact_law"]["engine"], "runge-kutta");
    assert_eq!(v["worst_case"]["law"]["engine"], "runge-kutta");
    // nominal + 4 corners + the report's 40 draws + 11 sweep points on each of v0 and k.
    assert_eq!(v["cases"], 5 + 40 + 22);
    assert!(f(&v, &["worst_utilization"]) <= 1.0 + 1e-9);

    // Raise m_i until, by our own run, the nominal simulated m_v exceeds m_t/e(v0).
    let d = &r["recommended"];
    let (mut mi, di, ki) = (
        f(d, &["hand_mass"]),
        f(d, &["hand_damping"]),
        f(d, &["hand_stiffness"]),
    );
    let mt = effective_mass();
    loop {
        mi *= 1.02;
        let (u_sim, _, _, e_r) = own_check(Impedance::new(mi, di, ki), mt, 0.05, 2e7);
        // Utilization (1 − γ)⁻¹ is m_v = m_t/e; past it the target bounces.
        if u_sim > 1.0 / (1.0 - MARGIN) {
            assert!(e_r > 0.0, "e_R = {e_r} beyond the boundary");
            break;
        }
        assert!(mi < 1e4);
    }
    let design = format!("{mi},{di},{ki}");
    let (code, out, err) = vmitune(&[
        "validate",
        "--problem",
        PROBLEM,
        "--design",
        &design,
        "--json",
    ]);
    assert_eq!(code, 1, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["pass"], false);
    assert!(v["failure_count"].as_u64().unwrap() > 0);
    assert!(f(&v, &["worst_utilization"]) > 1.0 / (1.0 - MARGIN));
    assert!(f(&v, &["worst_e_r"]) > 0.0);
    assert!(f(&v, &["margin_held"]) < 0.0);
}

fn cubesat(grid: usize, samples: usize) -> DesignProblem {
    let file = ProblemFile::load(&root().join("problems/cubesat-12kg.json")).unwrap();
    let o = DesignOverrides {
        grid: Some(grid),
        samples: Some(samples),
        ..Default::default()
    };
    DesignProblem::from_file(&file, &ScenarioOverrides::default(), &o).unwrap()
}

#[test]
fn the_linear_law_through_the_runge_kutta_path_agrees_with_the_exact_path() {
    let exact = cubesat(10, 24);
    let rk = exact.through_runge_kutta();
    assert!(exact.law.is_none());
    assert_eq!(rk.law.map(|l| l.name()), Some("linear"));
    let a = RecommendReport::new(&exact).unwrap();
    let b = RecommendReport::new(&rk).unwrap();
    assert_eq!(a.status, "recommended");
    assert_eq!(a.status, b.status);
    assert!(a.search.nonlinear.is_none() && a.contact_law.is_none());
    assert_eq!(b.search.nonlinear.as_ref().unwrap().engine, "runge-kutta");
    let (da, db) = (a.recommended.unwrap(), b.recommended.unwrap());
    for (x, y, what) in [
        (da.hand_mass, db.hand_mass, "m_i"),
        (da.hand_damping, db.hand_damping, "d_i"),
        (da.hand_stiffness, db.hand_stiffness, "k_i"),
        (
            da.worst_utilization,
            db.worst_utilization,
            "worst utilization",
        ),
        (da.peak_force, db.peak_force, "peak force"),
    ] {
        assert!(rel(x, y) < 1e-6, "{what}: exact {x}, Runge–Kutta {y}");
    }
    let (ra, rb) = (a.robust.unwrap(), b.robust.unwrap());
    assert_eq!(ra.pass, rb.pass);
    assert_eq!(ra.cases, rb.cases);
    assert!(rb.worst_case.law.is_some() && ra.worst_case.law.is_none());

    // validate: the same verdict, worst utilization and failures on both engines, for the
    // design and for one that fails (m_i doubled).
    let settings = ValidationSettings {
        samples: 24,
        seed: 3,
        sweep_points: 5,
    };
    let hand = Impedance::new(da.hand_mass, da.hand_damping, da.hand_stiffness);
    for h in [
        hand,
        Impedance::new(2.0 * hand.mass, hand.damping, hand.stiffness),
    ] {
        let va = vmitune::design::validate_design(&exact, h, &settings).unwrap();
        let vb = vmitune::design::validate_design(&rk, h, &settings).unwrap();
        assert_eq!(va.pass, vb.pass, "{h:?}");
        assert_eq!(va.failure_count, vb.failure_count, "{h:?}");
        assert!(
            rel(va.worst_utilization, vb.worst_utilization) < 1e-7,
            "{h:?}"
        );
        assert_eq!(va.cases, vb.cases);
    }
}

#[test]
fn hunt_crossley_restitution_falls_with_the_impact_speed() {
    // α = 3(1 − e)/(2·v_ref) with e = 0.8 at v_ref = 0.05 m/s; a = α·v.
    let alpha = 1.5 * (1.0 - 0.8) / 0.05;
    // The exact rebound of F = k·δ^n·(1 + α·δ̇): ln((1 + a)/(1 − a·e*)) = a·(1 + e*).
    let exact = |v: f64| {
        let a = alpha * v;
        let g = |e: f64| ((1.0 + a) / (1.0 - a * e)).ln() - a * (1.0 + e);
        let (mut lo, mut hi) = (0.0, (1.0 / a).min(1.0) - 1e-15);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if g(lo) * g(mid) <= 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let speeds = [0.005, 0.01, 0.03, 0.05, 0.07, 0.1, 0.2];
    let mut last = f64::INFINITY;
    for v in speeds {
        let e = collision::restitution_at_speed(&law(2e7), 80.0, v).unwrap();
        assert!(e < last, "e({v}) = {e} does not fall");
        assert!(e > 0.0 && e < 1.0);
        assert!(
            (e - exact(v)).abs() < 1e-6,
            "e({v}) = {e}, exact {}",
            exact(v)
        );
        // Independent of the masses and the stiffness.
        let other = collision::restitution_at_speed(&law(3e7), 2000.0, v).unwrap();
        assert!((e - other).abs() < 1e-8, "{e} vs {other}");
        last = e;
    }
    // At v_ref the law's e = 0.8 is recovered only to first order (e* ≈ 0.83).
    let e_ref = collision::restitution_at_speed(&law(2e7), 80.0, 0.05).unwrap();
    assert!(e_ref > 0.8 && e_ref < 0.86, "{e_ref}");
}

#[test]
fn sweep_and_trace_run_the_law() {
    let (code, out, err) = vmitune(&[
        "sweep",
        "--problem",
        PROBLEM,
        "--param",
        "mi",
        "--from",
        "100",
        "--to",
        "160",
        "--steps",
        "4",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["contact_law"]["name"], "hunt_crossley");
    let mt = effective_mass();
    let e = collision::matching_boundary(&law(2e7), SeparationRule::Penetration, mt, 0.05)
        .unwrap()
        .restitution;
    assert!(rel(f(&v, &["boundary", "restitution"]), e) < 1e-12);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for row in rows {
        let hand = Impedance::new(f(row, &["hand_mass"]), 300.0, 10.0);
        let s = Scenario::new(
            hand,
            Target::new(mt, 0.05),
            Contact::new(1.0, 0.0, SeparationRule::Penetration),
        );
        let nl = vmitune::simulate_with(
            vmitune::EngineKind::RungeKutta,
            &s.with_law(law(2e7)),
            &SimulationSettings::default(),
        )
        .unwrap();
        assert!((f(row, &["e_r"]) - nl.first_contact().e_r.unwrap()).abs() < 1e-12);
        assert_eq!(
            row["contacts"].as_u64().unwrap() as usize,
            nl.contacts.len()
        );
        let avg = nl.first_contact_averages();
        assert!(rel(f(row, &["virtual_mass", "impulse"]), avg.impulse.unwrap()) < 1e-12);
    }
    let svg = std::env::temp_dir().join(format!("vmitune-nl-trace-{}.svg", std::process::id()));
    let (code, _, err) = vmitune(&[
        "plot",
        "trace",
        "--problem",
        PROBLEM,
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    let _ = std::fs::remove_file(&svg);
    assert!(text.starts_with("<svg") || text.contains("<svg"));
    assert!(
        text.contains("3 contacts"),
        "the trace shows the Runge–Kutta run's 3 contacts"
    );
}

#[test]
fn intrinsically_linear_pictures_refuse_the_law_and_bad_ranges_are_named() {
    for (args, command) in [
        (
            vec!["plot", "map", "--problem", PROBLEM, "--out", "/dev/null"],
            "plot map",
        ),
        (
            vec!["plot", "fig6", "--problem", PROBLEM, "--out", "/dev/null"],
            "plot fig6",
        ),
        (
            vec!["recommend", "--problem", PROBLEM, "--html", "/dev/null"],
            "recommend --html",
        ),
    ] {
        let (code, out, err) = vmitune(&args);
        assert_eq!(code, 2, "{args:?}");
        assert!(out.is_empty());
        assert!(
            err.starts_with(&format!(
                "vmitune: contact.law = hunt_crossley: expected the linear law for {command}: "
            )),
            "{err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    let (code, _, err) = vmitune(&[
        "recommend",
        "--problem",
        PROBLEM,
        "--contact-damping-range",
        "1:2",
    ]);
    assert_eq!(code, 2);
    assert!(err.starts_with("vmitune: contact_damping_range = 1:2: expected no damping range beside contact.law = hunt_crossley"), "{err}");
    let (code, _, err) = vmitune(&[
        "validate",
        "--problem",
        PROBLEM,
        "--design",
        "120,300,10",
        "--contact-stiffness-range",
        "3e7:4e7",
    ]);
    assert_eq!(code, 2);
    assert_eq!(
        err,
        "vmitune: contact.law.hunt_crossley.stiffness = 2e7: expected a value inside its range [3e7, 4e7]\n"
    );
    // The library reads the stiffness range as the law's k.
    let file = ProblemFile::load(Path::new(&root().join(PROBLEM))).unwrap();
    let p = DesignProblem::from_file(&file, &Default::default(), &Default::default()).unwrap();
    let r = p.uncertainty.contact_stiffness.unwrap();
    assert_eq!((r.lo, r.hi), (1.5e7, 3e7));
    // The default samples are the linear path's.
    assert_eq!(
        p.settings.samples,
        vmitune::design::problem::DEFAULT_SAMPLES
    );
    assert_eq!(p.law.unwrap().reference_speed(), Some(0.05));
}

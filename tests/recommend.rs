//! `recommend` end to end: for every problem in problems/, the recommended design is
//! re-simulated here, independently of the search, over the problem's uncertainty set
//! (every corner plus draws of this test's own generator), and must keep the margin and
//! every constraint; `match` must land within 3 % of the margin boundary.

use serde_json::Value;
use std::path::Path;
use std::process::Command;
use vmitune::{
    Contact, Impedance, Scenario, SeparationRule, SimulationSettings, Target, matching_boundary,
    simulate,
};

const BIN: &str = env!("CARGO_BIN_EXE_vmitune");

fn run(args: &[&str], threads: &str) -> (i32, String, String) {
    let out = Command::new(BIN)
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .expect("run vmitune");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn num(v: &Value, path: &[&str]) -> Option<f64> {
    let mut v = v;
    for p in path {
        v = v.get(p)?;
    }
    v.as_f64()
}

/// `[lo, hi]` from a problem file section, or the nominal value twice.
fn range(problem: &Value, section: &str, key: &str, nominal: f64) -> (f64, f64) {
    match problem[section].get(format!("{key}_range")) {
        Some(Value::Array(a)) => (a[0].as_f64().unwrap(), a[1].as_f64().unwrap()),
        _ => (nominal, nominal),
    }
}

/// A small independent generator (64-bit LCG, top 53 bits), so the test's samples are not
/// the search's.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn check_problem(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    let problem: Value = serde_json::from_str(&text).unwrap();
    let p = path.to_str().unwrap();
    let (code, stdout, stderr) = run(
        &[
            "recommend",
            "--problem",
            p,
            "--grid",
            "12",
            "--samples",
            "64",
            "--json",
        ],
        "2",
    );
    assert_eq!(code, 0, "{p}: recommend failed: {stderr}\n{stdout}");
    let report: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["schema"], "vmitune.recommend/1");
    for key in [
        "restitution",
        "virtual_mass_limit",
        "margin",
        "virtual_mass_target",
        "e_r_limit",
    ] {
        assert!(report["boundary"].get(key).is_some(), "{p}: boundary.{key}");
    }
    let rec = &report["recommended"];
    for key in [
        "hand_mass",
        "hand_damping",
        "hand_stiffness",
        "e_r",
        "peak_force",
        "stroke",
        "contacts",
        "outcome",
    ] {
        assert!(rec.get(key).is_some(), "{p}: recommended.{key}");
    }
    assert!(
        rec["virtual_mass"].get("simulated").is_some()
            && rec["virtual_mass"].get("predicted").is_some()
    );
    for key in ["samples", "worst_e_r", "worst_case", "pass"] {
        assert!(report["robust"].get(key).is_some(), "{p}: robust.{key}");
    }
    assert_eq!(report["robust"]["pass"], true);
    for key in ["grid_points", "feasible", "verified", "refined", "clarabel"] {
        assert!(report["search"].get(key).is_some(), "{p}: search.{key}");
    }
    assert!(report["alternatives"].is_array() && report["warnings"].is_array());
    assert!(
        report["search"]["clarabel"]
            .as_array()
            .unwrap()
            .iter()
            .any(|s| s["stage"] == "feasibility")
    );

    let hand = Impedance::new(
        num(rec, &["hand_mass"]).unwrap(),
        num(rec, &["hand_damping"]).unwrap(),
        num(rec, &["hand_stiffness"]).unwrap(),
    );
    let margin = num(&problem, &["design", "margin"]).unwrap_or(0.2);
    let mt = num(&problem, &["target", "mass"]).unwrap();
    let v0 = num(&problem, &["target", "approach_speed"]).unwrap();
    let kc = num(&problem, &["contact", "stiffness"]).unwrap();
    let dc = num(&problem, &["contact", "damping"]).unwrap_or(0.0);
    let rule = match problem["contact"]["separation"].as_str() {
        Some("force") => SeparationRule::Force,
        _ => SeparationRule::Penetration,
    };
    // A target with a geometry is reduced to its effective mass along the normal.
    let file = vmitune::problem::ProblemFile::load(path).unwrap();
    let along = |m: f64| file.target_mass_along_normal(m).unwrap();
    let mass_range = range(&problem, "target", "mass", mt);
    let ranges = [
        (along(mass_range.0), along(mass_range.1)),
        range(&problem, "target", "approach_speed", v0),
        range(&problem, "contact", "stiffness", kc),
        range(&problem, "contact", "damping", dc),
    ];
    let max_stroke = num(&problem, &["constraints", "max_stroke"]);
    let max_force = num(&problem, &["constraints", "max_peak_force"]);
    if let Some(w) = num(&problem, &["constraints", "max_natural_frequency"]) {
        assert!(
            (hand.stiffness / hand.mass).sqrt() <= w * (1.0 + 1e-9),
            "{p}: bandwidth"
        );
    }
    if let Some(Value::Array(z)) = problem["constraints"].get("damping_ratio_range") {
        let zeta = hand.damping / (2.0 * (hand.stiffness * hand.mass).sqrt());
        assert!(
            zeta >= z[0].as_f64().unwrap() * (1.0 - 1e-9)
                && zeta <= z[1].as_f64().unwrap() * (1.0 + 1e-9)
        );
    }

    // The uncertainty set: every corner plus 48 independent draws.
    let mut cases = Vec::new();
    for mask in 0..16u32 {
        cases.push([0, 1, 2, 3].map(|i| {
            if mask >> i & 1 == 1 {
                ranges[i].1
            } else {
                ranges[i].0
            }
        }));
    }
    let mut rng = Lcg(0x5eed_1234_abcd_0001);
    for _ in 0..48 {
        cases.push([0, 1, 2, 3].map(|i| ranges[i].0 + rng.next() * (ranges[i].1 - ranges[i].0)));
    }
    let mut worst_ratio: f64 = 0.0;
    for c in &cases {
        let contact = Contact::new(c[2], c[3], rule);
        let s = Scenario::new(hand, Target::new(c[0], c[1]), contact);
        let sim = simulate(&s, &SimulationSettings::default()).unwrap();
        let e = matching_boundary(&contact, c[0]).restitution;
        let e_r = sim.first_contact().e_r.expect("first contact ends");
        // Section 6: margin held exactly when e_R <= -γe/(1-γ+e).
        let limit = -margin * e / (1.0 - margin + e);
        assert!(
            e_r <= limit + 1e-9,
            "{p}: case {c:?}: e_R = {e_r} > {limit}"
        );
        // The simulated virtual mass, from Eq. (11) with the hand at rest: m_t(1+e_R)/(e-e_R).
        let mv = c[0] * (1.0 + e_r) / (e - e_r);
        let ratio = mv * e / ((1.0 - margin) * c[0]);
        worst_ratio = worst_ratio.max(ratio);
        if let Some(sm) = max_stroke {
            assert!(
                sim.stroke.unwrap() <= sm * (1.0 + 1e-9),
                "{p}: stroke {:?} > {sm}",
                sim.stroke
            );
        }
        if let Some(fm) = max_force {
            let peak = sim
                .contacts
                .iter()
                .map(|c| c.peak_force)
                .fold(0.0, f64::max);
            assert!(peak <= fm * (1.0 + 1e-9), "{p}: peak force {peak} > {fm}");
        }
    }
    // `match` lands within 3 % of the margin boundary at the worst case.
    assert!(
        worst_ratio >= 0.97,
        "{p}: worst-case m_v is {:.2} % below the margin target",
        100.0 * (1.0 - worst_ratio)
    );
}

/// The shipped problem with a non-linear contact law (`contact.law`).
const LAW_PROBLEM: &str = "hertz-geometry.json";

#[test]
fn every_problem_gets_a_verified_design() {
    let mut n = 0;
    let mut skipped = false;
    for entry in std::fs::read_dir("problems").unwrap() {
        let path = entry.unwrap().path();
        // `check_problem` re-simulates the design with the exact linear engine and the
        // linear boundary `e`; the non-linear law problem is held to its own boundary
        // `e(v)` by the Runge–Kutta engine, which tests/nonlinear_design.rs checks.
        if path.file_name().is_some_and(|f| f == LAW_PROBLEM) {
            skipped = true;
            continue;
        }
        // A controller's design is verified with the realized hand, not the ideal one
        // `check_problem` re-simulates: tests/realized.rs re-checks it with an independent
        // integrator of the realized hand.
        if path
            .file_name()
            .is_some_and(|f| f == "controlled-capture.json")
        {
            continue;
        }
        if path.extension().is_some_and(|e| e == "json") {
            check_problem(&path);
            n += 1;
        }
    }
    assert!(n >= 4, "expected the shipped problems, found {n}");
    assert!(
        skipped,
        "problems/{LAW_PROBLEM} is shipped: update the skip"
    );
}

#[test]
fn infeasible_constraints_exit_1_naming_them() {
    let (code, stdout, stderr) = run(
        &[
            "recommend",
            "--mt",
            "50",
            "--v0",
            "0.1",
            "--kc",
            "50000",
            "--hand-mass-range",
            "1:10",
            "--hand-stiffness-range",
            "100:1000",
            "--max-natural-frequency",
            "0.5",
            "--json",
        ],
        "2",
    );
    assert_eq!(code, 1, "{stderr}");
    let report: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["status"], "infeasible");
    let names: Vec<&str> = report["conflicting"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "hand_mass_range.hi",
            "hand_stiffness_range.lo",
            "max_natural_frequency"
        ]
    );
    assert!(stderr.contains("max_natural_frequency"), "{stderr}");
}

#[test]
fn no_design_exits_1_with_the_closest_and_its_miss() {
    // A peak force far below what any hand in the box can give.
    let (code, stdout, _) = run(
        &[
            "recommend",
            "--problem",
            "problems/paper-target.json",
            "--grid",
            "8",
            "--max-peak-force",
            "1",
            "--json",
        ],
        "2",
    );
    assert_eq!(code, 1);
    let report: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["status"], "no_design");
    assert!(report["recommended"].is_null());
    assert!(report["miss"].as_f64().unwrap() > 0.0);
    assert!(
        report["closest"]["failures"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f.as_str().unwrap().contains("peak force"))
    );
}

#[test]
fn same_inputs_give_the_same_bytes_on_one_and_two_threads() {
    let args = [
        "recommend",
        "--problem",
        "problems/upper-stage-1500kg.json",
        "--grid",
        "8",
        "--samples",
        "50",
        "--json",
    ];
    let (c1, one, _) = run(&args, "1");
    let (c2, two, _) = run(&args, "2");
    assert_eq!((c1, c2), (0, 0));
    assert_eq!(one, two);
}

#[test]
fn output_file_holds_the_report() {
    let dir = std::env::temp_dir().join(format!("vmitune-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("report.json");
    let (code, stdout, _) = run(
        &[
            "recommend",
            "--problem",
            "problems/paper-target.json",
            "--grid",
            "8",
            "--json",
            "--output",
            out.to_str().unwrap(),
        ],
        "2",
    );
    assert_eq!(code, 0);
    let written = std::fs::read_to_string(&out).unwrap();
    assert_eq!(written.trim_end(), stdout.trim_end());
    std::fs::remove_dir_all(&dir).unwrap();
}

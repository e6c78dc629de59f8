//! The programs in examples/ run, and print what the library computes: `cargo test`
//! builds them (into target/<profile>/examples/), and each is run here and its numbers
//! checked, so an example cannot go stale.

use std::path::PathBuf;
use std::process::Command;

/// The built example `name`, beside this test binary's directory.
fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let profile = exe.parent().and_then(|d| d.parent()).unwrap();
    profile.join("examples").join(name)
}

fn run(name: &str) -> String {
    let path = example(name);
    let out = Command::new(&path)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap_or_else(|e| panic!("{}: {e} (built by cargo test)", path.display()));
    assert!(out.status.success(), "{name}: {:?}", out);
    String::from_utf8(out.stdout).unwrap()
}

/// The number after `key` in `text`.
fn after(text: &str, key: &str) -> f64 {
    let i = text
        .find(key)
        .unwrap_or_else(|| panic!("{key:?} in {text}"))
        + key.len();
    let s: String = text[i..]
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '-' | '.' | 'e'))
        .collect();
    s.parse().unwrap_or_else(|_| panic!("{key:?} then {s:?}"))
}

#[test]
fn simulate_capture_prints_the_papers_first_contact_and_boundary() {
    let out = run("simulate_capture");
    // The paper's Fig. 5 case (docs/physics.md section 7): e_R = -0.5677.
    assert!((after(&out, "e_R = ") + 0.5677).abs() < 1e-4, "{out}");
    let s = vmitune::Scenario::paper_fig5();
    let b = vmitune::boundary_of(&s).unwrap();
    let limit = b.virtual_mass_limit.unwrap();
    assert!((after(&out, "m_t/e = ") - limit).abs() < 0.01, "{out}");
    let sim = vmitune::simulate(&s, &Default::default()).unwrap();
    let mv = sim.first_contact_virtual_mass(b.restitution).unwrap();
    assert!((after(&out, "m_v = ") - mv).abs() < 0.01, "{out}");
    assert!(mv <= limit && out.contains("keeps contact"), "{out}");
}

#[test]
fn custom_contact_law_runs_the_runge_kutta_engine_and_e_falls_with_speed() {
    let out = run("custom_contact_law");
    let e = [0.05, 0.1, 0.2].map(|v| after(&out, &format!("e({v} m/s) = ")));
    assert!(e[0] > e[1] && e[1] > e[2], "{out}");
    assert!(e.iter().all(|e| (0.0..1.0).contains(e)), "{out}");
    // The boundary is the free collision's e at v0 = 0.1 m/s.
    assert!(
        (after(&out, "boundary at v0: e = ") - e[1]).abs() < 1e-4,
        "{out}"
    );
    // Its first contact is the Runge–Kutta engine's, not the linear contact's.
    let law = vmitune::ContactLaw::HuntCrossley {
        stiffness: 2e7,
        exponent: 1.5,
        restitution: 0.6,
        reference_speed: Some(0.1),
    };
    let s = vmitune::Scenario::paper_fig5().with_law(law);
    let sim = vmitune::simulate(&s, &Default::default()).unwrap();
    assert_eq!(sim.engine(), vmitune::EngineKind::RungeKutta);
    let e_r = sim.first_contact().e_r.unwrap();
    assert!((after(&out, "e_R = ") - e_r).abs() < 1e-4, "{out}");
    let linear = vmitune::simulate(&vmitune::Scenario::paper_fig5(), &Default::default()).unwrap();
    assert!((e_r - linear.first_contact().e_r.unwrap()).abs() > 0.01);
}

#[test]
fn recommend_design_finds_what_the_cli_finds_on_the_same_problem_and_it_passes() {
    let out = run("recommend_design");
    let got = [
        after(&out, "m_i = "),
        after(&out, "d_i = "),
        after(&out, "k_i = "),
    ];
    // The same problem as a file, recommended by the binary: the builder and the file
    // are one problem, and the library and the CLI one search.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("problem.json");
    std::fs::write(
        &file,
        r#"{"target": {"mass": 50, "approach_speed": 0.1, "approach_speed_range": [0.05, 0.15]},
            "contact": {"stiffness": 50000, "damping": 30, "stiffness_range": [30000, 70000]},
            "design": {"margin": 0.2, "objective": "match"}}"#,
    )
    .unwrap();
    let cli = Command::new(env!("CARGO_BIN_EXE_vmitune"))
        .args(["recommend", "--json", "--quiet", "--problem"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(cli.status.success(), "{cli:?}");
    let v: serde_json::Value = serde_json::from_slice(&cli.stdout).unwrap();
    let d = &v["recommended"];
    let want = ["hand_mass", "hand_damping", "hand_stiffness"].map(|k| d[k].as_f64().unwrap());
    for (g, w) in got.iter().zip(&want) {
        // Printed to 3 decimals.
        assert!(
            (g - w).abs() <= 5e-4 + 1e-9 * w.abs(),
            "{got:?} vs {want:?}\n{out}"
        );
    }
    assert!(out.contains("validate: PASS"), "{out}");
    let util = after(
        &out,
        "validate: PASS over 215 scenarios, worst utilization = ",
    );
    assert!(util <= 1.0, "{out}");
}

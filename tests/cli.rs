//! The `vmitune` binary: `simulate` and `sweep` output, flags over problem files, bad
//! inputs, determinism of the parallel sweep.

mod common;
use common::cli::{at, num, root};
use common::tempdir::TempDir;

use serde_json::Value;
use std::process::{Command, Output};

const FIG5: &str = "problems/paper-fig5.json";

fn vmitune_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vmitune"));
    cmd.args(args).current_dir(root());
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("the binary runs")
}

fn vmitune(args: &[&str]) -> Output {
    vmitune_env(args, &[])
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("UTF-8 stdout")
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("UTF-8 stderr")
}

/// Runs and parses stdout as exactly one JSON object, asserting success.
fn json(args: &[&str]) -> Value {
    let o = vmitune(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let text = stdout(&o);
    let v: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{args:?}: {e}\n{text}"));
    assert!(v.is_object());
    v
}

#[test]
fn simulate_json_has_every_key() {
    let v = json(&["simulate", "--problem", FIG5, "--json"]);
    assert_eq!(at(&v, "schema"), "vmitune.simulate/1");
    for key in [
        "first_contact.start",
        "first_contact.end",
        "first_contact.duration",
        "first_contact.e_r",
        "first_contact.target_velocity",
        "first_contact.hand_velocity",
        "first_contact.peak_force",
        "first_contact.max_penetration",
        "boundary.restitution",
        "boundary.virtual_mass_limit",
        "virtual_mass.simulated",
        "virtual_mass.impulse",
        "virtual_mass.energy",
        "prediction.omega",
        "prediction.impulse",
        "prediction.energy",
        "final.time",
        "final.target_velocity",
        "final.stroke",
    ] {
        num(&v, key);
    }
    assert!(at(&v, "first_contact.sticky").is_boolean());
    assert!(at(&v, "final.contacts").is_u64());
    let outcome = at(&v, "final.outcome").as_str().unwrap();
    assert!(["bounced", "stopped", "pushing", "horizon"].contains(&outcome));
    // The paper's convention value (docs/physics.md section 3) and its classification.
    let e_r = num(&v, "first_contact.e_r");
    assert_eq!((e_r * 1e4).round(), -5677.0, "{e_r}");
    assert!((num(&v, "first_contact.duration") - 0.0534).abs() < 5e-4);
    assert_eq!(at(&v, "classification"), "push");
    // contacts[] is every contact, the first equal to first_contact.
    let contacts = at(&v, "contacts").as_array().unwrap();
    assert!(contacts.len() >= 2, "low impedance: contacts repeat");
    assert_eq!(
        contacts.len() as u64,
        at(&v, "final.contacts").as_u64().unwrap()
    );
    assert_eq!(num(&contacts[0], "e_r"), e_r);
    assert_eq!(num(&contacts[0], "end"), num(&v, "first_contact.end"));
    for w in contacts.windows(2) {
        assert!(num(&w[1], "start") > num(&w[0], "end"));
    }
    // The boundary: m_t/e.
    let e = num(&v, "boundary.restitution");
    assert!((num(&v, "boundary.virtual_mass_limit") - 50.0 / e).abs() < 1e-9);
    // Pushing means a virtual mass below the boundary.
    assert!(num(&v, "virtual_mass.simulated") < num(&v, "boundary.virtual_mass_limit"));
}

#[test]
fn simulate_text_summary_by_default() {
    let o = vmitune(&["simulate", "--problem", FIG5]);
    assert!(o.status.success());
    let text = stdout(&o);
    assert!(text.contains("e_R"), "{text}");
    assert!(serde_json::from_str::<Value>(&text).is_err());
}

#[test]
fn flags_override_the_problem_file() {
    let base = json(&["simulate", "--problem", FIG5, "--json"]);
    let heavy = json(&["simulate", "--problem", FIG5, "--mi", "50", "--json"]);
    assert_eq!(num(&heavy, "scenario.hand_mass"), 50.0);
    // The rest still comes from the file.
    assert_eq!(num(&heavy, "scenario.hand_damping"), 300.0);
    assert_eq!(num(&heavy, "scenario.contact_stiffness"), 50_000.0);
    let (e0, e1) = (
        num(&base, "first_contact.e_r"),
        num(&heavy, "first_contact.e_r"),
    );
    assert!(e1 > e0 + 0.1, "a heavier hand bounces more: {e0} -> {e1}");
    // The long name is the same flag as its paper-symbol alias.
    let long = json(&["simulate", "--problem", FIG5, "--hand-mass", "50", "--json"]);
    assert_eq!(num(&long, "first_contact.e_r"), e1);
    // And the whole scenario can come from flags alone.
    let flags = json(&[
        "simulate", "--mi", "10", "--di", "300", "--ki", "50", "--mt", "50", "--v0", "0.1", "--kc",
        "50000", "--dc", "30", "--json",
    ]);
    assert_eq!(num(&flags, "first_contact.e_r"), e0);
}

const SWEEP: [&str; 12] = [
    "sweep",
    "--problem",
    FIG5,
    "--param",
    "mi",
    "--from",
    "1",
    "--to",
    "10",
    "--steps",
    "10",
    "--scale",
];

#[test]
fn sweep_json_rows_in_order() {
    let mut args = SWEEP.to_vec();
    args.push("--json");
    let v = json(&args);
    let rows = at(&v, "rows").as_array().unwrap();
    assert_eq!(rows.len(), 10);
    let mut prev_e_r = f64::NEG_INFINITY;
    for (i, r) in rows.iter().enumerate() {
        let a = (i + 1) as f64;
        assert!((num(r, "value") - a).abs() < 1e-12, "row {i}");
        // --scale: multipliers of the base m_i = 10, the others unchanged.
        assert!((num(r, "hand_mass") - 10.0 * a).abs() < 1e-9);
        assert_eq!(num(r, "hand_damping"), 300.0);
        assert_eq!(num(r, "hand_stiffness"), 50.0);
        let e_r = num(r, "e_r");
        assert!(e_r > prev_e_r, "e_R rises with m_i (Fig. 6)");
        prev_e_r = e_r;
        for key in [
            "virtual_mass.simulated",
            "virtual_mass.impulse",
            "virtual_mass.energy",
            "prediction.impulse",
            "prediction.energy",
        ] {
            assert!(at(r, key).is_number() || at(r, key).is_null(), "{key}");
        }
        num(r, "virtual_mass.simulated");
    }
    // Row A = 1 is the Fig. 5 case itself.
    let single = json(&["simulate", "--problem", FIG5, "--json"]);
    assert_eq!(num(&rows[0], "e_r"), num(&single, "first_contact.e_r"));
    assert_eq!(
        num(&rows[0], "virtual_mass.simulated"),
        num(&single, "virtual_mass.simulated")
    );
    assert_eq!(
        num(&rows[0], "prediction.impulse"),
        num(&single, "prediction.impulse")
    );
    // e_R crosses 0 between A = 4 and A = 6 ("around A = 5").
    assert!(num(&rows[3], "e_r") < 0.0 && num(&rows[5], "e_r") > 0.0);
}

#[test]
fn sweep_csv() {
    let mut args = SWEEP.to_vec();
    args.push("--csv");
    let o = vmitune(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let mut lines = text.lines();
    let header: Vec<_> = lines.next().unwrap().split(',').collect();
    for col in ["value", "hand_mass", "e_r"] {
        assert!(header.contains(&col), "{header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 10);
    let iv = header.iter().position(|c| *c == "value").unwrap();
    let ie = header.iter().position(|c| *c == "e_r").unwrap();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len());
        let value: f64 = r[iv].parse().unwrap();
        assert!((value - (i + 1) as f64).abs() < 1e-12);
        let _: f64 = r[ie].parse().unwrap();
    }
}

#[test]
fn trace_csv() {
    let dir = TempDir::new("cli-trace");
    let dir = &dir.0;
    let path = dir.join("trace.csv");
    let p = path.to_str().unwrap();
    let v = json(&[
        "simulate",
        "--problem",
        FIG5,
        "--json",
        "--trace",
        p,
        "--trace-step",
        "0.001",
    ]);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "t,x_h,x_t,v_h,v_t,force,in_contact");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            let r: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
            assert_eq!(r.len(), 7, "{l}");
            r
        })
        .collect();
    assert!(rows.len() > 100);
    for w in rows.windows(2) {
        assert!(w[1][0] >= w[0][0], "time-ordered");
    }
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows[0][4], 0.1);
    // The exact end of every contact is a row, in contact then apart.
    for c in at(&v, "contacts").as_array().unwrap() {
        let end = num(c, "end");
        let flags: Vec<f64> = rows.iter().filter(|r| r[0] == end).map(|r| r[6]).collect();
        assert!(
            flags.contains(&1.0) && flags.contains(&0.0),
            "end {end}: {flags:?}"
        );
    }
    assert_eq!(rows.last().unwrap()[0], num(&v, "final.time"));
    // Apart, no force; in contact the peak force matches the report.
    assert!(rows.iter().filter(|r| r[6] == 0.0).all(|r| r[5] == 0.0));
    let peak = rows.iter().map(|r| r[5]).fold(f64::MIN, f64::max);
    assert!(peak <= num(&v, "first_contact.peak_force") * (1.0 + 1e-12));
    assert!(peak > 0.95 * num(&v, "first_contact.peak_force"));
}

/// Exit code 2, nothing on stdout, and exactly one line on stderr that names `field`.
fn assert_bad_input(args: &[&str], field: &str) {
    let o = vmitune(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(o.stdout.is_empty(), "{args:?}: stdout {}", stdout(&o));
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: stderr is not one line:\n{err}"
    );
    assert!(err.contains(field), "{args:?}: {err} does not name {field}");
}

#[test]
fn bad_values_exit_2_naming_the_field() {
    assert_bad_input(&["simulate", "--problem", FIG5, "--mi", "NaN"], "hand_mass");
    assert_bad_input(
        &["simulate", "--problem", FIG5, "--mt", "-5"],
        "target_mass",
    );
    assert_bad_input(
        &[
            "simulate", "--mi", "10", "--ki", "50", "--mt", "50", "--v0", "0.1", "--kc", "5e4",
        ],
        "hand_damping",
    );
    assert_bad_input(
        &[
            "sweep",
            "--problem",
            FIG5,
            "--param",
            "all",
            "--from",
            "1",
            "--to",
            "2",
            "--steps",
            "3",
        ],
        "scale",
    );
    assert_bad_input(
        &["simulate", "--problem", "problems/no-such-file.json"],
        "no-such-file.json",
    );
}

#[test]
fn unknown_field_in_a_problem_file_is_named() {
    let dir = TempDir::new("cli-unknown");
    let dir = &dir.0;
    let path = dir.join("bad.json");
    std::fs::write(
        &path,
        r#"{"hand": {"mass": 10, "damping": 300, "stiffness": 50, "inertia": 3},
            "target": {"mass": 50, "approach_speed": 0.1},
            "contact": {"stiffness": 50000}}"#,
    )
    .unwrap();
    assert_bad_input(
        &["simulate", "--problem", path.to_str().unwrap()],
        "inertia",
    );
    std::fs::write(&path, r#"{"hand": {}, "colour": "red"}"#).unwrap();
    assert_bad_input(&["simulate", "--problem", path.to_str().unwrap()], "colour");
}

/// Values refused by the argument parser itself (not by the library's validation).
#[test]
fn bad_flag_values_exit_2_with_one_line() {
    assert_bad_input(
        &["simulate", "--problem", FIG5, "--separation", "sticky"],
        "separation",
    );
    assert_bad_input(&["simulate", "--problem", FIG5, "--mi", "abc"], "hand-mass");
    assert_bad_input(
        &[
            "sweep",
            "--problem",
            FIG5,
            "--param",
            "xx",
            "--from",
            "1",
            "--to",
            "2",
            "--steps",
            "3",
        ],
        "param",
    );
}

#[test]
fn horizon_and_contact_bound_are_reported() {
    // The horizon ends inside the first contact: e_R and the virtual masses are null with
    // a reason, never a number.
    let v = json(&["simulate", "--problem", FIG5, "--horizon", "0.01", "--json"]);
    assert!(at(&v, "first_contact.e_r").is_null());
    assert!(at(&v, "first_contact.end").is_null());
    assert!(at(&v, "classification").is_null());
    assert!(at(&v, "virtual_mass.simulated").is_null());
    assert!(at(&v, "virtual_mass.undefined.simulated").is_string());
    assert_eq!(at(&v, "final.outcome"), "horizon");
    assert_eq!(num(&v, "final.time"), 0.01);
    assert!(!at(&v, "warnings").as_array().unwrap().is_empty());
    // The contact bound is hit with a further contact ahead.
    let v = json(&[
        "simulate",
        "--problem",
        FIG5,
        "--max-contacts",
        "1",
        "--json",
    ]);
    assert_eq!(at(&v, "final.contacts"), 1);
    assert_eq!(at(&v, "final.outcome"), "horizon");
    assert_eq!(at(&v, "final.stop_reason"), "max_contacts");
    assert!(!at(&v, "warnings").as_array().unwrap().is_empty());
}

#[test]
fn sweep_is_deterministic_across_thread_counts() {
    let args = [
        "sweep",
        "--problem",
        FIG5,
        "--param",
        "all",
        "--from",
        "0.5",
        "--to",
        "10",
        "--steps",
        "24",
        "--scale",
        "--json",
    ];
    let one = vmitune_env(&args, &[("RAYON_NUM_THREADS", "1")]);
    let two = vmitune_env(&args, &[("RAYON_NUM_THREADS", "2")]);
    assert!(one.status.success() && two.status.success());
    assert!(!one.stdout.is_empty());
    assert_eq!(one.stdout, two.stdout, "byte-identical JSON");
}

#[test]
fn help_names_units_and_aliases() {
    let o = vmitune(&["simulate", "--help"]);
    assert!(o.status.success());
    let text = stdout(&o);
    for s in [
        "--hand-mass",
        "--mi",
        "kg",
        "N·s/m",
        "N/m",
        "m/s",
        "--separation",
    ] {
        assert!(text.contains(s), "help lacks {s}");
    }
}

/// The summary's run line uses the JSON's names, and says "undetermined" for a run cut
/// short and "unbounded" for the stroke of a free hand that drifts on.
#[test]
fn the_run_line_names_the_outcome_and_stop_reason_as_the_json_does() {
    let run_line = |args: &[&str]| {
        let text = stdout(&vmitune(args));
        text.lines()
            .find(|l| l.starts_with("run "))
            .unwrap()
            .to_string()
    };
    let line = run_line(&["simulate", "--problem", "problems/paper-fig5.json"]);
    assert!(
        line.contains("(stop: separated), outcome stopped"),
        "{line}"
    );
    let line = run_line(&[
        "simulate", "--mi", "1", "--di", "0", "--ki", "1", "--mt", "1e6", "--v0", "1", "--kc",
        "1e4", "--dc", "0",
    ]);
    assert!(
        line.contains("(stop: max_contacts), outcome undetermined"),
        "{line}"
    );
    let line = run_line(&[
        "simulate", "--mi", "1", "--di", "0", "--ki", "0", "--mt", "1e3", "--v0", "1", "--kc",
        "1e10", "--dc", "1",
    ]);
    assert!(
        line.contains("outcome pushing") && line.contains("stroke unbounded"),
        "{line}"
    );
}

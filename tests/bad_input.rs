//! Every bad input the binary can be given (issue 4, "Bad input, faults and limits"):
//! each must exit with code 2 within seconds, print exactly one line on stderr that names
//! the field (flag or problem-file key) and the offending value, print nothing on stdout,
//! and never panic. Every run is guarded by a 20 s timeout that kills the process and
//! fails the test.

mod common;
use common::cli::{Run, root, run_with_timeout};
use common::tempdir::TempDir;

use serde_json::{Value, json};
use std::path::Path;
use std::time::Duration;

const FIG5: &str = "problems/paper-fig5.json";
const TARGET: &str = "problems/paper-target.json";
/// A design that `validate` accepts, for rows that need one.
const DESIGN: &str = "10,300,50";
const TIMEOUT: Duration = Duration::from_secs(20);

/// Runs the binary from the crate root, killing it (and failing) after [`TIMEOUT`].
fn run(args: &[&str]) -> Run {
    run_with_timeout(args, TIMEOUT)
}

/// Exit code 2, nothing on stdout, exactly one line on stderr, no panic; the line names
/// one of `fields` and one of `values`. Returns the line, or what is wrong.
fn check_bad(args: &[&str], fields: &[&str], values: &[String]) -> Result<String, String> {
    let r = run(args);
    let err = r.stderr.clone();
    if err.contains("panicked") {
        return Err(format!("{args:?}: panicked:\n{err}"));
    }
    if r.code != Some(2) {
        return Err(format!("{args:?}: exit code {:?}\n{err}", r.code));
    }
    if !r.stdout.is_empty() {
        return Err(format!("{args:?}: stdout:\n{}", r.stdout));
    }
    let lines: Vec<&str> = err.trim_end().lines().collect();
    if lines.len() != 1 {
        return Err(format!("{args:?}: stderr is not one line:\n{err}"));
    }
    let line = lines[0];
    if !fields.iter().any(|f| line.contains(f)) {
        return Err(format!("{args:?}: {line:?} names none of {fields:?}"));
    }
    if !values.iter().any(|v| line.contains(v.as_str())) {
        return Err(format!(
            "{args:?}: {line:?} names none of the values {values:?}"
        ));
    }
    Ok(line.to_string())
}

/// [`check_bad`], panicking on the first failure.
#[track_caller]
fn assert_bad(args: &[&str], fields: &[&str], values: &[String]) -> String {
    check_bad(args, fields, values).unwrap_or_else(|e| panic!("{e}"))
}

/// Collects the failures of many rows and fails with all of them.
#[derive(Default)]
struct Failures(Vec<String>);

impl Failures {
    fn check(&mut self, args: &[&str], fields: &[&str], values: &[String]) {
        if let Err(e) = check_bad(args, fields, values) {
            self.0.push(e);
        }
    }

    #[track_caller]
    fn assert_none(self, rows: usize) {
        assert!(
            self.0.is_empty(),
            "{} of {rows} rows fail:\n{}",
            self.0.len(),
            self.0.join("\n")
        );
    }
}

/// Ways a number given as `text` may appear in a message: as typed, and as Rust prints
/// the parsed `f64` (`{}` and `{:e}`).
fn forms(text: &str) -> Vec<String> {
    let mut v = vec![text.to_string()];
    if let Ok(x) = text.parse::<f64>() {
        v.push(format!("{x}"));
        v.push(format!("{x:e}"));
    }
    v
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// A scalar parameter of the model or the run.
struct Param {
    /// Long flag.
    flag: &'static str,
    /// Problem-file key: section (or "" for top level) and name.
    key: (&'static str, &'static str),
    /// Spellings of the field that a message may use.
    names: &'static [&'static str],
    /// Zero is not physical.
    zero_bad: bool,
    /// Negative values are not physical.
    negative_bad: bool,
    /// Command to check it with.
    command: Cmd,
}

#[derive(Clone, Copy, PartialEq)]
enum Cmd {
    /// `simulate --problem FIG5`.
    Simulate,
    /// `validate --problem TARGET --design DESIGN` (no uncertainty: no draws).
    Validate,
}

const PARAMS: &[Param] = &[
    Param {
        flag: "--hand-mass",
        key: ("hand", "mass"),
        names: &["hand_mass", "hand-mass", "hand.mass"],
        zero_bad: true,
        negative_bad: true,
        command: Cmd::Simulate,
    },
    Param {
        flag: "--hand-damping",
        key: ("hand", "damping"),
        names: &["hand_damping", "hand-damping", "hand.damping"],
        zero_bad: false,
        negative_bad: true,
        command: Cmd::Simulate,
    },
    Param {
        flag: "--hand-stiffness",
        key: ("hand", "stiffness"),
        names: &["hand_stiffness", "hand-stiffness", "hand.stiffness"],
        zero_bad: false,
        negative_bad: true,
        command: Cmd::Simulate,
    },
    Param {
        flag: "--target-mass",
        key: ("target", "mass"),
        names: &["target_mass", "target-mass", "target.mass"],
        zero_bad: true,
        negative_bad: true,
        command: Cmd::Simulate,
    },
    Param {
        flag: "--approach-speed",
        key: ("target", "approach_speed"),
        names: &["approach_speed", "approach-speed"],
        zero_bad: true,
        negative_bad: true,
        command: Cmd::Simulate,
    },
    Param {
        flag: "--contact-stiffness",
        key: ("contact", "stiffness"),
        names: &[
            "contact_stiffness",
            "contact-stiffness",
            "contact.stiffness",
        ],
        zero_bad: true,
        negative_bad: true,
        command: Cmd::Simulate,
    },
    Param {
        flag: "--contact-damping",
        key: ("contact", "damping"),
        names: &["contact_damping", "contact-damping", "contact.damping"],
        zero_bad: false,
        negative_bad: true,
        command: Cmd::Simulate,
    },
    Param {
        flag: "--restitution",
        key: ("contact", "restitution"),
        names: &["restitution"],
        zero_bad: true,
        negative_bad: true,
        command: Cmd::Simulate,
    },
    Param {
        flag: "--equilibrium-velocity",
        key: ("", "equilibrium_velocity"),
        names: &["equilibrium_velocity", "equilibrium-velocity"],
        zero_bad: false,
        negative_bad: false,
        command: Cmd::Simulate,
    },
    Param {
        flag: "--horizon",
        key: ("simulation", "horizon"),
        names: &["horizon"],
        zero_bad: true,
        negative_bad: true,
        command: Cmd::Simulate,
    },
    Param {
        flag: "--margin",
        key: ("design", "margin"),
        names: &["margin"],
        zero_bad: false,
        negative_bad: true,
        command: Cmd::Validate,
    },
];

/// Bad values of a parameter as command-line text.
fn bad_values(p: &Param) -> Vec<&'static str> {
    let mut v = vec!["NaN", "nan", "inf", "-inf", "1e300", "-1e300"];
    if p.negative_bad {
        v.extend(["-1", "-1e-300"]);
    }
    if p.zero_bad {
        v.extend(["0", "-0"]);
    }
    v
}

fn base_args(cmd: Cmd) -> Vec<&'static str> {
    match cmd {
        Cmd::Simulate => vec!["simulate", "--problem", FIG5],
        Cmd::Validate => vec!["validate", "--problem", TARGET, "--design", DESIGN],
    }
}

/// `--flag VALUE` and `--flag=VALUE` for every bad value of every parameter.
#[test]
fn scenario_values_on_the_command_line() {
    for p in PARAMS {
        for v in bad_values(p) {
            let mut a = base_args(p.command);
            a.extend([p.flag, v]);
            assert_bad(&a, p.names, &forms(v));
            let joined = format!("{}={v}", p.flag);
            let mut a = base_args(p.command);
            a.push(&joined);
            assert_bad(&a, p.names, &forms(v));
        }
    }
    // Target and contact values go through `validate` (and so `recommend`) too.
    for p in PARAMS {
        if p.command == Cmd::Simulate && !p.flag.starts_with("--hand") {
            let mut a = base_args(Cmd::Validate);
            a.extend([p.flag, "NaN"]);
            assert_bad(&a, p.names, &forms("NaN"));
            let mut a = base_args(Cmd::Validate);
            a.extend([p.flag, "1e300"]);
            assert_bad(&a, p.names, &forms("1e300"));
        }
    }
    // And through `sweep` and `recommend`.
    for v in ["-1", "NaN", "0"] {
        assert_bad(
            &[
                "sweep",
                "--problem",
                FIG5,
                "--param",
                "mi",
                "--from",
                "1",
                "--to",
                "2",
                "--steps",
                "3",
                "--mt",
                v,
            ],
            &["target_mass", "target-mass"],
            &forms(v),
        );
        assert_bad(
            &["recommend", "--problem", TARGET, "--kc", v],
            &["contact_stiffness", "contact-stiffness"],
            &forms(v),
        );
    }
    // A sweep reaching a non-physical hand is refused before it runs.
    assert_bad(
        &[
            "sweep",
            "--problem",
            FIG5,
            "--param",
            "mi",
            "--from",
            "-1",
            "--to",
            "2",
            "--steps",
            "3",
        ],
        &["hand_mass", "hand-mass"],
        &forms("-1"),
    );
    for (from, to, field, v) in [
        ("NaN", "2", "from", "NaN"),
        ("1", "inf", "to", "inf"),
        ("-inf", "2", "from", "-inf"),
        ("1", "1e309", "to", "inf"),
    ] {
        assert_bad(
            &[
                "sweep",
                "--problem",
                FIG5,
                "--param",
                "mi",
                "--from",
                from,
                "--to",
                to,
                "--steps",
                "3",
            ],
            &[field],
            &forms(v),
        );
    }
}

/// The base problem file of a parameter, as JSON.
fn base_file(p: &Param) -> Value {
    let path = root().join(match p.command {
        Cmd::Simulate => FIG5,
        Cmd::Validate => TARGET,
    });
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn set_key(file: &mut Value, key: (&str, &str), v: Value) {
    if key.0.is_empty() {
        file[key.1] = v;
    } else {
        if file.get(key.0).is_none() {
            file[key.0] = json!({});
        }
        file[key.0][key.1] = v;
    }
}

fn file_args(p: &Param, path: &str) -> Vec<String> {
    let mut a: Vec<String> = base_args(p.command).iter().map(|s| s.to_string()).collect();
    a[2] = path.to_string();
    a
}

/// The same values written into a problem file (JSON has no NaN or infinity: those are
/// the `overflowing_numbers_…` test).
#[test]
fn scenario_values_in_problem_files() {
    let dir = TempDir::new("values");
    for p in PARAMS {
        let mut vals: Vec<(&str, Value)> = vec![("1e300", json!(1e300)), ("-1e300", json!(-1e300))];
        if p.negative_bad {
            vals.push(("-1", json!(-1)));
            vals.push(("-0.5", json!(-0.5)));
        }
        if p.zero_bad {
            vals.push(("0", json!(0)));
        }
        for (text, v) in vals {
            let mut f = base_file(p);
            set_key(&mut f, p.key, v);
            let path = dir.write("p.json", &f.to_string());
            let a = file_args(p, &path);
            let a: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
            assert_bad(&a, p.names, &forms(text));
        }
    }
}

/// Numbers too large for an `f64` in a problem file (`1e999`, the nearest JSON has to
/// infinity) must name the key and the value, not only a line and column.
#[test]
fn overflowing_numbers_in_problem_files_name_the_key() {
    let dir = TempDir::new("overflow");
    let (mut f_, mut rows) = (Failures::default(), 0);
    for p in PARAMS {
        for text in ["1e999", "-1e999"] {
            let mut f = base_file(p);
            set_key(&mut f, p.key, json!(0));
            let s = f.to_string().replace(
                &format!("\"{}\":0", p.key.1),
                &format!("\"{}\":{text}", p.key.1),
            );
            assert!(s.contains(text), "{s}");
            let path = dir.write("p.json", &s);
            let a = file_args(p, &path);
            let a: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
            let leaf = [p.key.1];
            rows += 1;
            f_.check(&a, &leaf, &strings(&[text]));
        }
    }
    f_.assert_none(rows);
}

const RANGE_FLAGS: &[(&str, &str, &str)] = &[
    ("--target-mass-range", "target", "mass_range"),
    ("--approach-speed-range", "target", "approach_speed_range"),
    ("--contact-stiffness-range", "contact", "stiffness_range"),
    ("--contact-damping-range", "contact", "damping_range"),
    ("--hand-mass-range", "hand", "mass_range"),
    ("--hand-damping-range", "hand", "damping_range"),
    ("--hand-stiffness-range", "hand", "stiffness_range"),
    (
        "--damping-ratio-range",
        "constraints",
        "damping_ratio_range",
    ),
];

/// `LO:HI` ranges that do not parse: LO > HI, a missing side, non-numbers, NaN, inf.
#[test]
fn malformed_ranges_on_the_command_line() {
    for (flag, _, _) in RANGE_FLAGS {
        let name = &flag[2..];
        let snake = name.replace('-', "_");
        for v in [
            "5:1", ":5", "5:", ":", "5", "a:b", "1:b", "nan:1", "1:inf", "1:2:3", "",
        ] {
            let mut a = base_args(Cmd::Validate);
            a.extend([flag, v]);
            let line = assert_bad(&a, &[name, &snake], &strings(&[v]));
            assert!(line.contains("expected"), "{line}");
        }
    }
}

/// Ranges that parse but whose ends are not physical.
#[test]
fn unphysical_ranges_on_the_command_line() {
    let rows: &[(&str, &str, &str)] = &[
        ("--target-mass-range", "-5:60", "-5"),
        ("--target-mass-range", "0:60", "0"),
        ("--target-mass-range", "40:1e300", "1e300"),
        ("--approach-speed-range", "0:0.2", "0"),
        ("--approach-speed-range", "-0.1:0.2", "-0.1"),
        ("--contact-stiffness-range", "0:1e5", "0"),
        ("--contact-stiffness-range", "1e4:1e300", "1e300"),
        ("--contact-damping-range", "-1:50", "-1"),
        ("--hand-mass-range", "0:10", "0"),
        ("--hand-mass-range", "-1:10", "-1"),
        ("--hand-damping-range", "1:1e300", "1e300"),
        ("--hand-stiffness-range", "-3:10", "-3"),
        ("--damping-ratio-range", "-1:2", "-1"),
    ];
    for (flag, v, bad) in rows {
        let name = &flag[2..];
        let snake = name.replace('-', "_");
        let mut a = base_args(Cmd::Validate);
        a.extend([flag, v]);
        assert_bad(&a, &[name, &snake], &forms(bad));
    }
    // A nominal value outside its own range.
    assert_bad(
        &[
            "validate",
            "--problem",
            TARGET,
            "--design",
            DESIGN,
            "--target-mass-range",
            "60:70",
        ],
        &["target_mass", "target-mass"],
        &forms("50"),
    );
}

/// Ranges in problem files: LO > HI, a missing side, non-numbers, wrong shapes.
#[test]
fn malformed_ranges_in_problem_files() {
    let dir = TempDir::new("ranges");
    let (mut f_, mut rows) = (Failures::default(), 0);
    for (_, section, key) in RANGE_FLAGS {
        for (v, shown) in [
            (json!([5, 1]), "5"),
            (json!([5]), "1"),
            (json!([]), "0"),
            (json!([1, 2, 3]), "3"),
            (json!(["a", 1]), "a"),
            (json!([1, null]), "null"),
            (json!("1:2"), "1:2"),
            (json!(5), "5"),
        ] {
            let mut f: Value =
                serde_json::from_str(&std::fs::read_to_string(root().join(TARGET)).unwrap())
                    .unwrap();
            set_key(&mut f, (section, key), v);
            let path = dir.write("r.json", &f.to_string());
            rows += 1;
            f_.check(
                &["validate", "--problem", &path, "--design", DESIGN],
                &[key],
                &strings(&[shown]),
            );
        }
    }
    f_.assert_none(rows);
}

/// Ranges in problem files that parse but whose ends are not physical.
#[test]
fn unphysical_ranges_in_problem_files() {
    let dir = TempDir::new("uranges");
    for (section, key, v, bad, names) in [
        (
            "target",
            "mass_range",
            json!([-5, 60]),
            "-5",
            ["target_mass_range", "mass_range"],
        ),
        (
            "target",
            "approach_speed_range",
            json!([0, 1]),
            "0",
            ["approach_speed_range", "approach_speed_range"],
        ),
        (
            "contact",
            "stiffness_range",
            json!([1e4, 1e300]),
            "1e300",
            ["contact_stiffness_range", "stiffness_range"],
        ),
        (
            "hand",
            "mass_range",
            json!([0, 10]),
            "0",
            ["hand_mass_range", "mass_range"],
        ),
        (
            "hand",
            "stiffness_range",
            json!([-1, 10]),
            "-1",
            ["hand_stiffness_range", "stiffness_range"],
        ),
    ] {
        let mut f: Value =
            serde_json::from_str(&std::fs::read_to_string(root().join(TARGET)).unwrap()).unwrap();
        set_key(&mut f, (section, key), v);
        let path = dir.write("r.json", &f.to_string());
        assert_bad(
            &["validate", "--problem", &path, "--design", DESIGN],
            &names,
            &forms(bad),
        );
    }
}

/// Values that are not numbers at all, or integers that overflow their type, are
/// refused by the argument parser.
#[test]
fn non_numbers_on_the_command_line() {
    for p in PARAMS {
        for v in ["abc", "1,5", "0x10", "1e", "--"] {
            let joined = format!("{}={v}", p.flag);
            let mut a = base_args(p.command);
            a.push(&joined);
            assert_bad(&a, &[&p.flag[2..]], &strings(&[v]));
        }
    }
    for (flag, v) in [
        ("--max-contacts", "-1"),
        ("--max-contacts", "1.5"),
        ("--max-contacts", "99999999999999999999999"),
        ("--grid", "99999999999999999999999"),
        ("--samples", "-5"),
        ("--samples", "1e6"),
        ("--seed", "-1"),
        ("--sweep-points", "many"),
    ] {
        let joined = format!("{flag}={v}");
        let mut a = base_args(Cmd::Validate);
        a.push(&joined);
        assert_bad(&a, &[&flag[2..]], &strings(&[v]));
    }
    for v in ["abc", "-1", "1e40"] {
        let joined = format!("--steps={v}");
        assert_bad(
            &[
                "sweep",
                "--problem",
                FIG5,
                "--param",
                "mi",
                "--from",
                "1",
                "--to",
                "2",
                &joined,
            ],
            &["steps"],
            &strings(&[v]),
        );
    }
}

/// Counts and sizes far too large: refused at once, never run for minutes nor allocated.
#[test]
fn sizes_far_too_large() {
    let v_rows: &[(&str, &str, &[&str])] = &[
        ("--grid", "1000", &["grid"]),
        ("--grid", "18446744073709551615", &["grid"]),
        ("--grid", "1", &["grid"]),
        ("--samples", "1000000", &["samples"]),
        ("--samples", "18446744073709551615", &["samples"]),
        (
            "--sweep-points",
            "1000000",
            &["sweep_points", "sweep-points"],
        ),
        (
            "--sweep-points",
            "18446744073709551615",
            &["sweep_points", "sweep-points"],
        ),
        (
            "--max-contacts",
            "99999999999",
            &["max_contacts", "max-contacts"],
        ),
        (
            "--max-contacts",
            "18446744073709551615",
            &["max_contacts", "max-contacts"],
        ),
        ("--max-contacts", "0", &["max_contacts", "max-contacts"]),
        ("--horizon", "1e8", &["horizon"]),
        ("--horizon", "1.7976931348623157e308", &["horizon"]),
    ];
    for (flag, v, names) in v_rows {
        let mut a = base_args(Cmd::Validate);
        a.extend([flag, v]);
        assert_bad(&a, names, &forms(v));
    }
    for (flag, v, names) in [
        ("--grid", "1000", &["grid"][..]),
        ("--samples", "1000000", &["samples"]),
        ("--horizon", "1e300", &["horizon"]),
        (
            "--max-contacts",
            "99999999999",
            &["max_contacts", "max-contacts"],
        ),
    ] {
        assert_bad(
            &["recommend", "--problem", TARGET, flag, v],
            names,
            &forms(v),
        );
    }
    for (flag, v, names) in [
        (
            "--max-contacts",
            "99999999999",
            &["max_contacts", "max-contacts"][..],
        ),
        ("--horizon", "1e8", &["horizon"]),
        ("--horizon", "1e300", &["horizon"]),
    ] {
        assert_bad(&["simulate", "--problem", FIG5, flag, v], names, &forms(v));
    }
    for v in ["0", "10000000", "18446744073709551615"] {
        assert_bad(
            &[
                "sweep",
                "--problem",
                FIG5,
                "--param",
                "mi",
                "--from",
                "1",
                "--to",
                "2",
                "--steps",
                v,
            ],
            &["steps"],
            &forms(v),
        );
    }
    // A trace step that would write billions of rows.
    let dir = TempDir::new("trace");
    let trace = dir.path("t.csv");
    assert_bad(
        &[
            "simulate",
            "--problem",
            FIG5,
            "--trace",
            &trace,
            "--trace-step",
            "1e-300",
        ],
        &["trace_step", "trace-step"],
        &forms("1e-300"),
    );
    assert!(!Path::new(&trace).exists(), "a refused trace left a file");
    // The same in problem files.
    for (section, key, v, names) in [
        ("design", "grid", json!(1_000_000u64), &["grid"][..]),
        ("design", "grid", json!(u64::MAX), &["grid"]),
        ("design", "samples", json!(10_000_000u64), &["samples"]),
        (
            "simulation",
            "max_contacts",
            json!(99_999_999_999u64),
            &["max_contacts"],
        ),
        ("simulation", "max_contacts", json!(0), &["max_contacts"]),
        ("simulation", "horizon", json!(1e8), &["horizon"]),
    ] {
        let mut f: Value =
            serde_json::from_str(&std::fs::read_to_string(root().join(TARGET)).unwrap()).unwrap();
        set_key(&mut f, (section, key), v.clone());
        let path = dir.write("s.json", &f.to_string());
        assert_bad(
            &["recommend", "--problem", &path],
            names,
            &forms(&v.to_string()),
        );
    }
}

/// Files that cannot be read as a problem: each named, with what is wrong.
#[test]
fn unreadable_problem_files() {
    let dir = TempDir::new("files");
    let malformed = [
        ("trunc.json", r#"{"hand": {"mass": 10,"#),
        ("junk.json", "not json at all"),
        ("array.json", "[1, 2, 3]"),
        ("number.json", "42"),
        ("nan.json", r#"{"hand": {"mass": NaN}}"#),
        ("comment.json", "// a comment\n{}"),
        // A byte order mark before the JSON is skipped (issue 15):
        // `a_byte_order_mark_is_skipped`.
    ];
    for (name, text) in malformed {
        let path = dir.write(name, text);
        for cmd in ["simulate", "recommend"] {
            // The parser's position, or (an array for the problem) what it should be.
            assert_bad(
                &[cmd, "--problem", &path],
                &[name],
                &strings(&["line", "not an array"]),
            );
        }
    }
    // Empty and blank files.
    for (name, text) in [("empty.json", ""), ("blank.json", " \n\t\n")] {
        let path = dir.write(name, text);
        assert_bad(
            &["simulate", "--problem", &path],
            &[name],
            &strings(&["empty"]),
        );
    }
    // Invalid UTF-8.
    let bin = dir.path("binary.json");
    std::fs::write(&bin, [0xff, 0xfe, b'{', b'}']).unwrap();
    assert_bad(
        &["simulate", "--problem", &bin],
        &["binary.json"],
        &strings(&["UTF-8"]),
    );
    // A directory.
    let d = dir.0.to_str().unwrap().to_string();
    assert_bad(
        &["simulate", "--problem", &d],
        &[&d],
        &strings(&["directory"]),
    );
    // A missing file.
    let missing = dir.path("no-such-file.json");
    for cmd in ["simulate", "recommend", "sweep"] {
        let mut a = vec![cmd, "--problem", &missing];
        if cmd == "sweep" {
            a.extend(["--param", "mi", "--from", "1", "--to", "2", "--steps", "2"]);
        }
        assert_bad(
            &a,
            &["no-such-file.json"],
            &strings(&["No such file", "not found"]),
        );
    }
    // A 100 MB file (sparse): refused without reading it all.
    let big = dir.path("big.json");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(100 << 20).unwrap();
    drop(f);
    for cmd in ["simulate", "recommend"] {
        let r = run(&[cmd, "--problem", &big]);
        assert!(r.elapsed < Duration::from_secs(2), "{cmd}: {:?}", r.elapsed);
        assert_bad(
            &[cmd, "--problem", &big],
            &["big.json"],
            &strings(&["larger than", "bytes"]),
        );
    }
    // A 100 MB report for validate.
    let r = run(&["validate", "--report", &big]);
    assert!(r.elapsed < Duration::from_secs(2), "{:?}", r.elapsed);
    assert_bad(
        &["validate", "--report", &big],
        &["big.json"],
        &strings(&["larger than", "bytes"]),
    );
    std::fs::remove_file(&big).unwrap();
}

/// Values of the wrong JSON type must name the key and the value.
#[test]
fn wrong_types_in_problem_files() {
    let dir = TempDir::new("types");
    let mut f_ = Failures::default();
    let rows: &[(&str, &str, Value, &str)] = &[
        ("hand", "mass", json!("ten"), "ten"),
        ("hand", "damping", json!(true), "true"),
        ("hand", "stiffness", json!([50]), "sequence"),
        ("target", "mass", json!({"kg": 50}), "map"),
        ("target", "approach_speed", json!("0.1"), "0.1"),
        // null is "not given": a required value is then missing.
        ("contact", "stiffness", json!(null), "missing"),
        ("contact", "separation", json!("sticky"), "sticky"),
        ("contact", "separation", json!(1), "1"),
        ("simulation", "max_contacts", json!(-1), "-1"),
        ("simulation", "max_contacts", json!(1.5), "1.5"),
        ("design", "grid", json!("big"), "big"),
        ("design", "seed", json!(-3), "-3"),
        ("", "description", json!(5), "5"),
        ("", "hand", json!("robot"), "robot"),
        ("", "equilibrium_velocity", json!("fast"), "fast"),
    ];
    for (section, key, v, shown) in rows {
        let mut f: Value =
            serde_json::from_str(&std::fs::read_to_string(root().join(FIG5)).unwrap()).unwrap();
        set_key(&mut f, (section, key), v.clone());
        let path = dir.write("t.json", &f.to_string());
        f_.check(
            &["simulate", "--problem", &path],
            &[key],
            &strings(&[shown]),
        );
    }
    f_.assert_none(rows.len());
}

/// Unknown fields, at the top level and in every section.
#[test]
fn unknown_fields_in_problem_files() {
    let dir = TempDir::new("unknown");
    for section in [
        "",
        "hand",
        "target",
        "contact",
        "simulation",
        "constraints",
        "design",
    ] {
        for key in ["colour", "Mass", "mass_rnage", "approach speed"] {
            let mut f: Value =
                serde_json::from_str(&std::fs::read_to_string(root().join(TARGET)).unwrap())
                    .unwrap();
            set_key(&mut f, (section, key), json!(1));
            let path = dir.write("u.json", &f.to_string());
            for cmd in ["simulate", "recommend"] {
                let line = assert_bad(&[cmd, "--problem", &path], &[key], &strings(&[key]));
                assert!(line.contains("unknown field"), "{line}");
            }
        }
    }
}

/// `validate --design` that is not three numbers, or not a physical hand.
#[test]
fn validate_with_a_malformed_design() {
    for d in [
        "1,2", "a,b,c", "1,2,3,4", "", ",,", "1;2;3", "10,300,", "1 2 3",
    ] {
        let a = ["validate", "--problem", TARGET, "--design", d];
        assert_bad(&a, &["design"], &strings(&[d]));
    }
    for (d, names, bad) in [
        ("-10,300,50", &["hand_mass"][..], "-10"),
        ("0,300,50", &["hand_mass"], "0"),
        ("NaN,300,50", &["hand_mass"], "NaN"),
        ("10,inf,50", &["hand_damping"], "inf"),
        ("10,300,-50", &["hand_stiffness"], "-50"),
        ("10,300,1e300", &["hand_stiffness"], "1e300"),
    ] {
        let joined = format!("--design={d}");
        let a = ["validate", "--problem", TARGET, &joined];
        assert_bad(&a, names, &forms(bad));
    }
    // Neither --design nor --report.
    assert_bad(
        &["validate", "--problem", TARGET],
        &["design"],
        &strings(&["--design"]),
    );
}

/// `validate --report` with something that is not a recommend report.
#[test]
fn validate_with_a_report_that_is_not_a_recommend_report() {
    let dir = TempDir::new("report");
    // A problem file, a simulate report, a validate report, junk.
    let sim = run(&["simulate", "--problem", FIG5, "--json"]);
    assert_eq!(sim.code, Some(0), "{}", sim.stderr);
    let sim_path = dir.write("simulate.json", &sim.stdout);
    let val = run(&[
        "validate",
        "--problem",
        TARGET,
        "--design",
        "20,300,50",
        "--json",
    ]);
    assert!(matches!(val.code, Some(0 | 1)), "{}", val.stderr);
    let val_path = dir.write("validate.json", &val.stdout);
    for path in [FIG5.to_string(), sim_path, val_path] {
        assert_bad(
            &["validate", "--report", &path],
            &[Path::new(&path).file_name().unwrap().to_str().unwrap()],
            &strings(&["not a recommend report"]),
        );
    }
    let junk = dir.write("junk.json", "{\"schema\": ");
    assert_bad(
        &["validate", "--report", &junk],
        &["junk.json"],
        &strings(&["line"]),
    );
    let missing = dir.path("missing.json");
    assert_bad(
        &["validate", "--report", &missing],
        &["missing.json"],
        &strings(&["No such file"]),
    );
    // A recommend report whose design is missing, or not numbers, or not physical.
    let rows: &[(&str, &str, &[&str], &[&str])] = &[
        (
            "nodesign.json",
            r#"{"schema": "vmitune.recommend/1", "inputs": {}, "recommended": null}"#,
            &["recommended"],
            &["null"],
        ),
        (
            "noinputs.json",
            r#"{"schema": "vmitune.recommend/1", "recommended": {"hand_mass": 1, "hand_damping": 1, "hand_stiffness": 1}}"#,
            &["inputs"],
            &["noinputs.json"],
        ),
        (
            "string.json",
            r#"{"schema": "vmitune.recommend/1", "inputs": {}, "recommended": {"hand_mass": "1", "hand_damping": 1, "hand_stiffness": 1}}"#,
            &["hand_mass"],
            &["string.json"],
        ),
        (
            "negative.json",
            r#"{"schema": "vmitune.recommend/1", "inputs": {}, "recommended": {"hand_mass": 1, "hand_damping": -1, "hand_stiffness": 1}}"#,
            &["hand_damping"],
            &["-1"],
        ),
        (
            "badinputs.json",
            r#"{"schema": "vmitune.recommend/1", "inputs": {"colour": 1}, "recommended": {"hand_mass": 1, "hand_damping": 1, "hand_stiffness": 1}}"#,
            &["colour"],
            &["badinputs.json"],
        ),
        (
            "schema.json",
            r#"{"schema": 7, "inputs": {}, "recommended": null}"#,
            &["schema"],
            &["schema.json"],
        ),
    ];
    for (name, text, fields, values) in rows {
        let path = dir.write(name, text);
        assert_bad(&["validate", "--report", &path], fields, &strings(values));
    }
    // A directory.
    let d = dir.0.to_str().unwrap().to_string();
    assert_bad(
        &["validate", "--report", &d],
        &[&d],
        &strings(&["directory"]),
    );
}

/// An unknown key holding a newline is quoted verbatim by the parser's message, which
/// then spans two lines of stderr.
#[test]
fn unknown_field_with_a_newline_in_its_name() {
    let dir = TempDir::new("newline");
    let path = dir.write("nl.json", "{\"hand\": {\"mass\\nx\": 1}}");
    assert_bad(
        &["simulate", "--problem", &path],
        &["unknown field"],
        &strings(&["mass"]),
    );
}

/// Text after the problem's JSON object is refused, not silently dropped.
#[test]
fn trailing_characters_after_the_problem_are_refused() {
    let dir = TempDir::new("trailing");
    let fig5 = std::fs::read_to_string(root().join(FIG5)).unwrap();
    for (name, text) in [
        ("trailing.json", format!("{} extra", fig5.trim_end())),
        ("two.json", format!("{fig5}\n{fig5}")),
        ("comma.json", format!("{},", fig5.trim_end())),
    ] {
        let path = dir.write(name, &text);
        assert_bad(
            &["simulate", "--problem", &path],
            &[name],
            &strings(&["trailing", "line"]),
        );
    }
}

// ---- Issue 15, "Hardening": each defect below is a row so that it cannot come back. ----

/// [`check_bad`], then the line must be exactly `expected`.
#[track_caller]
fn assert_line(args: &[&str], expected: &str) {
    let r = run(args);
    assert_eq!(r.code, Some(2), "{args:?}: exit code\n{}", r.stderr);
    assert!(r.stdout.is_empty(), "{args:?}: stdout:\n{}", r.stdout);
    assert_eq!(r.stderr, format!("{expected}\n"), "{args:?}");
}

/// Issue 15 item 19: the limits of a range read as a person writes them (`(0, 1]`,
/// `[0, 1e12]`), not as `{:e}` prints them (`(0e0, 1e0]`, `[0e0, 1e12]`).
#[test]
fn limits_in_messages_are_printed_readably() {
    for (args, line) in [
        (
            vec!["simulate", "--problem", FIG5, "--restitution", "0"],
            "vmitune: restitution = 0: expected a finite number in (0, 1] (dimensionless)",
        ),
        (
            vec!["simulate", "--problem", FIG5, "--hand-damping", "-300"],
            "vmitune: hand_damping = -300: expected a finite number in [0, 1e12] N·s/m",
        ),
        (
            vec!["simulate", "--problem", FIG5, "--horizon", "1e8"],
            "vmitune: horizon = 1e8: expected a finite number in (0, 1e7] s",
        ),
        (
            vec!["simulate", "--problem", FIG5, "--hand-mass", "0"],
            "vmitune: hand_mass = 0: expected a finite number in [1e-6, 1e8] kg",
        ),
        (
            vec!["simulate", "--problem", FIG5, "--approach-speed", "0"],
            "vmitune: approach_speed = 0: expected a finite number in [1e-9, 1e3] m/s",
        ),
        // An unbounded value (sweep's --from/--to) asks for a finite number, not for one
        // in [-1.7976931348623157e308, 1.7976931348623157e308] with a trailing space.
        (
            vec![
                "sweep",
                "--problem",
                FIG5,
                "--param",
                "mi",
                "--from",
                "nan",
                "--to",
                "2",
                "--steps",
                "3",
            ],
            "vmitune: from = NaN: expected a finite number",
        ),
        (
            vec![
                "sweep",
                "--problem",
                FIG5,
                "--param",
                "mi",
                "--from",
                "1",
                "--to",
                "1e999",
                "--steps",
                "3",
            ],
            "vmitune: to = inf: expected a finite number",
        ),
    ] {
        assert_line(&args, line);
    }
}

/// Runs `args` (a command that must succeed, exit 0) and parses its `--json` output.
#[track_caller]
fn run_json(args: &[&str]) -> Value {
    let r = run(args);
    assert_eq!(r.code, Some(0), "{args:?}: exit code\n{}", r.stderr);
    serde_json::from_str(&r.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}\n{}", r.stdout))
}

/// Issue 15 item 10: the default design box (`m_i ∈ [m_t/100, 10·m_t]` …) is clipped to
/// the hand values accepted (`m_i ∈ [1e-6, 1e8]` kg), so a valid target near either end
/// of its own range is designed for instead of being refused over a bound the user never
/// gave (`hand_mass_range.hi = 1.1e8`, `hand_mass = 9e-7`).
#[test]
fn default_design_bounds_fit_every_valid_target_mass() {
    let num = |v: &Value| v.as_f64().unwrap();
    // A heavy target: the default m_i range [1.1e5, 1.1e8] ends at 1e8.
    let heavy = run_json(&[
        "recommend",
        "--problem",
        TARGET,
        "--mt",
        "1.1e7",
        "--json",
        "--quiet",
    ]);
    assert_eq!(heavy["status"], "recommended");
    assert_eq!(heavy["inputs"]["hand"]["mass_range"], json!([1.1e5, 1e8]));
    let mi = num(&heavy["recommended"]["hand_mass"]);
    assert!((1.1e5..=1e8).contains(&mi), "{mi}");
    // A light one, through a contact scaled with it (m_t, k_c, d_c all × 1.8e-6, which
    // leaves the dynamics the paper target's): the default m_i range starts at 1e-6, not
    // at m_t/100 = 9e-7, and the design meets the same margin.
    let light = run_json(&[
        "recommend",
        "--problem",
        TARGET,
        "--mt",
        "9e-5",
        "--kc",
        "0.09",
        "--dc",
        "5.4e-5",
        "--json",
        "--quiet",
    ]);
    assert_eq!(light["status"], "recommended");
    let range = &light["inputs"]["hand"]["mass_range"];
    assert_eq!(num(&range[0]), 1e-6, "{range}");
    let e_r = num(&light["recommended"]["e_r"]);
    let limit = num(&light["boundary"]["e_r_limit"]);
    assert!(
        e_r <= limit && e_r > limit - 0.01,
        "e_R = {e_r}, limit {limit}"
    );
    // A range the user gives is held to the same limits, naming it.
    assert_line(
        &[
            "recommend",
            "--problem",
            TARGET,
            "--hand-mass-range",
            "1e-7:1",
            "--quiet",
        ],
        "vmitune: hand_mass_range.lo = 1e-7: expected a finite number in [1e-6, 1e8] kg",
    );
}

/// Issue 15 item 14: a value given only by its range (`target.mass_range`,
/// `approach_speed_range`, `contact.stiffness_range`) is the middle of the range in every
/// command, not only in `recommend` and `plot map`: `simulate`, `sweep`, `plot trace` and
/// `validate` ran into "approach_speed is missing". A value outside its range is refused
/// alike everywhere.
#[test]
fn a_value_given_by_its_range_alone_is_its_middle_everywhere() {
    let dir = TempDir::new("range-only");
    let file = json!({
        "hand": {"mass": 10, "damping": 300, "stiffness": 50},
        "target": {"mass_range": [40, 60], "approach_speed_range": [0.04, 0.08]},
        "contact": {"stiffness_range": [40000, 60000], "damping": 30}
    });
    let p = dir.write("p.json", &file.to_string());
    let mid = |lo: f64, hi: f64| json!(0.5 * (lo + hi));
    let (mt, v0, kc) = (mid(40.0, 60.0), mid(0.04, 0.08), mid(4e4, 6e4));
    let sim = run_json(&["simulate", "--problem", &p, "--json"]);
    let rec = run_json(&["recommend", "--problem", &p, "--json", "--quiet"]);
    let sweep = run_json(&[
        "sweep",
        "--problem",
        &p,
        "--param",
        "mi",
        "--from",
        "5",
        "--to",
        "20",
        "--steps",
        "2",
        "--json",
    ]);
    for s in [&sim["scenario"], &sweep["scenario"]] {
        assert_eq!(s["target_mass"], mt, "{s}");
        assert_eq!(s["approach_speed"], v0, "{s}");
        assert_eq!(s["contact_stiffness"], kc, "{s}");
    }
    // The very nominal values recommend designed for.
    assert_eq!(rec["inputs"]["target"]["mass"], mt);
    assert_eq!(rec["inputs"]["target"]["approach_speed"], v0);
    assert_eq!(rec["inputs"]["contact"]["stiffness"], kc);
    let svg = dir.path("t.svg");
    let r = run(&["plot", "trace", "--problem", &p, "--out", &svg]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let r = run(&[
        "validate",
        "--problem",
        &p,
        "--design",
        DESIGN,
        "--quiet",
        "--json",
    ]);
    assert!(r.code == Some(0) || r.code == Some(1), "{}", r.stderr);
    // Outside its range: the same refusal from simulate as from recommend.
    let line = "vmitune: approach_speed = 0.2: expected a value inside its range [0.04, 0.08]";
    assert_line(&["simulate", "--problem", &p, "--v0", "0.2"], line);
    assert_line(
        &["recommend", "--problem", &p, "--v0", "0.2", "--quiet"],
        line,
    );
    assert_line(
        &["simulate", "--problem", &p, "--kc", "1e5"],
        "vmitune: contact_stiffness = 100000: expected a value inside its range [4e4, 6e4]",
    );
}

/// Issue 15 item 19: a UTF-8 byte order mark before the JSON (as Windows editors write
/// it) was refused as "expected value at line 1 column 1"; it is skipped.
#[test]
fn a_byte_order_mark_is_skipped() {
    let dir = TempDir::new("bom");
    let fig5 = std::fs::read_to_string(root().join(FIG5)).unwrap();
    let p = dir.write("bom.json", &format!("\u{feff}{fig5}"));
    let with = run(&["simulate", "--problem", &p, "--json"]);
    let without = run(&["simulate", "--problem", FIG5, "--json"]);
    assert_eq!(with.code, Some(0), "{}", with.stderr);
    assert_eq!(with.stdout, without.stdout);
    // A report with a mark is read back too (validate --report reads its own JSON).
    let report = run(&["recommend", "--problem", TARGET, "--json", "--quiet"]);
    assert_eq!(report.code, Some(0), "{}", report.stderr);
    let r = dir.write("report.json", &format!("\u{feff}{}", report.stdout));
    let v = run(&["validate", "--report", &r, "--quiet", "--samples", "0"]);
    assert_eq!(v.code, Some(0), "{}", v.stderr);
    // A mark alone is an empty file.
    let empty = dir.write("empty.json", "\u{feff}");
    assert_line(
        &["simulate", "--problem", &empty],
        &format!("vmitune: {empty}: empty file; expected a JSON object"),
    );
}

/// Issue 15 item 19: serde takes an array for a struct, its elements as the fields in
/// order, so `"hand": [10, 300, 50]` was read as a hand (and a 6-element one silently);
/// an array where an object belongs is refused, naming the key.
#[test]
fn an_array_where_an_object_belongs_is_refused() {
    let dir = TempDir::new("array");
    let expected = "expected an object of named keys ({\"key\": value, …}), not an array";
    for (text, line) in [
        (
            r#"{"hand": [10, 300, 50], "target": {"mass": 50, "approach_speed": 0.1}}"#,
            "hand = [10,300,50]",
        ),
        (
            r#"{"hand": [10, 300, 50, null, null, null]}"#,
            "hand = [10,300,50,null,null,null]",
        ),
        (
            r#"[{"mass": 10}, {}, {}]"#,
            r#"the problem = [{"mass":10},{},{}]"#,
        ),
        (
            r#"{"contact": {"law": {"hertz": [2e8, 1.5]}}}"#,
            "contact.law.hertz = [200000000.0,1.5]",
        ),
        (
            r#"{"target": {"geometry": [[[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0, 0, 0], [1, 0, 0]]}}"#,
            "target.geometry = [[[1,0,0],[0,1,0],[0,0,1]],[0,0,0],[1,0,0]]",
        ),
        (r#"{"design": [0.2, "match"]}"#, r#"design = [0.2,"match"]"#),
    ] {
        let p = dir.write("p.json", text);
        assert_line(
            &["simulate", "--problem", &p],
            &format!("vmitune: {p}: {line}: {expected}"),
        );
    }
}

/// Messages about a problem file's types speak JSON, not Rust: no `struct ProblemFile`,
/// `struct HandSection with 6 elements`, `f64` or `usize`; an array too deep for the JSON
/// reader (100000 `[`) is named as an array, not by its first element.
#[test]
fn type_errors_in_problem_files_name_no_rust_types() {
    let dir = TempDir::new("rust-types");
    let object = "expected an object of named keys";
    for (text, line) in [
        (
            "null".to_string(),
            format!("invalid type: null, {object} at line 1 column 4"),
        ),
        (
            "5".to_string(),
            format!("invalid type: integer `5`, {object} at line 1 column 1"),
        ),
        (
            r#"{"hand": null}"#.to_string(),
            format!("hand: invalid type: null, {object} at line 1 column 13"),
        ),
        // Cut short: no whole array to name, serde reads the hand from its elements.
        (
            r#"{"hand": [1, 2, 3], "#.to_string(),
            format!("hand: invalid type: sequence (an array), {object} at line 1 column 18"),
        ),
        (
            r#"{"contact": {"law": "hertz"}}"#.to_string(),
            format!("contact.law.hertz: invalid type: a bare name, {object} at line 1 column 28"),
        ),
        (
            r#"{"hand": {"mass": "10"}}"#.to_string(),
            r#"hand.mass: invalid type: string "10", expected a number at line 1 column 22"#
                .to_string(),
        ),
        (
            r#"{"simulation": {"max_contacts": 1.5}}"#.to_string(),
            "simulation.max_contacts: invalid type: floating point `1.5`, expected a whole \
             number at line 1 column 35"
                .to_string(),
        ),
        (
            "[".repeat(100_000),
            format!("the problem is an array; {object} ({{\"key\": value, …}})"),
        ),
    ] {
        let p = dir.write("p.json", &text);
        assert_line(
            &["simulate", "--problem", &p],
            &format!("vmitune: {p}: {line}"),
        );
    }
}

/// `--seed` with nothing drawn (`--samples 0`, or no uncertainty range) was accepted and
/// ignored; it is refused, saying why.
#[test]
fn a_seed_with_nothing_drawn_is_refused() {
    let zero = "vmitune: --seed = 3: expected no --seed here: with 0 Monte Carlo samples \
                nothing is drawn";
    let fixed = "vmitune: --seed = 3: expected no --seed here: the problem has no uncertainty \
                 range (target mass, approach speed, contact stiffness or damping, closing time), so no \
                 Monte Carlo sample is drawn";
    for (args, line) in [
        (
            vec![
                "recommend",
                "--problem",
                TARGET,
                "--samples",
                "0",
                "--seed",
                "3",
            ],
            zero,
        ),
        (vec!["recommend", "--problem", TARGET, "--seed", "3"], fixed),
        (
            vec![
                "validate",
                "--problem",
                TARGET,
                "--design",
                DESIGN,
                "--samples",
                "0",
                "--target-mass-range",
                "45:55",
                "--seed",
                "3",
            ],
            zero,
        ),
        (
            vec![
                "validate",
                "--problem",
                TARGET,
                "--design",
                DESIGN,
                "--seed",
                "3",
            ],
            fixed,
        ),
    ] {
        assert_line(&args, line);
    }
    // With draws from a range the seed is taken.
    let r = run(&[
        "validate",
        "--problem",
        TARGET,
        "--design",
        DESIGN,
        "--samples",
        "3",
        "--target-mass-range",
        "45:55",
        "--seed",
        "3",
        "--quiet",
    ]);
    assert!(matches!(r.code, Some(0 | 1)), "{}", r.stderr);
}

/// `plot fig6 --steps 100000` ran 400000 simulations for a 1000-pixel picture (minutes);
/// the figures take at most 2000 points per curve and say so at once.
#[test]
fn figure_steps_beyond_what_a_figure_shows_are_refused() {
    let expected = "expected a whole number from 1 to 2000 (a figure shows no more points \
                    per curve; sweep --csv tabulates up to 100000)";
    for kind in ["fig6", "fig9", "fig10"] {
        let start = std::time::Instant::now();
        assert_line(
            &["plot", kind, "--out", "/dev/null", "--steps", "100000"],
            &format!("vmitune: steps = 100000: {expected}"),
        );
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "{kind}: not at once"
        );
    }
    let r = run(&["plot", "fig9", "--out", "/dev/null", "--steps", "2000"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
}

/// A report given as `--problem` was refused for its unknown field `schema`; it is named
/// as a report, with the flag that reads a recommend report.
#[test]
fn a_report_given_as_the_problem_is_named_as_a_report() {
    let dir = TempDir::new("report-as-problem");
    let r = run(&[
        "recommend",
        "--problem",
        TARGET,
        "--json",
        "--quiet",
        "--samples",
        "0",
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let report = dir.write("report.json", &r.stdout);
    assert_line(
        &["simulate", "--problem", &report],
        &format!(
            "vmitune: {report}: schema = vmitune.recommend/1: expected a problem file, not a \
             report of vmitune; give a recommend report as --report REPORT.json (simulate, \
             validate, plot trace)"
        ),
    );
    let sweep = dir.write("sweep.json", r#"{"schema": "vmitune.sweep/1", "rows": []}"#);
    assert_line(
        &["recommend", "--problem", &sweep],
        &format!(
            "vmitune: {sweep}: schema = vmitune.sweep/1: expected a problem file, not a \
             report of vmitune"
        ),
    );
}

/// Issue 15 item 19, through the binary: a normal of extreme length is accepted (the same
/// target as its unit direction), and a tiny inertia is refused naming
/// `target.geometry.inertia`, not `target_mass = NaN`.
#[test]
fn extreme_normals_and_tiny_inertia_in_problem_files() {
    let dir = TempDir::new("geometry");
    let file = |inertia: Value, normal: Value| {
        json!({
            "hand": {"mass": 10, "damping": 300, "stiffness": 50},
            "target": {"mass": 50, "approach_speed": 0.1, "geometry": {
                "inertia": inertia, "contact_point": [0.5, 0.2, 0.0], "normal": normal}},
            "contact": {"stiffness": 50000, "damping": 30}
        })
        .to_string()
    };
    let j = json!([[40, 0, 0], [0, 50, 0], [0, 0, 30]]);
    let m_t = |normal: Value| {
        let p = dir.write("n.json", &file(j.clone(), normal));
        run_json(&["simulate", "--problem", &p, "--json"])["scenario"]["target_mass"].clone()
    };
    assert_eq!(m_t(json!([1e308, 1e308, 0])), m_t(json!([1, 1, 0])));
    assert_eq!(m_t(json!([1e-320, 0, 0])), m_t(json!([1, 0, 0])));
    let p = dir.write(
        "j.json",
        &file(
            json!([[1e-310, 0, 0], [0, 1e-310, 0], [0, 0, 1e-310]]),
            json!([-1, 0, 0]),
        ),
    );
    assert_line(
        &["simulate", "--problem", &p],
        "vmitune: target.geometry.inertia = [[1e-310, 0.0, 0.0], [0.0, 1e-310, 0.0], [0.0, \
         0.0, 1e-310]]: expected principal moments that leave the body of 50 kg an effective \
         mass of at least 1e-6 kg along the normal at the contact point [0.5, 0.2, 0.0] m (its \
         principal moments [1e-310, 1e-310, 1e-310] kg·m² are too small to invert)",
    );
}

/// Issue 15 item 19: the unit of a law's stiffness carries the law's own exponent
/// (`N/m^1.5` for `n = 1.5`), not the generic `N/m^n`.
#[test]
fn law_units_carry_the_law_s_exponent() {
    const HERTZ: &str = "problems/hertz-geometry.json";
    for (args, line) in [
        (
            vec!["simulate", "--problem", HERTZ, "--contact-law", "hertz:-1"],
            "vmitune: contact.law.hertz.stiffness = -1: expected a finite number in [1e-6, \
             1e16] N/m^1.5",
        ),
        (
            vec![
                "simulate",
                "--problem",
                HERTZ,
                "--contact-law",
                "hertz:-1:2",
            ],
            "vmitune: contact.law.hertz.stiffness = -1: expected a finite number in [1e-6, \
             1e16] N/m^2",
        ),
        (
            vec![
                "recommend",
                "--problem",
                HERTZ,
                "--contact-damping-range",
                "1:2",
                "--quiet",
            ],
            "vmitune: contact_damping_range = 1:2: expected no damping range beside \
             contact.law = hunt_crossley: the law's damping is part of the law (give \
             contact.stiffness_range for its k, N/m^1.5)",
        ),
        (
            vec![
                "recommend",
                "--problem",
                HERTZ,
                "--contact-stiffness-range",
                "0:3e7",
                "--quiet",
            ],
            "vmitune: contact_stiffness_range.lo = 0: expected a finite number in [1e-6, 1e16] \
             N/m^1.5 (the contact law's stiffness k)",
        ),
        (
            vec!["simulate", "--problem", HERTZ, "--kc", "5"],
            "vmitune: --contact-stiffness = 5: expected no --contact-stiffness beside \
             contact.law = hunt_crossley: the law gives the whole contact force (with its own \
             stiffness, in N/m^1.5); give only one of them",
        ),
        (
            vec![
                "simulate",
                "--problem",
                HERTZ,
                "--contact-law",
                r#"{"general": {"stiffness": 1e7, "exponent": 1.5, "damping": -1,
                    "penetration_exponent": 1.5, "rate_exponent": 1}}"#,
            ],
            "vmitune: contact.law.general.damping = -1: expected a finite number in [0, 1e16] \
             N·s/m^2.5",
        ),
    ] {
        assert_line(&args, line);
    }
}

// ---- The gripper (docs/physics.md section 10): the `grasp` section and its flags. ----

/// A valid gripper, as flags.
const GRASP_FLAGS: &[&str] = &["--closing-time", "0.5", "--capture-depth", "0.02"];

/// One bad gripper: its flags (over [`GRASP_FLAGS`]: a flag given here replaces the
/// valid one) and the same as a `grasp` section (over a valid one), the field the line
/// must name, the value it must show and what it must say is expected.
struct GraspRow {
    flags: &'static [&'static str],
    section: Value,
    field: &'static str,
    value: &'static str,
    expected: &'static str,
}

/// `GRASP_FLAGS` with `flags` replacing or added to them.
fn grasp_flags(flags: &[&'static str]) -> Vec<&'static str> {
    let mut a: Vec<&str> = GRASP_FLAGS.to_vec();
    for c in flags.chunks(2) {
        match a.iter().position(|x| *x == c[0]) {
            Some(i) => a[i + 1] = c[1],
            None => a.extend(c),
        }
    }
    a
}

/// A problem file (`base`, with `section` as its `grasp`) written to `dir`.
fn with_grasp(dir: &TempDir, base: &str, section: &Value) -> String {
    let mut f: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join(base)).unwrap()).unwrap();
    f["grasp"] = section.clone();
    dir.write("grasp.json", &f.to_string())
}

fn grasp_rows() -> Vec<GraspRow> {
    let ok = |extra: Value| {
        let mut s = json!({"closing_time": 0.5, "capture_depth": 0.02});
        for (k, v) in extra.as_object().unwrap() {
            s[k] = v.clone();
        }
        s
    };
    let time = "expected a finite number in (0, 1e7] s";
    let depth = "expected a finite number in (0, 1e3] m";
    let mut rows = Vec::new();
    for v in ["-1", "0", "-0.5", "1e8"] {
        rows.push(GraspRow {
            flags: Box::leak(Box::new(["--closing-time", v])),
            section: ok(json!({"closing_time": v.parse::<f64>().unwrap()})),
            field: "grasp.closing_time",
            value: v,
            expected: time,
        });
    }
    for v in ["0", "-1", "-1e-3", "1e6"] {
        rows.push(GraspRow {
            flags: Box::leak(Box::new(["--capture-depth", v])),
            section: ok(json!({"capture_depth": v.parse::<f64>().unwrap()})),
            field: "grasp.capture_depth",
            value: v,
            expected: depth,
        });
    }
    for v in ["-1", "-1e-9", "1e8"] {
        rows.push(GraspRow {
            flags: Box::leak(Box::new(["--grasp-latency", v])),
            section: ok(json!({"latency": v.parse::<f64>().unwrap()})),
            field: "grasp.latency",
            value: v,
            expected: "expected a finite number in [0, 1e7] s",
        });
    }
    for v in ["0", "-1", "1e4"] {
        rows.push(GraspRow {
            flags: Box::leak(Box::new(["--max-catch-speed", v])),
            section: ok(json!({"max_catch_speed": v.parse::<f64>().unwrap()})),
            field: "grasp.max_catch_speed",
            value: v,
            expected: "expected a finite number in (0, 1e3] m/s",
        });
    }
    for v in ["-1", "-1e-3", "101"] {
        rows.push(GraspRow {
            flags: Box::leak(Box::new(["--time-margin", v])),
            section: ok(json!({"time_margin": v.parse::<f64>().unwrap()})),
            field: "grasp.time_margin",
            value: v,
            expected: "expected a finite number in [0, 100] (dimensionless)",
        });
    }
    // A closing-time range whose low end is not positive (its middle is: see the
    // ignored test below for a middle that is not).
    for (r, lo, hi) in [("0:1", "0", 1.0), ("-0.5:1", "-0.5", 1.0)] {
        rows.push(GraspRow {
            flags: Box::leak(Box::new(["--closing-time-range", r])),
            section: json!({"capture_depth": 0.02, "closing_time_range": [lo.parse::<f64>().unwrap(), hi]}),
            field: "grasp.closing_time_range",
            value: lo,
            expected: time,
        });
    }
    // The same range with the closing time given: the range's end is still refused.
    rows.push(GraspRow {
        flags: &["--closing-time-range", "-1:1"],
        section: ok(json!({"closing_time_range": [-1, 1]})),
        field: "grasp.closing_time_range",
        value: "-1",
        expected: time,
    });
    // A closing time outside its range.
    for (t, r, lo, hi) in [("2", "0.1:1", 0.1, 1.0), ("0.05", "0.1:1", 0.1, 1.0)] {
        rows.push(GraspRow {
            flags: Box::leak(Box::new(["--closing-time", t, "--closing-time-range", r])),
            section: ok(
                json!({"closing_time": t.parse::<f64>().unwrap(), "closing_time_range": [lo, hi]}),
            ),
            field: "grasp.closing_time",
            value: t,
            expected: "expected a value inside its range [0.1, 1]",
        });
    }
    rows
}

/// Every grasp value out of its range is refused with one line naming the field, the
/// value and what is expected (exit 2, nothing on stdout), as a flag of simulate and
/// validate and as a key of the problem file's `grasp` section for simulate and recommend.
#[test]
fn grasp_values_are_refused_as_flags_and_as_keys() {
    let dir = TempDir::new("grasp-values");
    let (mut f_, mut n) = (Failures::default(), 0);
    let mut check = |args: &[&str], row: &GraspRow| {
        n += 1;
        match check_bad(args, &[row.field], &forms(row.value)) {
            Ok(line) if !line.contains(row.expected) => {
                f_.0.push(format!("{args:?}: {line:?} lacks {:?}", row.expected))
            }
            Ok(_) => {}
            Err(e) => f_.0.push(e),
        }
    };
    for row in grasp_rows() {
        let flags = grasp_flags(row.flags);
        for base in [base_args(Cmd::Simulate), base_args(Cmd::Validate)] {
            check(&[&base[..], &flags[..]].concat(), &row);
        }
        // `--flag=VALUE` too.
        let joined: Vec<String> = row
            .flags
            .chunks(2)
            .map(|c| format!("{}={}", c[0], c[1]))
            .collect();
        let mut a = base_args(Cmd::Simulate);
        let given: Vec<&str> = row.flags.iter().step_by(2).copied().collect();
        for c in GRASP_FLAGS.chunks(2) {
            if !given.contains(&c[0]) {
                a.extend(c);
            }
        }
        a.extend(joined.iter().map(String::as_str));
        check(&a, &row);
        for (cmd, base) in [("simulate", FIG5), ("recommend", TARGET)] {
            let path = with_grasp(&dir, base, &row.section);
            check(&[cmd, "--problem", &path], &row);
        }
    }
    f_.assert_none(n);
}

/// NaN, infinities and numbers beyond an `f64` are refused for every grasp flag, and
/// `1e999` for every grasp key, naming the field.
#[test]
fn grasp_non_finite_values_are_refused() {
    let (mut f_, mut n) = (Failures::default(), 0);
    for (flag, field) in [
        ("--closing-time", "grasp.closing_time"),
        ("--capture-depth", "grasp.capture_depth"),
        ("--grasp-latency", "grasp.latency"),
        ("--max-catch-speed", "grasp.max_catch_speed"),
        ("--time-margin", "grasp.time_margin"),
    ] {
        for v in ["NaN", "nan", "inf", "-inf", "1e300", "-1e300", "1e999"] {
            let a = [&base_args(Cmd::Simulate)[..], &grasp_flags(&[flag, v])[..]].concat();
            n += 1;
            let mut values = forms(v);
            values.push("inf".into());
            f_.check(&a, &[field], &values);
        }
    }
    let dir = TempDir::new("grasp-overflow");
    for key in [
        "closing_time",
        "capture_depth",
        "latency",
        "max_catch_speed",
        "time_margin",
    ] {
        for text in ["1e999", "-1e999"] {
            let s = json!({"closing_time": 0.5, "capture_depth": 0.02, key: 7})
                .to_string()
                .replace(&format!("\"{key}\":7"), &format!("\"{key}\":{text}"));
            let mut f: Value =
                serde_json::from_str(&std::fs::read_to_string(root().join(FIG5)).unwrap()).unwrap();
            f["grasp"] = json!("@");
            let path = dir.write("o.json", &f.to_string().replace("\"@\"", &s));
            n += 1;
            f_.check(
                &["simulate", "--problem", &path],
                &[&format!("grasp.{key}")],
                &strings(&[text]),
            );
        }
    }
    f_.assert_none(n);
}

/// A gripper needs both its closing time and its capture depth: given one (or only a
/// latency, speed or margin), the line says which is missing and how to give it.
#[test]
fn a_grasp_without_closing_time_or_capture_depth_names_the_missing_one() {
    let dir = TempDir::new("grasp-missing");
    let time = "grasp.closing_time is missing: give --closing-time or \"grasp.closing_time\" in the problem file";
    let depth = "grasp.capture_depth is missing: give --capture-depth or \"grasp.capture_depth\" in the problem file";
    let (mut f_, mut n) = (Failures::default(), 0);
    let mut expect = |args: &[&str], line: &str| {
        n += 1;
        match check_bad(args, &["is missing"], &strings(&["grasp."])) {
            Ok(l) if l != format!("vmitune: {line}") => f_.0.push(format!("{args:?}: {l:?}")),
            Ok(_) => {}
            Err(e) => f_.0.push(e),
        }
    };
    for (flags, line) in [
        (vec!["--closing-time", "0.5"], depth),
        (vec!["--capture-depth", "0.02"], time),
        (vec!["--closing-time-range", "0.4:0.6"], depth),
        (vec!["--grasp-latency", "0.1"], time),
        (vec!["--max-catch-speed", "1"], time),
        (vec!["--time-margin", "0.5"], time),
    ] {
        // paper-target.json has a grasp section of its own: a copy without it.
        let target = common::cli::without_grasp(&dir, TARGET, "target-without-grasp.json");
        let validate = vec!["validate", "--problem", &target, "--design", DESIGN];
        for base in [base_args(Cmd::Simulate), validate] {
            expect(&[&base[..], &flags[..]].concat(), line);
        }
    }
    for (section, line) in [
        (json!({"closing_time": 0.5}), depth),
        (json!({"capture_depth": 0.02}), time),
        (json!({"closing_time_range": [0.4, 0.6]}), depth),
        (json!({"latency": 0.1, "capture_depth": 0.02}), time),
        (json!({}), time),
    ] {
        for (cmd, base) in [("simulate", FIG5), ("recommend", TARGET)] {
            let path = with_grasp(&dir, base, &section);
            expect(&[cmd, "--problem", &path], line);
        }
    }
    // The flag completes the file's section, and the file the flag.
    let path = with_grasp(&dir, FIG5, &json!({"closing_time": 0.5}));
    let r = run(&["simulate", "--problem", &path, "--capture-depth", "0.02"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    f_.assert_none(n);
}

/// `grasp` refuses unknown keys (a misspelt key is not silently ignored) and anything but
/// an object, naming the key.
#[test]
fn unknown_keys_and_wrong_types_in_the_grasp_section() {
    let dir = TempDir::new("grasp-unknown");
    let (mut f_, mut n) = (Failures::default(), 0);
    for key in [
        "colour",
        "closing",
        "closingtime",
        "Closing_time",
        "depth",
        "grasp_latency",
        "time margin",
    ] {
        let path = with_grasp(
            &dir,
            FIG5,
            &json!({"closing_time": 0.5, "capture_depth": 0.02, key: 1}),
        );
        for cmd in ["simulate", "recommend"] {
            n += 1;
            match check_bad(
                &[cmd, "--problem", &path],
                &[&format!("grasp.{key}")],
                &strings(&[key]),
            ) {
                Ok(l) if !l.contains("unknown field") => f_.0.push(l),
                Ok(_) => {}
                Err(e) => f_.0.push(e),
            }
        }
    }
    for (section, shown) in [
        (json!([0.5, 0.02]), "array"),
        (json!(5), "5"),
        (json!("0.5"), "0.5"),
        (json!(true), "true"),
        (json!({"closing_time": "0.5", "capture_depth": 0.02}), "0.5"),
        (
            json!({"closing_time": 0.5, "capture_depth": [0.02]}),
            "sequence",
        ),
        (
            json!({"closing_time": 0.5, "capture_depth": 0.02, "closing_time_range": [1, 0.5]}),
            "[1, 0.5]",
        ),
        (
            json!({"closing_time": 0.5, "capture_depth": 0.02, "closing_time_range": [1]}),
            "1",
        ),
        (
            json!({"closing_time": 0.5, "capture_depth": 0.02, "closing_time_range": "0.4:0.6"}),
            "0.4:0.6",
        ),
    ] {
        let path = with_grasp(&dir, FIG5, &section);
        n += 1;
        f_.check(
            &["simulate", "--problem", &path],
            &["grasp"],
            &strings(&[shown]),
        );
    }
    f_.assert_none(n);
}

/// `--closing-time-range` that does not parse is refused by the argument parser, naming
/// the flag and the text.
#[test]
fn malformed_closing_time_ranges_on_the_command_line() {
    let (mut f_, mut n) = (Failures::default(), 0);
    for v in [
        "1:0.5", ":5", "5:", ":", "5", "a:b", "1:b", "nan:1", "1:inf", "1:2:3", "",
    ] {
        let a = [
            &base_args(Cmd::Simulate)[..],
            &["--capture-depth", "0.02", "--closing-time-range", v],
        ]
        .concat();
        n += 1;
        f_.check(&a, &["--closing-time-range"], &strings(&[v]));
    }
    f_.assert_none(n);
}

/// DEFECT (src/problem.rs, `ProblemFile::grasp`, 917d4eb): a closing-time range is given
/// its middle as the closing time, and that middle is validated (as `grasp.closing_time`)
/// before the range's ends are. A range whose middle is out of `(0, 1e7]` is refused
/// naming `grasp.closing_time` and a value the user never typed, not the range and its
/// bad end: `--closing-time-range -1:1` says `grasp.closing_time = 0`, `-1:0.5` says
/// `grasp.closing_time = -0.25`, `0.1:1e300` says `grasp.closing_time = 5e299` (the same
/// from a file's `grasp.closing_time_range`). Kept failing until src/ is fixed.
#[test]
fn a_bad_closing_time_range_is_named_as_the_range() {
    let dir = TempDir::new("grasp-range-middle");
    let (mut f_, mut n) = (Failures::default(), 0);
    for (r, lo, hi, bad) in [
        ("-1:1", -1.0, 1.0, "-1"),
        ("-1:0.5", -1.0, 0.5, "-1"),
        ("0.1:1e300", 0.1, 1e300, "1e300"),
    ] {
        let a = [
            &base_args(Cmd::Simulate)[..],
            &["--capture-depth", "0.02", "--closing-time-range", r],
        ]
        .concat();
        n += 1;
        f_.check(&a, &["grasp.closing_time_range"], &forms(bad));
        let path = with_grasp(
            &dir,
            FIG5,
            &json!({"capture_depth": 0.02, "closing_time_range": [lo, hi]}),
        );
        n += 1;
        f_.check(
            &["simulate", "--problem", &path],
            &["grasp.closing_time_range"],
            &forms(bad),
        );
    }
    f_.assert_none(n);
}

/// The gripper rows of docs/errors.md, line for line.
#[test]
fn the_gripper_rows_of_errors_md() {
    let base = ["simulate", "--problem", FIG5];
    for (flags, line) in [
        (
            &["--closing-time", "0", "--capture-depth", "0.02"][..],
            "vmitune: grasp.closing_time = 0: expected a finite number in (0, 1e7] s",
        ),
        (
            &["--closing-time", "0.5"][..],
            "vmitune: grasp.capture_depth is missing: give --capture-depth or \"grasp.capture_depth\" in the problem file",
        ),
        (
            &["--closing-time", "0.5", "--capture-depth", "-1"][..],
            "vmitune: grasp.capture_depth = -1: expected a finite number in (0, 1e3] m",
        ),
        (
            &[
                "--closing-time",
                "0.5",
                "--capture-depth",
                "0.02",
                "--time-margin",
                "-1",
            ][..],
            "vmitune: grasp.time_margin = -1: expected a finite number in [0, 100] (dimensionless)",
        ),
        (
            &[
                "--closing-time",
                "0.7",
                "--closing-time-range",
                "0.4:0.6",
                "--capture-depth",
                "0.02",
            ][..],
            "vmitune: grasp.closing_time = 0.7: expected a value inside its range [0.4, 0.6]",
        ),
    ] {
        assert_line(&[&base[..], flags].concat(), line);
    }
}

//! Every flag of every subcommand, called once with a valid value (issue 15: the stack
//! overflow of `plot map --y-range 1:1000` and the panic of `plot fig5 --values` were in
//! flags no test had called), and the regressions of issue 15's items 5, 6 and 12.

mod common;
use common::cli::{Run, run_with_timeout};
use common::tempdir::TempDir;

use std::time::Duration;

const FIG5: &str = "problems/paper-fig5.json";
const TIMEOUT: Duration = Duration::from_secs(120);

fn run(args: &[&str]) -> Run {
    run_with_timeout(args, TIMEOUT)
}

/// Exit 0 and no panic, or the failure as text.
fn check_ok(args: &[String]) -> Result<(), String> {
    let r = run_with_timeout(args, TIMEOUT);
    if r.stderr.contains("panicked") || r.stderr.contains("overflow") || r.code != Some(0) {
        return Err(format!("{args:?}: exit {:?}\n{}", r.code, r.stderr));
    }
    Ok(())
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

/// Item 5: log ticks of the map's axes recursed forever on ranges of about 3 decades.
#[test]
fn plot_map_log_ranges_of_three_decades_end() {
    let dir = TempDir::new("map-ranges");
    let out = dir.path("m.svg");
    for range in ["1:1000", "1:500", "2:2000", "0.1:100", "10:10000"] {
        for axis in ["--x-range", "--y-range"] {
            let args = strings(&[
                "plot",
                "map",
                "--problem",
                FIG5,
                "--resolution",
                "3",
                axis,
                range,
                "--out",
                &out,
            ]);
            check_ok(&args).unwrap();
        }
    }
}

/// Item 6: `plot fig5 --values` panicked in clap (a `Vec<f64>` taken for many values).
#[test]
fn plot_fig5_values_do_not_panic() {
    let dir = TempDir::new("fig5-values");
    let out = dir.path("f.svg");
    for values in ["0.5,1,3,5,10", "1", "2,4"] {
        check_ok(&strings(&[
            "plot", "fig5", "--values", values, "--out", &out,
        ]))
        .unwrap();
        let svg = std::fs::read_to_string(&out).unwrap();
        assert!(svg.contains("<svg"));
    }
    let r = run(&["plot", "fig5", "--values", "1,x", "--out", &out]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
}

/// Item 12: a usage error shows clap's whole message (the missing arguments, the
/// suggestion), exit 2; a bad value stays one line.
#[test]
fn usage_errors_are_shown_whole() {
    for (args, wanted) in [
        (
            vec!["plot", "trace"],
            vec!["not provided", "--out <FILE.svg>"],
        ),
        (
            vec!["sweep", "--param", "mi"],
            vec!["not provided", "--from <X>", "--to <Y>", "--steps <N>"],
        ),
        (
            vec!["plot", "map"],
            vec!["not provided", "--out <FILE.svg>"],
        ),
        (
            vec!["simulate", "--hand-mas", "3"],
            vec!["--hand-mas", "similar argument exists: '--hand-mass'"],
        ),
        (vec!["simulat"], vec!["simulat", "simulate"]),
    ] {
        let r = run(&args);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert!(r.stdout.is_empty(), "{args:?}: {}", r.stdout);
        assert!(r.stderr.starts_with("vmitune: "), "{args:?}: {}", r.stderr);
        for w in wanted {
            assert!(r.stderr.contains(w), "{args:?}: {w:?} not in\n{}", r.stderr);
        }
    }
    let r = run(&["simulate", "--problem", FIG5, "--mi", "abc"]);
    assert_eq!(r.code, Some(2));
    assert_eq!(
        r.stderr,
        "vmitune: invalid value 'abc' for '--hand-mass <KG>': invalid float literal\n"
    );
}

/// Item 13: a flag that cannot change the result is refused (exit 2, one line naming
/// it and why), not accepted and ignored.
#[test]
fn flags_that_cannot_matter_are_refused() {
    let dir = TempDir::new("refused");
    let out = dir.path("x.svg");
    let target = "problems/paper-target.json";
    let rows: Vec<(Vec<&str>, &str)> = vec![
        // Without --scale every row sets the swept parameter: its own flag.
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
                "2",
                "--steps",
                "3",
                "--mi",
                "5",
            ],
            "--hand-mass",
        ),
        // The map draws the capture window's requirement, not the catch speed's.
        (
            vec![
                "plot",
                "map",
                "--problem",
                "problems/upper-stage-1500kg.json",
                "--resolution",
                "3",
                "--max-catch-speed",
                "0.0001",
                "--out",
                &out,
            ],
            "--max-catch-speed",
        ),
        (
            vec!["recommend", "--problem", target, "--mi", "3"],
            "--hand-mass",
        ),
        (
            vec!["recommend", "--problem", target, "--hand-stiffness", "3"],
            "--hand-stiffness",
        ),
        (
            vec![
                "validate",
                "--problem",
                target,
                "--design",
                "10,300,50",
                "--grid",
                "5",
            ],
            "--grid",
        ),
        (
            vec![
                "validate",
                "--problem",
                target,
                "--design",
                "10,300,50",
                "--objective",
                "min-force",
            ],
            "--objective",
        ),
        (
            vec![
                "validate",
                "--problem",
                target,
                "--design",
                "10,300,50",
                "--di",
                "3",
            ],
            "--hand-damping",
        ),
        (
            vec![
                "validate",
                "--problem",
                target,
                "--design",
                "10,300,50",
                "--max-natural-frequency",
                "3",
            ],
            "--max-natural-frequency",
        ),
        (
            vec!["plot", "fig9", "--di", "3", "--out", &out],
            "--hand-damping",
        ),
        (
            vec!["plot", "fig10", "--hand-damping", "3", "--out", &out],
            "--hand-damping",
        ),
        (
            vec![
                "plot",
                "trace",
                "--problem",
                FIG5,
                "--restitution",
                "0.5",
                "--out",
                &out,
            ],
            "--restitution",
        ),
        (
            vec!["plot", "fig5", "--restitution", "0.5", "--out", &out],
            "--restitution",
        ),
        (
            vec![
                "plot",
                "trace",
                "--problem",
                FIG5,
                "--closing-time",
                "0.5",
                "--capture-depth",
                "0.02",
                "--time-margin",
                "3",
                "--out",
                &out,
            ],
            "--time-margin",
        ),
        (
            vec!["plot", "fig6", "--restitution", "0.5", "--out", &out],
            "--restitution",
        ),
        (
            vec![
                "plot",
                "map",
                "--problem",
                FIG5,
                "--x-range",
                "1:10",
                "--mi",
                "3",
                "--out",
                &out,
            ],
            "--hand-mass",
        ),
        (
            vec![
                "plot",
                "map",
                "--problem",
                FIG5,
                "--design",
                "1,2,3",
                "--ki",
                "3",
                "--out",
                &out,
            ],
            "--hand-stiffness",
        ),
    ];
    for (args, flag) in rows {
        let r = run(&args);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert!(r.stdout.is_empty(), "{args:?}");
        assert!(r.stderr.contains(flag), "{args:?}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{args:?}: {}", r.stderr);
        assert!(
            !std::path::Path::new(&out).exists(),
            "{args:?} wrote the plot"
        );
    }
    // The refused flags are not in those subcommands' help.
    for (sub, flags) in [
        (vec!["recommend", "--help"], vec!["--hand-mass ", "--mi"]),
        (
            vec!["validate", "--help"],
            vec!["--grid", "--objective", "--hand-mass "],
        ),
    ] {
        let r = run(&sub);
        for f in flags {
            assert!(!r.stdout.contains(f), "{sub:?} lists {f}");
        }
    }
}

/// A positive `--samples` or `validate --sweep-points` on a problem without an
/// uncertainty range has nothing to draw or sweep: the run is the same as without it, and
/// a warning says so (where `--seed` has nothing to seed and is refused).
#[test]
fn a_sample_budget_with_nothing_to_draw_is_taken_with_a_warning() {
    let target = "problems/paper-target.json";
    let validate = [
        "validate",
        "--problem",
        target,
        "--design",
        "10,300,50",
        "--json",
    ];
    let plain = run(&validate);
    assert_eq!(plain.code, Some(0), "{}", plain.stderr);
    assert!(!plain.stderr.contains("warning"), "{}", plain.stderr);
    let no_range = "the problem has no uncertainty range (target mass, approach speed, \
                    contact stiffness or damping, closing time)";
    let budget = run(&[&validate[..], &["--samples", "500", "--sweep-points", "11"]].concat());
    assert_eq!(budget.code, Some(0), "{}", budget.stderr);
    assert_eq!(budget.stdout, plain.stdout);
    assert_eq!(
        budget.stderr,
        format!(
            "vmitune: warning: --samples 500: no Monte Carlo sample is drawn: {no_range}\n\
             vmitune: warning: --sweep-points 11: no range is swept: {no_range}\n"
        )
    );
    // A count of 0 asks for what happens anyway: no warning.
    let zero = run(&[&validate[..], &["--samples", "0", "--sweep-points", "0"]].concat());
    assert_eq!(zero.code, Some(0), "{}", zero.stderr);
    assert_eq!(zero.stdout, plain.stdout);
    assert!(zero.stderr.is_empty(), "{}", zero.stderr);
    let r = run(&[
        "recommend",
        "--problem",
        target,
        "--grid",
        "4",
        "--samples",
        "5",
        "--json",
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(
        r.stderr,
        format!("vmitune: warning: --samples 5: no Monte Carlo sample is drawn: {no_range}\n")
    );
    // With a range the budget is spent, without a warning.
    let r = run(&[
        &validate[..],
        &["--samples", "5", "--target-mass-range", "45:55"],
    ]
    .concat());
    assert!(matches!(r.code, Some(0 | 1)), "{}", r.stderr);
    assert!(!r.stderr.contains("warning"), "{}", r.stderr);
}

/// Item 14: `simulate --report R.json` and `--design MI,DI,KI` run the report's or the
/// design's hand, the same run as the hand's flags; `plot trace` takes them too.
#[test]
fn simulate_and_trace_take_a_report_or_a_design() {
    let dir = TempDir::new("sim-report");
    let report = dir.path("r.json");
    let target = "problems/paper-target.json";
    let r = run(&[
        "recommend",
        "--problem",
        target,
        "--grid",
        "6",
        "--samples",
        "0",
        "--quiet",
        "--output",
        &report,
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let rec = &v["recommended"];
    let hand: Vec<String> = ["hand_mass", "hand_damping", "hand_stiffness"]
        .iter()
        .map(|k| format!("{:?}", rec[k].as_f64().unwrap()))
        .collect();
    let by_flags = run(&[
        "simulate",
        "--problem",
        target,
        "--mi",
        &hand[0],
        "--di",
        &hand[1],
        "--ki",
        &hand[2],
        "--json",
    ]);
    assert_eq!(by_flags.code, Some(0), "{}", by_flags.stderr);
    let design = hand.join(",");
    for args in [
        vec!["simulate", "--report", &report, "--json"],
        vec![
            "simulate",
            "--report",
            &report,
            "--problem",
            target,
            "--json",
        ],
        vec![
            "simulate",
            "--problem",
            target,
            "--design",
            &design,
            "--json",
        ],
    ] {
        let r = run(&args);
        assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
        assert_eq!(r.stdout, by_flags.stdout, "{args:?}");
    }
    let svg = dir.path("t.svg");
    let r = run(&["plot", "trace", "--report", &report, "--out", &svg]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    // With the hand's flags, or both sources: a usage error.
    for args in [
        vec!["simulate", "--report", &report, "--mi", "3"],
        vec![
            "simulate",
            "--problem",
            target,
            "--design",
            &design,
            "--report",
            &report,
        ],
        vec!["simulate", "--problem", target, "--design", "1,2"],
    ] {
        let r = run(&args);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
    }
}

#[test]
fn completions_for_each_shell() {
    for shell in ["bash", "zsh", "fish"] {
        let r = run(&["completions", shell]);
        assert_eq!(r.code, Some(0), "{shell}: {}", r.stderr);
        for word in [
            "recommend",
            "validate",
            "template",
            "cases-csv",
            "hand-mass",
        ] {
            assert!(r.stdout.contains(word), "{shell}: {word} missing");
        }
    }
    assert_eq!(run(&["completions", "tcsh"]).code, Some(2));
}

/// The subcommands, as their help names them, with the plot kinds.
const SUBCOMMANDS: &[&[&str]] = &[
    &["simulate"],
    &["sweep"],
    &["recommend"],
    &["validate"],
    &["plot", "trace"],
    &["plot", "fig5"],
    &["plot", "fig6"],
    &["plot", "fig9"],
    &["plot", "fig10"],
    &["plot", "map"],
    &["template"],
    &["completions"],
];

/// The example lines of a subcommand's `--help` (clap `after_help`).
fn examples(sub: &[&str]) -> Vec<String> {
    let mut args = sub.to_vec();
    args.push("--help");
    let r = run(&args);
    assert_eq!(r.code, Some(0), "{args:?}");
    let (_, tail) = r
        .stdout
        .split_once("Examples:\n")
        .unwrap_or_else(|| panic!("{sub:?}: no examples in --help"));
    tail.lines()
        .map(str::trim)
        .filter(|l| l.starts_with("vmitune "))
        .map(|l| l.split("  #").next().unwrap().trim().to_string())
        .collect()
}

/// Every example of every `--help` runs (exit 0), in a scratch directory that sees the
/// shipped problems, after a `report.json` has been made for the examples that read one.
#[test]
fn every_help_example_runs() {
    let dir = TempDir::new("examples");
    let root = common::cli::root();
    std::os::unix::fs::symlink(root.join("problems"), dir.0.join("problems")).unwrap();
    let sh = |line: &str| {
        let o = std::process::Command::new("sh")
            .arg("-c")
            .arg(line)
            .current_dir(&dir.0)
            .env(
                "PATH",
                format!(
                    "{}:{}",
                    std::path::Path::new(common::cli::BIN)
                        .parent()
                        .unwrap()
                        .display(),
                    std::env::var("PATH").unwrap_or_default()
                ),
            )
            .env("HOME", &dir.0)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(
            o.status.success() && !err.contains("panicked"),
            "{line}: {err}"
        );
    };
    sh(
        "vmitune recommend --problem problems/upper-stage-1500kg.json --grid 8 --samples 20 --quiet --output report.json",
    );
    for d in [
        ".local/share/bash-completion/completions",
        ".zfunc",
        ".config/fish/completions",
    ] {
        std::fs::create_dir_all(dir.0.join(d)).unwrap();
    }
    let mut n = 0;
    for sub in SUBCOMMANDS {
        let lines = examples(sub);
        assert!(!lines.is_empty(), "{sub:?}: no examples");
        for line in lines {
            // Keep the map examples small; everything else runs as printed.
            let line = if line.contains("plot map") && !line.contains("--resolution") {
                format!("{line} --resolution 8")
            } else {
                line.replace("--resolution 40", "--resolution 8")
            };
            sh(&line.replace("~", "$HOME"));
            n += 1;
        }
    }
    assert!(n >= 20, "{n} examples");
}

/// One valid value for a flag of a subcommand: `(flag, value, extra args)`; a value
/// `None` is a switch. `{dir}` in a value is the test's scratch directory, `{report}` a
/// recommend report made there first.
type Row = (&'static str, Option<&'static str>, &'static [&'static str]);

const TARGET: &str = "problems/paper-target.json";
const DESIGN: &str = "21.033147932215247,867.2341902765673,1820.8404281654748";

/// The scenario flags of the subcommands that run a given hand.
const SCENARIO_ROWS: &[Row] = &[
    ("--hand-mass", Some("12"), &[]),
    ("--hand-damping", Some("250"), &[]),
    ("--hand-stiffness", Some("40"), &[]),
    ("--target-mass", Some("55"), &[]),
    ("--approach-speed", Some("0.12"), &[]),
    ("--contact-stiffness", Some("40000"), &[]),
    ("--contact-damping", Some("20"), &[]),
    ("--contact-law", Some("linear:50000:30"), &[]),
    ("--separation", Some("force"), &[]),
    ("--restitution", Some("0.9"), &[]),
    ("--equilibrium-velocity", Some("0.01"), &[]),
    ("--horizon", Some("50"), &[]),
    ("--max-contacts", Some("50"), &[]),
    ("--quiet", None, &[]),
];

/// The gripper's flags (docs/physics.md section 10) of the subcommands that model the
/// capture: simulate, recommend, validate, plot trace and plot map. A gripper needs both a
/// closing time and a capture depth, so each row brings the other.
const GRASP_ROWS: &[Row] = &[
    ("--closing-time", Some("0.5"), &["--capture-depth", "0.02"]),
    ("--capture-depth", Some("0.02"), &["--closing-time", "0.5"]),
    (
        "--grasp-latency",
        Some("0.1"),
        &["--closing-time", "0.5", "--capture-depth", "0.02"],
    ),
    (
        "--max-catch-speed",
        Some("1"),
        &["--closing-time", "0.5", "--capture-depth", "0.02"],
    ),
    (
        "--closing-time-range",
        Some("0.4:0.6"),
        &["--closing-time", "0.5", "--capture-depth", "0.02"],
    ),
    (
        "--time-margin",
        Some("0.5"),
        &["--closing-time", "0.5", "--capture-depth", "0.02"],
    ),
];

/// The controller's flags (docs/physics.md section 11) of simulate, recommend and
/// validate: the realized hand needs a control rate, the servo both its bandwidth and
/// the arm's mass.
const CONTROLLER_ROWS: &[Row] = &[
    ("--control-rate", Some("500"), &[]),
    ("--control-delay", Some("1"), &["--control-rate", "500"]),
    (
        "--servo-bandwidth",
        Some("200"),
        &["--control-rate", "500", "--arm-mass", "5"],
    ),
    (
        "--arm-mass",
        Some("5"),
        &["--control-rate", "500", "--servo-bandwidth", "200"],
    ),
    ("--control-phase", Some("0.5"), &["--control-rate", "500"]),
];

/// The controller's flags of recommend and validate, on the paper's target without its
/// grasp, at 2 kHz (the paper's design keeps the margin there).
const DESIGN_CONTROLLER_ROWS: &[Row] = &[
    (
        "--control-rate",
        Some("2000"),
        &["--problem", "{dir}/target-no-grasp.json"],
    ),
    (
        "--control-delay",
        Some("1"),
        &[
            "--problem",
            "{dir}/target-no-grasp.json",
            "--control-rate",
            "2000",
        ],
    ),
    (
        "--servo-bandwidth",
        Some("2000"),
        &[
            "--problem",
            "{dir}/target-no-grasp.json",
            "--control-rate",
            "2000",
            "--arm-mass",
            "5",
        ],
    ),
    (
        "--arm-mass",
        Some("5"),
        &[
            "--problem",
            "{dir}/target-no-grasp.json",
            "--control-rate",
            "2000",
            "--servo-bandwidth",
            "2000",
        ],
    ),
    (
        "--control-phase",
        Some("0.5"),
        &[
            "--problem",
            "{dir}/target-no-grasp.json",
            "--control-rate",
            "2000",
        ],
    ),
];

/// The target and contact flags of recommend and validate (no hand: they refuse it).
const DESIGN_SCENARIO_ROWS: &[Row] = &[
    ("--problem", Some(TARGET), &[]),
    ("--target-mass", Some("55"), &[]),
    ("--approach-speed", Some("0.12"), &[]),
    ("--contact-stiffness", Some("40000"), &[]),
    ("--contact-damping", Some("20"), &[]),
    ("--contact-law", Some("linear:50000:30"), &[]),
    ("--separation", Some("force"), &[]),
    ("--restitution", Some("0.9"), &[]),
    ("--equilibrium-velocity", Some("0.01"), &[]),
    ("--horizon", Some("50"), &[]),
    ("--max-contacts", Some("50"), &[]),
    ("--quiet", None, &[]),
    ("--target-mass-range", Some("45:55"), &[]),
    ("--approach-speed-range", Some("0.08:0.12"), &[]),
    ("--contact-stiffness-range", Some("40000:60000"), &[]),
    ("--contact-damping-range", Some("20:40"), &[]),
    ("--max-stroke", Some("1"), &[]),
    ("--max-peak-force", Some("10000"), &[]),
    ("--margin", Some("0.03"), &[]),
    // Samples are drawn only from a range (else a positive count is refused).
    ("--samples", Some("5"), &["--target-mass-range", "45:55"]),
    // A seed matters only when samples are drawn from a range (else it is refused).
    (
        "--seed",
        Some("3"),
        &["--target-mass-range", "45:55", "--samples", "2"],
    ),
    ("--json", None, &[]),
    ("--output", Some("{dir}/out.json"), &[]),
];

/// [`GRASP_ROWS`] but the row of `flag` (refused by that subcommand).
fn grasp_rows_but(flag: &str) -> Vec<Row> {
    GRASP_ROWS.iter().copied().filter(|r| r.0 != flag).collect()
}

/// Every subcommand: its base arguments (a valid run) and the rows beyond the shared
/// ones; a flag already in the base gets the row's value instead.
fn table() -> Vec<(Vec<&'static str>, Vec<Row>)> {
    let with =
        |shared: &[Row], own: &[Row]| -> Vec<Row> { shared.iter().chain(own).copied().collect() };
    let figure = |problem: &'static str| -> Vec<Row> {
        with(
            SCENARIO_ROWS,
            &[
                ("--problem", Some(problem), &[]),
                ("--out", Some("{dir}/f.svg"), &[]),
            ],
        )
    };
    let no_restitution = |rows: Vec<Row>| -> Vec<Row> {
        rows.into_iter()
            .filter(|r| r.0 != "--restitution")
            .collect()
    };
    let no_damping = |rows: Vec<Row>| -> Vec<Row> {
        rows.into_iter()
            .filter(|r| r.0 != "--hand-damping")
            .collect()
    };
    vec![
        (
            vec!["simulate", "--problem", FIG5],
            with(
                &with(&with(SCENARIO_ROWS, GRASP_ROWS), CONTROLLER_ROWS),
                &[
                    (
                        "--problem",
                        Some(TARGET),
                        &["--mi", "10", "--di", "300", "--ki", "50"],
                    ),
                    ("--json", None, &[]),
                    ("--trace", Some("{dir}/t.csv"), &[]),
                    ("--trace-step", Some("0.01"), &["--trace", "{dir}/t.csv"]),
                    ("--design", Some("10,300,50"), &[]),
                    ("--report", Some("{report}"), &[]),
                ],
            ),
        ),
        (
            vec![
                "sweep",
                "--problem",
                FIG5,
                "--param",
                "ki",
                "--from",
                "10",
                "--to",
                "20",
                "--steps",
                "2",
            ],
            with(
                // The swept parameter's own flag is refused without --scale
                // (flags_that_cannot_matter_are_refused): --ki with another swept.
                &SCENARIO_ROWS
                    .iter()
                    .map(|&r| match r {
                        ("--hand-stiffness", v, _) => {
                            ("--hand-stiffness", v, &["--param", "mi"][..])
                        }
                        r => r,
                    })
                    .collect::<Vec<_>>(),
                &[
                    ("--problem", Some(FIG5), &[]),
                    ("--param", Some("mi"), &[]),
                    ("--from", Some("5"), &[]),
                    ("--to", Some("50"), &[]),
                    ("--steps", Some("3"), &[]),
                    ("--scale", None, &["--from", "1", "--to", "2"]),
                    ("--json", None, &[]),
                    ("--csv", None, &[]),
                ],
            ),
        ),
        (
            vec![
                "recommend",
                "--problem",
                TARGET,
                "--grid",
                "4",
                "--samples",
                "0",
            ],
            with(
                &with(
                    &with(DESIGN_SCENARIO_ROWS, GRASP_ROWS),
                    DESIGN_CONTROLLER_ROWS,
                ),
                &[
                    ("--hand-mass-range", Some("1:100"), &[]),
                    ("--hand-damping-range", Some("10:5000"), &[]),
                    ("--hand-stiffness-range", Some("1:5000"), &[]),
                    ("--max-natural-frequency", Some("50"), &[]),
                    ("--damping-ratio-range", Some("0.1:50"), &[]),
                    ("--objective", Some("min-force"), &[]),
                    ("--grid", Some("5"), &[]),
                    ("--html", Some("{dir}/r.html"), &[]),
                ],
            ),
        ),
        (
            vec![
                "validate",
                "--problem",
                TARGET,
                "--design",
                DESIGN,
                "--samples",
                "0",
                "--sweep-points",
                "0",
                "--margin",
                "0.02",
            ],
            with(
                &with(
                    &with(DESIGN_SCENARIO_ROWS, GRASP_ROWS),
                    DESIGN_CONTROLLER_ROWS,
                ),
                &[
                    ("--design", Some(DESIGN), &[]),
                    ("--report", Some("{report}"), &["--margin", "0.02"]),
                    // Only a range is swept (else a positive count is refused).
                    (
                        "--sweep-points",
                        Some("3"),
                        &["--target-mass-range", "45:55"],
                    ),
                    ("--cases-csv", Some("{dir}/c.csv"), &[]),
                ],
            ),
        ),
        (
            vec!["plot", "trace", "--problem", FIG5, "--out", "{dir}/t.svg"],
            no_restitution(with(
                &with(
                    &with(
                        &figure(FIG5),
                        // --time-margin: refused (flags_that_cannot_matter_are_refused).
                        &grasp_rows_but("--time-margin"),
                    ),
                    CONTROLLER_ROWS,
                ),
                &[
                    ("--until", Some("1"), &[]),
                    ("--design", Some("10,300,50"), &[]),
                    ("--report", Some("{report}"), &[]),
                ],
            )),
        ),
        (
            vec![
                "plot",
                "rate",
                "--problem",
                FIG5,
                "--control-rate",
                "500",
                "--steps",
                "3",
                "--out",
                "{dir}/r.svg",
            ],
            with(
                &with(&figure(FIG5), CONTROLLER_ROWS),
                &[
                    ("--design", Some("10,300,50"), &[]),
                    ("--report", Some("{report}"), &["--control-rate", "500"]),
                    ("--margin", Some("0.3"), &[]),
                    ("--from", Some("50"), &[]),
                    ("--to", Some("800"), &[]),
                    ("--steps", Some("4"), &[]),
                ],
            ),
        ),
        (
            vec!["plot", "fig5", "--out", "{dir}/f.svg", "--values", "1"],
            no_restitution(with(
                &figure(FIG5),
                &[("--values", Some("1,3"), &[]), ("--until", Some("2"), &[])],
            )),
        ),
        (
            vec!["plot", "fig6", "--out", "{dir}/f.svg", "--steps", "3"],
            no_restitution(with(
                &figure(FIG5),
                &[
                    ("--from", Some("0.5"), &[]),
                    ("--to", Some("2"), &[]),
                    ("--steps", Some("4"), &[]),
                ],
            )),
        ),
        (
            vec!["plot", "fig9", "--out", "{dir}/f.svg", "--steps", "3"],
            no_damping(with(
                &figure("problems/paper-fig9.json"),
                &[
                    ("--from", Some("10"), &[]),
                    ("--to", Some("50"), &[]),
                    ("--steps", Some("4"), &[]),
                ],
            )),
        ),
        (
            vec!["plot", "fig10", "--out", "{dir}/f.svg", "--steps", "3"],
            no_damping(with(
                &figure("problems/paper-fig10.json"),
                &[
                    ("--from", Some("10"), &[]),
                    ("--to", Some("50"), &[]),
                    ("--steps", Some("4"), &[]),
                ],
            )),
        ),
        (
            vec![
                "plot",
                "map",
                "--problem",
                FIG5,
                "--out",
                "{dir}/m.svg",
                "--resolution",
                "3",
            ],
            with(
                &with(
                    &figure(FIG5),
                    // --max-catch-speed: refused (flags_that_cannot_matter_are_refused).
                    &grasp_rows_but("--max-catch-speed"),
                ),
                &[
                    ("--x", Some("di"), &[]),
                    ("--y", Some("ki"), &[]),
                    ("--x-range", Some("1:100"), &[]),
                    ("--y-range", Some("1:1000"), &[]),
                    ("--resolution", Some("4"), &[]),
                    ("--design", Some("10,300,50"), &[]),
                    ("--margin", Some("0.1"), &[]),
                    ("--max-stroke", Some("0.1"), &[]),
                    ("--max-peak-force", Some("100"), &[]),
                    ("--max-natural-frequency", Some("5"), &[]),
                    ("--damping-ratio-range", Some("0.5:3"), &[]),
                    ("--hand-mass-range", Some("1:100"), &[]),
                    ("--hand-damping-range", Some("10:1000"), &[]),
                    ("--hand-stiffness-range", Some("1:100"), &[]),
                ],
            ),
        ),
        (vec!["template", "design"], vec![("--quiet", None, &[])]),
        (vec!["completions", "bash"], vec![("--quiet", None, &[])]),
    ]
}

/// The long flags a subcommand's `--help` lists (without --help and --version).
fn help_flags(sub: &[&str]) -> std::collections::BTreeSet<String> {
    let mut args = sub.to_vec();
    args.push("--help");
    let r = run(&args);
    assert_eq!(r.code, Some(0), "{args:?}");
    r.stdout
        .lines()
        .map(str::trim_start)
        .filter(|l| l.starts_with('-'))
        .filter_map(|l| {
            l.split([',', ' '])
                .find(|w| w.starts_with("--"))
                .map(str::to_string)
        })
        .filter(|f| f != "--help" && f != "--version")
        .collect()
}

/// The table covers every flag clap offers (a new flag without a row fails here), and
/// every row runs: exit 0, no panic. Items 5 and 6 were flags no test had called.
#[test]
fn every_flag_of_every_subcommand_runs() {
    let dir = TempDir::new("every-flag");
    let d = dir.0.to_str().unwrap().to_string();
    let report = dir.path("report.json");
    // The paper's target without its grasp: a controller refuses one (docs/physics.md
    // section 11).
    common::cli::without_grasp(&dir, TARGET, "target-no-grasp.json");
    let r = run(&[
        "recommend",
        "--problem",
        TARGET,
        "--grid",
        "6",
        "--samples",
        "0",
        "--quiet",
        "--output",
        &report,
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let fill = |s: &str| s.replace("{dir}", &d).replace("{report}", &report);
    let mut failures = Vec::new();
    let mut runs = 0;
    for (base, rows) in table() {
        let sub: Vec<&str> = base
            .iter()
            .take_while(|a| !a.starts_with('-'))
            .copied()
            .take(if base[0] == "plot" { 2 } else { 1 })
            .collect();
        let in_table: std::collections::BTreeSet<String> =
            rows.iter().map(|r| r.0.to_string()).collect();
        assert_eq!(
            in_table,
            help_flags(&sub),
            "{sub:?}: the table's flags (left) and --help's (right) differ"
        );
        for (flag, value, extra) in rows {
            let mut args: Vec<String> = base.iter().map(|a| fill(a)).collect();
            let extra: Vec<String> = extra.iter().map(|a| fill(a)).collect();
            // A flag of the base (or of the extras) takes the row's value instead.
            for (f, v) in std::iter::once((flag, value.map(fill)))
                .chain(extra.chunks(2).map(|c| (c[0].as_str(), c.get(1).cloned())))
            {
                match args.iter().position(|a| a == f) {
                    Some(i) if v.is_some() => args[i + 1] = v.unwrap(),
                    Some(_) => {}
                    None => {
                        args.push(f.to_string());
                        args.extend(v);
                    }
                }
            }
            // The given hand and --design/--report exclude each other.
            if ["--design", "--report"].contains(&flag) && sub[0] != "validate" {
                args = strip_hand_and(
                    &args,
                    if flag == "--design" {
                        "--report"
                    } else {
                        "--design"
                    },
                );
            }
            if flag == "--report" && sub[0] == "validate" {
                args = strip_hand_and(&args, "--design");
            }
            runs += 1;
            if let Err(e) = check_ok(&args) {
                failures.push(e);
            }
        }
    }
    assert!(runs >= 200, "only {runs} rows ran");
    assert!(
        failures.is_empty(),
        "{} of {runs} rows fail:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// `args` without the hand's flags and without `other` (and their values).
fn strip_hand_and(args: &[String], other: &str) -> Vec<String> {
    let drop = [
        "--mi",
        "--di",
        "--ki",
        "--hand-mass",
        "--hand-damping",
        "--hand-stiffness",
        other,
    ];
    let mut out = Vec::new();
    let mut i = 0;
    while i < args.len() {
        if drop.contains(&args[i].as_str()) {
            i += 2;
        } else {
            out.push(args[i].clone());
            i += 1;
        }
    }
    out
}

// ---- The gripper's flags (docs/physics.md section 10): each has its effect. ----

const GRASP: &[&str] = &["--closing-time", "0.5", "--capture-depth", "0.02"];

/// `simulate --problem FIG5 --json` with `args`, exit 0; its `capture` object.
#[track_caller]
fn capture(args: &[&str]) -> serde_json::Value {
    let mut a = vec!["simulate", "--problem", FIG5, "--json"];
    a.extend(args);
    let r = run(&a);
    assert_eq!(r.code, Some(0), "{a:?}: {}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    v["capture"].clone()
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number: {v}"))
}

/// `args` followed by `more`.
fn and<'a>(args: &[&'a str], more: &[&'a str]) -> Vec<&'a str> {
    args.iter().chain(more).copied().collect()
}

/// Without a grasp `capture` is null with its reason in the top-level `undefined`; with
/// `--closing-time` and `--capture-depth` it is the object, the values echoed.
#[test]
fn closing_time_and_capture_depth_make_the_capture() {
    let r = run(&["simulate", "--problem", FIG5, "--json"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert!(v["capture"].is_null(), "{}", v["capture"]);
    let why = v["undefined"]["capture"].as_str().unwrap();
    assert!(
        why.contains("--closing-time") && why.contains("--capture-depth"),
        "{why}"
    );

    let r = run(&and(&["simulate", "--problem", FIG5, "--json"], GRASP));
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert!(
        v["undefined"].get("capture").is_none(),
        "{}",
        v["undefined"]
    );
    let c = &v["capture"];
    assert_eq!(num(c, "closing_time"), 0.5);
    assert_eq!(num(c, "capture_depth"), 0.02);
    assert_eq!(num(c, "closing_start"), 0.0);
    assert_eq!(num(c, "closing_end"), 0.5);
    assert_eq!(num(c, "time_margin"), 0.25);
    assert!(c["max_catch_speed"].is_null());
    assert_eq!(c["captured"], true, "{c}");
    assert!(num(c, "window") > 0.5, "{c}");
    assert!(c["held"].is_object(), "{c}");

    // A closing time past the window: the target escapes first.
    let c = capture(&["--closing-time", "20", "--capture-depth", "0.02"]);
    assert_eq!(c["captured"], false, "{c}");
    assert!(num(&c, "window") < 20.0, "{c}");
    assert!(
        c["reason"]
            .as_str()
            .unwrap()
            .contains("before the gripper closes"),
        "{c}"
    );
    assert!(
        c["held"].is_null() && c["undefined"]["held"].is_string(),
        "{c}"
    );

    // A deeper capture depth: the gap reaches it later.
    let shallow = num(&capture(GRASP), "window");
    let deep = num(
        &capture(&["--closing-time", "0.5", "--capture-depth", "0.05"]),
        "window",
    );
    assert!(deep > shallow, "W({deep}) at 5 cm, W({shallow}) at 2 cm");

    // The text summary's capture line.
    let r = run(&and(&["simulate", "--problem", FIG5], GRASP));
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stdout
            .lines()
            .any(|l| l.starts_with("capture    captured:")),
        "{}",
        r.stdout
    );
    let r = run(&["simulate", "--problem", FIG5]);
    assert!(!r.stdout.contains("capture "), "{}", r.stdout);
}

/// `--grasp-latency` delays the closing: `closing_start` moves to it and `closing_end`
/// to `t_l + t_g`, the closing time unchanged.
#[test]
fn grasp_latency_moves_the_closing() {
    let c = capture(&and(GRASP, &["--grasp-latency", "0.1"]));
    assert_eq!(num(&c, "closing_start"), 0.1);
    assert!((num(&c, "closing_end") - 0.6).abs() < 1e-12, "{c}");
    assert_eq!(num(&c, "closing_time"), 0.5);
    assert!(c["reason"].as_str().unwrap().contains("t_c = 0.6 s"), "{c}");
}

/// `--max-catch-speed` below the relative speed at the closing: not captured, with the
/// speed reason; above it, captured.
#[test]
fn max_catch_speed_refuses_a_fast_catch() {
    // Closing within the first contact (0.053 s), while the bodies still move apart fast.
    let early = ["--closing-time", "0.02", "--capture-depth", "0.02"];
    let free = capture(&early);
    assert_eq!(free["captured"], true, "{free}");
    let speed = num(&free, "relative_speed_at_closure");
    assert!(speed > 0.001, "{free}");

    let c = capture(&and(&early, &["--max-catch-speed", "0.001"]));
    assert_eq!(c["captured"], false, "{c}");
    assert_eq!(num(&c, "max_catch_speed"), 0.001);
    let reason = c["reason"].as_str().unwrap();
    assert!(
        reason.contains("exceeds max_catch_speed 0.001 m/s"),
        "{reason}"
    );
    assert!(c["held"].is_null() && c["catch_impulse"].is_null(), "{c}");
    assert_eq!(c["undefined"]["held"], "not captured", "{c}");

    let c = capture(&and(&early, &["--max-catch-speed", "1"]));
    assert_eq!(c["captured"], true, "{c}");
    assert_eq!(num(&c, "max_catch_speed"), 1.0);

    let r = run(&and(
        &["simulate", "--problem", FIG5],
        &and(&early, &["--max-catch-speed", "0.001"]),
    ));
    assert!(
        r.stdout
            .lines()
            .any(|l| l.starts_with("capture    NOT captured:")),
        "{}",
        r.stdout
    );
}

/// `--time-margin` is echoed and scales the capture utilization `(1 + μ)·t_c/W`; the
/// window does not change.
#[test]
fn time_margin_changes_the_utilization() {
    let base = capture(GRASP);
    let c = capture(&and(GRASP, &["--time-margin", "1"]));
    assert_eq!(num(&c, "time_margin"), 1.0);
    assert_eq!(num(&c, "window"), num(&base, "window"));
    let (u0, u1) = (num(&base, "utilization"), num(&c, "utilization"));
    assert!((u1 / u0 - 2.0 / 1.25).abs() < 1e-12, "{u0} -> {u1}");
    assert!(
        (u1 - 2.0 * 0.5 / num(&c, "window")).abs() < 1e-12,
        "{u1}: not (1 + μ)·t_c/W"
    );
    let c = capture(&and(GRASP, &["--time-margin", "0"]));
    assert!((num(&c, "utilization") - 0.5 / num(&c, "window")).abs() < 1e-12);
}

/// `--closing-time-range` without `--closing-time` gives its middle as the closing time;
/// with `--closing-time` inside it, the flag's value.
#[test]
fn closing_time_range_gives_the_middle() {
    let c = capture(&["--closing-time-range", "0.4:0.6", "--capture-depth", "0.02"]);
    assert!((num(&c, "closing_time") - 0.5).abs() < 1e-12, "{c}");
    let c = capture(&[
        "--closing-time-range",
        "0.2:1",
        "--closing-time",
        "0.45",
        "--capture-depth",
        "0.02",
    ]);
    assert_eq!(num(&c, "closing_time"), 0.45);
}

/// Each flag overrides the problem file's `grasp` key; what no flag gives comes from it.
#[test]
fn grasp_flags_override_the_problem_file() {
    let dir = TempDir::new("grasp-file");
    let mut f: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(common::cli::root().join(FIG5)).unwrap())
            .unwrap();
    f["grasp"] = serde_json::json!({
        "closing_time": 0.3,
        "capture_depth": 0.01,
        "latency": 0.05,
        "max_catch_speed": 2,
        "time_margin": 0.5,
    });
    let path = dir.write("g.json", &f.to_string());
    let file = |args: &[&str]| {
        let mut a = vec!["simulate", "--problem", &path, "--json"];
        a.extend(args);
        let r = run(&a);
        assert_eq!(r.code, Some(0), "{a:?}: {}", r.stderr);
        serde_json::from_str::<serde_json::Value>(&r.stdout).unwrap()["capture"].clone()
    };
    let c = file(&[]);
    for (k, v) in [
        ("closing_time", 0.3),
        ("capture_depth", 0.01),
        ("closing_start", 0.05),
        ("max_catch_speed", 2.0),
        ("time_margin", 0.5),
    ] {
        assert_eq!(num(&c, k), v, "{k}: {c}");
    }
    let c = file(&[
        "--closing-time",
        "0.4",
        "--capture-depth",
        "0.03",
        "--grasp-latency",
        "0",
        "--max-catch-speed",
        "3",
        "--time-margin",
        "0.1",
    ]);
    for (k, v) in [
        ("closing_time", 0.4),
        ("capture_depth", 0.03),
        ("closing_start", 0.0),
        ("max_catch_speed", 3.0),
        ("time_margin", 0.1),
    ] {
        assert_eq!(num(&c, k), v, "{k}: {c}");
    }
    // Only the closing time from the flags: the rest from the file.
    let c = file(&["--closing-time", "0.4"]);
    assert_eq!(num(&c, "closing_time"), 0.4);
    assert_eq!(num(&c, "capture_depth"), 0.01);
}

/// recommend, validate, plot trace and plot map take the gripper's flags: a run with
/// them succeeds, and a bad value of each is refused naming its field (the flag reaches
/// the problem). Only these robust facts: their capture output is still being designed.
#[test]
fn grasp_flags_reach_recommend_validate_and_the_plots() {
    let dir = TempDir::new("grasp-design");
    let svg = dir.path("p.svg");
    let commands: Vec<Vec<&str>> = vec![
        vec![
            "recommend",
            "--problem",
            TARGET,
            "--grid",
            "4",
            "--samples",
            "0",
        ],
        vec![
            "validate",
            "--problem",
            TARGET,
            "--design",
            DESIGN,
            "--samples",
            "0",
            "--sweep-points",
            "0",
            "--margin",
            "0.02",
        ],
        vec!["plot", "trace", "--problem", FIG5, "--out", &svg],
        vec![
            "plot",
            "map",
            "--problem",
            FIG5,
            "--resolution",
            "3",
            "--out",
            &svg,
        ],
    ];
    for base in &commands {
        let r = run(&and(base, GRASP));
        assert_eq!(r.code, Some(0), "{base:?}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{base:?}: {}", r.stderr);
        for (flag, bad, field) in [
            ("--closing-time", "-1", "grasp.closing_time"),
            ("--capture-depth", "0", "grasp.capture_depth"),
            ("--grasp-latency", "-1", "grasp.latency"),
            ("--max-catch-speed", "0", "grasp.max_catch_speed"),
            ("--closing-time-range", "0:1", "grasp.closing_time_range"),
            ("--time-margin", "-1", "grasp.time_margin"),
        ] {
            // plot trace refuses --time-margin and plot map --max-catch-speed whatever
            // their values (flags_that_cannot_matter_are_refused).
            let field = if flag == "--time-margin" && base[..2] == ["plot", "trace"] {
                "no --time-margin here"
            } else if flag == "--max-catch-speed" && base[..2] == ["plot", "map"] {
                "no --max-catch-speed here"
            } else {
                field
            };
            let mut a = and(base, GRASP);
            match a.iter().position(|x| *x == flag) {
                Some(i) => a[i + 1] = bad,
                None => a.extend([flag, bad]),
            }
            let r = run(&a);
            assert_eq!(r.code, Some(2), "{a:?}: {}", r.stderr);
            assert!(r.stderr.contains(field), "{a:?}: {}", r.stderr);
        }
    }
    // recommend's JSON report echoes the grasp among its inputs.
    let mut a = and(&commands[0], GRASP);
    a.push("--json");
    let r = run(&a);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stdout.contains("capture"), "{}", r.stdout);
}

/// sweep and the paper's figures have no gripper flags and drop a problem file's `grasp`
/// section: sweep says so in one warning, and both give the same output as without it.
#[test]
fn sweep_and_figures_drop_a_grasp_section() {
    let dir = TempDir::new("grasp-dropped");
    let mut f: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(common::cli::root().join(FIG5)).unwrap())
            .unwrap();
    f["grasp"] = serde_json::json!({"closing_time": 0.3, "capture_depth": 0.01});
    let path = dir.write("g.json", &f.to_string());
    let sweep = |problem: &str| {
        run(&[
            "sweep",
            "--problem",
            problem,
            "--param",
            "ki",
            "--from",
            "10",
            "--to",
            "20",
            "--steps",
            "2",
            "--json",
        ])
    };
    let (with, without) = (sweep(&path), sweep(FIG5));
    assert_eq!(with.code, Some(0), "{}", with.stderr);
    assert_eq!(with.stdout, without.stdout);
    let warnings: Vec<&str> = with
        .stderr
        .lines()
        .filter(|l| l.contains("grasp"))
        .collect();
    assert_eq!(warnings.len(), 1, "{}", with.stderr);
    assert!(
        warnings[0].starts_with("vmitune: warning: ") && warnings[0].contains("not used by sweep"),
        "{}",
        warnings[0]
    );
    assert!(!without.stderr.contains("grasp"), "{}", without.stderr);
    for (kind, extra) in [("fig5", &[][..]), ("fig6", &["--steps", "3"][..])] {
        let (a, b) = (dir.path("a.svg"), dir.path("b.svg"));
        for (problem, svg) in [(path.as_str(), &a), (FIG5, &b)] {
            let r = run(&and(
                &["plot", kind, "--problem", problem, "--out", svg],
                extra,
            ));
            assert_eq!(r.code, Some(0), "{kind} {problem}: {}", r.stderr);
            assert!(!r.stderr.contains("grasp"), "{kind}: {}", r.stderr);
        }
        assert_eq!(
            std::fs::read_to_string(&a).unwrap(),
            std::fs::read_to_string(&b).unwrap(),
            "{kind}: the grasp section changed the figure"
        );
    }
    // The flags themselves are usage errors there.
    let r = run(&[
        "sweep",
        "--problem",
        FIG5,
        "--param",
        "ki",
        "--from",
        "10",
        "--to",
        "20",
        "--steps",
        "2",
        "--closing-time",
        "0.5",
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("--closing-time"), "{}", r.stderr);
}

/// DEFECT (src/main.rs, `unused_grasp`, 917d4eb): sweep's warning about a dropped grasp
/// section has a run of 14 spaces inside it ("…(simulate, recommend,              validate,
/// plot trace…"): the string literal was broken across two source lines without a `\`.
/// Kept failing until src/ is fixed; run with `--ignored`.
#[test]
fn sweep_grasp_warning_has_no_run_of_spaces() {
    let dir = TempDir::new("grasp-warning");
    let mut f: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(common::cli::root().join(FIG5)).unwrap())
            .unwrap();
    f["grasp"] = serde_json::json!({"closing_time": 0.3, "capture_depth": 0.01});
    let path = dir.write("g.json", &f.to_string());
    let r = run(&[
        "sweep",
        "--problem",
        &path,
        "--param",
        "ki",
        "--from",
        "10",
        "--to",
        "20",
        "--steps",
        "2",
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let line = r.stderr.lines().find(|l| l.contains("grasp")).unwrap();
    assert!(!line.contains("  "), "{line:?}");
}

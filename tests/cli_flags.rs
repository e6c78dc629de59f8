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

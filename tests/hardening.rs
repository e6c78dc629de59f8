//! Issue 15, "Hardening": behaviour that is not a refusal (those rows are in
//! `tests/bad_input.rs`): the HTML page's wording of inputs and the SI unit warnings.

mod common;
use common::cli::run_with_timeout;
use common::tempdir::TempDir;
use std::time::Duration;

const TIMEOUT: Duration = Duration::from_secs(60);

/// Issue 15 item 19: the page said "(range known)" for a value that has no range; each
/// input now says either its range or that it is known exactly.
#[test]
fn the_html_page_tells_the_truth_about_each_input_s_range() {
    let dir = TempDir::new("html");
    let page = dir.path("c.html");
    let r = run_with_timeout(
        &[
            "recommend",
            "--problem",
            "problems/cubesat-12kg.json",
            "--html",
            &page,
            "--quiet",
        ],
        TIMEOUT,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("range known"), "the old wording is back");
    for cell in [
        "12 kg (range 11 … 13)",
        "0.02 m/s (range 0.015 … 0.025)",
        "20000 N/m (known exactly, no range)",
        "20 N·s/m (known exactly, no range)",
    ] {
        assert!(html.contains(cell), "{cell} missing");
    }
}

fn warning_lines(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.starts_with("vmitune: warning: "))
        .collect()
}

/// Issue 15 item 18: values are SI; a stroke limit over 1 m or an approach speed over
/// 1 m/s is valid but more likely cm or cm/s (`--max-stroke 5` meant 5 cm), so every
/// command warns on stderr, and runs as asked.
#[test]
fn implausible_si_values_are_warned_about_by_every_command() {
    let dir = TempDir::new("units");
    let svg = dir.path("x.svg");
    let fig5 = "problems/paper-fig5.json";
    let target = "problems/paper-target.json";
    let v5 = "vmitune: warning: approach_speed = 5 m/s is over 1 m/s, unusual for a capture; \
              values are SI: m, m/s (5 cm/s is 0.05 m/s)";
    let s5 = "vmitune: warning: max_stroke = 5 m is over 1 m, unusual for a hand's stroke; \
              values are SI: m, m/s (5 cm is 0.05 m)";
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["simulate", "--problem", fig5, "--v0", "5"], vec![v5]),
        (
            vec![
                "sweep",
                "--problem",
                fig5,
                "--v0",
                "5",
                "--param",
                "mi",
                "--from",
                "5",
                "--to",
                "20",
                "--steps",
                "2",
            ],
            vec![v5],
        ),
        (
            vec![
                "recommend",
                "--problem",
                target,
                "--max-stroke",
                "5",
                "--quiet",
            ],
            vec![s5],
        ),
        (
            vec![
                "validate",
                "--problem",
                target,
                "--design",
                "10,300,50",
                "--v0",
                "5",
                "--max-stroke",
                "5",
                "--quiet",
            ],
            vec![v5, s5],
        ),
        (
            vec![
                "plot",
                "trace",
                "--problem",
                fig5,
                "--v0",
                "5",
                "--out",
                &svg,
            ],
            vec![v5],
        ),
        (vec!["plot", "fig5", "--v0", "5", "--out", &svg], vec![v5]),
        (vec!["plot", "fig9", "--v0", "5", "--out", &svg], vec![v5]),
        (
            vec![
                "plot",
                "map",
                "--problem",
                fig5,
                "--max-stroke",
                "5",
                "--resolution",
                "8",
                "--out",
                &svg,
            ],
            vec![s5],
        ),
    ];
    for (args, expected) in cases {
        let r = run_with_timeout(&args, TIMEOUT);
        assert!(
            r.code == Some(0) || r.code == Some(1),
            "{args:?}: exit {:?}\n{}",
            r.code,
            r.stderr
        );
        assert_eq!(warning_lines(&r.stderr), expected, "{args:?}");
    }
    // The top of a range counts; a plausible value gives no warning.
    let r = run_with_timeout(&["simulate", "--problem", fig5, "--v0", "0.5"], TIMEOUT);
    assert_eq!(r.code, Some(0));
    assert!(r.stderr.is_empty(), "{}", r.stderr);
    let p = dir.write(
        "r.json",
        r#"{"hand": {"mass": 10, "damping": 300, "stiffness": 50},
            "target": {"mass": 50, "approach_speed_range": [0.5, 3]},
            "contact": {"stiffness": 50000, "damping": 30}}"#,
    );
    let r = run_with_timeout(&["simulate", "--problem", &p], TIMEOUT);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(
        warning_lines(&r.stderr),
        [
            "vmitune: warning: approach_speed_range = [0.5, 3] m/s reaches over 1 m/s, unusual \
          for a capture; values are SI: m, m/s (3 cm/s is 0.03 m/s)"
        ]
    );
}

/// No shipped problem is warned about.
#[test]
fn the_shipped_problems_give_no_unit_warnings() {
    use vmitune::design::DesignProblem;
    use vmitune::problem::ProblemFile;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for entry in std::fs::read_dir(root.join("problems")).unwrap() {
        let path = entry.unwrap().path();
        let file = ProblemFile::load(&path).unwrap();
        let o = Default::default();
        assert!(file.unit_warnings(&o).is_empty(), "{path:?}");
        let p = DesignProblem::from_file(&file, &o, &Default::default()).unwrap();
        assert!(p.unit_warnings().is_empty(), "{path:?}");
    }
    assert!(vmitune::problem::unit_warnings(Some(1.0), None, Some(1.0)).is_empty());
    assert_eq!(
        vmitune::problem::unit_warnings(Some(1.5), None, Some(5.0)).len(),
        2
    );
}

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

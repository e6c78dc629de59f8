//! `validate --cases-csv FILE` (issue 15, item 17): every scenario checked, one row each,
//! under a header with units, for a planner's tables.

mod common;
use common::cli::vmitune;
use common::tempdir::TempDir;

const TEMPLATE_DESIGN: &str = include_str!("../templates/design.json");

fn rows(path: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

#[test]
fn every_case_is_a_row_and_the_json_is_unchanged() {
    let dir = TempDir::new("cases-csv");
    let problem = dir.write("p.json", TEMPLATE_DESIGN);
    let csv_path = dir.path("cases.csv");
    // A design that fails some scenarios, so both kinds of rows are there.
    for (design, passes) in [("73.4932,1212.38,81.2317", true), ("10,300,50", false)] {
        let base = [
            "validate",
            "--problem",
            &problem,
            "--design",
            design,
            "--samples",
            "7",
            "--sweep-points",
            "3",
            "--json",
            "--quiet",
        ];
        let (code, plain, err) = vmitune(&base);
        assert_eq!(code, if passes { 0 } else { 1 }, "{err}");
        let mut with = base.to_vec();
        with.extend(["--cases-csv", &csv_path]);
        let (code2, json, _) = vmitune(&with);
        assert_eq!(
            (code2, &json),
            (code, &plain),
            "--cases-csv changes nothing else"
        );
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        let (header, rows) = rows(&csv_path);
        // The template has a gripper: the four capture columns follow the seventeen.
        assert_eq!(header.len(), 21);
        for h in [
            "window W [s]",
            "closing end t_c [s]",
            "capture utilization [-]",
            "captured",
            "target_mass [kg]",
            "approach_speed [m/s]",
            "e_R [-]",
            "m_v simulated [kg]",
            "utilization [-]",
            "stroke [m]",
            "peak force [N]",
            "pass",
        ] {
            assert!(header.iter().any(|x| x == h), "{h} not in {header:?}");
        }
        assert_eq!(rows.len() as u64, v["cases"].as_u64().unwrap());
        let failing = rows.iter().filter(|r| r[15] == "false").count();
        assert_eq!(failing as u64, v["failure_count"].as_u64().unwrap());
        assert_eq!(rows[0][0], "nominal");
        for kind in ["corner", "sample", "sweep"] {
            assert!(rows.iter().any(|r| r[0] == kind), "no {kind} row");
        }
        // The worst case is one of the rows, at full precision.
        let wu = v["worst_utilization"].as_f64().unwrap();
        assert!(rows.iter().any(|r| r[10].parse::<f64>().ok() == Some(wu)));
        // A failing row says why; a passing row has no reasons.
        for r in &rows {
            assert_eq!(r[15] == "true", r[16].is_empty(), "{r:?}");
        }
    }
}

//! `vmitune template design|scenario` (issue 15, item 16): a complete problem file that
//! recommend (design) and simulate (scenario) accept as printed.

mod common;
use common::cli::vmitune;
use common::tempdir::TempDir;

use serde_json::Value;
use std::collections::BTreeSet;

/// Every dotted key path of a JSON object (objects descended into; arrays are leaves).
fn keys(v: &Value, prefix: &str, out: &mut BTreeSet<String>) {
    if let Value::Object(m) = v {
        for (k, x) in m {
            let p = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if x.is_object() {
                keys(x, &p, out);
            } else {
                out.insert(p);
            }
        }
    }
}

fn template(kind: &str) -> String {
    let (code, out, err) = vmitune(&["template", kind]);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
    out
}

#[test]
fn design_template_has_every_key_and_recommend_accepts_it() {
    let text = template("design");
    let v: Value = serde_json::from_str(&text).unwrap();
    let mut got = BTreeSet::new();
    keys(&v, "", &mut got);
    // Every key a problem file can hold: the serialized default with a (default) grasp
    // section, plus the two keys serialized only when given.
    let mut all = BTreeSet::new();
    let file = vmitune::problem::ProblemFile {
        grasp: Some(vmitune::problem::GraspSection::default()),
        ..Default::default()
    };
    keys(&serde_json::to_value(file).unwrap(), "", &mut all);
    all.insert("target.geometry".into());
    all.insert("contact.law".into());
    // A controller (docs/problems.md) is refused beside the template's grasp: null.
    all.insert("controller".into());
    assert_eq!(got, all);
    let dir = TempDir::new("template-design");
    let path = dir.write("design.json", &text);
    let (code, out, err) = vmitune(&["recommend", "--problem", &path, "--quiet"]);
    assert_eq!(code, 0, "{err}\n{out}");
    assert!(out.contains("recommended"), "{out}");
}

#[test]
fn scenario_template_simulate_accepts_it() {
    let text = template("scenario");
    let dir = TempDir::new("template-scenario");
    let path = dir.write("scenario.json", &text);
    let (code, out, err) = vmitune(&["simulate", "--problem", &path]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("scenario   m_i = 10 kg"), "{out}");
    // Every key of one scenario (no ranges, constraints or design settings).
    let v: Value = serde_json::from_str(&text).unwrap();
    let mut got = BTreeSet::new();
    keys(&v, "", &mut got);
    for k in [
        "hand.mass",
        "hand.damping",
        "hand.stiffness",
        "target.mass",
        "target.approach_speed",
        "target.geometry",
        "contact.stiffness",
        "contact.damping",
        "contact.separation",
        "contact.restitution",
        "contact.law",
        "equilibrium_velocity",
        "simulation.horizon",
        "simulation.max_contacts",
        "grasp",
    ] {
        assert!(got.contains(k), "{k} missing");
    }
}

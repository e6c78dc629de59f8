//! The problem-file parser against arbitrary input (issue 4): arbitrary bytes, arbitrary
//! JSON values, and near-valid problem objects with random keys and values are fed to
//! `ProblemFile::from_json`, and every successful parse to `scenario`, `settings` and
//! `DesignProblem::from_file`. Each must return `Ok` or `Err`, never panic; an `Ok` must
//! hold only finite, valid values; an `Err` must print as one line naming the file or
//! the field.

use proptest::prelude::*;
use serde_json::{Map, Value, json};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use vmitune::design::DesignProblem;
use vmitune::problem::ProblemFile;

const ORIGIN: &str = "fuzz.json";

/// Error messages seen while exercising one input.
type Messages = Vec<String>;

/// Records an error message (not empty: the binary prints nothing else).
fn check_message(e: &vmitune::Error, seen: &mut Messages) -> Result<(), String> {
    let m = e.to_string();
    if m.trim().is_empty() {
        return Err(format!("empty message from {e:?}"));
    }
    seen.push(m);
    Ok(())
}

/// Each message prints as one line (the binary's stderr is exactly one line).
fn one_line(seen: &Messages) -> Result<(), String> {
    match seen.iter().find(|m| m.contains('\n') || m.contains('\r')) {
        Some(m) => Err(format!("message is not one line: {m:?}")),
        None => Ok(()),
    }
}

/// Parses `text` and exercises everything built from the result, returning the error
/// messages met. `Err` describes a violated invariant (or a panic).
fn exercise_messages(text: &str) -> Result<Messages, String> {
    let mut seen = Messages::new();
    let outcome = catch_unwind(AssertUnwindSafe(|| -> Result<(), String> {
        let seen = &mut seen;
        let file = match ProblemFile::from_json(text, Path::new(ORIGIN)) {
            Ok(f) => f,
            Err(e) => {
                check_message(&e, seen)?;
                if !e.to_string().contains(ORIGIN) {
                    return Err(format!("parse error does not name the file: {e}"));
                }
                return Ok(());
            }
        };
        let o = Default::default();
        match file.scenario(&o) {
            Ok(s) => {
                s.validate()
                    .map_err(|e| format!("scenario() gave an invalid {s:?}: {e}"))?;
                let v = [
                    s.hand.mass,
                    s.hand.damping,
                    s.hand.stiffness,
                    s.target.mass,
                    s.target.approach_speed,
                    s.contact.stiffness,
                    s.contact.damping,
                    s.equilibrium_velocity,
                ];
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(format!("non-finite scenario {s:?}"));
                }
            }
            Err(e) => check_message(&e, seen)?,
        }
        match file.settings(&o) {
            Ok(s) => s
                .validate()
                .map_err(|e| format!("settings() gave invalid {s:?}: {e}"))?,
            Err(e) => check_message(&e, seen)?,
        }
        match DesignProblem::from_file(&file, &Default::default(), &Default::default()) {
            Ok(p) => {
                p.nominal
                    .contact
                    .validate()
                    .and(p.nominal.target.validate())
                    .map_err(|e| format!("from_file gave an invalid nominal scenario: {e}"))?;
                p.settings
                    .validate()
                    .map_err(|e| format!("from_file gave invalid settings: {e}"))?;
                p.simulation
                    .validate()
                    .map_err(|e| format!("from_file gave invalid simulation settings: {e}"))?;
                for r in [p.bounds.mass, p.bounds.damping, p.bounds.stiffness] {
                    if !(r.lo.is_finite() && r.hi.is_finite() && 0.0 < r.lo && r.lo <= r.hi) {
                        return Err(format!("from_file gave a bad design box {:?}", p.bounds));
                    }
                }
                let u = &p.uncertainty;
                for r in [
                    u.target_mass,
                    u.approach_speed,
                    u.contact_stiffness,
                    u.contact_damping,
                ]
                .into_iter()
                .flatten()
                {
                    if !(r.lo.is_finite() && r.hi.is_finite() && r.lo <= r.hi) {
                        return Err(format!("from_file gave a bad range {r:?}"));
                    }
                }
                // Its own problem file round-trips.
                let again = serde_json::to_string(&p.to_problem_file()).unwrap();
                let back = ProblemFile::from_json(&again, Path::new(ORIGIN))
                    .map_err(|e| format!("to_problem_file does not parse back: {e}"))?;
                DesignProblem::from_file(&back, &Default::default(), &Default::default())
                    .map_err(|e| format!("to_problem_file is not a valid problem: {e}"))?;
            }
            Err(e) => check_message(&e, seen)?,
        }
        Ok(())
    }));
    match outcome {
        Ok(r) => r.map(|()| seen),
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Err(format!("panicked: {msg}"))
        }
    }
}

/// [`exercise_messages`] without the messages.
fn exercise(text: &str) -> Result<(), String> {
    exercise_messages(text).map(|_| ())
}

fn config() -> ProptestConfig {
    let seed = std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x6675_7a7a);
    ProptestConfig {
        cases: 256,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        ..ProptestConfig::default()
    }
}

/// Any JSON number serde_json can hold.
fn json_number() -> impl Strategy<Value = Value> {
    prop_oneof![
        any::<i64>().prop_map(|i| json!(i)),
        any::<u64>().prop_map(|u| json!(u)),
        any::<f64>().prop_filter_map("finite", |x| serde_json::Number::from_f64(x)
            .map(Value::Number)),
        prop::sample::select(vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            2.0,
            10.0,
            50.0,
            300.0,
            5e4,
            1e-6,
            1e-9,
            1e8,
            1e12,
            1e13,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            0.999_999_999,
        ])
        .prop_map(|x| json!(x)),
    ]
}

/// Keys: ASCII words, anything printable, and control characters.
fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => "[a-z_]{0,16}",
        1 => "\\PC{0,8}",
        1 => prop::sample::select(vec!["a\nb".to_string(), "\r".into(), "\t".into(), "\u{0}".into(), "`".into()]),
    ]
}

/// Arbitrary JSON values, nested up to 4 deep.
fn json_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        json_number(),
        "\\PC{0,24}".prop_map(Value::String),
    ];
    leaf.prop_recursive(4, 64, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..8).prop_map(Value::Array),
            prop::collection::vec((key(), inner), 0..8)
                .prop_map(|kv| Value::Object(kv.into_iter().collect::<Map<_, _>>())),
        ]
    })
}

/// Values a problem-file field may plausibly be given: numbers of every size, ranges
/// (good, reversed, short, long, of the wrong type), the enum names, and anything else.
fn field_value() -> impl Strategy<Value = Value> {
    prop_oneof![
        6 => json_number(),
        3 => (json_number(), json_number()).prop_map(|(a, b)| json!([a, b])),
        1 => prop::collection::vec(json_number(), 0..4).prop_map(Value::Array),
        2 => prop::sample::select(vec![
            "penetration", "force", "match", "min-force", "min-stroke", "Force", "", "1", "NaN",
            "inf", "1:2",
        ])
        .prop_map(|s| json!(s)),
        1 => json_value(),
    ]
}

const SECTIONS: &[(&str, &[&str])] = &[
    (
        "hand",
        &[
            "mass",
            "damping",
            "stiffness",
            "mass_range",
            "damping_range",
            "stiffness_range",
        ],
    ),
    (
        "target",
        &[
            "mass",
            "mass_range",
            "approach_speed",
            "approach_speed_range",
        ],
    ),
    (
        "contact",
        &[
            "stiffness",
            "stiffness_range",
            "damping",
            "damping_range",
            "separation",
            "restitution",
        ],
    ),
    ("simulation", &["horizon", "max_contacts"]),
    (
        "constraints",
        &[
            "max_stroke",
            "max_peak_force",
            "max_natural_frequency",
            "damping_ratio_range",
        ],
    ),
    (
        "design",
        &["margin", "objective", "grid", "samples", "seed"],
    ),
    ("", &["description", "equilibrium_velocity"]),
];

/// A valid problem (the paper's target with some uncertainty) to mutate.
fn base_problem() -> Value {
    json!({
        "description": "fuzz",
        "hand": {"mass": 10, "damping": 300, "stiffness": 50},
        "target": {"mass": 50, "mass_range": [40, 60], "approach_speed": 0.1},
        "contact": {"stiffness": 50000, "damping": 30, "separation": "penetration"},
        "simulation": {"max_contacts": 100},
        "constraints": {"max_stroke": 0.1},
        "design": {"margin": 0.2, "grid": 8, "samples": 10, "seed": 1}
    })
}

#[derive(Clone, Debug)]
enum Edit {
    /// Set a known key of a section (index into SECTIONS, index into its keys).
    Set(usize, usize, Value),
    /// Remove a known key.
    Remove(usize, usize),
    /// Add a random key to a section.
    Unknown(usize, String, Value),
    /// Replace a whole section by something.
    Section(usize, Value),
}

fn edit() -> impl Strategy<Value = Edit> {
    let n = SECTIONS.len();
    prop_oneof![
        8 => (0..n, 0..8usize, field_value()).prop_map(|(s, k, v)| Edit::Set(s, k, v)),
        3 => (0..n, 0..8usize).prop_map(|(s, k)| Edit::Remove(s, k)),
        1 => (0..n, key(), field_value()).prop_map(|(s, k, v)| Edit::Unknown(s, k, v)),
        1 => (0..n, json_value()).prop_map(|(s, v)| Edit::Section(s, v)),
    ]
}

fn apply(mut p: Value, edits: &[Edit]) -> Value {
    for e in edits {
        let (section, keys) = match e {
            Edit::Set(s, ..) | Edit::Remove(s, _) | Edit::Unknown(s, ..) | Edit::Section(s, _) => {
                SECTIONS[*s]
            }
        };
        if let Edit::Section(_, v) = e {
            if !section.is_empty() {
                p[section] = v.clone();
            }
            continue;
        }
        let obj = if section.is_empty() {
            p.as_object_mut().unwrap()
        } else {
            if !p[section].is_object() {
                p[section] = json!({});
            }
            p[section].as_object_mut().unwrap()
        };
        match e {
            Edit::Set(_, k, v) => {
                obj.insert(keys[k % keys.len()].to_string(), v.clone());
            }
            Edit::Remove(_, k) => {
                obj.remove(keys[k % keys.len()]);
            }
            Edit::Unknown(_, k, v) => {
                obj.insert(k.clone(), v.clone());
            }
            Edit::Section(..) => unreachable!(),
        }
    }
    p
}

/// Number literals that no `serde_json::Value` prints: overflow, underflow, huge
/// integers.
const LITERALS: &[&str] = &[
    "1e999",
    "-1e999",
    "1e-999",
    "-0",
    "0.0",
    "1E+308",
    "2e308",
    "123456789012345678901234567890",
    "-9223372036854775809",
    "18446744073709551616",
    "4.9e-324",
    "0.00000000000000000000000000000000000000001",
    "1.7976931348623157e308",
];

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        let text = String::from_utf8_lossy(&bytes);
        prop_assert_eq!(exercise(&text), Ok(()), "{:?}", text);
    }

    #[test]
    fn arbitrary_json_like_text(text in "[{}\\[\\]\":, 0-9a-z_.eE+\\-\n]{0,300}") {
        prop_assert_eq!(exercise(&text), Ok(()), "{:?}", text);
    }

    #[test]
    fn arbitrary_json_values(v in json_value()) {
        let text = v.to_string();
        prop_assert_eq!(exercise(&text), Ok(()), "{}", text);
        let pretty = serde_json::to_string_pretty(&v).unwrap();
        prop_assert_eq!(exercise(&pretty), Ok(()), "{}", pretty);
    }

    #[test]
    fn arbitrary_objects_with_problem_sections(
        sections in prop::collection::vec((prop::sample::select(vec![
            "hand", "target", "contact", "simulation", "constraints", "design", "description",
            "equilibrium_velocity",
        ]), json_value()), 0..8)
    ) {
        let v = Value::Object(sections.into_iter().map(|(k, v)| (k.to_string(), v)).collect());
        let text = v.to_string();
        prop_assert_eq!(exercise(&text), Ok(()), "{}", text);
    }

    #[test]
    fn near_valid_problems(edits in prop::collection::vec(edit(), 0..6)) {
        let v = apply(base_problem(), &edits);
        let text = v.to_string();
        prop_assert_eq!(exercise(&text), Ok(()), "{}", text);
    }

    #[test]
    fn near_valid_problems_with_odd_number_literals(
        edits in prop::collection::vec(edit(), 0..3),
        targets in prop::collection::vec((0..SECTIONS.len(), 0..8usize, prop::sample::select(LITERALS)), 1..4),
    ) {
        let mut v = apply(base_problem(), &edits);
        // Mark fields with placeholders, then splice the literals into the text.
        let mut marks = Vec::new();
        for (i, (s, k, lit)) in targets.iter().enumerate() {
            let mark = format!("@@{i}@@");
            let (section, keys) = SECTIONS[*s];
            let key = keys[k % keys.len()];
            let obj = if section.is_empty() { &mut v } else {
                if !v[section].is_object() { v[section] = json!({}); }
                &mut v[section]
            };
            obj[key] = json!(mark.clone());
            marks.push((format!("\"{mark}\""), *lit));
        }
        let mut text = v.to_string();
        for (m, lit) in marks {
            text = text.replace(&m, lit);
        }
        prop_assert_eq!(exercise(&text), Ok(()), "{}", text);
    }
}

/// Fixed inputs that have broken parsers before: deep nesting, huge arrays, odd
/// encodings, and every known field at its extremes.
#[test]
fn hand_picked_inputs() {
    let deep_array = format!("{}{}", "[".repeat(10_000), "]".repeat(10_000));
    let deep_object = format!("{}{}", "{\"hand\":".repeat(5_000), "}".repeat(5_000));
    let long_key = format!("{{\"{}\": 1}}", "k".repeat(100_000));
    let many = format!("[{}0]", "0,".repeat(200_000));
    let mut inputs: Vec<String> = vec![
        String::new(),
        " ".into(),
        "\u{feff}{}".into(),
        "{}".into(),
        "null".into(),
        "{\"hand\": null}".into(),
        "{\"hand\": {\"mass\": 1e999}}".into(),
        "{\"hand\": {\"mass\": 10, \"mass\": 20}}".into(),
        "{\"target\": {\"mass_range\": [1e308, 1.7976931348623157e308]}}".into(),
        "{\"design\": {\"grid\": 18446744073709551616}}".into(),
        "{\"design\": {\"seed\": -1}}".into(),
        "{\"simulation\": {\"max_contacts\": 1.0}}".into(),
        "{\"contact\": {\"separation\": \"penetration\\u0000\"}}".into(),
        "{\"\\ud800\": 1}".into(),
        "{\"hand\": {\"mass\": 10}} {\"hand\": {}}".into(),
        "\"\\u0000\"".into(),
        deep_array,
        deep_object,
        long_key,
        many,
    ];
    inputs.extend(
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("problems"))
            .unwrap()
            .map(|e| std::fs::read_to_string(e.unwrap().path()).unwrap()),
    );
    let mut failures = Vec::new();
    for text in &inputs {
        if let Err(e) = exercise(text) {
            let shown: String = text.chars().take(80).collect();
            failures.push(format!("{shown:?}: {e}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The shipped problems parse and build.
    for e in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")).unwrap() {
        let path = e.unwrap().path();
        let f = ProblemFile::load(&path).unwrap();
        DesignProblem::from_file(&f, &Default::default(), &Default::default()).unwrap();
    }
}

/// Every error message is one line, even when it quotes an unknown key that holds a
/// newline: the binary prints `vmitune: <message>` and promises one line on stderr.
#[test]
fn error_messages_are_one_line() {
    let mut failures = Vec::new();
    for text in [
        "{\"a\\nb\": 1}",
        "{\"hand\": {\"a\\nb\": 1}}",
        "{\"hand\": {\"mass\\r\": 1}}",
        "{\"contact\": {\"separation\": \"pen\\netration\"}}",
        "{\"design\": {\"objective\": \"min\\nforce\"}}",
    ] {
        match exercise_messages(text) {
            Ok(seen) => {
                if let Err(e) = one_line(&seen) {
                    failures.push(format!("{text}: {e}"));
                }
            }
            Err(e) => failures.push(format!("{text}: {e}")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

proptest! {
    #![proptest_config(config())]

    /// The same over arbitrary JSON values.
    #[test]
    fn arbitrary_json_values_give_one_line_messages(v in json_value()) {
        let seen = exercise_messages(&v.to_string());
        prop_assert!(seen.is_ok(), "{:?}", seen);
        prop_assert_eq!(one_line(&seen.unwrap()), Ok(()));
    }
}

proptest! {
    #![proptest_config(config())]

    /// Issue 15 item 19: an array in place of any object of a valid problem (a section,
    /// the geometry, the law or the law's parameters) is refused naming that key, never
    /// read as the fields in order.
    #[test]
    fn an_array_in_place_of_an_object_is_named(
        which in 0usize..8,
        items in prop::collection::vec(json_number(), 0..8),
    ) {
        let mut p = json!({
            "hand": {"mass": 10, "damping": 300, "stiffness": 50},
            "target": {"mass": 50, "approach_speed": 0.1, "geometry": {
                "inertia": [[40, 0, 0], [0, 50, 0], [0, 0, 30]],
                "contact_point": [0.5, 0.2, 0], "normal": [-1, 0, 0]}},
            "contact": {"law": {"hertz": {"stiffness": 2e8}}},
            "simulation": {}, "constraints": {}, "design": {}
        });
        let keys = [
            "hand", "target", "target.geometry", "contact", "contact.law",
            "contact.law.hertz", "simulation", "design",
        ];
        let key = keys[which];
        let mut at = &mut p;
        for part in key.split('.') {
            at = at.get_mut(part).unwrap();
        }
        *at = Value::Array(items);
        let err = ProblemFile::from_json(&p.to_string(), Path::new(ORIGIN)).unwrap_err();
        let m = err.to_string();
        prop_assert!(m.starts_with(&format!("{ORIGIN}: {key} = [")), "{}", m);
        prop_assert!(m.ends_with("not an array"), "{}", m);
    }
}

//! The text reports (issue 15, item 19): 5–6 significant digits (JSON keeps every digit),
//! singular counts, the lowercase names of the JSON, and the sticky warning for any
//! contact, not only the first.

mod common;
use common::cli::{json_of, vmitune};
use vmitune::report::fmt_sig;

#[test]
fn fmt_sig_rounds_to_significant_digits() {
    for (x, want) in [
        (144.81800124180072, "144.818"),
        (10.0, "10"),
        (0.0, "0"),
        (-0.567712345, "-0.567712"),
        (0.0013432, "0.0013432"),
        (5.94858e-4, "5.94858e-4"),
        (440947.39342549175, "440947"),
        (2e7, "2e7"),
        (9.9999996, "10"),
        (999999.7, "1e6"),
        (-1.5e-12, "-1.5e-12"),
        (f64::INFINITY, "inf"),
    ] {
        assert_eq!(fmt_sig(x, 6), want, "{x}");
    }
}

/// No number in a text line has more than 6 significant digits.
fn assert_short_numbers(text: &str) {
    for word in text.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-')) {
        let mantissa = word.split('e').next().unwrap_or("");
        let digits: String = mantissa
            .trim_start_matches('-')
            .trim_start_matches(['0', '.'])
            .chars()
            .filter(char::is_ascii_digit)
            .collect();
        assert!(
            digits.len() <= 6,
            "{word:?} has {} digits in\n{text}",
            digits.len()
        );
    }
}

#[test]
fn simulate_text_is_short_and_names_every_sticky_contact() {
    let (code, out, err) = vmitune(&["simulate", "--problem", "problems/paper-fig5.json"]);
    assert_eq!(code, 0, "{err}");
    assert_short_numbers(&out);
    assert!(out.contains("e_R = -0.567712"), "{out}");
    assert!(out.contains("(penetration)"), "{out}");
    assert!(!out.contains("(Penetration)"), "{out}");
    assert!(out.contains("run        2 contacts until"), "{out}");
    // The Fig. 5 case's second contact is sticky: the text and the JSON warn.
    assert!(
        out.contains("sticky regime: the hand reversed while still in contact 2 (of 2)"),
        "{out}"
    );
    let v = json_of(&[
        "simulate",
        "--problem",
        "problems/paper-fig5.json",
        "--json",
    ]);
    assert!(v["contacts"][1]["sticky"].as_bool().unwrap());
    assert!(
        v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("contact 2 (of 2)"))
    );
    // One contact: singular.
    let (code, out, _) = vmitune(&[
        "simulate",
        "--problem",
        "problems/paper-fig5.json",
        "--di",
        "3000",
    ]);
    assert_eq!(code, 0);
    assert!(out.contains("run        1 contact until"), "{out}");
    // The geometry case: m_t is the effective mass, 6 digits in text, all in JSON.
    let g = "problems/hertz-geometry.json";
    let (code, out, err) = vmitune(&["simulate", "--problem", g]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("m_t = 144.818 kg"), "{out}");
    let v = json_of(&["simulate", "--problem", g, "--json"]);
    assert_eq!(
        v["scenario"]["target_mass"].as_f64().unwrap(),
        144.81800124180072
    );
}

#[test]
fn recommend_and_validate_text_are_short() {
    let target = "problems/paper-target.json";
    let (code, out, err) = vmitune(&[
        "recommend",
        "--problem",
        target,
        "--grid",
        "6",
        "--samples",
        "0",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    // The warnings quote the JSON's own messages; the report's lines are checked.
    let lines: String = out
        .lines()
        .filter(|l| !l.starts_with("warning"))
        .collect::<Vec<_>>()
        .join("\n");
    assert_short_numbers(&lines);
    assert!(out.contains("robust    1 case (0 samples)"), "{out}");
    let (code, out, err) = vmitune(&[
        "validate",
        "--problem",
        target,
        "--design",
        "21.033147932215247,867.2341902765673,1820.8404281654748",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_short_numbers(&out);
    assert!(
        out.contains("PASS  design m_i = 21.0331 kg, d_i = 867.234 N·s/m, k_i = 1820.84 N/m"),
        "{out}"
    );
    assert!(out.contains("1 corner with nominal"), "{out}");
}

/// The non-linear law's warning gives the equivalent stiffness to 6 digits, in the text
/// and in the JSON's warnings alike (the JSON's number fields keep every digit).
#[test]
fn the_law_warning_prints_six_digits() {
    let (code, out, err) =
        common::cli::vmitune(&["simulate", "--problem", "problems/hertz-geometry.json"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("equivalent linear stiffness k_c = 440947 N/m"),
        "{out}"
    );
}

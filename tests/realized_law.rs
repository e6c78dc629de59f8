//! The realized hand through a non-linear contact law (docs/physics.md section 11,
//! "Through a non-linear law"): the law path on the linear contact against the matrix
//! exponential, an independent integrator through Hunt–Crossley and Hertz
//! (`tests/common/sampled_reference.rs`), the limit of a fast ideal controller, and the
//! refusals.

mod common;

use common::cli::{json_of, num, vmitune};
use common::sampled_reference::Setup;
use common::tempdir::TempDir;
use vmitune::{
    Contact, ContactLaw, Controller, Impedance, Scenario, SeparationRule, Simulation,
    SimulationSettings, Target, realize, realize_through, simulate,
};

/// The hand, target and linear contact of tests/realized.rs's independent-integrator case.
const HAND: (f64, f64, f64) = (10.0, 300.0, 50.0);
const TARGET: (f64, f64) = (50.0, 0.1);

fn scenario(rule: SeparationRule) -> Scenario {
    Scenario::new(
        Impedance::new(HAND.0, HAND.1, HAND.2),
        Target::new(TARGET.0, TARGET.1),
        Contact::new(5e4, 30.0, rule),
    )
}

fn controller(rate: f64, delay: u32, servo: Option<(f64, f64)>, phase: f64) -> Controller {
    let c = Controller::new(rate).delay(delay).phase(phase);
    match servo {
        Some((ws, ma)) => c.servo(ws, ma),
        None => c,
    }
}

/// Relative difference, against `scale` when the values are smaller.
fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(scale)
}

/// The largest relative difference of two realized runs' contacts (end, `e_R`, peak force,
/// largest penetration, the hand's velocity after), the first contact alone when
/// `first_only`.
fn contacts_gap(a: &Simulation, b: &Simulation, first_only: bool) -> f64 {
    let n = if first_only { 1 } else { a.contacts.len() };
    assert_eq!(
        a.contacts.len().min(n),
        b.contacts.len().min(n),
        "contacts {} {}",
        a.contacts.len(),
        b.contacts.len()
    );
    let v0 = TARGET.1;
    let mut gap: f64 = 0.0;
    for (x, y) in a.contacts.iter().zip(&b.contacts).take(n) {
        gap = gap
            .max(rel(x.end.unwrap(), y.end.unwrap(), 1e-3))
            .max(rel(x.e_r.unwrap(), y.e_r.unwrap(), 1e-3))
            .max(rel(x.peak_force, y.peak_force, 1e-3))
            .max(rel(x.max_penetration, y.max_penetration, 1e-9))
            .max(rel(
                x.hand_velocity_after.unwrap(),
                y.hand_velocity_after.unwrap(),
                v0,
            ));
    }
    gap
}

/// A controller: rate (Hz), delay (periods), servo `(ω_s, m_a)` (`None`: ideal), phase.
type Loop = (f64, u32, Option<(f64, f64)>, f64);

/// The controllers of these tests: rates, delays, servos and clock phases mixed.
const LOOPS: [Loop; 6] = [
    (200.0, 0, None, 0.0),
    (500.0, 1, None, 0.37),
    (1000.0, 3, Some((500.0, 20.0)), 0.0),
    (200.0, 2, Some((50.0, 2.0)), 0.5),
    (2000.0, 0, Some((2000.0, 5.0)), 0.9),
    (100.0, 1, None, 0.0),
];

/// The law path forced on the linear contact ([`realize_through`] its own law) agrees with
/// the matrix exponential ([`realize`]) over the whole run, under both rules: the same
/// contacts, their records to 1e-9 (docs/physics.md section 11, "Limits that hold").
#[test]
fn the_linear_law_through_the_law_path_agrees_with_the_matrix_exponential() {
    let settings = SimulationSettings::default();
    let mut worst: f64 = 0.0;
    for rule in [SeparationRule::Penetration, SeparationRule::Force] {
        let base = scenario(rule);
        for (rate, delay, servo, phase) in LOOPS {
            let s = base.with_controller(Some(controller(rate, delay, servo, phase)));
            let (exact, le) = realize(&s, &settings).unwrap();
            let (law, ll) = realize_through(&s.contact_law(), &s, &settings).unwrap();
            let what = format!("{rule:?} {rate} Hz delay {delay} servo {servo:?} phase {phase}");
            // The same loop: the linear law is its own stand-in.
            assert_eq!(le, ll, "{what}");
            assert_eq!(ll.contact_stand_in_stiffness, None, "{what}");
            assert_eq!(exact.stop_reason, law.stop_reason, "{what}");
            assert_eq!(exact.contacts.len(), law.contacts.len(), "{what}");
            let gap = contacts_gap(&exact, &law, false);
            assert!(gap < 1e-9, "{what}: {gap:e}");
            worst = worst.max(gap);
        }
    }
    eprintln!("linear law through the law path: largest relative gap {worst:e}");
}

/// The general law with `n = 1, p = 0, q = 1` is the linear contact clamped at 0; under
/// the `force` rule the clamp never acts, so the public path ([`realize`] dispatching on
/// the non-linear law) gives the linear contact's realized first contact.
#[test]
fn the_general_law_reduced_to_linear_under_the_force_rule_is_the_linear_contact() {
    let settings = SimulationSettings::default();
    let base = scenario(SeparationRule::Force);
    let general = ContactLaw::General {
        stiffness: 5e4,
        exponent: 1.0,
        damping: 30.0,
        penetration_exponent: 0.0,
        rate_exponent: 1.0,
    };
    for (rate, delay, servo, phase) in LOOPS {
        let s = base.with_controller(Some(controller(rate, delay, servo, phase)));
        let (exact, _) = realize(&s, &settings).unwrap();
        let (law, ll) = realize(&s.with_law(general), &settings).unwrap();
        let what = format!("{rate} Hz delay {delay} servo {servo:?} phase {phase}");
        // Its loop in contact is the stand-in's (k_eq, no damping), reported as such.
        assert!(ll.contact_stand_in_stiffness.is_some(), "{what}");
        let gap = contacts_gap(&exact, &law, true);
        assert!(gap < 1e-9, "{what}: {gap:e}");
    }
}

/// A contact force `F(δ, δ̇)`, N.
type LawForce = Box<dyn Fn(f64, f64) -> f64>;

/// The laws of the independent-integrator comparison: `(law, F(δ, δ̇))`, the force written
/// here from contact_law.rs's formulas (Hunt–Crossley's `α = 3(1 − e)/(2·v_ref)`, `v_ref`
/// the approach speed), clamped at 0.
fn laws() -> Vec<(ContactLaw, LawForce)> {
    let (k, n, e, v0) = (2e7, 1.5, 0.8, TARGET.1);
    let alpha = 3.0 * (1.0 - e) / (2.0 * v0);
    vec![
        (
            ContactLaw::HuntCrossley {
                stiffness: k,
                exponent: n,
                restitution: e,
                reference_speed: None,
            },
            Box::new(move |d: f64, r: f64| (k * d.max(0.0).powf(n) * (1.0 + alpha * r)).max(0.0)),
        ),
        (
            ContactLaw::Hertz {
                stiffness: k,
                exponent: n,
            },
            Box::new(move |d: f64, _| k * d.max(0.0).powf(n)),
        ),
    ]
}

/// The engine through Hunt–Crossley and Hertz agrees with fixed-step RK4 between the
/// samples (sharing no code with the library) on the realized first contact: its end,
/// `e_R`, the hand's velocity after it and the peak force, over rates, delays, servo
/// bandwidths and clock phases. The reference's steps are 0.25 µs: at 2 µs its error
/// reached 5e-9 in `e_R` for the light hand, falling onto the engine's value as the step
/// shrank.
#[test]
fn the_engine_through_a_law_agrees_with_an_independent_rk4_integrator() {
    let settings = SimulationSettings::default();
    let (m_t, v0) = TARGET;
    let mut cases = 0;
    let (mut worst_t, mut worst_e, mut worst_f): (f64, f64, f64) = (0.0, 0.0, 0.0);
    // The hand of tests/realized.rs, and a light one whose command jumps far at a sample.
    for (m_i, d_i, k_i) in [HAND, (1.0, 20.0, 10.0)] {
        let base = scenario(SeparationRule::Penetration).with_hand(Impedance::new(m_i, d_i, k_i));
        for (law, force) in laws() {
            let s = base.with_law(law);
            for rate in [200.0, 1000.0, 3000.0] {
                for delay in [0u32, 2] {
                    for servo in [None, Some((500.0, 20.0))] {
                        for phase in [0.0, 0.37] {
                            let reference = Setup {
                                m_i,
                                d_i,
                                k_i,
                                m_t,
                                k_c: f64::NAN,
                                d_c: f64::NAN,
                                v0,
                                rate,
                                delay: delay as usize,
                                servo,
                                phase,
                                h_max: 2.5e-7,
                            }
                            .first_contact_through(&*force, 10.0);
                            let c = controller(rate, delay, servo, phase);
                            let (run, _) = realize(&s.with_controller(Some(c)), &settings).unwrap();
                            let first = &run.contacts[0];
                            let (te, vt, vh, peak) =
                                reference.expect("the reference's contact ends");
                            let what = format!(
                                "{} m_i {m_i} {rate} Hz delay {delay} servo {servo:?} phase {phase}",
                                law.name()
                            );
                            let dt = (first.end.unwrap() - te).abs();
                            let de = (first.e_r.unwrap() + vt / v0).abs();
                            let dh = (first.hand_velocity_after.unwrap() - vh).abs() / v0;
                            assert!(dt < 1e-9, "{what}: t_e {:?} {te}", first.end);
                            assert!(de < 1e-9, "{what}: e_R {:?} {}", first.e_r, -vt / v0);
                            assert!(dh < 1e-9, "{what}: hand velocity");
                            // The peak: located on the dense output by the engine, the largest
                            // grid value (0.25 µs apart) by the reference, below it by O(h²).
                            let df = (first.peak_force - peak) / peak;
                            assert!(
                                (-1e-9..1e-6).contains(&df),
                                "{what}: peak force {} {peak}",
                                first.peak_force
                            );
                            worst_t = worst_t.max(dt);
                            worst_e = worst_e.max(de.max(dh));
                            worst_f = worst_f.max(df.abs());
                            cases += 1;
                        }
                    }
                }
            }
        }
    }
    assert_eq!(cases, 96);
    eprintln!(
        "through a law against RK4: |Δt_e| ≤ {worst_t:e} s, |Δe_R|, |Δv_h|/v0 ≤ {worst_e:e}, \
         peak force ≤ {worst_f:e} relative"
    );
}

/// As the rate grows, without delay and with the ideal servo, the realized first contact
/// through a law converges to the ideal one through it at first order in `T`: halving
/// the period halves the error in `e_R` (to 2–4 % here: Hertz's ratio is 2.24 from 1 to
/// 2 kHz, 2.07 from 4 to 8 kHz, a second-order term fading).
#[test]
fn through_a_law_the_realized_e_r_converges_to_the_ideal_one_as_one_over_the_rate() {
    let settings = SimulationSettings::default();
    for (law, _) in laws() {
        let s = scenario(SeparationRule::Penetration).with_law(law);
        let ideal = simulate(&s, &settings).unwrap().contacts[0].e_r.unwrap();
        let err: Vec<f64> = [4e3, 8e3, 16e3]
            .iter()
            .map(|&r| {
                let (run, _) =
                    realize(&s.with_controller(Some(Controller::new(r))), &settings).unwrap();
                (run.contacts[0].e_r.unwrap() - ideal).abs()
            })
            .collect();
        for w in err.windows(2) {
            let ratio = w[0] / w[1];
            assert!((1.9..2.1).contains(&ratio), "{}: {err:?}", law.name());
        }
        assert!(err[2] < 1e-3, "{}: {err:?}", law.name());
        eprintln!("{}: |e_R − ideal| at 4, 8, 16 kHz {err:?}", law.name());
    }
}

/// `simulate --json` with a law and a controller: the realized run through the law, the
/// loop's contact radius its stand-in's at the scenario's `k_eq`, said in a warning.
#[test]
fn simulate_reports_the_realized_hand_through_a_law_and_its_stand_in() {
    let args = [
        "simulate",
        "--problem",
        "problems/paper-fig5.json",
        "--contact-law",
        "hertz:2e7",
        "--control-rate",
        "500",
        "--json",
    ];
    let v = json_of(&args);
    let k_eq = num(&v, "contact_law.equivalent_stiffness");
    assert!(k_eq > 1e5, "{k_eq}");
    assert_eq!(num(&v, "realization.contact_stand_in_stiffness"), k_eq);
    assert!(num(&v, "realized.e_r") < 0.0);
    let warnings = v["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("linear stand-in")),
        "{warnings:?}"
    );
    // Without the law: no stand-in.
    let v = json_of(&[&args[..3], &args[5..]].concat());
    assert!(v["realization"].get("contact_stand_in_stiffness").is_none());
}

/// plot rate through a law with a controller is refused naming the law (its margin
/// lines are the linear contact's boundary), and writes nothing.
#[test]
fn a_rate_plot_through_a_law_with_a_controller_is_refused() {
    let dir = TempDir::new("realized-law");
    let svg = dir.path("rate.svg");
    let args = [
        "plot",
        "rate",
        "--out",
        &svg,
        "--problem",
        "problems/controlled-capture.json",
        "--design",
        "10.5374,580.288,80.5036",
        "--contact-law",
        "hertz:2e7",
        "--control-rate",
        "250",
    ];
    let (code, out, err) = vmitune(&args);
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("contact.law = hertz"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!std::path::Path::new(&svg).exists());
}

/// `problems/hertz-geometry.json` without its gripper (the realized capture sequence is
/// the linear contact's), written to `dir`.
fn hertz_without_grasp(dir: &TempDir) -> String {
    common::cli::without_grasp(dir, "problems/hertz-geometry.json", "hertz.json")
}

/// validate through a law with a controller (docs/physics.md section 11, "Design through
/// a law"): its nominal realized e_R is simulate's through the law to the bit; as the rate
/// grows (no delay, the ideal servo) it converges to the ideal hand's at first order in T;
/// the minimum control rate it gives is confirmed by validate just above and below it.
#[test]
fn validate_through_a_law_with_a_controller_holds_the_realized_hand() {
    let dir = TempDir::new("realized-law-design");
    let problem = hertz_without_grasp(&dir);
    let design = "126.104,241.27,6674.08";
    let validate = |rate: &str| {
        let args = [
            "validate",
            "--problem",
            &problem,
            "--design",
            design,
            "--samples",
            "5",
            "--sweep-points",
            "2",
            "--control-rate",
            rate,
            "--json",
        ];
        let (code, out, err) = vmitune(&args);
        let v: serde_json::Value =
            serde_json::from_str(&out).unwrap_or_else(|e| panic!("{rate} Hz: {e}: {err}"));
        (code, v)
    };
    let mut gaps = Vec::new();
    for rate in ["2500", "5000", "10000"] {
        let (code, v) = validate(rate);
        assert_eq!(code, 0, "{rate} Hz: {v}");
        let r = &v["realization"];
        gaps.push((num(r, "realized_e_r") - num(r, "ideal_e_r")).abs());
        // Every case through the law and the realized hand.
        let worst = &v["worst_case"];
        assert_eq!(worst["law"]["engine"], "sampled", "{worst}");
        assert!(worst["spectral_radius"].as_f64().is_some());
    }
    assert!(
        gaps.windows(2).all(|g| (1.8..2.2).contains(&(g[0] / g[1]))),
        "first order in T: {gaps:?}"
    );
    // The nominal realized e_R is simulate's through the law.
    let (_, v) = validate("5000");
    let sim = json_of(&[
        "simulate",
        "--problem",
        &problem,
        "--design",
        design,
        "--control-rate",
        "5000",
        "--json",
    ]);
    assert_eq!(
        v["realization"]["realized_e_r"], sim["realized"]["e_r"],
        "{} {}",
        v["realization"], sim["realized"]
    );
    // The minimum control rate, confirmed.
    let m = &v["realization"]["minimum_control_rate"];
    let (rate, failing) = (num(m, "rate"), num(m, "failing_rate"));
    assert!(
        failing < rate && rate / failing <= 1.0 + 1e-3 + 1e-12,
        "{m}"
    );
    assert_eq!(validate(&rate.to_string()).0, 0);
    assert_eq!(validate(&failing.to_string()).0, 1);
}

/// recommend through a law with a controller verifies with the realized hand through the
/// law, and its recommended design passes validate with that controller.
#[test]
fn recommend_through_a_law_with_a_controller_gives_a_design_validate_passes() {
    let dir = TempDir::new("realized-law-recommend");
    let problem = hertz_without_grasp(&dir);
    let v = json_of(&[
        "recommend",
        "--problem",
        &problem,
        "--control-rate",
        "500",
        "--grid",
        "4",
        "--samples",
        "5",
        "--json",
        "--quiet",
    ]);
    assert_eq!(v["status"], "recommended", "{v}");
    assert_eq!(v["search"]["nonlinear"]["engine"], "sampled");
    // Its validation ran the realized hand through the law: set only by that evaluator.
    let worst = &v["robust"]["worst_case"];
    assert_eq!(worst["law"]["engine"], "sampled", "{worst}");
    assert!(worst["spectral_radius"].as_f64().is_some(), "{worst}");
    // And the report says the loop's stability through the law is an indicator.
    assert!(
        v["realization"]["contact_stand_in_stiffness"]
            .as_f64()
            .is_some()
    );
    let d = &v["recommended"];
    let design = format!(
        "{},{},{}",
        num(d, "hand_mass"),
        num(d, "hand_damping"),
        num(d, "hand_stiffness")
    );
    let (code, out, err) = vmitune(&[
        "validate",
        "--problem",
        &problem,
        "--design",
        &design,
        "--control-rate",
        "500",
        "--samples",
        "5",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.starts_with("PASS"), "{out}");
}

/// The Fig. 5 case through a Hertz law with a 500 Hz controller.
const FIG5_HERTZ_500: [&str; 6] = [
    "--problem",
    "problems/paper-fig5.json",
    "--contact-law",
    "hertz:2e7",
    "--control-rate",
    "500",
];

/// The realized trace is drawn from the exact engine's phases: through a law,
/// `simulate --trace` and `plot trace` with a controller are refused naming the trace,
/// and write nothing (docs/physics.md section 11).
#[test]
fn the_realized_trace_through_a_law_is_refused() {
    let dir = TempDir::new("realized-law-trace");
    let (csv, svg) = (dir.path("t.csv"), dir.path("t.svg"));
    let given = FIG5_HERTZ_500;
    for args in [
        [&["simulate", "--trace", &csv][..], &given].concat(),
        [&["plot", "trace", "--out", &svg][..], &given].concat(),
    ] {
        let (code, out, err) = vmitune(&args);
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        assert!(
            err.contains("trace = of a realized run through the hertz law"),
            "{err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    assert!(!std::path::Path::new(&csv).exists());
    assert!(!std::path::Path::new(&svg).exists());
    // Without the law both draw the realized run.
    let (code, _, err) = vmitune(
        &[
            &["plot", "trace", "--out", &svg][..],
            &given[..2],
            &given[4..],
        ]
        .concat(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::read_to_string(&svg)
            .unwrap()
            .contains("commanded v_c")
    );
}

/// recommend and validate through a law with a controller and a grasp are refused naming
/// the grasp, before any run.
#[test]
fn a_design_through_a_law_with_a_controller_and_a_grasp_is_refused() {
    let given = [
        "--problem",
        "problems/hertz-geometry.json",
        "--control-rate",
        "500",
    ];
    for args in [
        [&["recommend"][..], &given].concat(),
        [
            &["validate", "--design", "126.104,241.27,6674.08"][..],
            &given,
        ]
        .concat(),
    ] {
        let (code, out, err) = vmitune(&args);
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        assert!(
            err.contains(
                "grasp = given: expected no grasp with a controller through the hunt_crossley law"
            ),
            "{err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}

/// The realized capture sequence is the linear contact's: a grasp with a controller
/// through a law is refused naming the grasp (docs/physics.md section 11).
#[test]
fn a_grasp_with_a_controller_through_a_law_is_refused() {
    let grasp = ["--closing-time", "0.3", "--capture-depth", "0.01"];
    let (code, out, err) = vmitune(&[&["simulate"][..], &FIG5_HERTZ_500, &grasp].concat());
    assert_eq!(code, 2, "{out}{err}");
    assert!(
        err.contains("grasp = given: expected no grasp with a controller through the hertz law"),
        "{err}"
    );
}

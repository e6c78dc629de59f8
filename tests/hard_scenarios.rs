//! Numerically hard but valid scenarios (issue 4): stiffness ratios `k_c/k_i` up to 1e8,
//! contacts lasting microseconds to minutes, damping ratios of exactly 1, no damping at
//! all, Zeno-like chattering, a moving equilibrium point. Each runs `vmitune simulate
//! --json` under a 20 s timeout and must give a correct answer (exit 0, JSON without NaN
//! or infinity, every null explained) or a clear one-line refusal; closed forms and the
//! independent reference integrator of tests/common/reference.rs check the answers.

mod common;
use common::cli::{Run, at, num, run_with_timeout};
use common::reference::*;

use serde_json::Value;
use std::f64::consts::PI;
use std::time::Duration;

const TIMEOUT: Duration = Duration::from_secs(20);

/// Runs the binary under [`TIMEOUT`], killing it and failing the test if it hangs.
fn run(args: &[String]) -> Run {
    run_with_timeout(args, TIMEOUT)
}

/// A scenario given by flags.
#[derive(Clone, Copy, Debug)]
struct Case {
    mi: f64,
    di: f64,
    ki: f64,
    mt: f64,
    v0: f64,
    kc: f64,
    dc: f64,
    force: bool,
    u: f64,
}

impl Case {
    fn new(mi: f64, di: f64, ki: f64, mt: f64, v0: f64, kc: f64, dc: f64) -> Self {
        Case {
            mi,
            di,
            ki,
            mt,
            v0,
            kc,
            dc,
            force: false,
            u: 0.0,
        }
    }

    fn force(mut self) -> Self {
        self.force = true;
        self
    }

    fn u(mut self, u: f64) -> Self {
        self.u = u;
        self
    }

    fn args(&self, extra: &[&str]) -> Vec<String> {
        let mut a: Vec<String> = vec!["simulate".into()];
        for (flag, v) in [
            ("--hand-mass", self.mi),
            ("--hand-damping", self.di),
            ("--hand-stiffness", self.ki),
            ("--target-mass", self.mt),
            ("--approach-speed", self.v0),
            ("--contact-stiffness", self.kc),
            ("--contact-damping", self.dc),
            ("--equilibrium-velocity", self.u),
        ] {
            // `{:?}` prints every f64 so that it parses back to the same value.
            a.push(format!("{flag}={v:?}"));
        }
        a.push(format!(
            "--separation={}",
            if self.force { "force" } else { "penetration" }
        ));
        a.extend(extra.iter().map(|s| s.to_string()));
        a.push("--json".into());
        a
    }

    fn reference(&self) -> RefScenario {
        RefScenario {
            mi: self.mi,
            di: self.di,
            ki: self.ki,
            mt: self.mt,
            v0: self.v0,
            kc: self.kc,
            dc: self.dc,
            rule: if self.force {
                RefRule::Force
            } else {
                RefRule::Penetration
            },
        }
    }
}

/// Every number in `v` is finite; returns how many there are.
fn walk_numbers(v: &Value, path: &str) -> usize {
    match v {
        Value::Number(n) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            assert!(x.is_finite(), "{path} = {n}");
            1
        }
        Value::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, x)| walk_numbers(x, &format!("{path}[{i}]")))
            .sum(),
        Value::Object(m) => m
            .iter()
            .map(|(k, x)| walk_numbers(x, &format!("{path}.{k}")))
            .sum(),
        _ => 0,
    }
}

/// The checks every simulate report must pass: finite numbers only, the values that are
/// never undefined present (serde_json writes a NaN as null), every null explained.
fn check_report(args: &[String], text: &str) -> Value {
    for bad in ["NaN", "nan", "inf", "Infinity"] {
        assert!(
            !text.contains(bad),
            "{args:?}: output contains {bad:?}:\n{text}"
        );
    }
    let v: Value = serde_json::from_str(text).unwrap_or_else(|e| panic!("{args:?}: {e}\n{text}"));
    assert_eq!(at(&v, "schema"), "vmitune.simulate/1");
    assert!(walk_numbers(&v, "") > 20);
    for key in [
        "scenario.hand_mass",
        "scenario.hand_damping",
        "scenario.hand_stiffness",
        "scenario.target_mass",
        "scenario.approach_speed",
        "scenario.contact_stiffness",
        "scenario.contact_damping",
        "scenario.equilibrium_velocity",
        "first_contact.start",
        "first_contact.peak_force",
        "first_contact.max_penetration",
        "boundary.restitution",
        "boundary.reduced_mass",
        "prediction.omega",
        "prediction.omega_free_end",
        "prediction.duration",
        "final.time",
        "final.target_velocity",
        "final.hand_velocity",
        "final.relative_target_velocity",
        "final.horizon",
    ] {
        assert!(at(&v, key).is_number(), "{args:?}: {key} = {}", at(&v, key));
    }
    let warnings: Vec<&str> = at(&v, "warnings")
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    let ended = !at(&v, "first_contact.end").is_null();
    for key in [
        "first_contact.duration",
        "first_contact.e_r",
        "first_contact.target_velocity",
        "first_contact.hand_velocity",
    ] {
        assert_eq!(at(&v, key).is_null(), !ended, "{args:?}: {key}");
    }
    if !ended {
        assert!(
            warnings.iter().any(|w| w.contains("did not end")),
            "{args:?}: {warnings:?}"
        );
        assert!(at(&v, "classification").is_null());
    }
    for (section, key) in [
        ("virtual_mass", "simulated"),
        ("virtual_mass", "impulse"),
        ("virtual_mass", "energy"),
        ("prediction", "impulse"),
        ("prediction", "energy"),
    ] {
        if at(&v, section)[key].is_null() {
            assert!(
                at(&v, section)["undefined"][key].is_string(),
                "{args:?}: {section}.{key} is null without a reason"
            );
        }
    }
    if at(&v, "boundary.virtual_mass_limit").is_null() {
        assert_eq!(num(&v, "boundary.restitution"), 0.0, "{args:?}");
    }
    if at(&v, "final.stroke").is_null() {
        assert_eq!(
            num(&v, "scenario.hand_stiffness"),
            0.0,
            "{args:?}: stroke null"
        );
    }
    let contacts = at(&v, "contacts").as_array().unwrap();
    assert_eq!(
        contacts.len() as u64,
        at(&v, "final.contacts").as_u64().unwrap()
    );
    assert!(contacts.len() as u64 <= at(&v, "final.max_contacts").as_u64().unwrap());
    for (i, c) in contacts.iter().enumerate() {
        for key in [
            "start",
            "target_velocity_before",
            "hand_velocity_before",
            "peak_force",
            "max_penetration",
        ] {
            assert!(
                c[key].is_number(),
                "{args:?}: contacts[{i}].{key} = {}",
                c[key]
            );
        }
        if i + 1 < contacts.len() {
            assert!(c["end"].is_number(), "{args:?}: contacts[{i}] did not end");
        }
    }
    assert!(num(&v, "final.time") <= num(&v, "final.horizon") * (1.0 + 1e-12));
    // The stop reason is reported, and a run cut short says so.
    let stop = at(&v, "final.stop_reason").as_str().unwrap();
    assert!(
        ["separated", "at_rest", "horizon", "max_contacts"].contains(&stop),
        "{stop}"
    );
    if stop == "horizon" || stop == "max_contacts" {
        assert_eq!(at(&v, "final.outcome"), "horizon");
        assert!(!warnings.is_empty(), "{args:?}: {stop} without a warning");
    }
    v
}

/// Runs a scenario that must be answered: exit 0 and a clean report.
fn simulate(case: &Case, extra: &[&str]) -> Value {
    let args = case.args(extra);
    let r = run(&args);
    assert!(!r.stderr.contains("panicked"), "{args:?}: {}", r.stderr);
    assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
    check_report(&args, &r.stdout)
}

/// Runs a scenario that must be answered or refused clearly: exit 0 with a clean report,
/// or exit 1 or 2 with exactly one line on stderr and nothing on stdout.
fn simulate_or_refuse(case: &Case, extra: &[&str]) -> Option<Value> {
    let args = case.args(extra);
    let r = run(&args);
    assert!(!r.stderr.contains("panicked"), "{args:?}: {}", r.stderr);
    match r.code {
        Some(0) => Some(check_report(&args, &r.stdout)),
        Some(1 | 2) => {
            assert!(r.stdout.is_empty(), "{args:?}: {}", r.stdout);
            assert_eq!(
                r.stderr.trim_end().lines().count(),
                1,
                "{args:?}: {}",
                r.stderr
            );
            assert!(r.stderr.starts_with("vmitune: "), "{}", r.stderr);
            println!("{args:?}: refused: {}", r.stderr.trim_end());
            None
        }
        c => panic!("{args:?}: exit {c:?}: {}", r.stderr),
    }
}

/// The first contact agrees with the reference integrator: `e_R` and the velocities at
/// its end to 1e-8 of `v0`, the contact duration, the largest penetration and the peak
/// force to 1e-8 relative. Where the end is
/// ill-conditioned (the gate signal crosses 0 so slowly that its rounding noise moves
/// the crossing), the duration may differ up to 1e-6 relative if the end states agree.
fn compare_with_reference(case: &Case, v: &Value) {
    let s = case.reference();
    let dur = num(v, "first_contact.duration");
    let r = reference_first_contact(&s, 1e-12, 1e-12, 10.0 * dur + 1.0)
        .unwrap_or_else(|| panic!("{case:?}: the reference contact did not end"));
    let e_r = num(v, "first_contact.e_r");
    println!(
        "{case:?}: e_R = {e_r:.15} (reference {:.15}), duration {dur:e} (reference {:e})",
        r.e_r, r.end
    );
    assert!(
        (e_r - r.e_r).abs() <= 1e-8,
        "{case:?}: e_R {e_r} vs {}",
        r.e_r
    );
    let u = case.u;
    let vt = num(v, "first_contact.target_velocity") - u;
    let vh = num(v, "first_contact.hand_velocity") - u;
    let tol = 1e-8 * case.v0;
    assert!(
        (vt - r.state_at_end[3]).abs() <= tol,
        "{case:?}: {vt} vs {:?}",
        r.state_at_end
    );
    assert!(
        (vh - r.state_at_end[2]).abs() <= tol,
        "{case:?}: {vh} vs {:?}",
        r.state_at_end
    );
    let dt = (dur - r.end).abs();
    if dt > 1e-8 * r.end {
        // Ill-conditioned end: the gate is flat there, so the same state is reached over
        // a range of times; the end states already agree above.
        let (ref_f, _) = reference_gate(case, &r.state_at_end);
        println!(
            "{case:?}: duration differs by {dt:e} s; the gate at the reference end is {ref_f:e}"
        );
        assert!(dt <= 1e-6 * r.end, "{case:?}: duration {dur} vs {}", r.end);
        assert!(
            ref_f.abs() <= 1e-9 * case.kc * case.v0 * r.end,
            "{case:?}: gate {ref_f}"
        );
    }
    // The record's extremes, located independently on the reference's dense output.
    for (field, want) in [
        ("first_contact.max_penetration", r.max_penetration),
        ("first_contact.peak_force", r.peak_force),
    ] {
        let got = num(v, field);
        assert!(
            (got - want).abs() <= 1e-8 * want.abs(),
            "{case:?}: {field} {got} vs {want}"
        );
    }
}

/// The force and the penetration of a state (the two gate signals).
fn reference_gate(case: &Case, x: &[f64; 4]) -> (f64, f64) {
    let delta = x[1] - x[0];
    (case.kc * delta + case.dc * (x[3] - x[2]), delta)
}

/// Conventional restitution of the linear contact for reduced mass `m` under the
/// penetration rule (docs/physics.md section 4).
fn e_penetration(kc: f64, dc: f64, m: f64) -> f64 {
    let zeta = dc / (2.0 * (kc * m).sqrt());
    if zeta < 1.0 {
        (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
    } else {
        0.0
    }
}

fn pure_mass_e_r(mi: f64, mt: f64, e: f64) -> f64 {
    (e * mi - mt) / (mi + mt)
}

#[test]
fn a_hand_far_faster_than_the_contact_is_a_wall_not_rounding_contacts() {
    // m_i = 1e-6 kg, d_i = 1e12 N·s/m: the hand's own rate d_i/m_i = 1e18 s⁻¹ beside the
    // contact's 31.6 rad/s. Within the first 1e-18 s the penetration (v0·t) is below the
    // closed form's rounding of δ (ε times its modes, ~3e-3 m), and the run used to end
    // three "contacts" of 1e-19 s there (e_R = −1, a negative virtual mass). The hand
    // barely moves (ẋ_h = F/d_i < 2e-10 m/s): the target meets a wall through the
    // contact, e_R = exp(−πζ/sqrt(1 − ζ²)) over π/ω_d, ζ = d_c/(2·sqrt(k_c·m_t)), to
    // the hand's 2e-9 of v0; under the force rule, to its own closed form.
    let (mt, v0, kc, dc) = (50.0, 0.1, 5e4, 30.0);
    for force in [false, true] {
        let mut c = Case::new(1e-6, 1e12, 0.0, mt, v0, kc, dc);
        if force {
            c = c.force();
        }
        let v = simulate(&c, &[]);
        assert_eq!(at(&v, "contacts").as_array().unwrap().len(), 1, "{c:?}");
        let zeta = dc / (2.0 * (kc * mt).sqrt());
        let wd = (kc / mt).sqrt() * (1.0 - zeta * zeta).sqrt();
        let e_r = num(&v, "first_contact.e_r");
        let duration = num(&v, "first_contact.duration");
        // Against the wall δ = (v0/ω_d)·e^{−σt}·sin ω_d t (σ = d_c/(2m_t)): the
        // penetration rule ends it at π/ω_d; the force rule where k_c·δ + d_c·δ̇ = 0,
        // tan ω_d t = −d_c·ω_d/(k_c − d_c·σ).
        let sigma = dc / (2.0 * mt);
        let (t_e, wall) = if force {
            let t = (PI - (dc * wd).atan2(kc - dc * sigma)) / wd;
            let rate = (-sigma * t).exp() * ((wd * t).cos() - sigma / wd * (wd * t).sin());
            (t, -rate)
        } else {
            (PI / wd, e_penetration(kc, dc, mt))
        };
        assert!((e_r - wall).abs() < 1e-7, "{c:?}: e_R {e_r} vs {wall}");
        assert!(
            (duration / t_e - 1.0).abs() < 1e-7,
            "{c:?}: {duration} vs {t_e}"
        );
        // The deepest penetration, where δ̇ = 0: tan ω_d t = ω_d/σ (before either end).
        let t_max = wd.atan2(sigma) / wd;
        let deepest = v0 / wd * (-sigma * t_max).exp() * (wd * t_max).sin();
        let got = num(&v, "first_contact.max_penetration");
        assert!(
            (got / deepest - 1.0).abs() < 1e-7,
            "{c:?}: {got} vs {deepest}"
        );
    }
}

#[test]
fn a_horizon_within_the_penetrations_rounding_leaves_the_contact_open() {
    // The Fig. 5 case stopped at 1e-17 s, before its penetration leaves rounding (a few
    // 1e-16 s): the first contact is undetermined, as at 1e-15 s, not ended at once.
    for horizon in ["1e-17", "1e-15", "1e-300"] {
        let c = Case::new(10.0, 300.0, 50.0, 50.0, 0.1, 5e4, 30.0);
        let v = simulate(&c, &["--horizon", horizon]);
        assert!(at(&v, "first_contact.e_r").is_null(), "{horizon}: {v}");
        assert!(at(&v, "first_contact.duration").is_null(), "{horizon}: {v}");
    }
}

#[test]
fn stiffness_ratio_up_to_1e8() {
    // k_c/k_i = 1e8 with light bodies and a stiff contact (the paper's masses are
    // `stiffness_ratio_1e8_with_the_paper_masses`).
    let c = Case::new(1.0, 1.0, 1.0, 1.0, 0.1, 1e8, 10.0);
    let v = simulate(&c, &[]);
    compare_with_reference(&c, &v);
    let c = c.force();
    let v = simulate(&c, &[]);
    compare_with_reference(&c, &v);
    // And the other way: k_i/k_c = 1e8 (a hand far stiffer than the contact).
    let c = Case::new(10.0, 300.0, 1e6, 50.0, 0.1, 1e-2, 0.0);
    if let Some(v) = simulate_or_refuse(&c, &[])
        && !at(&v, "first_contact.e_r").is_null()
    {
        compare_with_reference(&c, &v);
    }
}

#[test]
fn microsecond_contacts() {
    // Pure mass, equal masses, undamped: e_R = 0, duration π·sqrt(m̃/k_c) ≈ 0.22 µs.
    let (m, kc) = (0.01, 1e12);
    let c = Case::new(m, 0.0, 0.0, m, 0.1, kc, 0.0);
    let v = simulate(&c, &[]);
    let mr = 0.5 * m;
    let dur = PI * (mr / kc).sqrt();
    assert!(num(&v, "first_contact.e_r").abs() <= 1e-9, "{v}");
    assert!((num(&v, "first_contact.duration") - dur).abs() <= 1e-9 * dur);
    assert!((num(&v, "virtual_mass.simulated") - m).abs() <= 1e-9 * m);
    // Damped: e_R = (e·m_i − m_t)/(m_i + m_t) = (e − 1)/2.
    let c = Case::new(m, 0.0, 0.0, m, 0.1, kc, 10.0);
    let v = simulate(&c, &[]);
    let e = e_penetration(kc, 10.0, mr);
    let expect = pure_mass_e_r(m, m, e);
    assert!((num(&v, "first_contact.e_r") - expect).abs() <= 1e-9, "{v}");
    compare_with_reference(&c, &v);
    // An impedance hand at the same time scale.
    let c = Case::new(m, 1.0, 1.0, m, 0.1, kc, 10.0);
    let v = simulate(&c, &[]);
    compare_with_reference(&c, &v);
    let c = c.force();
    let v = simulate(&c, &[]);
    compare_with_reference(&c, &v);
}

#[test]
fn minute_long_contacts() {
    // Pure mass, 10 kg each, k_c = 0.01 N/m: the contact lasts π/ω_d ≈ 70 s.
    let (m, kc, dc) = (10.0, 1e-2, 1e-3);
    let c = Case::new(m, 0.0, 0.0, m, 0.1, kc, dc);
    let v = simulate(&c, &[]);
    let mr = 0.5 * m;
    let beta = dc / (2.0 * mr);
    let wd = (kc / mr - beta * beta).sqrt();
    let dur = PI / wd;
    assert!(dur > 60.0);
    assert!(
        (num(&v, "first_contact.duration") - dur).abs() <= 1e-9 * dur,
        "{} vs {dur}",
        num(&v, "first_contact.duration")
    );
    let expect = pure_mass_e_r(m, m, e_penetration(kc, dc, mr));
    assert!((num(&v, "first_contact.e_r") - expect).abs() <= 1e-9, "{v}");
    compare_with_reference(&c, &v);
    // An impedance hand, sticky, about 100 s.
    let c = Case::new(m, 1.0, 1e-2, m, 0.1, kc, 0.0);
    let v = simulate(&c, &[]);
    assert!(num(&v, "first_contact.duration") > 60.0);
    compare_with_reference(&c, &v);
    // Hours: k_c = 1e-6 N/m.
    let c = Case::new(m, 0.0, 0.0, m, 0.1, 1e-6, 0.0);
    let v = simulate(&c, &[]);
    let dur = PI * (mr / 1e-6).sqrt();
    assert!((num(&v, "first_contact.duration") - dur).abs() <= 1e-9 * dur);
    assert!(num(&v, "first_contact.e_r").abs() <= 1e-9);
}

#[test]
fn hand_damping_ratio_exactly_one() {
    let (mi, ki) = (10.0_f64, 50.0_f64);
    let di = 2.0 * (ki * mi).sqrt();
    for c in [
        Case::new(mi, di, ki, 50.0, 0.1, 5e4, 30.0),
        Case::new(mi, di, ki, 50.0, 0.1, 5e4, 30.0).force(),
        Case::new(mi, di, ki, 50.0, 0.1, 5e4, 0.0),
        Case::new(mi, di, ki, 5.0, 0.1, 5e4, 0.0),
    ] {
        let v = simulate(&c, &[]);
        compare_with_reference(&c, &v);
        // Under exact critical damping the prediction is still defined (closed form for
        // every damping regime).
        assert!(at(&v, "prediction.impulse").is_number(), "{v}");
    }
}

#[test]
fn contact_damping_ratio_exactly_one() {
    // A pure-mass hand, d_c = 2·sqrt(k_c·m̃): under the penetration rule e = 0, so
    // e_R = −m_t/(m_i + m_t) (the two bodies end with the same velocity).
    let (mi, mt, kc) = (10.0_f64, 50.0_f64, 5e4_f64);
    let mr = mi * mt / (mi + mt);
    let dc = 2.0 * (kc * mr).sqrt();
    let c = Case::new(mi, 0.0, 0.0, mt, 0.1, kc, dc);
    let v = simulate(&c, &[]);
    if !at(&v, "first_contact.e_r").is_null() {
        let e_r = num(&v, "first_contact.e_r");
        assert!((e_r - (-mt / (mi + mt))).abs() <= 1e-9, "e_R = {e_r}");
    } else {
        // Or the contact never ends (δ → 0 without crossing), which must be reported.
        assert_ne!(at(&v, "final.stop_reason"), "separated");
    }
    // The force rule: e = exp(−2) at critical damping.
    let c = c.force();
    let v = simulate(&c, &[]);
    let expect = pure_mass_e_r(mi, mt, (-2.0f64).exp());
    let e_r = num(&v, "first_contact.e_r");
    assert!((e_r - expect).abs() <= 1e-9, "e_R = {e_r} vs {expect}");
    compare_with_reference(&c, &v);
    // Both with an impedance hand.
    for c in [
        Case::new(mi, 300.0, 50.0, mt, 0.1, kc, dc),
        Case::new(mi, 300.0, 50.0, mt, 0.1, kc, dc).force(),
    ] {
        let v = simulate(&c, &[]);
        if !at(&v, "first_contact.e_r").is_null() {
            compare_with_reference(&c, &v);
        }
    }
}

#[test]
fn undamped_hand_and_contact() {
    // Pure mass: e = 1 and e_R = (m_i − m_t)/(m_i + m_t).
    for (mi, mt) in [(10.0, 50.0), (50.0, 10.0), (7.0, 7.0)] {
        let c = Case::new(mi, 0.0, 0.0, mt, 0.1, 5e4, 0.0);
        let v = simulate(&c, &[]);
        let expect = (mi - mt) / (mi + mt);
        assert!(
            (num(&v, "first_contact.e_r") - expect).abs() <= 1e-12,
            "{v}"
        );
        assert_eq!(num(&v, "boundary.restitution"), 1.0);
        assert!((num(&v, "virtual_mass.simulated") - mi).abs() <= 1e-9 * mi);
    }
    // With a spring: the contacts repeat; the run ends separated or its bound is reported.
    let c = Case::new(10.0, 0.0, 50.0, 50.0, 0.1, 5e4, 0.0);
    let v = simulate(&c, &[]);
    compare_with_reference(&c, &v);
    let v = simulate(&c, &["--max-contacts=2"]);
    assert_eq!(at(&v, "final.stop_reason"), "max_contacts");
    assert_eq!(at(&v, "final.contacts"), 2);
    let v = simulate(&c, &["--horizon=0.2"]);
    assert_eq!(at(&v, "final.stop_reason"), "horizon");
    // A light hand on a spring bouncing on a heavy target without loss: many contacts.
    let c = Case::new(1e-3, 0.0, 100.0, 100.0, 0.1, 1e6, 0.0);
    let v = simulate(&c, &[]);
    assert!(at(&v, "final.contacts").as_u64().unwrap() > 2, "{v}");
    compare_with_reference(&c, &v);
    // The bound on contacts is hit and reported.
    let v = simulate(&c, &["--max-contacts=5"]);
    assert_eq!(at(&v, "final.stop_reason"), "max_contacts");
}

#[test]
fn zeno_like_chattering() {
    for c in [
        // A light hand on a spring bouncing on a heavy target with losses: the bounces
        // shrink geometrically (a bouncing ball on the target).
        Case::new(1e-3, 0.0, 100.0, 100.0, 0.1, 1e6, 20.0).force(),
        Case::new(1e-3, 0.0, 100.0, 100.0, 0.1, 1e6, 20.0),
        Case::new(1e-4, 0.0, 1e3, 1e4, 0.1, 1e8, 100.0).force(),
        Case::new(1e-3, 0.0, 100.0, 100.0, 0.1, 1e6, 1.0).force(),
        // A very light, heavily damped hand under the force rule: in
        // `light_heavily_damped_hand_under_the_force_rule`.
    ] {
        if let Some(v) = simulate_or_refuse(&c, &[]) {
            if !at(&v, "first_contact.e_r").is_null() {
                compare_with_reference(&c, &v);
            }
            let contacts = at(&v, "contacts").as_array().unwrap();
            // Contacts are in order and do not overlap.
            for w in contacts.windows(2) {
                let end = w[0]["end"].as_f64().unwrap();
                assert!(end <= w[1]["start"].as_f64().unwrap(), "{c:?}");
            }
        }
    }
}

/// Contacts that creep out over minutes and end with the bodies moving apart at
/// 1e-21 to 1e-14 m/s (random runs of `benches/differential.py`): apart, `δ` then stays
/// within the rounding of the positions, and these runs touched again up to the
/// 1000-contact cap (or 42 times), with contacts 1e-23 m deep and no force. A 50-digit
/// integration of each (`python3 benches/contact_sequence_reference.py` with these flags)
/// separates for good after the first contact (no contact within 1e4 s), at the end times
/// and rates of `δ̇` below; docs/physics.md section 2 (touching within rounding).
#[test]
fn contacts_that_creep_out_separate_for_good() {
    for (c, (end, rate)) in [
        (
            Case::new(
                1.4700656712125146,
                1521.1510924769627,
                0.011487276871452937,
                0.01451039873177758,
                0.06907633165086237,
                21.2830727055583,
                66.94875399732175,
            ),
            (106.95203660562772, -8.1385e-21),
        ),
        (
            Case::new(
                0.12196915567003117,
                3129.997975253854,
                0.20888515231198848,
                1210.7966564764042,
                0.01462496109810249,
                8872907.568220077,
                0.011862783849973885,
            ),
            (8.167846885919592, -8.8913e-15),
        ),
        (
            Case::new(
                0.5092530760982683,
                258.34563501040765,
                0.016016609473493027,
                0.11019948328619161,
                0.016608652616538697,
                909.2127900444417,
                5865.673321548277,
            ),
            (163.10389010448597, -5.0643e-19),
        ),
        (
            Case::new(
                0.4288741114845885,
                1666.863389441351,
                0.08863318809415516,
                590.8456664553948,
                0.07988393913492435,
                7122409.394321696,
                2.736360098460106,
            )
            .force(),
            (7.713254177615821, -1.8729e-14),
        ),
    ] {
        let v = simulate(&c, &[]);
        let contacts = at(&v, "contacts").as_array().unwrap();
        assert_eq!(contacts.len(), 1, "{c:?}");
        assert_eq!(at(&v, "final.stop_reason"), "separated", "{c:?}");
        // The end itself is ill-conditioned: `δ` crosses 0 at the reference's `δ̇`
        // (`rate`, 1e-21 to 1e-14 m/s), while the closed form knows `δ` to about `ε`
        // times the contact's size (its largest penetration): the end to that over
        // `|δ̇|` (0.4 s for the first case, whose end is 9e-6 s off), and 1e-12 beside.
        let got = contacts[0]["end"].as_f64().unwrap();
        let depth = contacts[0]["max_penetration"].as_f64().unwrap();
        let tol = 64.0 * f64::EPSILON * depth / f64::abs(rate) + 1e-12 * end;
        assert!((got - end).abs() <= tol, "{c:?}: {got} vs {end} (±{tol})");
    }
}

/// k_c/k_i = 1e8 with the paper's masses: m_i = 10, d_i = 300, k_i = 0.01, m_t = 50,
/// k_c = 1e6, d_c = 30, whose long free relaxation afterwards (d_i/m_i = 30 s⁻¹ over
/// ~60000 s) once made the final hand velocity NaN (null).
#[test]
fn stiffness_ratio_1e8_with_the_paper_masses() {
    let c = Case::new(10.0, 300.0, 1e-2, 50.0, 0.1, 1e6, 30.0);
    let v = simulate(&c, &[]);
    compare_with_reference(&c, &v);
}

/// Zeno-like chattering of a very light, heavily damped hand under the force rule
/// (`d_i/m_i` = 1e6 to 1e8 s⁻¹), which once made the final hand velocity NaN (null).
#[test]
fn light_heavily_damped_hand_under_the_force_rule() {
    for c in [
        Case::new(1e-3, 1e3, 10.0, 10.0, 0.1, 1e5, 100.0).force(),
        Case::new(1e-4, 1e4, 100.0, 100.0, 0.1, 1e7, 1e3).force(),
        Case::new(1e-3, 1e3, 10.0, 10.0, 0.1, 1e5, 1e3).force(),
    ] {
        if let Some(v) = simulate_or_refuse(&c, &[])
            && !at(&v, "first_contact.e_r").is_null()
        {
            compare_with_reference(&c, &v);
        }
    }
}

#[test]
fn moving_equilibrium_point() {
    // The force depends on relative motion only: e_R, the contact duration and the
    // simulated virtual mass do not depend on u.
    for base in [
        Case::new(10.0, 300.0, 50.0, 50.0, 0.1, 5e4, 30.0),
        Case::new(10.0, 300.0, 50.0, 50.0, 0.1, 5e4, 30.0).force(),
        Case::new(10.0, 0.0, 0.0, 50.0, 0.1, 5e4, 30.0),
    ] {
        let v0 = simulate(&base, &[]);
        compare_with_reference(&base, &v0);
        for u in [0.5, -0.3, 1e-6, -0.1, 1e3, -1e3] {
            let c = base.u(u);
            let v = simulate(&c, &[]);
            let tol = 1e-9 * (1.0 + u.abs() / c.v0);
            for key in ["first_contact.e_r", "virtual_mass.simulated"] {
                let (a, b) = (num(&v, key), num(&v0, key));
                assert!(
                    (a - b).abs() <= tol * b.abs().max(1.0),
                    "{c:?}: {key} {a} vs {b}"
                );
            }
            let (a, b) = (
                num(&v, "first_contact.duration"),
                num(&v0, "first_contact.duration"),
            );
            assert!((a - b).abs() <= 1e-9 * b, "{c:?}: {a} vs {b}");
            assert_eq!(num(&v, "scenario.equilibrium_velocity"), u);
            // Velocities are reported in the approach frame.
            let vt = num(&v, "first_contact.target_velocity");
            let e_r = num(&v, "first_contact.e_r");
            assert!(
                (vt - u + e_r * c.v0).abs() <= 1e-12 * (1.0 + u.abs()),
                "{vt} {u} {e_r}"
            );
            if u.abs() < 10.0 {
                compare_with_reference(&c, &v);
            }
        }
    }
}

// Slow runs. The contract is an answer or a clear refusal, within the 20 s timeout.

/// A strongly damped contact under the penetration rule with a nearly free, heavy hand
/// (`d_i ≈ 0.025`, `k_i = 0`): after a few contacts the target pushes the hand along
/// for good, the pair slowing together with time constant `(m_i+m_t)/d_i ≈ 1.8e5 s`
/// while `δ = m_t·d_i·v/((m_i+m_t)·k_c)` stays positive. The automatic horizon is 1e7 s.
/// It once took 100 s to be refused (the sampling step stayed at the contact
/// oscillation's scale long after it had died out), then, answered fast, ended the push
/// by rounding noise — `x_t − x_h` of kilometre-scale positions — and chattered through
/// 988 noise contacts. Now the last contact lasts until the pair is at rest.
#[test]
fn critically_damped_contact_with_a_nearly_free_hand_is_quick() {
    let c = Case::new(
        183.33634163913356,
        0.024626026751137297,
        0.0,
        4251.0324407952285,
        0.006779415581768553,
        61702.48652511609,
        1916.4426134307362,
    );
    let v = simulate(&c, &[]);
    assert_eq!(at(&v, "final.stop_reason"), "at_rest");
    let contacts = v["contacts"].as_array().unwrap();
    assert!(contacts.len() < 20, "{} contacts", contacts.len());
    let last = contacts.last().unwrap();
    assert!(last["end"].is_null(), "{last}");
    // Rest: the energy fell by 1e24, so the speed by 1e12, after a push of about
    // ln(1e12)·(m_i+m_t)/d_i.
    let tau = (c.mi + c.mt) / c.di;
    let t_end = num(&v, "final.time");
    let push = t_end - last["start"].as_f64().unwrap();
    assert!(
        (push / tau - 1e12_f64.ln()).abs() < 1.0,
        "push {push} s, τ {tau} s"
    );
    compare_with_reference(&c, &v);
}

/// A 1 mg hand (`m_i = 1e-6`) on a 1e6 N/m contact under the force rule, with the
/// automatic horizon (the contact oscillation, ω ≈ 1e6 rad/s, dies out within
/// microseconds): answered within 20 s (it was once refused after 4 s). The contact then
/// lasts about half a period of the target on the hand's spring (98 s), far beyond what
/// an explicit integrator can follow at the 1e6 rad/s stability limit, so the check is
/// the limit this case is close to: a massless hand behind a rigid contact makes the
/// target meet the hand's own spring–damper, whose force-rule restitution is the closed
/// form of `contact_restitution(k_i, d_i, m_t)` (Schwager & Pöschel). The corrections
/// are of order `k_i/k_c = 1e-6` relative in the frequency and `m_i/m_t = 1e-9`.
#[test]
fn very_light_hand_under_the_force_rule_is_quick() {
    let c = Case::new(1e-6, 1.0, 1.0, 1e3, 0.1, 1e6, 0.5).force();
    let v = simulate(&c, &[]);
    let e_r = num(&v, "first_contact.e_r");
    let spring = vmitune::model::Contact::new(c.ki, c.di, vmitune::model::SeparationRule::Force);
    let limit = vmitune::restitution::contact_restitution(&spring, c.mt);
    assert!((e_r - limit).abs() < 1e-6, "e_R {e_r} vs limit {limit}");
    // The hand pushes the target back: the contact is sticky.
    assert_eq!(v["first_contact"]["sticky"], true, "{}", v["first_contact"]);
}

/// A nearly free hand (`d_i = 0.01`, `k_i = 0`) on an equal target through a stiff,
/// nearly critically damped contact: the first contact leaves both at about v0/2, the
/// hand's damper slows it, the target catches up, and the second contact never ends:
/// the pair slows together (time constant `(m_i+m_t)/d_i = 20 s`) with `δ > 0`. This
/// once took 40 s and reported 1000 contacts chattering at the rounding level of
/// `x_t − x_h`; then, answered fast, a separation by rounding noise at 435 s.
#[test]
fn nearly_free_hand_chattering_is_quick() {
    let c = Case::new(
        0.1,
        0.01,
        0.0,
        0.1,
        0.001,
        7697346.042617439,
        1178.7684636149315,
    );
    let v = simulate(&c, &[]);
    compare_with_reference(&c, &v);
    assert_eq!(at(&v, "final.stop_reason"), "at_rest");
    let contacts = v["contacts"].as_array().unwrap();
    assert_eq!(contacts.len(), 2, "{contacts:?}");
    assert!(contacts[1]["end"].is_null());
    let tau = (c.mi + c.mt) / c.di;
    let push = num(&v, "final.time") - contacts[1]["start"].as_f64().unwrap();
    assert!((push / tau - 1e12_f64.ln()).abs() < 1.0, "push {push} s");
    let v = simulate(&c, &["--max-contacts=1"]);
    assert_eq!(at(&v, "final.stop_reason"), "max_contacts");
}

// Issue 15, item 7: heavily over-damped contacts and the corners of the valid ranges.

/// The hand carrying the target after an over-damped contact has locked them: the pair
/// `M = m_i + m_t` leaves at `v = m_t·v0/M` on the hand's impedance, whose first
/// extreme is the stroke, `(v/ω)·exp(−ζ·φ/sqrt(1 − ζ²))` with `ω = sqrt(k_i/M)`,
/// `ζ = d_i/(2·sqrt(k_i·M))`, `φ = atan(sqrt(1 − ζ²)/ζ)`. The contact passes the force
/// through its damper, so `δ ≈ ∫F/d_c`: the penetration is largest when the target
/// stops decelerating, half a damped period on, `m_t·(v0 + v·exp(−ζπ/sqrt(1 − ζ²)))/d_c`.
fn locked_pair(c: &Case) -> (f64, f64) {
    let m = c.mi + c.mt;
    let v = c.mt * c.v0 / m;
    let omega = (c.ki / m).sqrt();
    let zeta = c.di / (2.0 * (c.ki * m).sqrt());
    let root = (1.0 - zeta * zeta).sqrt();
    let phi = (root / zeta).atan();
    let stroke = v / omega * (-zeta * phi / root).exp();
    let penetration = c.mt * (c.v0 + v * (-zeta * PI / root).exp()) / c.dc;
    (stroke, penetration)
}

/// `simulate --mt 50 --v0 0.1 --kc 5e4 --dc 1e10 --mi 0.5 --di 0.5 --ki 5000` once took
/// 26 s and exited 1 (5e6 sampling steps), `--dc 1e8` 5 s: the fast mode at `−d_c/m̃`
/// made the three slow roots look like a cluster, solved by `exp(A'·t)`, whose
/// oscillation capped the steps for the whole 1e7 s horizon. The first contact never
/// ends (the hand reverses while the damper holds the target: sticky) and the run comes
/// to rest; the stroke and the largest penetration are those of the locked pair.
#[test]
fn heavily_over_damped_contact_is_quick_and_exact() {
    for (dc, tol) in [(1e10, 1e-6), (1e8, 2e-4)] {
        let c = Case::new(0.5, 0.5, 5000.0, 50.0, 0.1, 5e4, dc);
        let args = c.args(&[]);
        let r = run(&args);
        assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
        assert!(r.elapsed < Duration::from_secs(2), "{:?}", r.elapsed);
        let v = check_report(&args, &r.stdout);
        assert_eq!(at(&v, "final.stop_reason"), "at_rest");
        assert_eq!(v["first_contact"]["sticky"], true);
        let (stroke, penetration) = locked_pair(&c);
        let s = num(&v, "final.stroke");
        assert!((s / stroke - 1.0).abs() < tol, "stroke {s} vs {stroke}");
        let p = num(&v, "first_contact.max_penetration");
        assert!(
            (p / penetration - 1.0).abs() < tol,
            "penetration {p} vs {penetration}"
        );
        // The target ends at rest with the hand.
        assert!(num(&v, "final.target_velocity").abs() < 1e-12 * c.v0);
    }
}

/// An over-damped contact that ends, against the independent integrator: the damper
/// (`d_c/m̃ = 2e6`) locks target and hand, whose over-damped impedance (`ζ ≈ 3.5`)
/// carries the pair back; under the force rule the contact ends as the pair's return
/// slows. The slow roots (about −7 and the creep at −1e-4) are within 1e-5 of the
/// spectral radius of each other: once solved by `exp(A'·t)`, now by its modes.
#[test]
fn over_damped_contact_that_ends_matches_the_reference() {
    let c = Case::new(1.0, 1e3, 1e4, 1.0, 0.1, 1e2, 1e6).force();
    let v = simulate(&c, &[]);
    compare_with_reference(&c, &v);
}

/// `recommend` over a contact-damping range up to 1e8 (`--grid 8 --samples 20`) once
/// ran past 60 s; now a few seconds (its answer: no design meets the margin, exit 1).
#[test]
fn recommend_over_a_wide_contact_damping_range_is_quick() {
    let args = [
        "recommend",
        "--mt",
        "50",
        "--v0",
        "0.1",
        "--kc",
        "5e4",
        "--dc",
        "1",
        "--contact-damping-range",
        "0:1e8",
        "--grid",
        "8",
        "--samples",
        "20",
        "--quiet",
    ];
    let r = run_with_timeout(&args, Duration::from_secs(30));
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert!(matches!(r.code, Some(0 | 1)), "{:?}: {}", r.code, r.stderr);
    assert!(r.stdout.contains("boundary"), "{}", r.stdout);
}

/// The locked pair's energy decay rate, 1/s: with `d_c` far above `m_t·ω` the damper
/// passes the force that carries the target, `F = m_t·ẍ` (`x` the pair's motion,
/// `ω² = k_i/M`), and dissipates `F²/d_c`; over a period that is `2σ·E` with
/// `2σ = m_t²·ω²/(M·d_c)` (first order in `m_t·ω/d_c`), plus `d_i/M` from the hand's
/// damper.
fn locked_pair_energy_rate(c: &Case) -> f64 {
    let m = c.mi + c.mt;
    c.mt * c.mt * c.ki / (m * m * c.dc) + c.di / m
}

/// Corners once refused after seconds ("more than 5000000 sampling steps"): an undamped
/// hand spring (`k_i = 1e12, d_i = 0`) behind a locking damper (`d_c = 1e12`). The pair
/// oscillates at `ω = sqrt(k_i/M)` (7e8 rad/s for `m_i = m_t = 1e-6`, 100 rad/s for
/// `m_i = 1e8`) while its energy decays at `2σ` ([`locked_pair_energy_rate`]), for
/// minutes or (`m_i = 1e8`: `2σ = 1e-28/s`) not at all. Once the sampling has seen one
/// swing, the rest of the contact is skipped: the envelope bounds of the watched
/// signals cannot beat their records, and the penetration's slow creep keeps it above
/// the oscillation. Closed forms: the pair leaves at `v = m_t·v0/M`, its stroke is
/// `v/ω`; the run comes to rest when the energy, `m_t/M` of the target's after the
/// locking, has fallen to 1e-24 of it, at `ln(1e24·m_t/M)/(2σ)`; the heavy hand carries
/// the target undamped to the horizon, where `ẋ_t = v·cos(ω·T)`.
#[test]
fn locked_pair_corners_are_answered_in_closed_form() {
    for v0 in [1e-9, 1e3] {
        let c = Case::new(1e-6, 0.0, 1e12, 1e-6, v0, 1e-6, 1e12);
        let m = c.mi + c.mt;
        let (v, omega) = (c.mt * v0 / m, (c.ki / m).sqrt());
        let args = c.args(&[]);
        let r = run(&args);
        assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
        assert!(r.elapsed < Duration::from_secs(2), "{:?}", r.elapsed);
        let out = check_report(&args, &r.stdout);
        assert_eq!(at(&out, "final.stop_reason"), "at_rest");
        assert_eq!(out["first_contact"]["sticky"], true);
        let rest = (1e24 * c.mt / m).ln() / locked_pair_energy_rate(&c);
        let t = num(&out, "final.time");
        assert!((t / rest - 1.0).abs() < 1e-6, "rest at {t} s vs {rest} s");
        let s = num(&out, "final.stroke");
        assert!(
            (s * omega / v - 1.0).abs() < 1e-9,
            "stroke {s} vs {}",
            v / omega
        );

        let c = Case::new(1e8, 0.0, 1e12, 1e-6, v0, 1e-6, 1e12);
        let m = c.mi + c.mt;
        let (v, omega) = (c.mt * v0 / m, (c.ki / m).sqrt());
        let args = c.args(&[]);
        let r = run(&args);
        assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
        assert!(r.elapsed < Duration::from_secs(2), "{:?}", r.elapsed);
        let out = check_report(&args, &r.stdout);
        assert_eq!(at(&out, "final.stop_reason"), "horizon");
        let horizon = num(&out, "final.time");
        assert_eq!(horizon, 1e7);
        let vt = num(&out, "final.target_velocity");
        let want = v * (omega * horizon).cos();
        assert!(
            (vt - want).abs() < 1e-5 * v,
            "target velocity {vt} vs {want}"
        );
        let s = num(&out, "final.stroke");
        assert!(
            (s * omega / v - 1.0).abs() < 1e-9,
            "stroke {s} vs {}",
            v / omega
        );
    }
}

/// A locked pair whose contact ends after about 2100 swings of the pair (12 600
/// sampling steps before the skip): `m_i = 2 > m_t = 1`, so the penetration's creep
/// (`≈ m̃·v0/d_c`, rate `k_c/d_c = 0.025/s`) starts `m_i/m_t` times above its
/// oscillation (`≈ m_t·v/d_c`, decaying at `σ ≈ 0.017/s`) and falls below it after
/// about `ln 2/(k_c/d_c − σ) ≈ 83 s`; the contact ends at the first trough that
/// reaches 0, 132 s in. The skip jumps to where the creep's lower bound meets the
/// oscillation's envelope; the end is located on the exact solution from there, as the
/// independent integrator finds it.
#[test]
fn locked_pair_whose_creep_ends_the_contact_matches_the_reference() {
    let c = Case::new(2.0, 0.0, 3e4, 1.0, 0.1, 2.5e3, 1e5);
    let v = simulate(&c, &["--max-contacts=1"]);
    assert_eq!(v["first_contact"]["sticky"], true);
    let d = num(&v, "first_contact.duration");
    assert!(d > 100.0 && d < 150.0, "duration {d} s");
    compare_with_reference(&c, &v);
}

/// Every corner of the valid ranges of docs/errors.md (`m_i, m_t ∈ {1e-6, 1e8}`,
/// `k_c ∈ {1e-6, 1e12}`, `d_i, k_i, d_c ∈ {0, 1e12}`, `v0 ∈ {1e-9, 1e3}`) is answered
/// with a sane report under the watchdog, none refused; an answered first
/// contact keeps `|e_R| ≤ 1` (the system is passive: the target cannot leave faster than
/// it came) and stays in `[−1, 1]`. `benches/corners.rs` times them.
#[test]
fn corners_of_the_valid_ranges() {
    let mut refused = Vec::new();
    let mut slowest = (Duration::ZERO, String::new());
    for mi in [1e-6, 1e8] {
        for mt in [1e-6, 1e8] {
            for kc in [1e-6, 1e12] {
                for di in [0.0, 1e12] {
                    for ki in [0.0, 1e12] {
                        for dc in [0.0, 1e12] {
                            for v0 in [1e-9, 1e3] {
                                let c = Case::new(mi, di, ki, mt, v0, kc, dc);
                                let start = std::time::Instant::now();
                                let v = simulate_or_refuse(&c, &[]);
                                let dt = start.elapsed();
                                if dt > slowest.0 {
                                    slowest = (dt, format!("{c:?}"));
                                }
                                let Some(v) = v else {
                                    refused.push(c);
                                    continue;
                                };
                                if let Some(e_r) = v["first_contact"]["e_r"].as_f64() {
                                    assert!(e_r.abs() <= 1.0 + 1e-9, "{c:?}: e_R = {e_r}");
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    println!("slowest corner: {:?} {}", slowest.0, slowest.1);
    // Every corner is answered: the undamped hand spring behind a locking damper, once
    // refused (the pair oscillating for minutes at up to 7e8 rad/s), too.
    assert!(refused.is_empty(), "refused: {refused:?}");
}

// Issue 15, items 8, 9, 11.

/// The `general` law with `p = 0, q = 1, d = 1e16` once ran 27 s and exited 1: it is
/// refused at once, naming the law's field, with the damping the engine can follow.
#[test]
fn general_law_too_over_damped_for_the_runge_kutta_engine_is_refused_at_once() {
    let law = r#"{"general": {"stiffness": 5e4, "exponent": 1, "damping": 1e16, "penetration_exponent": 0, "rate_exponent": 1}}"#;
    let args = [
        "simulate",
        "--problem",
        "problems/paper-fig5.json",
        "--contact-law",
        law,
    ];
    let r = run_with_timeout(&args, Duration::from_secs(10));
    assert!(r.elapsed < Duration::from_secs(3), "{:?}", r.elapsed);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert_eq!(r.stderr.trim_end().lines().count(), 1, "{}", r.stderr);
    assert!(
        r.stderr.starts_with(
            "vmitune: contact.law.general.damping = 1e16: expected at most about 4.12e9 N·s/m for this scenario"
        ),
        "{}",
        r.stderr
    );
    // A damping the engine can follow within its budget still runs.
    let law = law.replace("1e16", "1e6");
    let args = [
        "simulate",
        "--problem",
        "problems/paper-fig5.json",
        "--contact-law",
        &law,
        "--json",
    ];
    let r = run_with_timeout(&args, TIMEOUT);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
}

/// The dynamics are invariant under the shift by `u`: e_R and the simulated m_v are the
/// same to the bit for `u = 0` and `u = ±1e3` with `v0 = 1e-9` (once they kept 4 digits),
/// for the linear and a non-linear law, and `recommend` picks the same design.
#[test]
fn results_do_not_depend_on_u_to_the_bit() {
    // The Hertz problem's approach speed has a range (3–7 cm/s) that a given value must
    // lie in: a copy without it takes 1 µm/s.
    let dir = common::tempdir::TempDir::new("u-bits");
    let mut hertz: Value = serde_json::from_str(
        &std::fs::read_to_string(common::cli::root().join("problems/hertz-geometry.json")).unwrap(),
    )
    .unwrap();
    hertz["target"]
        .as_object_mut()
        .unwrap()
        .remove("approach_speed_range");
    let hertz = dir.write("hertz-geometry.json", &hertz.to_string());
    for (problem, v0) in [
        ("problems/paper-fig5.json", "1e-9"),
        (hertz.as_str(), "1e-6"),
    ] {
        let json = |u: &str| {
            let args = [
                "simulate",
                "--problem",
                problem,
                "--v0",
                v0,
                "--u",
                u,
                "--json",
            ];
            let r = run(&args.map(String::from));
            assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
            serde_json::from_str::<Value>(&r.stdout).unwrap()
        };
        let base = json("0");
        for u in ["1e3", "-1e3"] {
            let v = json(u);
            for key in [
                "first_contact.e_r",
                "first_contact.duration",
                "first_contact.peak_force",
                "first_contact.max_penetration",
                "virtual_mass.simulated",
                "virtual_mass.impulse",
                "virtual_mass.energy",
            ] {
                assert_eq!(at(&v, key), at(&base, key), "{problem} u = {u}: {key}");
            }
        }
    }
    let rec = |u: &str| {
        let args = [
            "recommend",
            "--problem",
            "problems/paper-target.json",
            "--v0",
            "1e-9",
            "--u",
            u,
            "--grid",
            "12",
            "--samples",
            "50",
            "--json",
            "--quiet",
        ];
        let r = run(&args.map(String::from));
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        let mut v: Value = serde_json::from_str(&r.stdout).unwrap();
        // The one field that carries u.
        let path = find_key(&mut v, "equilibrium_velocity").expect("u is reported");
        *path = Value::Null;
        v
    };
    assert_eq!(rec("0"), rec("1e3"));
}

/// The first value under `key` anywhere in `v`.
fn find_key<'a>(v: &'a mut Value, key: &str) -> Option<&'a mut Value> {
    match v {
        Value::Object(m) => {
            if m.contains_key(key) {
                return m.get_mut(key);
            }
            m.values_mut().find_map(|x| find_key(x, key))
        }
        Value::Array(a) => a.iter_mut().find_map(|x| find_key(x, key)),
        _ => None,
    }
}

/// `--trace` without `--trace-step` once refused the automatic step (a 1e-17 s first
/// contact in a longer run: 1.8e7 rows); the automatic choice always satisfies the
/// trace's limit.
#[test]
fn automatic_trace_step_is_always_accepted() {
    let dir = std::env::temp_dir().join(format!("vmitune-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("t.csv");
    let c = Case::new(1e-6, 1e12, 0.0, 1e8, 1e3, 1e12, 1e12);
    let mut args = c.args(&[]);
    args.pop(); // no --json
    args.push(format!("--trace={}", path.display()));
    let r = run(&args);
    assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
    let rows = std::fs::read_to_string(&path).unwrap().lines().count();
    assert!(rows > 2 && rows <= 10_000_001, "{rows} rows");
    let _ = std::fs::remove_dir_all(&dir);
    // The library's choice, for runs that refused it.
    for (first, total) in [
        (Some(1e-17), 3.6e-12),
        (None, 1e7),
        (Some(0.0), 0.0),
        (None, 0.0),
    ] {
        let step = vmitune::simulation::auto_trace_step(first, total);
        assert!(step > 0.0 && step <= 1e7, "{step}");
        assert!(
            total / step <= 5e6 * (1.0 + 1e-12),
            "{first:?} {total}: {step}"
        );
    }
}

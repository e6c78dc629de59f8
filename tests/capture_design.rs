//! Issue 17: the design recommended for each shipped problem with a grasp, re-simulated
//! outside the search scenario by scenario, captures in every corner and Monte Carlo
//! sample with the time margin (docs/physics.md section 10), and keeps its stroke within
//! `max_stroke` over the whole capture sequence. With a controller (docs/physics.md
//! section 11) the requirement is held on the realized capture sequence, and the held loop
//! must be stable.

use vmitune::design::evaluate::{corner_set, monte_carlo_set};
use vmitune::design::{DesignOverrides, DesignProblem, RecommendReport};
use vmitune::problem::{ProblemFile, ScenarioOverrides};
use vmitune::{Impedance, simulate};

fn problem(name: &str) -> DesignProblem {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(name);
    let file = ProblemFile::load(&path).unwrap();
    DesignProblem::from_file(
        &file,
        &ScenarioOverrides::default(),
        &DesignOverrides::default(),
    )
    .unwrap()
}

fn recommended(p: &DesignProblem) -> Impedance {
    let report = RecommendReport::new(p).unwrap();
    let d = report
        .recommended
        .as_ref()
        .unwrap_or_else(|| panic!("no design: {}", report.to_text()));
    Impedance::new(d.hand_mass, d.hand_damping, d.hand_stiffness)
}

/// Every corner and sample of `p`, simulated with `hand` by the public `simulate`.
fn check_captures(name: &str, p: &DesignProblem, hand: Impedance) {
    let mu = p.capture.expect("a problem with a grasp").time_margin;
    let mut set = corner_set(p);
    set.extend(monte_carlo_set(p, p.settings.samples, p.settings.seed));
    for (i, s) in set.iter().enumerate() {
        let s = s.with_hand(hand);
        let sim = simulate(&s, &p.simulation).unwrap();
        let c = sim
            .capture
            .unwrap_or_else(|| panic!("{name} #{i}: no capture"));
        assert!(c.captured(), "{name} #{i}: not captured: {c:?}");
        let required = (1.0 + mu) * c.grasp.closing_end();
        if let Ok(w) = c.window {
            assert!(
                w >= required * (1.0 - 1e-9),
                "{name} #{i}: W = {w} s < (1 + μ)·t_c = {required} s"
            );
        }
        if let Some(limit) = p.constraints.max_stroke {
            let total = c.total_stroke().expect("a bounded held stroke");
            assert!(
                total <= limit * (1.0 + 1e-9),
                "{name} #{i}: total stroke {total} m > {limit} m"
            );
        }
        if let Some(v) = c.grasp.max_catch_speed {
            let speed = c.relative_speed_at_closure.unwrap();
            assert!(speed <= v, "{name} #{i}: catch speed {speed} > {v}");
        }
    }
}

#[test]
fn the_recommended_designs_capture_in_every_corner_and_sample() {
    for name in [
        "upper-stage-1500kg.json",
        "cubesat-12kg.json",
        "microsat-offset-contact.json",
        "paper-target.json",
    ] {
        let p = problem(name);
        assert!(p.nominal.grasp.is_some(), "{name} ships with a grasp");
        check_captures(name, &p, recommended(&p));
    }
}

#[test]
fn a_design_that_lets_the_target_go_too_soon_fails_the_capture_requirement() {
    // The upper stage's recommended hand, with a gripper far slower than its window.
    let mut p = problem("upper-stage-1500kg.json");
    let hand = Impedance::new(764.286, 3399.79, 14775.8);
    let slow = p.nominal.grasp.unwrap().with_closing_time(30.0);
    p.nominal.grasp = Some(slow);
    p.uncertainty.closing_time = None;
    let corners = corner_set(&p);
    let e = vmitune::design::evaluate::evaluate(&p, hand, &corners).unwrap();
    let summary = e.capture.unwrap();
    assert!(summary.worst_utilization > 1.0, "{summary:?}");
    assert!(!e.pass());
    assert!(
        e.failures.iter().any(|f| f.contains("capture window")),
        "{:?}",
        e.failures
    );
}

/// With a controller (docs/physics.md section 11, "The realized capture sequence") the
/// capture requirement is held on the realized hand's capture sequence: the evaluation's
/// shortest window is the shortest realized window over the scenarios (not the ideal
/// impedance's, which differs), and each case carries its held loop's spectral radius.
#[test]
fn with_a_controller_the_capture_requirement_is_held_on_the_realized_sequence() {
    use vmitune::design::evaluate::CaseEvaluator;
    use vmitune::design::realized::RealizedCases;
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/controlled-capture.json");
    let file = ProblemFile::load(&path).unwrap();
    let mut o = ScenarioOverrides::default();
    o.grasp.closing_time = Some(0.3);
    o.grasp.capture_depth = Some(0.01);
    let p = DesignProblem::from_file(&file, &o, &DesignOverrides::default()).unwrap();
    assert!(p.capture.is_some() && p.nominal.controller.is_some());
    let hand = Impedance::new(10.5374, 580.288, 80.5036);
    let set = corner_set(&p);
    let e = RealizedCases(&p).evaluate(hand, &set).unwrap();
    let (mut realized, mut ideal) = (f64::INFINITY, f64::INFINITY);
    for s in &set {
        let s = s.with_hand(hand);
        let (run, _) = vmitune::realize(&s, &p.simulation).unwrap();
        let k = run.capture.unwrap();
        realized = realized.min(k.window_or_infinite());
        let i = simulate(&s.with_controller(None), &p.simulation)
            .unwrap()
            .capture
            .unwrap();
        ideal = ideal.min(i.window_or_infinite());
    }
    let summary = e.capture.unwrap();
    assert_eq!(summary.shortest_window, Some(realized), "{summary:?}");
    assert!((realized / ideal - 1.0).abs() > 1e-3, "{realized} {ideal}");
    let nominal = vmitune::realize(&p.nominal.with_hand(hand), &p.simulation)
        .unwrap()
        .0;
    assert_eq!(
        e.nominal.held_spectral_radius,
        nominal
            .capture
            .unwrap()
            .held_loop
            .map(|l| l.spectral_radius)
    );
    assert!(e.pass(), "{:?}", e.failures);
}

/// A hand whose loop is stable in contact and apart but not holding the target's mass
/// (a light impedance mass reading the held load through a fast servo; the closed form
/// of tests/realized.rs) fails with a grasp, and passes the loop's check without one.
#[test]
fn an_unstable_held_loop_fails_the_design() {
    use vmitune::design::evaluate::CaseEvaluator;
    use vmitune::design::realized::RealizedCases;
    let mut p = DesignProblem::builder(50.0, 0.1, 100.0, 0.0)
        .grasp(vmitune::Grasp::new(0.05, 0.01))
        .build()
        .unwrap();
    p.nominal.controller = Some(vmitune::Controller::new(100.0).servo(300.0, 1.0));
    let hand = Impedance::new(1.0, 0.0, 0.0);
    let unstable = |f: &str| f.contains("held loop is unstable");
    let cases = [p.nominal];
    let e = RealizedCases(&p).evaluate(hand, &cases).unwrap();
    assert!(e.nominal.held_spectral_radius.unwrap() > 1.0);
    assert!(!e.nominal.loop_unstable());
    assert!(e.failures.iter().any(|f| unstable(f)), "{:?}", e.failures);
    assert!(!RealizedCases(&p).loop_stable(&cases[0], hand).unwrap());
    let mut q = p;
    q.nominal.grasp = None;
    q.capture = None;
    let cases = [q.nominal];
    let e = RealizedCases(&q).evaluate(hand, &cases).unwrap();
    assert_eq!(e.nominal.held_spectral_radius, None);
    assert!(!e.failures.iter().any(|f| unstable(f)), "{:?}", e.failures);
    assert!(RealizedCases(&q).loop_stable(&cases[0], hand).unwrap());
}

//! The capture sequence of docs/physics.md section 10: the capture window `W`, the catch
//! at `t_c = t_l + t_g` and the held phase.
//!
//! Expected values come from closed forms derived by hand in the comments below (the
//! elastic first contact of a free hand, the modal solution of an undamped first contact,
//! the undamped held oscillator), from the independent RK4 integrator of
//! `tests/common/capture_reference.rs`, from the Runge–Kutta engine against the exact one,
//! and from properties the contract implies (monotonicity in `D`, `W ≥ t_c` when caught,
//! strokes). The grasp must not change the uncaught run.
//!
//! One test, `bug_stroke_before_keeps_its_precision_at_short_closing_times`, is marked
//! `#[ignore]`: it fails on a library bug (the exact engine's `x_h` at short times),
//! described in its comment; `cargo test --release --test capture -- --ignored` runs it.

mod common;

use common::capture_reference::{CaptureCase, RefCapture, reference_capture};
use common::cli::{at, json_of, num, vmitune};
use proptest::prelude::*;
use std::f64::consts::PI;
use vmitune::capture::Miss;
use vmitune::{
    Capture, Contact, EngineKind, Grasp, Impedance, Scenario, SeparationRule, Simulation,
    SimulationSettings, Target, simulate, simulate_with,
};

// ---------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------

/// `(m_i, d_i, k_i, m_t, v0, k_c, d_c)`.
type Params = (f64, f64, f64, f64, f64, f64, f64);

fn scenario((mi, di, ki, mt, v0, kc, dc): Params) -> Scenario {
    Scenario::new(
        Impedance::new(mi, di, ki),
        Target::new(mt, v0),
        Contact::new(kc, dc, SeparationRule::Penetration),
    )
}

fn run(s: &Scenario) -> Simulation {
    simulate(s, &SimulationSettings::default()).expect("simulation runs")
}

/// The scenario with a gripper closing at `t_c` (split 30 % latency, 70 % closing time so
/// that both count) and capture depth `depth`.
fn with_grasp(s: &Scenario, tc: f64, depth: f64, vmax: Option<f64>) -> Scenario {
    let g = Grasp::new(0.7 * tc, depth)
        .latency(0.3 * tc)
        .max_catch_speed(vmax);
    s.with_grasp(Some(g))
}

fn capture_of(s: &Scenario) -> Capture {
    run(s)
        .capture
        .expect("a scenario with a grasp has a capture")
}

#[track_caller]
fn assert_rel(got: f64, want: f64, rel: f64, what: &str) {
    let err = (got - want).abs();
    assert!(
        err <= rel * want.abs().max(f64::MIN_POSITIVE),
        "{what}: got {got:e}, want {want:e} (relative error {:e} > {rel:e})",
        err / want.abs()
    );
}

/// `|got − want| ≤ rel·scale`, for quantities that may be 0 (gaps, velocities).
#[track_caller]
fn assert_abs(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got:e}, want {want:e} (difference {:e} > {tol:e})",
        (got - want).abs()
    );
}

/// The free damped oscillator `m·ẍ + d·ẋ + k·x = 0` from `(x0, v0)` after `t`, by hand:
/// roots `r = −σ ± sqrt(σ² − k/m)`, `σ = d/(2m)`; under-damped
/// `x = e^{−σt}·(x0·cos ωt + (v0 + σ·x0)/ω·sin ωt)`, `ω = sqrt(k/m − σ²)`; over-damped
/// `x = A·e^{r₁t} + (x0 − A)·e^{r₂t}`, `A = (v0 − r₂·x0)/(r₁ − r₂)`; critical
/// `x = (x0 + (v0 + σ·x0)·t)·e^{−σt}`; `d = k = 0`: `x0 + v0·t`.
fn free_oscillator(m: f64, d: f64, k: f64, x0: f64, v0: f64, t: f64) -> (f64, f64) {
    if d == 0.0 && k == 0.0 {
        return (x0 + v0 * t, v0);
    }
    let sigma = 0.5 * d / m;
    let disc = sigma * sigma - k / m;
    if disc < 0.0 {
        let w = (-disc).sqrt();
        let (sn, cs, e) = ((w * t).sin(), (w * t).cos(), (-sigma * t).exp());
        let x = e * (x0 * cs + (v0 + sigma * x0) / w * sn);
        let v = e * (v0 * cs - (sigma * v0 + (k / m) * x0) / w * sn);
        (x, v)
    } else if disc > 0.0 {
        let q = disc.sqrt();
        let (r1, r2) = (-sigma + q, -sigma - q);
        let a = (v0 - r2 * x0) / (r1 - r2);
        let b = x0 - a;
        let (e1, e2) = ((r1 * t).exp(), (r2 * t).exp());
        (a * e1 + b * e2, a * r1 * e1 + b * r2 * e2)
    } else {
        let e = (-sigma * t).exp();
        let c = v0 + sigma * x0;
        ((x0 + c * t) * e, (c - sigma * (x0 + c * t)) * e)
    }
}

/// The state `[x_h, x_t, ẋ_h, ẋ_t]` at time `t` of the uncaught run, from the library by a
/// route other than the closing: a run whose horizon is `t`, or, when that run separates
/// for good earlier, its final state carried on by the free motion in closed form (the
/// hand's free oscillator, the target's uniform motion); `None` when the run stops at its
/// horizon or contact bound before `t`.
fn library_state_at(s: &Scenario, t: f64) -> Option<[f64; 4]> {
    use vmitune::simulation::StopReason;
    let sim = simulate(
        &s.with_grasp(None),
        &SimulationSettings::default().horizon(Some(t)),
    )
    .unwrap();
    let x = sim.final_state;
    let dt = t - sim.final_time;
    if dt.abs() <= 1e-12 * t {
        return Some([x[0], x[1], x[2], x[3]]);
    }
    match sim.stop_reason {
        StopReason::Separated => {
            let h = s.hand;
            let (xh, vh) = free_oscillator(h.mass, h.damping, h.stiffness, x[0], x[2], dt);
            Some([xh, x[1] + x[3] * dt, vh, x[3]])
        }
        StopReason::AtRest => Some([x[0], x[1], x[2], x[3]]),
        _ => None,
    }
}

// ---------------------------------------------------------------------------------------
// Closed forms
// ---------------------------------------------------------------------------------------

/// A free hand (`k_i = d_i = 0`) and an undamped contact, by hand: the pair's relative
/// motion in contact is `m̃·δ̈ = −k_c·δ` with `m̃ = m_i·m_t/(m_i + m_t)`, so
/// `δ = (v0/ω)·sin(ω t)`, `ω = sqrt(k_c/m̃)`, and the contact ends at
/// `t_e = π/ω = π·sqrt(m̃/k_c)` with `δ̇ = −v0`. Nothing acts on the hand afterwards, so
/// the gap grows at `v0`: `W = t_e + D/v0`. The centre of mass moves at
/// `v_cm = m_t·v0/(m_i + m_t)` throughout; after the contact the hand moves at `2·v_cm`
/// and the target at `(m_t − m_i)·v0/(m_i + m_t)`, so a catch at `t_c ∈ (t_e, W)` gives
/// `v_p = v_cm`, `|J| = m_t·|v_cm − ẋ_t| = m̃·v0`, a gap `v0·(t_c − t_e)`, and (the hand
/// moving forward throughout, `ẋ_h = (m_t/(m_i + m_t))·v0·(1 − cos ω t) ≥ 0` in contact)
/// the stroke before `t_c` is `x_h(t_c) = v_cm·t_e + 2·v_cm·(t_c − t_e)`.
#[test]
fn free_hand_elastic_contact_window_and_drifting_pair_in_closed_form() {
    for &(mi, mt, v0, kc, depth) in &[
        (10.0, 20.0, 0.1, 1e4, 0.02),
        (5.0, 50.0, 0.3, 2e5, 0.001),
        (60.0, 3.0, 0.05, 1e3, 0.1),
        (100.0, 1.0, 0.02, 5e4, 0.005),
    ] {
        let base = scenario((mi, 0.0, 0.0, mt, v0, kc, 0.0));
        let m_red = mi * mt / (mi + mt);
        let te = PI * (m_red / kc).sqrt();
        let w = te + depth / v0;
        let v_cm = mt * v0 / (mi + mt);
        let what = format!("m_i {mi}, m_t {mt}, v0 {v0}, k_c {kc}, D {depth}");

        // Caught between the contact's end and the window's end.
        let tc = te + 0.5 * depth / v0;
        let sim = run(&with_grasp(&base, tc, depth, None));
        let end = sim.contacts[0].end.expect("the contact ends");
        assert_rel(end, te, 1e-9, &format!("{what}: t_e"));
        assert_eq!(sim.contacts.len(), 1, "{what}: one contact");
        let c = sim.capture.expect("capture");
        let window = c.window.expect("the window closes");
        assert_rel(window, w, 1e-9, &format!("{what}: W closed form"));
        assert_rel(
            window,
            end + depth / v0,
            1e-9,
            &format!("{what}: W = t_e + D/v0"),
        );
        assert!(c.captured(), "{what}: caught at t_c < W: {c:?}");
        assert_eq!(c.miss, None);
        let held = c.held.expect("held");
        assert_rel(held.velocity, v_cm, 1e-9, &format!("{what}: drift"));
        assert_rel(
            c.catch_impulse.unwrap(),
            m_red * v0,
            1e-9,
            &format!("{what}: |J|"),
        );
        assert_rel(
            c.gap_at_closure.unwrap(),
            v0 * (tc - te),
            1e-9,
            &format!("{what}: gap"),
        );
        assert_rel(
            c.relative_speed_at_closure.unwrap(),
            v0,
            1e-9,
            &format!("{what}: speed"),
        );
        assert_rel(
            c.stroke_before.unwrap(),
            v_cm * te + 2.0 * v_cm * (tc - te),
            1e-9,
            &format!("{what}: stroke before"),
        );
        // A free pair drifts: no bounded stroke, no load; it settles at once exactly when
        // its drift is within the tolerance.
        assert_eq!(held.stroke, None, "{what}");
        assert_eq!(c.total_stroke(), None, "{what}");
        assert_eq!(held.peak_load, Some(0.0), "{what}");
        let settles = v_cm <= 0.05 * v0;
        assert_eq!(held.settling_time, settles.then_some(0.0), "{what}");

        // Closing after the window: escaped, nothing held, the same window.
        let late = capture_of(&with_grasp(&base, 1.5 * w, depth, None));
        assert_eq!(late.miss, Some(Miss::Escaped), "{what}");
        assert!(!late.captured());
        assert_eq!(late.held, None);
        assert_eq!(late.catch_impulse, None);
        assert_rel(late.window.unwrap(), w, 1e-9, &format!("{what}: late W"));

        // A speed limit below v0 refuses the catch; one above accepts it.
        let slow = capture_of(&with_grasp(&base, tc, depth, Some(0.5 * v0)));
        assert_eq!(slow.miss, Some(Miss::TooFast), "{what}");
        let fast = capture_of(&with_grasp(&base, tc, depth, Some(2.0 * v0)));
        assert!(fast.captured(), "{what}");
    }
}

/// The undamped first contact of a hand with stiffness (`d_i = d_c = 0`), by hand: the
/// positions `q = [x_h, x_t]` obey `M·q̈ + K·q = 0`, `M = diag(m_i, m_t)`,
/// `K = [[k_i + k_c, −k_c], [−k_c, k_c]]`, `q(0) = 0`, `q̇(0) = [0, v0]`. The modes solve
/// `m_i·m_t·λ² − (m_t·(k_i + k_c) + m_i·k_c)·λ + k_i·k_c = 0` (`λ = ω²`), with shapes
/// `φ = [k_c, k_i + k_c − λ·m_i]` (first row of `(K − λM)·φ = 0`), `M`-orthogonal, so
/// `q(t) = Σ φ·(φᵀ·M·q̇(0))/(φᵀ·M·φ)·sin(ω t)/ω`. A catch at `t_c` inside the contact then
/// has `x0 = x_h(t_c)` and `v_p = (m_i·ẋ_h + m_t·ẋ_t)/(m_i + m_t)`, and the held pair is
/// the undamped oscillator of `ω_h = sqrt(k_i/(m_i + m_t))`: stroke
/// `sqrt(x0² + (v_p/ω_h)²)`, peak acceleration `ω_h²·stroke`, velocity amplitude
/// `ω_h·stroke`.
#[test]
fn undamped_held_pair_in_closed_form_after_a_catch_in_contact() {
    for &(mi, ki, mt, v0, kc, frac) in &[
        (10.0, 500.0, 20.0, 0.1, 1e4, 0.3),
        (10.0, 500.0, 20.0, 0.1, 1e4, 0.8),
        (4.0, 2000.0, 40.0, 0.2, 3e5, 0.5),
        (50.0, 80.0, 5.0, 0.05, 2e3, 0.65),
    ] {
        let what = format!("m_i {mi}, k_i {ki}, m_t {mt}, v0 {v0}, k_c {kc}, t_c/t_e {frac}");
        let base = scenario((mi, 0.0, ki, mt, v0, kc, 0.0));
        // t_c is only chosen from the library's contact end; nothing expected uses it.
        let te = run(&base).contacts[0].end.unwrap();
        let tc = frac * te;
        let depth = 0.01;

        // The modal solution at t_c.
        let (a, b, cc) = (mi * mt, -(mt * (ki + kc) + mi * kc), ki * kc);
        let disc = (b * b - 4.0 * a * cc).sqrt();
        let (mut xh, mut xt, mut vh, mut vt) = (0.0, 0.0, 0.0, 0.0);
        for lambda in [(-b - disc) / (2.0 * a), 2.0 * cc / (-b - disc)] {
            let w = lambda.sqrt();
            let phi = [kc, ki + kc - lambda * mi];
            let norm = mi * phi[0] * phi[0] + mt * phi[1] * phi[1];
            let coef = mt * phi[1] * v0 / norm;
            let (s, co) = ((w * tc).sin() / w, (w * tc).cos());
            xh += phi[0] * coef * s;
            xt += phi[1] * coef * s;
            vh += phi[0] * coef * co;
            vt += phi[1] * coef * co;
        }
        assert!(xt > xh, "{what}: still in contact at t_c");
        let vp = (mi * vh + mt * vt) / (mi + mt);
        let wh = (ki / (mi + mt)).sqrt();
        let stroke = (xh * xh + (vp / wh).powi(2)).sqrt();

        let c = capture_of(&with_grasp(&base, tc, depth, None));
        assert!(c.captured(), "{what}: {c:?}");
        assert_eq!(c.gap_at_closure, Some(0.0), "{what}: in contact");
        assert_rel(
            c.relative_speed_at_closure.unwrap(),
            (vt - vh).abs(),
            1e-9,
            &format!("{what}: |δ̇(t_c)|"),
        );
        assert_rel(
            c.catch_impulse.unwrap(),
            (mt * (vp - vt)).abs(),
            1e-9,
            &format!("{what}: |J|"),
        );
        let held = c.held.unwrap();
        assert_rel(held.velocity, vp, 1e-9, &format!("{what}: v_p"));
        assert_rel(
            held.stroke.unwrap(),
            stroke,
            1e-9,
            &format!("{what}: stroke"),
        );
        assert_rel(
            held.peak_load.unwrap(),
            mt * wh * wh * stroke,
            1e-9,
            &format!("{what}: peak load"),
        );
        let settles = wh * stroke <= 0.05 * v0;
        assert_eq!(held.settling_time.is_some(), settles, "{what}: {held:?}");
        let total = c.total_stroke().unwrap();
        assert_rel(
            total,
            stroke.max(c.stroke_before.unwrap()),
            1e-15,
            &format!("{what}: total stroke"),
        );
        // The hand moves forward only during the first part of an undamped contact: the
        // stroke before t_c is at least x_h(t_c).
        assert!(c.stroke_before.unwrap() >= xh * (1.0 - 1e-9), "{what}");
    }
}

/// Held with `k_i > 0 = d_i` after a catch apart (the state at `t_c` taken from the
/// library's run cut by its horizon at `t_c`, another route than the closing): the held
/// stroke is the oscillator's amplitude `sqrt(x0² + (v_p/ω)²)`, `ω = sqrt(k_i/(m_i + m_t))`,
/// and the peak load `m_t·ω²·stroke`.
#[test]
fn undamped_held_pair_after_a_catch_apart_is_the_oscillator_amplitude() {
    for &(p, depth) in &[
        ((10.0, 0.0, 50.0, 20.0, 0.1, 1e4, 30.0), 0.05),
        ((8.0, 0.0, 400.0, 2.0, 0.3, 5e4, 10.0), 0.2),
    ] {
        let base = scenario(p);
        let sim = run(&base);
        let te = sim.contacts[0].end.unwrap();
        let w = capture_of(&with_grasp(&base, te, depth, None))
            .window
            .unwrap();
        let tc = te + 0.5 * (w - te);
        let c = capture_of(&with_grasp(&base, tc, depth, None));
        assert!(c.captured(), "{p:?}: {c:?}");
        assert!(c.gap_at_closure.unwrap() > 0.0, "{p:?}: caught apart");
        let x = library_state_at(&base, tc).unwrap();
        let (mi, ki, mt) = (p.0, p.2, p.3);
        let vp = (mi * x[2] + mt * x[3]) / (mi + mt);
        let om = (ki / (mi + mt)).sqrt();
        let stroke = (x[0] * x[0] + (vp / om).powi(2)).sqrt();
        let held = c.held.unwrap();
        assert_rel(held.velocity, vp, 1e-9, "v_p");
        assert_rel(held.stroke.unwrap(), stroke, 1e-9, "held stroke");
        assert_rel(
            held.peak_load.unwrap(),
            mt * om * om * stroke,
            1e-9,
            "peak load",
        );
        assert_rel(c.gap_at_closure.unwrap(), x[0] - x[1], 1e-9, "gap");
    }
}

// ---------------------------------------------------------------------------------------
// Engines and the independent reference
// ---------------------------------------------------------------------------------------

/// Damped cases whose window closes (the target leaves), with `t_c` as a fraction of `W`.
/// `(params, D, t_c/W)`.
const DAMPED: &[(Params, f64, f64)] = &[
    ((10.0, 20.0, 100.0, 20.0, 0.1, 1e4, 50.0), 0.02, 0.5),
    ((10.0, 20.0, 100.0, 20.0, 0.1, 1e4, 50.0), 0.02, 1.3),
    ((30.0, 40.0, 0.0, 5.0, 0.2, 5e4, 20.0), 0.05, 0.7),
    ((20.0, 5.0, 300.0, 4.0, 0.05, 2e3, 4.0), 0.01, 0.4),
    ((2.0, 8.0, 50.0, 10.0, 0.3, 1e5, 100.0), 0.1, 0.9),
    ((30.0, 60.0, 800.0, 15.0, 0.08, 2e4, 10.0), 0.003, 0.6),
];

/// The damped case with its gripper: `t_c` from the library's window at `D` (a choice of
/// case only).
fn damped_case(&(p, depth, frac): &(Params, f64, f64)) -> (Scenario, f64) {
    let base = scenario(p);
    let w = capture_of(&with_grasp(&base, 1e-3, depth, None))
        .window
        .unwrap_or_else(|e| panic!("{p:?}: the window closes: {e:?}"));
    let tc = frac * w;
    (with_grasp(&base, tc, depth, None), tc)
}

/// Both engines locate `W` as an event of the phases apart; the Runge–Kutta engine's
/// dense output and root finder must put it within 1e-7 of the exact engine's.
#[test]
fn exact_and_runge_kutta_engines_agree_on_the_window() {
    let settings = SimulationSettings::default();
    for case in DAMPED {
        let (s, _) = damped_case(case);
        let exact = simulate_with(EngineKind::Exact, &s, &settings).unwrap();
        let rk = simulate_with(EngineKind::RungeKutta, &s, &settings).unwrap();
        let (ce, cr) = (exact.capture.unwrap(), rk.capture.unwrap());
        assert_rel(
            cr.window.unwrap(),
            ce.window.unwrap(),
            1e-7,
            &format!("{:?}: W", case.0),
        );
        assert_eq!(ce.captured(), cr.captured(), "{:?}", case.0);
        if let (Some(he), Some(hr)) = (ce.held, cr.held) {
            assert_rel(hr.velocity, he.velocity, 1e-6, "v_p");
            if let (Some(a), Some(b)) = (he.stroke, hr.stroke) {
                assert_rel(b, a, 1e-6, "held stroke");
            }
        }
    }
}

fn ref_case(s: &Scenario) -> CaptureCase {
    let g = s.grasp.unwrap();
    CaptureCase {
        mi: s.hand.mass,
        di: s.hand.damping,
        ki: s.hand.stiffness,
        mt: s.target.mass,
        v0: s.target.approach_speed,
        kc: s.contact.stiffness,
        dc: s.contact.damping,
        depth: g.capture_depth,
        tc: g.closing_end(),
        max_catch_speed: g.max_catch_speed,
        horizon: 50.0,
    }
}

/// Compares the library's capture with the reference's. Tolerances: the reference's
/// RK4 at 1/4000 of the shortest time scale carries about 1e-11 relative error (the
/// differences seen on the fixed cases are 1e-13 to 1e-11), the library's exact engine
/// rounding; 1e-8 relative (of `v0`, `m_t·v0` or the positions for quantities that may be
/// 0) leaves three orders of magnitude for the error growth over a long run and still
/// catches any modelling difference (a wrong mass, a missed impulse, an extreme outside
/// the held phase), each of which is of order 1.
fn compare_with_reference(sim: &Simulation, r: &RefCapture, what: &str) {
    let c = sim.capture.unwrap();
    let v0 = sim.scenario.target.approach_speed;
    const REL: f64 = 1e-8;
    match (c.window, r.window) {
        (Ok(a), Some(b)) => assert_rel(a, b, REL, &format!("{what}: W")),
        (a, b) => panic!("{what}: library W {a:?}, reference {b:?}"),
    }
    assert_eq!(c.captured(), r.captured, "{what}: captured");
    let tc = c.grasp.closing_end();
    // Contacts before t_c.
    for (lib, (start, end)) in sim.contacts.iter().zip(&r.contacts) {
        if lib.start > tc {
            break;
        }
        assert_abs(
            lib.start,
            *start,
            REL * tc,
            &format!("{what}: contact start"),
        );
        if let (Some(a), Some(b)) = (lib.end, end) {
            assert_abs(a, *b, REL * tc, &format!("{what}: contact end"));
        }
    }
    let [xh, xt, vh, vt] = r.at_tc;
    assert_abs(
        c.gap_at_closure.unwrap(),
        (xh - xt).max(0.0),
        REL * (xh.abs() + xt.abs()).max(1e-3),
        &format!("{what}: gap at t_c"),
    );
    assert_abs(
        c.relative_speed_at_closure.unwrap(),
        (vt - vh).abs(),
        REL * v0,
        &format!("{what}: |δ̇(t_c)|"),
    );
    assert_rel(
        c.stroke_before.unwrap(),
        r.stroke_before,
        REL,
        &format!("{what}: stroke before"),
    );
    if c.captured() && r.held.is_none() {
        // The reference's free pair: the library's drifts too.
        assert_eq!(c.held.unwrap().stroke, None, "{what}: a free pair drifts");
    }
    if let (Some(h), Some(rh)) = (c.held, r.held) {
        assert_abs(
            c.catch_impulse.unwrap(),
            r.impulse,
            REL * sim.scenario.target.mass * v0,
            &format!("{what}: |J|"),
        );
        assert_abs(h.velocity, rh.velocity, REL * v0, &format!("{what}: v_p"));
        assert_rel(
            h.stroke.unwrap(),
            rh.stroke,
            REL,
            &format!("{what}: held stroke"),
        );
        assert_rel(
            h.peak_load.unwrap(),
            rh.peak_load,
            REL,
            &format!("{what}: peak load"),
        );
        match (h.settling_time, rh.settling_time) {
            (Some(a), Some(b)) => {
                // The last crossing of |ẋ| = tol is transversal (the velocity's slope there
                // is of order ω·tol): as well conditioned as the rest.
                assert_abs(a, b, 1e-6 * b.max(1e-3), &format!("{what}: settling"));
            }
            (a, b) => panic!("{what}: settling {a:?}, reference {b:?}"),
        }
        assert_rel(
            c.total_stroke().unwrap(),
            r.stroke_before.max(rh.stroke),
            REL,
            &format!("{what}: total stroke"),
        );
    }
}

#[test]
fn the_independent_reference_agrees_on_window_catch_and_held_phase() {
    for case in DAMPED {
        let (s, _) = damped_case(case);
        let sim = run(&s);
        let r = reference_capture(&ref_case(&s));
        compare_with_reference(
            &sim,
            &r,
            &format!("{:?} D {} t_c/W {}", case.0, case.1, case.2),
        );
    }
    // A catch inside the first contact and a speed limit that refuses one.
    let base = scenario((10.0, 20.0, 100.0, 20.0, 0.1, 1e4, 50.0));
    let te = run(&base).contacts[0].end.unwrap();
    for (tc, vmax) in [
        (0.4 * te, None),
        (0.4 * te, Some(0.01)),
        (0.4 * te, Some(1.0)),
    ] {
        let s = with_grasp(&base, tc, 0.02, vmax);
        let sim = run(&s);
        let r = reference_capture(&ref_case(&s));
        compare_with_reference(&sim, &r, &format!("in contact, t_c {tc}, vmax {vmax:?}"));
    }
}

// ---------------------------------------------------------------------------------------
// Properties
// ---------------------------------------------------------------------------------------

fn config() -> ProptestConfig {
    let seed = std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x6361_7074_7572_6531);
    ProptestConfig {
        cases: 96,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        max_shrink_iters: 64,
        ..ProptestConfig::default()
    }
}

/// Log-uniform in `[lo, hi]`.
fn log_range(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

/// A scenario (a third of them with a free hand, a third with an undamped contact) and a
/// capture depth, a closing `t_c` as a multiple of the first contact's half period.
fn cases() -> impl Strategy<Value = (Scenario, f64, f64)> {
    (
        (
            log_range(1.0, 100.0),
            log_range(0.1, 200.0),
            log_range(1.0, 2000.0),
            0..3u8,
        ),
        (log_range(1.0, 100.0), log_range(0.01, 1.0)),
        (log_range(1e3, 1e6), log_range(0.1, 500.0), any::<bool>()),
        (log_range(1e-4, 0.5), log_range(0.05, 20.0)),
    )
        .prop_map(
            |((mi, di, ki, hand), (mt, v0), (kc, dc, elastic), (depth, tc_scale))| {
                let (di, ki) = match hand {
                    0 => (0.0, 0.0),
                    1 => (di, ki),
                    _ => (di, 0.0),
                };
                let dc = if elastic { 0.0 } else { dc };
                let s = scenario((mi, di, ki, mt, v0, kc, dc));
                let half = PI * (s.reduced_mass() / kc).sqrt();
                (s, depth, tc_scale * half)
            },
        )
}

proptest! {
    #![proptest_config(config())]

    /// `W` grows (non-strictly) with `D`, an open window counting as unbounded; caught
    /// implies `W ≥ t_c` or open; the total stroke is at least the stroke before `t_c`;
    /// a caught pair's held stroke is at least `|x_h(t_c)|` (the state at `t_c` from a run
    /// cut there by its horizon); the gap and relative speed at `t_c` are that state's.
    #[test]
    fn window_and_strokes_obey_the_contract((s, depth, tc) in cases()) {
        let mut last = 0.0f64;
        for f in [0.5, 1.0, 2.0, 4.0] {
            let c = capture_of(&with_grasp(&s, tc, f * depth, None));
            let w = c.window_or_infinite();
            prop_assert!(w >= last, "W({}) = {w} < {last}", f * depth);
            prop_assert!(w > 0.0);
            last = w;
        }
        let sim = run(&with_grasp(&s, tc, depth, None));
        let c = sim.capture.unwrap();
        if c.miss == Some(Miss::RunEnded) {
            // The run stopped before t_c (its horizon or contact bound): nothing to hold.
            prop_assert!(c.held.is_none());
            return Ok(());
        }
        if c.captured() {
            prop_assert!(c.window.is_err() || c.window.unwrap() >= tc, "{c:?}");
            let x = library_state_at(&s, tc).unwrap();
            let held = c.held.unwrap();
            if let Some(stroke) = held.stroke {
                prop_assert!(stroke >= x[0].abs() * (1.0 - 1e-12), "{stroke} < |{}|", x[0]);
                let total = c.total_stroke().unwrap();
                prop_assert!(total >= c.stroke_before.unwrap());
                prop_assert!(total >= stroke);
            } else {
                prop_assert!(s.hand.stiffness == 0.0 && s.hand.damping == 0.0);
            }
            prop_assert!(held.peak_load.is_some_and(|p| p >= 0.0 && p.is_finite()));
            prop_assert!(c.catch_impulse.unwrap() >= 0.0);
        } else {
            prop_assert!(c.held.is_none() && c.total_stroke().is_none());
            if c.miss == Some(Miss::Escaped) {
                prop_assert!(c.window.unwrap() < tc);
            }
        }
        // The closing state is the uncaught run's state at t_c.
        if let Some(x) = library_state_at(&s, tc) {
            let scale = x[0].abs().max(x[1].abs()).max(1e-9);
            prop_assert!((c.gap_at_closure.unwrap() - (x[0] - x[1]).max(0.0)).abs() <= 1e-9 * scale);
            let v = s.target.approach_speed;
            prop_assert!((c.relative_speed_at_closure.unwrap() - (x[3] - x[2]).abs()).abs() <= 1e-9 * v);
        }
    }

    /// The grasp does not touch the run (docs/physics.md section 10, "How it is located"):
    /// its window and closing come from side propagations, so the contacts, segments,
    /// outcome, stop, final state and stroke with fingers are those without, to the bit.
    #[test]
    fn a_grasp_does_not_change_the_uncaught_run((s, depth, tc) in cases()) {
        let plain = run(&s);
        prop_assert!(plain.capture.is_none());
        let grasped = run(&with_grasp(&s, tc, depth, None));
        prop_assert!(grasped.capture.is_some());
        prop_assert_eq!(&plain.contacts, &grasped.contacts);
        prop_assert_eq!(&plain.segments, &grasped.segments);
        prop_assert_eq!(plain.stop_reason, grasped.stop_reason);
        prop_assert_eq!(plain.final_time.to_bits(), grasped.final_time.to_bits());
        prop_assert_eq!(plain.final_state, grasped.final_state);
        prop_assert_eq!(plain.stroke, grasped.stroke);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..config() })]

    /// Random cases against the independent reference (free hands, damped and undamped
    /// contacts, catches in contact and apart, windows before and after `t_c`). The
    /// reference follows the uncaught motion to just past the library's `W` (or, for an
    /// open window, to the library's final time or 40 contact half periods, and must find
    /// none there); cases needing more than 2e6 reference steps are skipped.
    #[test]
    fn random_cases_agree_with_the_reference((s, depth, tc) in cases()) {
        let s = with_grasp(&s, tc, depth, None);
        let sim = run(&s);
        let c = sim.capture.unwrap();
        prop_assume!(c.miss != Some(Miss::RunEnded));
        let half = PI * (s.reduced_mass() / s.contact.stiffness).sqrt();
        let mut case = ref_case(&s);
        case.horizon = match c.window {
            Ok(w) => w * (1.0 + 1e-6),
            Err(_) => sim.final_time.min(40.0 * half).max(tc),
        };
        let mut scale = half;
        if s.hand.stiffness > 0.0 {
            scale = scale.min(2.0 * PI * (s.hand.mass / s.hand.stiffness).sqrt());
        }
        if s.hand.damping > 0.0 {
            scale = scale.min(s.hand.mass / s.hand.damping);
        }
        if s.contact.damping > 0.0 {
            scale = scale.min(s.reduced_mass() / s.contact.damping);
        }
        prop_assume!(case.horizon.max(tc) / (scale / 4000.0) < 2e6);
        let r = reference_capture(&case);
        if c.window.is_err() {
            prop_assert!(r.window.is_none(), "library open ({:?}), reference W {:?}", c.window, r.window);
            prop_assert_eq!(c.captured(), r.captured);
        } else {
            compare_with_reference(&sim, &r, &format!("{s:?}"));
        }
    }
}

/// Open windows and runs that end first. A light damped hand without a spring under a
/// heavy target comes to rest in contact with it: the window stays open (`W` counts as
/// unbounded, utilization 0) and a catch in that contact holds, its held phase as the
/// reference integrates it (no window found over the reference's run either). A run cut
/// by its horizon or contact bound before `t_c` holds nothing.
#[test]
fn open_windows_and_runs_that_end_before_the_closing() {
    use vmitune::capture::OpenWindow;
    let base = scenario((1.0, 100.0, 0.0, 50.0, 0.1, 1e4, 1000.0));
    let s = with_grasp(&base, 0.05, 0.01, None);
    let sim = run(&s);
    let c = sim.capture.unwrap();
    assert_eq!(c.window, Err(OpenWindow::HeldInContact), "{c:?}");
    assert_eq!(c.window_or_infinite(), f64::INFINITY);
    assert_eq!(c.utilization(0.25), 0.0);
    assert!(c.captured(), "an open window counts as unbounded: {c:?}");
    assert_eq!(c.gap_at_closure, Some(0.0), "caught in contact");
    let mut case = ref_case(&s);
    case.horizon = 0.06;
    let r = reference_capture(&case);
    assert_eq!(r.window, None, "the reference finds no window either");
    assert!(r.captured);
    let (h, rh) = (c.held.unwrap(), r.held.unwrap());
    let v0 = base.target.approach_speed;
    let [_, _, vh, vt] = r.at_tc;
    assert_abs(
        c.relative_speed_at_closure.unwrap(),
        (vt - vh).abs(),
        1e-8 * v0,
        "|δ̇(t_c)|",
    );
    assert_abs(h.velocity, rh.velocity, 1e-8 * v0, "v_p");
    assert_rel(h.stroke.unwrap(), rh.stroke, 1e-8, "held stroke");
    assert_rel(h.peak_load.unwrap(), rh.peak_load, 1e-8, "peak load");
    assert_rel(
        h.settling_time.unwrap(),
        rh.settling_time.unwrap(),
        1e-6,
        "settling",
    );
    assert_rel(
        c.stroke_before.unwrap(),
        r.stroke_before,
        1e-8,
        "stroke before",
    );

    // Closing after the run came to rest (at its final time): the pair is caught at rest.
    let late = capture_of(&with_grasp(&base, 2.0 * sim.final_time, 0.01, None));
    assert!(late.captured(), "{late:?}");
    assert_eq!(late.gap_at_closure, Some(0.0));
    assert!(
        late.relative_speed_at_closure.unwrap() <= 1e-9 * v0,
        "{late:?}"
    );
    let held = late.held.unwrap();
    assert!(held.velocity.abs() <= 1e-9 * v0, "{held:?}");
    assert_eq!(held.settling_time, Some(0.0), "{held:?}");
    assert_rel(
        held.stroke.unwrap(),
        sim.final_state[0].abs(),
        1e-9,
        "held stroke at rest is the rest deflection",
    );

    // The horizon before t_c: the run ended, nothing caught, no state at the closing.
    let cut = simulate(&s, &SimulationSettings::default().horizon(Some(0.01)))
        .unwrap()
        .capture
        .unwrap();
    assert_eq!(cut.window, Err(OpenWindow::Horizon));
    assert_eq!(cut.miss, Some(Miss::RunEnded));
    assert!(!cut.captured());
    assert_eq!(cut.gap_at_closure, None);
    assert_eq!(cut.relative_speed_at_closure, None);
    assert_eq!(cut.held, None);
    assert_eq!(cut.total_stroke(), None);

    // The contact bound before the window and t_c: the window is open for that reason.
    let damped = scenario((10.0, 20.0, 100.0, 20.0, 0.1, 1e4, 50.0));
    let sim = simulate(
        &with_grasp(&damped, 5.0, 0.01, None),
        &SimulationSettings::default().max_contacts(1),
    )
    .unwrap();
    let c = sim.capture.unwrap();
    assert_eq!(c.window, Err(OpenWindow::MaxContacts), "{c:?}");
    assert_eq!(c.miss, Some(Miss::RunEnded));
}

/// After a final separation nothing more can happen: the window and the closing are
/// followed in the free motion past the run's automatic horizon (review of issue 17). A
/// free hand after an elastic first contact: `W = t_e + D/v0` with `t_e = π·sqrt(m̃/k_c)`
/// (the relative speed after it is `v0`), here 9.04 s against a horizon of 200 × the
/// contact's half period (about 8 s); and a stiff damped hand whose closing comes after
/// its automatic horizon is still caught, as with a horizon given past it.
#[test]
fn the_window_and_the_closing_do_not_depend_on_the_automatic_horizon() {
    let (mi, mt, v0, kc, depth) = (10.0, 50.0, 0.1, 5e4, 0.9);
    let s = scenario((mi, 0.0, 0.0, mt, v0, kc, 0.0));
    let sim = run(&s.with_grasp(Some(Grasp::new(8.0, depth))));
    let reduced = mi * mt / (mi + mt);
    let want = PI * (reduced / kc).sqrt() + depth / v0;
    assert!(
        sim.horizon < want,
        "the horizon {} is not shorter",
        sim.horizon
    );
    let c = sim.capture.unwrap();
    assert_rel(c.window.unwrap(), want, 1e-9, "W past the horizon");
    assert!(c.captured());
    assert!(c.utilization(0.25) > 1.0);

    let stiff =
        scenario((1.0, 2000.0, 1e6, 10.0, 0.02, 1e6, 0.0)).with_grasp(Some(Grasp::new(1.3, 0.05)));
    let auto = run(&stiff);
    assert!(
        auto.horizon < 1.3,
        "the automatic horizon {} is past t_c",
        auto.horizon
    );
    let given = simulate(&stiff, &SimulationSettings::default().horizon(Some(2.0))).unwrap();
    let (a, g) = (auto.capture.unwrap(), given.capture.unwrap());
    assert!(a.captured(), "{a:?}");
    assert_eq!(a.window, g.window);
    assert_eq!(a.gap_at_closure, g.gap_at_closure);
    assert_eq!(a.held, g.held);

    // Escaped, and the closing after the automatic horizon (the CLI attack of issue 17):
    // the state at the closing is still that of the free motion, not a bare null.
    let fig5 = scenario((10.0, 300.0, 50.0, 50.0, 0.1, 5e4, 30.0));
    let late = run(&fig5.with_grasp(Some(Grasp::new(1300.0, 0.02))));
    assert!(late.horizon < 1300.0);
    let c = late.capture.unwrap();
    assert_eq!(c.miss, Some(Miss::Escaped));
    assert!(c.gap_at_closure.unwrap() > 0.02, "{c:?}");
}

/// The capture is a relative quantity (section 1, invariance under `u`): the same for an
/// equilibrium point moving at `u`.
#[test]
fn the_capture_is_invariant_under_the_equilibrium_velocity() {
    for case in DAMPED {
        let (s, _) = damped_case(case);
        let a = capture_of(&s);
        let b = capture_of(&s.with_equilibrium_velocity(0.37));
        assert_rel(b.window.unwrap(), a.window.unwrap(), 1e-12, "W under u");
        assert_eq!(a.captured(), b.captured());
        if let (Some(x), Some(y)) = (a.held, b.held) {
            assert_abs(y.velocity, x.velocity, 1e-12, "v_p under u");
            assert_rel(
                y.stroke.unwrap(),
                x.stroke.unwrap(),
                1e-9,
                "held stroke under u",
            );
            assert_rel(
                y.peak_load.unwrap(),
                x.peak_load.unwrap(),
                1e-9,
                "peak load under u",
            );
            assert_abs(
                y.settling_time.unwrap(),
                x.settling_time.unwrap(),
                1e-9 * x.settling_time.unwrap().max(1.0),
                "settling under u",
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Command line
// ---------------------------------------------------------------------------------------

/// `simulate` with every grasp flag: the capture object's keys and values (the free-hand
/// elastic case, whose values are closed forms above).
#[test]
fn cli_simulate_reports_the_capture_object() {
    let (mi, mt, v0, kc, depth): (f64, f64, f64, f64, f64) = (10.0, 20.0, 0.1, 1e4, 0.02);
    let te = PI * (mi * mt / (mi + mt) / kc).sqrt();
    let w = te + depth / v0;
    let (tl, tg, mu) = (0.1, 0.1, 0.3);
    let tc = tl + tg;
    assert!(te < tc && tc < w);
    let args: Vec<String> = [
        "simulate",
        "--mi",
        "10",
        "--di",
        "0",
        "--ki",
        "0",
        "--mt",
        "20",
        "--v0",
        "0.1",
        "--kc",
        "10000",
        "--dc",
        "0",
        "--closing-time",
        "0.1",
        "--capture-depth",
        "0.02",
        "--grasp-latency",
        "0.1",
        "--max-catch-speed",
        "0.5",
        "--time-margin",
        "0.3",
        "--json",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let v = json_of(&args);
    let c = at(&v, "capture");
    for key in [
        "closing_time",
        "capture_depth",
        "max_catch_speed",
        "window",
        "closing_start",
        "closing_end",
        "captured",
        "reason",
        "time_margin",
        "utilization",
        "gap_at_closure",
        "relative_speed_at_closure",
        "catch_impulse",
        "held",
        "total_stroke",
        "undefined",
    ] {
        assert!(c.get(key).is_some(), "capture.{key} missing: {c}");
    }
    for key in [
        "velocity",
        "stroke",
        "settling_time",
        "peak_load",
        "undefined",
    ] {
        assert!(
            at(c, "held").get(key).is_some(),
            "capture.held.{key} missing: {c}"
        );
    }
    assert_rel(num(&v, "capture.window"), w, 1e-9, "W");
    assert_rel(num(&v, "capture.closing_start"), tl, 1e-12, "closing start");
    assert_rel(num(&v, "capture.closing_end"), tc, 1e-12, "closing end");
    assert_eq!(
        at(&v, "capture.captured"),
        &serde_json::Value::Bool(true),
        "{c}"
    );
    assert_rel(num(&v, "capture.time_margin"), mu, 1e-12, "μ");
    assert_rel(num(&v, "capture.closing_time"), tg, 1e-12, "t_g");
    assert_rel(num(&v, "capture.capture_depth"), depth, 1e-12, "D");
    assert_rel(num(&v, "capture.max_catch_speed"), 0.5, 1e-12, "v_catch");
    assert!(at(&v, "capture.reason").is_string(), "{c}");
    assert_rel(
        num(&v, "capture.utilization"),
        (1.0 + mu) * tc / w,
        1e-9,
        "utilization",
    );
    assert_rel(
        num(&v, "capture.gap_at_closure"),
        v0 * (tc - te),
        1e-9,
        "gap",
    );
    assert_rel(
        num(&v, "capture.relative_speed_at_closure"),
        v0,
        1e-9,
        "speed",
    );
    let m_red = mi * mt / (mi + mt);
    assert_rel(num(&v, "capture.catch_impulse"), m_red * v0, 1e-9, "|J|");
    assert_rel(
        num(&v, "capture.held.velocity"),
        mt * v0 / (mi + mt),
        1e-9,
        "v_p",
    );
    assert_eq!(num(&v, "capture.held.peak_load"), 0.0, "{c}");
    // The free pair drifts: its stroke and the total are null, with reasons.
    assert!(at(&v, "capture.held.stroke").is_null(), "{c}");
    assert!(at(&v, "capture.total_stroke").is_null(), "{c}");
    assert!(
        at(&v, "capture.held.undefined").get("stroke").is_some(),
        "{c}"
    );
    assert!(
        at(&v, "capture.undefined").get("total_stroke").is_some(),
        "{c}"
    );

    // Without a grasp: capture null, with the reason.
    let plain: Vec<&str> = args[..15].to_vec();
    assert_eq!(plain[14], "0", "the scenario flags only: {plain:?}");
    let mut plain = plain;
    plain.push("--json");
    let v = json_of(&plain);
    assert!(at(&v, "capture").is_null(), "{v}");
    assert!(at(&v, "undefined").get("capture").is_some(), "{v}");

    // A damped hand: every number defined and equal to the library's.
    let s = with_grasp(
        &scenario((10.0, 20.0, 100.0, 20.0, 0.1, 1e4, 50.0)),
        0.2,
        0.02,
        None,
    );
    let lib = capture_of(&s);
    let v = json_of(&[
        "simulate",
        "--mi",
        "10",
        "--di",
        "20",
        "--ki",
        "100",
        "--mt",
        "20",
        "--v0",
        "0.1",
        "--kc",
        "10000",
        "--dc",
        "50",
        "--closing-time",
        &format!("{}", 0.7 * 0.2),
        "--capture-depth",
        "0.02",
        "--grasp-latency",
        &format!("{}", 0.3 * 0.2),
        "--json",
    ]);
    assert_eq!(
        at(&v, "capture.captured").as_bool(),
        Some(lib.captured()),
        "{v}"
    );
    assert_rel(num(&v, "capture.window"), lib.window.unwrap(), 1e-12, "W");
    if let Some(h) = lib.held {
        assert_rel(
            num(&v, "capture.held.stroke"),
            h.stroke.unwrap(),
            1e-12,
            "stroke",
        );
        assert_rel(
            num(&v, "capture.held.peak_load"),
            h.peak_load.unwrap(),
            1e-12,
            "load",
        );
        assert_rel(
            num(&v, "capture.total_stroke"),
            lib.total_stroke().unwrap(),
            1e-12,
            "total",
        );
    }
}

/// A bad grasp value exits 2 with one line naming the field.
#[test]
fn cli_refuses_a_bad_grasp_naming_the_field() {
    let base = [
        "simulate", "--mi", "10", "--di", "0", "--ki", "0", "--mt", "20", "--v0", "0.1", "--kc",
        "10000", "--dc", "0",
    ];
    for (flags, field) in [
        (
            ["--closing-time", "0.5", "--capture-depth", "-1"],
            "grasp.capture_depth",
        ),
        (
            ["--closing-time", "0", "--capture-depth", "0.02"],
            "grasp.closing_time",
        ),
    ] {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(flags);
        args.push("--json");
        let (code, out, err) = vmitune(&args);
        assert_eq!(code, 2, "{flags:?}: {out}{err}");
        let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "{flags:?}: one line: {err}");
        assert!(lines[0].contains(field), "{flags:?}: names {field}: {err}");
    }
}

// ---------------------------------------------------------------------------------------
// Known library bug (exposed here, not fixed: src/ is not this test's to change)
// ---------------------------------------------------------------------------------------

/// LIBRARY BUG: the exact engine's hand position `x_h` at short times loses its precision
/// for a hand with a weak damper and no spring, and with it the capture's `stroke_before`
/// (the largest `|x_h|` before `t_c`, here `x_h(t_c)`, the hand moving forward in the
/// early contact).
///
/// Scenario `m_i = 10.676985557659394, d_i = 0.25678763187419174, k_i = 0,
/// m_t = 54.665634325668314, v0 = 0.10907860983130835, k_c = 871169.2527887038, d_c = 0`,
/// `Grasp::new(t_c, 0.001)`, `t_c` early in the first contact (it lasts 0.01006 s). The
/// expected `x_h(t_c)` is `exp(A·t_c)·[0, 0, 0, v0]` evaluated at 40 digits (mpmath
/// `expm`, the matrix `A` of docs/physics.md section 1) and agrees with this file's RK4
/// reference to 2e-9 relative at worst. The library reports (the run cut by its horizon at
/// `t_c` gives the same `x_h`):
///
/// | `t_c`, s | expected `x_h(t_c)`, m | library `stroke_before`, m | relative error |
/// |---|---|---|---|
/// | 1e-5 | 1.4833443774318968e-12 | 1.4798774462657284e-12 | 2.3e-3 |
/// | 1e-4 | 1.4832719648567768e-9 | 1.4832681367617082e-9 | 2.6e-6 |
/// | 5.930878329310421e-4 | 3.089247764000656e-7 | 3.0892477070614297e-7 | 1.8e-8 |
/// | 2e-3 | 1.1637288734183853e-5 | 1.1637288730759595e-5 | 2.9e-10 |
///
/// The absolute error is about 3.5e-15 m throughout: rounding of the hand's drift scale
/// `v0·(m_i + m_t)/d_i ≈ 28 m`, consistent with the exact engine adding the modes of the
/// eigenvalues `0` and `≈ −d_i/(m_i + m_t) = −0.004 /s` with coefficients of that size
/// that cancel to `x_h ∝ t³` (they are far apart as eigenvalues, but `|λ|·t ≈ 1e-6`, so
/// `e^{λt}` nearly coincide). docs/physics.md section 1 promises each component its own
/// precision and extremes to 1e-12 relative. The random reference comparison above finds
/// the same with `PROPTEST_RNG_SEED=202` and 400 cases. Physically negligible (fm), but
/// `stroke_before` is reported as a number to 16 digits.
#[test]
#[ignore = "library bug (exact engine): x_h loses precision at short times for a weakly \
            damped hand without a spring: stroke_before off by 2.3e-3 relative at t_c = \
            1e-5 s; see the test's comment"]
fn bug_stroke_before_keeps_its_precision_at_short_closing_times() {
    let p = (
        10.676985557659394,
        0.25678763187419174,
        0.0,
        54.665634325668314,
        0.10907860983130835,
        871169.2527887038,
        0.0,
    );
    let base = scenario(p);
    for (tc, expected) in [
        (1e-5, 1.4833443774318968e-12),
        (1e-4, 1.4832719648567768e-9),
        (5.930878329310421e-4, 3.089247764000656e-7),
        (2e-3, 1.1637288734183853e-5),
    ] {
        let s = base.with_grasp(Some(Grasp::new(tc, 0.001)));
        let mut case = ref_case(&s);
        case.horizon = 0.0;
        let r = reference_capture(&case);
        // The reference is right (a check of this test, not of the library).
        assert_rel(r.stroke_before, expected, 1e-8, "reference x_h(t_c)");
        let c = capture_of(&s);
        assert_rel(
            c.stroke_before.unwrap(),
            expected,
            1e-10,
            &format!("library stroke_before at t_c = {tc:e}"),
        );
    }
}

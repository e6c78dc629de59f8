//! Physics checks of docs/physics.md (sections 3–7) from the project's own simulation.
//!
//! Expected values come only from independent sources: the paper (Fig. 5 convention value,
//! the qualitative shape of Figs. 5, 6, 9 and 10), closed forms written here (docs/physics.md
//! section 4, the two-body collision, Eq. 24 as an eigenvalue problem), and the adaptive
//! Dormand–Prince reference integrator of `tests/common/reference.rs`.

mod common;

use common::reference::{RefRule, RefScenario, reference_first_contact};
use std::f64::consts::PI;
use vmitune::internals::Dynamics;
use vmitune::internals::{PhaseSolution, RelativeState};
use vmitune::problem::ProblemFile;
use vmitune::simulation::{ContactRecord, Simulation};
use vmitune::virtual_mass::{Undefined, contact_frequency, simulated_virtual_mass};
use vmitune::{
    Classification, Contact, Impedance, Outcome, Scenario, SeparationRule, SimulationSettings,
    Target, contact_restitution, matching_boundary, predict, simulate,
};

// ---------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------

fn scenario(
    (mi, di, ki): (f64, f64, f64),
    (mt, v0): (f64, f64),
    (kc, dc): (f64, f64),
    rule: SeparationRule,
) -> Scenario {
    Scenario::new(
        Impedance::new(mi, di, ki),
        Target::new(mt, v0),
        Contact::new(kc, dc, rule),
    )
}

/// A full run with the default settings.
fn run(s: &Scenario) -> Simulation {
    simulate(s, &SimulationSettings::default()).expect("simulation runs")
}

/// Only the first contact (the run stops at the next contact).
fn first(s: &Scenario) -> ContactRecord {
    let sim = simulate(s, &SimulationSettings::default().max_contacts(1)).expect("runs");
    *sim.first_contact()
}

fn e_r(s: &Scenario) -> f64 {
    first(s).e_r.expect("the first contact ends")
}

/// Bisection for a sign change of `f` on `[lo, hi]`, to `tol` in the argument.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, tol: f64) -> f64 {
    let (flo, fhi) = (f(lo), f(hi));
    assert!(
        flo.signum() != fhi.signum(),
        "no sign change on [{lo}, {hi}]: {flo}, {fhi}"
    );
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        let fm = f(mid);
        if fm == 0.0 {
            return mid;
        }
        if fm.signum() == flo.signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// `[m_i d_i k_i] = A·[10 300 50]` (Eq. 8) in the Fig. 5 case.
fn fig5_scaled(a: f64) -> Scenario {
    let s = Scenario::paper_fig5();
    s.with_hand(s.hand.scaled(a))
}

/// Fig. 5 case with `m_i` alone scaled by `a` (`d_i = 300`, `k_i = 50`).
fn fig5_mass_scaled(a: f64) -> Scenario {
    let s = Scenario::paper_fig5();
    s.with_hand(Impedance::new(
        a * s.hand.mass,
        s.hand.damping,
        s.hand.stiffness,
    ))
}

fn problem(name: &str) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(name);
    let p = ProblemFile::load(&path).expect("problem file parses");
    assert!(
        p.description.as_deref().is_some_and(|d| !d.is_empty()),
        "{name} has a description"
    );
    p.scenario(&Default::default()).expect("complete scenario")
}

/// docs/physics.md section 4, written out independently of the library: the conventional
/// restitution of a free two-body collision of reduced mass `m` through `(k_c, d_c)`.
fn closed_form_e(rule: SeparationRule, m: f64, kc: f64, dc: f64) -> f64 {
    let beta = dc / (2.0 * m);
    let w0 = (kc / m).sqrt();
    if dc == 0.0 {
        return 1.0;
    }
    match rule {
        SeparationRule::Penetration => {
            let zeta = beta / w0;
            if zeta < 1.0 {
                (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
            } else {
                0.0
            }
        }
        SeparationRule::Force => {
            if beta < w0 / 2f64.sqrt() {
                let w = (w0 * w0 - beta * beta).sqrt();
                (-(beta / w) * (PI - (2.0 * beta * w / (w * w - beta * beta)).atan())).exp()
            } else if beta < w0 {
                let w = (w0 * w0 - beta * beta).sqrt();
                (-(beta / w) * (2.0 * beta * w / (beta * beta - w * w)).atan()).exp()
            } else {
                let big = (beta * beta - w0 * w0).sqrt();
                (-(beta / big) * ((beta + big) / (beta - big)).ln()).exp()
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Section 3: the Fig. 5 convention value, and the problem files
// ---------------------------------------------------------------------------------------

#[test]
fn fig5_convention_value() {
    let s = Scenario::paper_fig5();
    let sim = run(&s);
    let c = sim.first_contact();
    let er = c.e_r.unwrap();
    let t = c.duration.unwrap();
    eprintln!("Fig. 5 (A = 1): e_R = {er:.6}, duration = {t:.6} s");
    assert_eq!((er * 1e4).round(), -5677.0, "e_R = {er} to 4 digits");
    assert!((t - 0.0534).abs() < 5e-4, "duration {t}");
    assert_eq!(c.start, 0.0);
    assert_eq!(c.end, Some(c.start + t));
    assert!(!c.sticky);
    // e_R of Eq. 9 is the ratio of the relative velocities.
    let u = s.equilibrium_velocity;
    let from_velocities = -(c.target_velocity_after.unwrap() - u) / (c.target_velocity_before - u);
    assert!((er - from_velocities).abs() < 1e-15);
    assert_eq!(sim.classification(), Some(Classification::Push));
}

#[test]
fn problem_files_are_the_papers_cases() {
    assert_eq!(problem("paper-fig5.json"), Scenario::paper_fig5());
    let fig9 = scenario(
        (10.0, 0.0, 50.0),
        (50.0, 0.1),
        (5000.0, 0.0),
        SeparationRule::Penetration,
    );
    assert_eq!(problem("paper-fig9.json"), fig9);
    let fig10 = scenario(
        (10.0, 0.0, 50.0),
        (50.0, 0.1),
        (50_000.0, 0.0),
        SeparationRule::Penetration,
    );
    assert_eq!(problem("paper-fig10.json"), fig10);
}

// ---------------------------------------------------------------------------------------
// Section 7: Figs. 5 and 6
// ---------------------------------------------------------------------------------------

#[test]
fn fig5_high_impedance_bounces_low_pushes_medium_stops() {
    // High impedance: the target bounces off after a single contact.
    let high = run(&fig5_scaled(10.0));
    let er_high = high.first_contact().e_r.unwrap();
    assert!(er_high > 0.0, "A = 10: e_R = {er_high}");
    assert_eq!(high.classification(), Some(Classification::Bounce));
    assert_eq!(high.contacts.len(), 1, "A = 10 touches once");
    assert_eq!(high.outcome(), Outcome::Bounced);
    assert!(high.final_target_velocity() < 0.0);

    // Low impedance: the target pushes on and the contacts repeat.
    let low = run(&fig5_scaled(0.5));
    let er_low = low.first_contact().e_r.unwrap();
    assert!(er_low < 0.0, "A = 0.5: e_R = {er_low}");
    assert_eq!(low.classification(), Some(Classification::Push));
    assert!(
        low.contacts.len() > 1,
        "A = 0.5: {} contacts",
        low.contacts.len()
    );
    assert!(low.first_contact().target_velocity_after.unwrap() > 0.0);

    // Medium impedance: e_R(A) = 0 between A = 2 and A = 5, where the target stops.
    let (er2, er5) = (e_r(&fig5_scaled(2.0)), e_r(&fig5_scaled(5.0)));
    assert!(er2 < 0.0 && er5 > 0.0, "e_R(2) = {er2}, e_R(5) = {er5}");
    let a = bisect(|a| e_r(&fig5_scaled(a)), 2.0, 5.0, 1e-10);
    let medium = run(&fig5_scaled(a));
    let c = medium.first_contact();
    eprintln!("Fig. 5: e_R(A) = 0 at A = {a:.8}; e_R(0.5) = {er_low:.5}, e_R(10) = {er_high:.5}");
    assert!(c.e_r.unwrap().abs() < 1e-6, "e_R = {:?}", c.e_r);
    assert_eq!(medium.classification(), Some(Classification::Matched));
    // The target is (nearly) at rest right after the first contact.
    assert!(c.target_velocity_after.unwrap().abs() < 1e-6 * s_v0());
    // Near the root the classification changes on either side.
    assert_eq!(
        run(&fig5_scaled(a * 0.9)).classification(),
        Some(Classification::Push)
    );
    assert_eq!(
        run(&fig5_scaled(a * 1.1)).classification(),
        Some(Classification::Bounce)
    );
}

fn s_v0() -> f64 {
    Scenario::paper_fig5().target.approach_speed
}

/// e_R over a grid of A, with the sticky flag.
fn e_r_grid(make: impl Fn(f64) -> Scenario, grid: &[f64]) -> Vec<(f64, f64, bool)> {
    grid.iter()
        .map(|&a| {
            let c = first(&make(a));
            (a, c.e_r.unwrap(), c.sticky)
        })
        .collect()
}

fn assert_increasing(name: &str, rows: &[(f64, f64, bool)]) {
    for w in rows.windows(2) {
        assert!(
            w[1].1 > w[0].1,
            "{name}: e_R({}) = {} is not above e_R({}) = {}",
            w[1].0,
            w[1].1,
            w[0].0,
            w[0].1
        );
    }
}

#[test]
fn fig6_e_r_rises_with_impedance() {
    let grid = [
        0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 7.0, 10.0, 15.0, 20.0,
    ];
    // All three scaled together (Eq. 8): e_R rises over the whole grid, from pushing to
    // bouncing.
    let all = e_r_grid(fig5_scaled, &grid);
    assert_increasing("all three", &all);
    assert!(all[0].1 < -0.5 && all[all.len() - 1].1 > 0.5, "{all:?}");

    // m_i alone: the hand is then strongly over-damped at small A (d_i = 300 with a
    // small m_i) and the first contact becomes sticky (δ does not return to 0 before the
    // hand reverses, and k_i finally pushes the target out slowly). Outside that regime
    // e_R rises with A.
    let mass = e_r_grid(fig5_mass_scaled, &grid);
    eprintln!("Fig. 6, m_i alone: {mass:?}");
    let (sticky, regular): (Vec<&(f64, f64, bool)>, Vec<_>) = mass.iter().partition(|r| r.2);
    assert!(
        sticky.iter().all(|r| r.0 <= 0.5) && !sticky.is_empty(),
        "sticky rows {sticky:?}"
    );
    for r in &sticky {
        // Sticky: a long contact ending in a slow push-out.
        assert!(r.1 > 0.0 && r.1 < 0.1, "{r:?}");
    }
    let regular: Vec<_> = regular.into_iter().copied().collect();
    assert_increasing("m_i alone", &regular);

    // k_i alone: a weak but monotone effect.
    let ki = e_r_grid(
        |a| {
            let s = Scenario::paper_fig5();
            s.with_hand(Impedance::new(10.0, 300.0, 50.0 * a))
        },
        &grid,
    );
    assert_increasing("k_i alone", &ki);
}

#[test]
fn fig6_mass_alone_crosses_zero_around_a_5() {
    let (er4, er6) = (e_r(&fig5_mass_scaled(4.0)), e_r(&fig5_mass_scaled(6.0)));
    assert!(er4 < 0.0 && er6 > 0.0, "e_R(4) = {er4}, e_R(6) = {er6}");
    let a = bisect(|a| e_r(&fig5_mass_scaled(a)), 4.0, 6.0, 1e-10);
    eprintln!("Fig. 6: m_i alone, e_R = 0 at A = {a:.8}");
    assert!(a > 4.0 && a < 6.0);
}

// ---------------------------------------------------------------------------------------
// Section 7: Figs. 9 and 10
// ---------------------------------------------------------------------------------------

#[test]
fn figs9_10_predictions_track_simulation_and_drift_with_damping() {
    use std::fmt::Write;
    let dis = [0.0, 10.0, 20.0, 50.0, 100.0];
    // (k_c, d_i, simulated m_v, predicted impulse, predicted energy) first, so that the
    // table is printed even when an assertion below fails.
    let mut rows = Vec::new();
    let mut table = String::from(
        "\nFigs. 9/10: m_i = 10 kg, k_i = 50 N/m, m_t = 50 kg, d_c = 0, v0 = 0.1 m/s; m_v in kg\n",
    );
    let _ = writeln!(
        table,
        "{:>7} {:>6} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8} {:>8}",
        "k_c", "d_i", "sim", "pred_imp", "pred_en", "avg_imp", "avg_en", "dev_imp", "dev_en"
    );
    for (file, kc) in [("paper-fig9.json", 5000.0), ("paper-fig10.json", 50_000.0)] {
        let base = problem(file);
        assert_eq!(base.contact.stiffness, kc);
        let boundary = matching_boundary(&base.contact, base.target.mass);
        assert_eq!(boundary.restitution, 1.0, "d_c = 0 gives e = 1");
        for &di in &dis {
            let s = base.with_hand(Impedance::new(10.0, di, 50.0));
            let sim = run(&s);
            let mv = sim
                .first_contact_virtual_mass(boundary.restitution)
                .unwrap();
            let avg = sim.first_contact_averages();
            let p = predict(&s);
            let (pi, pe) = (p.impulse.unwrap(), p.energy.unwrap());
            let _ = writeln!(
                table,
                "{:>7} {:>6} {:>10.5} {:>10.5} {:>10.5} {:>10.5} {:>10.5} {:>7.3}% {:>7.3}%",
                kc,
                di,
                mv,
                pi,
                pe,
                avg.impulse.unwrap(),
                avg.energy.unwrap(),
                100.0 * rel(pi, mv),
                100.0 * rel(pe, mv)
            );
            rows.push((kc, di, mv, pi, pe));
        }
    }
    eprintln!("{table}");
    for w in rows.chunks(dis.len()) {
        let mut prev: Option<(f64, f64, f64)> = None;
        for &(kc, di, mv, pi, pe) in w {
            let (di_dev, de_dev) = (rel(pi, mv), rel(pe, mv));
            // The virtual mass is that of the hand, a little above m_i.
            assert!(mv > 10.0 && mv < 50.0, "{mv}");
            if di <= 20.0 {
                assert!(
                    di_dev < 0.03 && de_dev < 0.03,
                    "k_c = {kc}, d_i = {di}: {pi} {pe} vs {mv}"
                );
            }
            if let Some((mv0, d0, e0)) = prev {
                assert!(mv > mv0, "k_c = {kc}: m_v rises with d_i");
                assert!(
                    di_dev > d0,
                    "k_c = {kc}, d_i = {di}: impulse deviation {di_dev} not above {d0}"
                );
                assert!(
                    de_dev > e0,
                    "k_c = {kc}, d_i = {di}: energy deviation {de_dev} not above {e0}"
                );
            }
            prev = Some((mv, di_dev, de_dev));
        }
    }
    // The softer contact (Fig. 9) drifts more than the stiffer one (Fig. 10) at d_i = 100.
    let dev = |r: &(f64, f64, f64, f64, f64)| rel(r.3, r.2);
    assert!(dev(&rows[dis.len() - 1]) > dev(&rows[2 * dis.len() - 1]));
}

// ---------------------------------------------------------------------------------------
// Section 4: the pure-mass exact case
// ---------------------------------------------------------------------------------------

#[test]
fn pure_mass_hand_is_a_free_body() {
    let cases = [
        // (m_i, m_t, k_c, d_c, rule)
        (10.0, 50.0, 50_000.0, 30.0, SeparationRule::Penetration),
        (10.0, 50.0, 50_000.0, 30.0, SeparationRule::Force),
        (50.0, 10.0, 5000.0, 200.0, SeparationRule::Penetration),
        (50.0, 10.0, 5000.0, 200.0, SeparationRule::Force),
        // force rule: ω0/√2 < β < ω0 and β > ω0 (over-damped contact)
        (5.0, 5.0, 1e4, 300.0, SeparationRule::Force),
        (5.0, 5.0, 1e4, 900.0, SeparationRule::Force),
        (2.0, 500.0, 1e6, 10.0, SeparationRule::Penetration),
        (300.0, 1.0, 1e3, 5.0, SeparationRule::Force),
    ];
    for (mi, mt, kc, dc, rule) in cases {
        let s = scenario((mi, 0.0, 0.0), (mt, 0.2), (kc, dc), rule);
        let sim = run(&s);
        let c = sim.first_contact();
        let m_red = mi * mt / (mi + mt);
        let e = contact_restitution(&s.contact, m_red);
        assert!(
            (e - closed_form_e(rule, m_red, kc, dc)).abs() < 1e-12,
            "{rule:?}"
        );
        let expected = (e * mi - mt) / (mi + mt);
        let er = c.e_r.unwrap();
        assert!(
            (er - expected).abs() < 1e-10,
            "m_i={mi} m_t={mt} d_c={dc} {rule:?}: e_R = {er}, expected {expected}"
        );
        // Momentum: the hand takes what the target loses.
        let p0 = mt * c.target_velocity_before;
        let p1 = mt * c.target_velocity_after.unwrap() + mi * c.hand_velocity_after.unwrap();
        assert!(rel(p1, p0) < 1e-10);
        // With e at the collision's own reduced mass, the hand's virtual mass is m_i.
        let mv = simulated_virtual_mass(
            mt,
            e,
            c.hand_velocity_before,
            c.target_velocity_before,
            c.target_velocity_after.unwrap(),
        )
        .unwrap();
        assert!(rel(mv, mi) < 1e-9, "{mv} vs {mi}");
        // A free hand under any force: ∫F = m_i·ẋ_h and 2∫ẋ_h·F = m_i·ẋ_h², pointwise.
        let avg = sim.first_contact_averages();
        assert!(rel(avg.impulse.unwrap(), mi) < 1e-9, "{:?}", avg.impulse);
        assert!(rel(avg.energy.unwrap(), mi) < 1e-9, "{:?}", avg.energy);
        let p = predict(&s);
        assert!(rel(p.impulse.unwrap(), mi) < 1e-9);
        assert!(rel(p.energy.unwrap(), mi) < 1e-9);
    }
}

#[test]
fn pure_mass_undamped_contact_every_virtual_mass_is_m_i() {
    for (mi, mt, kc, rule) in [
        (10.0, 50.0, 50_000.0, SeparationRule::Penetration),
        (10.0, 50.0, 5000.0, SeparationRule::Force),
        (80.0, 20.0, 1e5, SeparationRule::Penetration),
        (1.0, 1.0, 1e2, SeparationRule::Force),
    ] {
        let s = scenario((mi, 0.0, 0.0), (mt, 0.1), (kc, 0.0), rule);
        let sim = run(&s);
        let boundary = matching_boundary(&s.contact, mt);
        assert_eq!(boundary.restitution, 1.0);
        let er = sim.first_contact().e_r.unwrap();
        assert!((er - (mi - mt) / (mi + mt)).abs() < 1e-10);
        // Contact duration of two free bodies on a spring: π·sqrt(m̃/k_c).
        let t = PI * (mi * mt / (mi + mt) / kc).sqrt();
        assert!(rel(sim.first_contact().duration.unwrap(), t) < 1e-10);
        // δ is a half sine of amplitude v0/ω0, ω0 = sqrt(k_c/m̃).
        let amplitude = 0.1 / (kc * (mi + mt) / (mi * mt)).sqrt();
        assert!(rel(sim.first_contact().max_penetration, amplitude) < 1e-10);
        assert!(rel(sim.first_contact().peak_force, kc * amplitude) < 1e-10);
        let mv = sim
            .first_contact_virtual_mass(boundary.restitution)
            .unwrap();
        let avg = sim.first_contact_averages();
        let p = predict(&s);
        for (name, v) in [
            ("simulated", mv),
            ("impulse", avg.impulse.unwrap()),
            ("energy", avg.energy.unwrap()),
            ("predicted impulse", p.impulse.unwrap()),
            ("predicted energy", p.energy.unwrap()),
        ] {
            assert!(rel(v, mi) < 1e-9, "{name}: {v} vs m_i = {mi}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Section 7: energy conservation without damping
// ---------------------------------------------------------------------------------------

#[test]
fn undamped_first_contact_conserves_energy() {
    for (mi, ki, mt, kc) in [
        (10.0, 50.0, 50.0, 50_000.0),
        (10.0, 50.0, 50.0, 5000.0),
        (1.0, 1e3, 100.0, 1e4),
        (3.0, 2e4, 0.5, 1e4),
        (20.0, 0.0, 5.0, 1e6),
    ] {
        let s = scenario(
            (mi, 0.0, ki),
            (mt, 0.1),
            (kc, 0.0),
            SeparationRule::Penetration,
        );
        let sim = run(&s);
        let c = sim.first_contact();
        let e0 = 0.5 * mt * 0.1 * 0.1;
        let end = c.end.unwrap();
        // Directly: kinetic energy of both plus what k_i stores (δ = 0 at the end).
        let x_end = sim.first_contact_state(end).unwrap();
        assert!((x_end[1] - x_end[0]).abs() < 1e-12 * x_end[0].abs().max(1e-3));
        let vh = c.hand_velocity_after.unwrap();
        let vt = c.target_velocity_after.unwrap();
        let e1 = 0.5 * mi * vh * vh + 0.5 * mt * vt * vt + 0.5 * ki * x_end[0] * x_end[0];
        assert!(
            rel(e1, e0) < 1e-10,
            "m_i={mi} k_i={ki} m_t={mt} k_c={kc}: {e1} vs {e0}"
        );
        if ki > 0.0 {
            // k_i stores a noticeable part: leaving it out would fail.
            assert!(0.5 * ki * x_end[0] * x_end[0] > 1e-8 * e0);
        }
        // Inside the contact, counting k_c too.
        let d = Dynamics::new(&s);
        for f in [0.1, 0.37, 0.5, 0.81, 0.99] {
            let x = sim.first_contact_state(f * end).unwrap();
            assert!(rel(d.energy(&x, true), e0) < 1e-10, "at {f}·t_e");
        }
        // Over the whole run, where d_i = d_c = 0 everywhere.
        let last = sim.segments.last().unwrap();
        let e_final = d.energy(&sim.final_state, last.in_contact);
        assert!(rel(e_final, e0) < 1e-9, "final {e_final} vs {e0}");
    }
}

/// Composite Simpson's rule of `f` on `[0, t]` with `n` (even) panels.
fn simpson(f: impl Fn(f64) -> f64, t: f64, n: usize) -> f64 {
    let h = t / n as f64;
    let mut sum = f(0.0) + f(t);
    for i in 1..n {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * h);
    }
    sum * h / 3.0
}

#[test]
fn damped_first_contact_balances_energy_and_momentum() {
    // E(0) − E(t_e) = ∫(d_i·ẋ_h² + d_c·δ̇²) dt, and m_t·(v_t − v_t') = ∫F dt.
    for s in [
        Scenario::paper_fig5(),
        fig5_scaled(10.0),
        scenario(
            (10.0, 5.0, 500.0),
            (50.0, 0.1),
            (5e4, 30.0),
            SeparationRule::Force,
        ),
        scenario(
            (2.0, 30.0, 1e3),
            (1.0, 0.1),
            (1e6, 20.0),
            SeparationRule::Penetration,
        ),
    ] {
        let sim = simulate(&s, &SimulationSettings::default().max_contacts(1)).unwrap();
        let c = sim.first_contact();
        let end = c.end.unwrap();
        let d = Dynamics::new(&s);
        let e0 = d.energy(&sim.first_contact_state(0.0).unwrap(), true);
        let e1 = d.energy(&sim.first_contact_state(end).unwrap(), true);
        let dissipated = simpson(
            |t| {
                let x = sim.first_contact_state(t).unwrap();
                let rate = x[3] - x[2];
                s.hand.damping * x[2] * x[2] + s.contact.damping * rate * rate
            },
            end,
            4000,
        );
        assert!(
            ((e0 - e1) - dissipated).abs() < 1e-9 * e0,
            "{:?}: lost {} vs dissipated {dissipated}",
            s.hand,
            e0 - e1
        );
        let impulse = simpson(
            |t| d.contact_force(&sim.first_contact_state(t).unwrap()),
            end,
            4000,
        );
        let dp = s.target.mass * (c.target_velocity_before - c.target_velocity_after.unwrap());
        assert!(rel(impulse, dp) < 1e-9, "{impulse} vs {dp}");
    }
}

// ---------------------------------------------------------------------------------------
// Sections 5–7: e_R = 0 exactly where m_v = m_t/e, and the margin identity
// ---------------------------------------------------------------------------------------

#[test]
fn e_r_zero_exactly_at_the_matching_boundary() {
    let base = Scenario::paper_fig5();
    let boundary = matching_boundary(&base.contact, base.target.mass);
    let e = boundary.restitution;
    let limit = boundary.virtual_mass_limit.unwrap();
    assert!(rel(limit, base.target.mass / e) < 1e-15);
    let a = bisect(|a| e_r(&fig5_mass_scaled(a)), 4.0, 6.0, 1e-13);
    let sim = run(&fig5_mass_scaled(a));
    let er = sim.first_contact().e_r.unwrap();
    assert!(er.abs() < 1e-9, "e_R = {er} at the root");
    let mv = sim.first_contact_virtual_mass(e).unwrap();
    eprintln!(
        "e_R = {er:e} at m_i = {:.8} kg: m_v = {mv:.9} kg, m_t/e = {limit:.9} kg",
        10.0 * a
    );
    assert!(rel(mv, limit) < 1e-6, "{mv} vs {limit}");
}

/// Designs around the Fig. 5 case under both rules, away from the sticky regime.
fn designs() -> Vec<Scenario> {
    let mut out = Vec::new();
    for rule in [SeparationRule::Penetration, SeparationRule::Force] {
        for (mi, di, ki) in [
            (10.0, 300.0, 50.0),
            (30.0, 300.0, 50.0),
            (45.0, 300.0, 50.0),
            (60.0, 300.0, 50.0),
            (100.0, 300.0, 50.0),
            (20.0, 100.0, 500.0),
            (40.0, 900.0, 150.0),
            (5.0, 0.0, 0.0),
            (80.0, 0.0, 0.0),
            (30.0, 3000.0, 1000.0),
        ] {
            let mut s = Scenario::paper_fig5().with_hand(Impedance::new(mi, di, ki));
            s.contact.separation = rule;
            out.push(s);
        }
    }
    out
}

#[test]
fn push_iff_virtual_mass_below_boundary() {
    let (mut pushes, mut bounces) = (0, 0);
    let mut check = |s: &Scenario| {
        let sim = run(s);
        let b = matching_boundary(&s.contact, s.target.mass);
        let er = sim.first_contact().e_r.unwrap();
        let below = match sim.first_contact_virtual_mass(b.restitution) {
            Ok(mv) => mv <= b.virtual_mass_limit.unwrap(),
            Err(Undefined::BeyondRigid) => false,
            Err(u) => panic!("{u}"),
        };
        assert_eq!(er <= 0.0, below, "{:?}: e_R = {er}", s.hand);
        if er <= 0.0 { pushes += 1 } else { bounces += 1 }
    };
    for s in designs() {
        check(&s);
    }
    // Right next to the root of e_R(m_i), on both sides.
    let a = bisect(|a| e_r(&fig5_mass_scaled(a)), 4.0, 6.0, 1e-12);
    for f in [1.0 - 1e-7, 1.0 + 1e-7] {
        check(&fig5_mass_scaled(a * f));
    }
    assert!(
        pushes >= 3 && bounces >= 3,
        "{pushes} pushes, {bounces} bounces"
    );
}

#[test]
fn margin_identity() {
    for s in designs() {
        let sim = run(&s);
        let b = matching_boundary(&s.contact, s.target.mass);
        let e = b.restitution;
        let er = sim.first_contact().e_r.unwrap();
        let mv = sim.first_contact_virtual_mass(e);
        for gamma in [0.0, 0.05, 0.2, 0.5, 0.9] {
            let lim = b.e_r_limit(gamma);
            assert!((lim - (-gamma * e / (1.0 - gamma + e))).abs() < 1e-15);
            let target = (1.0 - gamma) * s.target.mass / e;
            assert!(rel(b.virtual_mass_target(gamma).unwrap(), target) < 1e-15);
            // At e_R = limit, Eq. 11 inverted gives exactly (1 − γ)·m_t/e.
            let v0 = s.target.approach_speed;
            let at = simulated_virtual_mass(s.target.mass, e, 0.0, v0, -lim * v0).unwrap();
            assert!(rel(at, target) < 1e-12, "γ = {gamma}: {at} vs {target}");
            let ok_mass = mv.is_ok_and(|m| m <= target);
            assert_eq!(ok_mass, er <= lim, "{:?} γ = {gamma}: e_R = {er}", s.hand);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Section 4: restitution of the contact and the boundary
// ---------------------------------------------------------------------------------------

#[test]
fn restitution_matches_closed_forms() {
    let m: f64 = 4.0;
    let kc: f64 = 1e4;
    let w0 = (kc / m).sqrt();
    // β/ω0 over all three force-rule branches and the penetration rule's range.
    for ratio in [
        0.0, 1e-3, 0.05, 0.3, 0.6, 0.70, 0.72, 0.9, 0.999, 1.001, 1.5, 4.0, 30.0,
    ] {
        let dc = 2.0 * m * ratio * w0;
        for rule in [SeparationRule::Penetration, SeparationRule::Force] {
            let lib = contact_restitution(&Contact::new(kc, dc, rule), m);
            let indep = closed_form_e(rule, m, kc, dc);
            assert!(
                (lib - indep).abs() < 1e-12 * indep.max(1e-300) || lib == indep,
                "{rule:?} β/ω0 = {ratio}: {lib} vs {indep}"
            );
            assert!((0.0..=1.0).contains(&lib));
        }
        // No adhesion means less pull before separating: force-rule e ≥ penetration e.
        let ep = contact_restitution(&Contact::new(kc, dc, SeparationRule::Penetration), m);
        let ef = contact_restitution(&Contact::new(kc, dc, SeparationRule::Force), m);
        assert!(ef >= ep, "β/ω0 = {ratio}: {ef} < {ep}");
    }
    // The critically damped force-rule value, e = exp(−2) (limit of both neighbours).
    let crit = contact_restitution(&Contact::new(kc, 2.0 * m * w0, SeparationRule::Force), m);
    assert!((crit - (-2.0f64).exp()).abs() < 1e-12);
}

#[test]
fn boundary_is_the_fixed_point_of_section_4() {
    for (mt, kc, dc) in [
        (50.0, 50_000.0, 30.0),
        (50.0, 5000.0, 300.0),
        (1.0, 1e3, 40.0),
        (2000.0, 1e6, 5e4),
        (10.0, 1e4, 1.0),
    ] {
        for rule in [SeparationRule::Penetration, SeparationRule::Force] {
            let c = Contact::new(kc, dc, rule);
            let b = matching_boundary(&c, mt);
            // Independent: bisection of e − e(m_t/(1 + e)) on [0, 1].
            let g = |e: f64| e - closed_form_e(rule, mt / (1.0 + e), kc, dc);
            let e = if g(0.0) >= 0.0 {
                0.0
            } else {
                bisect(g, 0.0, 1.0, 1e-15)
            };
            assert!(
                (b.restitution - e).abs() < 1e-12,
                "{rule:?} m_t={mt} k_c={kc} d_c={dc}: {} vs {e}",
                b.restitution
            );
            assert!(rel(b.reduced_mass, mt / (1.0 + e)) < 1e-12);
            match b.virtual_mass_limit {
                Some(l) => assert!(rel(l, mt / e) < 1e-12),
                None => assert_eq!(e, 0.0),
            }
            // A measured e replaces the computed one.
            let m = matching_boundary(&c.with_restitution(Some(0.8)), mt);
            assert_eq!(m.restitution, 0.8);
            assert!(rel(m.virtual_mass_limit.unwrap(), mt / 0.8) < 1e-15);
        }
        // d_c = 0: e = 1 under both rules.
        for rule in [SeparationRule::Penetration, SeparationRule::Force] {
            let b = matching_boundary(&Contact::new(kc, 0.0, rule), mt);
            assert_eq!(b.restitution, 1.0);
            assert_eq!(b.virtual_mass_limit, Some(mt));
        }
    }
    // Penetration rule with a contact over-damped at the boundary: no rebound, e = 0.
    let b = matching_boundary(&Contact::new(1e3, 1e3, SeparationRule::Penetration), 10.0);
    assert_eq!(b.restitution, 0.0);
    assert_eq!(b.virtual_mass_limit, None);
}

#[test]
fn force_rule_ends_no_later_and_changes_e_r() {
    for (hand, mt, kc, dc) in [
        ((10.0, 300.0, 50.0), 50.0, 50_000.0, 30.0),
        ((10.0, 300.0, 50.0), 50.0, 50_000.0, 600.0),
        ((5.0, 10.0, 500.0), 20.0, 1e4, 50.0),
        ((50.0, 0.0, 0.0), 10.0, 1e5, 100.0),
        ((2.0, 30.0, 1e3), 1.0, 1e6, 20.0),
    ] {
        let pen = scenario(hand, (mt, 0.1), (kc, dc), SeparationRule::Penetration);
        let mut force = pen;
        force.contact.separation = SeparationRule::Force;
        let (cp, cf) = (first(&pen), first(&force));
        let (tp, tf) = (cp.end.unwrap(), cf.end.unwrap());
        assert!(
            tf <= tp,
            "{hand:?}: force rule ends at {tf}, penetration at {tp}"
        );
        assert!(tf < tp * (1.0 - 1e-6), "the rules differ with d_c > 0");
        let (ep, ef) = (cp.e_r.unwrap(), cf.e_r.unwrap());
        assert!((ep - ef).abs() > 1e-6, "{hand:?}: e_R {ep} vs {ef}");
        // No adhesion: the force never pulls during the force-rule contact.
        let sim = simulate(&force, &SimulationSettings::default().max_contacts(1)).unwrap();
        let d = Dynamics::new(&force);
        let peak = cf.peak_force;
        for k in 1..200 {
            let x = sim.first_contact_state(tf * k as f64 / 200.0).unwrap();
            assert!(d.contact_force(&x) > -1e-9 * peak);
        }
        // The penetration rule does pull before δ = 0 (the force turns negative).
        let simp = simulate(&pen, &SimulationSettings::default().max_contacts(1)).unwrap();
        let x = simp.first_contact_state(0.5 * (tf + tp)).unwrap();
        assert!(d.contact_force(&x) < 0.0);
    }
    // Without contact damping the two rules are the same.
    let pen = scenario(
        (10.0, 300.0, 50.0),
        (50.0, 0.1),
        (5e4, 0.0),
        SeparationRule::Penetration,
    );
    let mut force = pen;
    force.contact.separation = SeparationRule::Force;
    let (cp, cf) = (first(&pen), first(&force));
    assert!(rel(cf.end.unwrap(), cp.end.unwrap()) < 1e-12);
    assert!((cf.e_r.unwrap() - cp.e_r.unwrap()).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------
// The exact engine against the independent adaptive Dormand–Prince reference
// ---------------------------------------------------------------------------------------

/// A reference case: name, `(m_i, d_i, k_i)`, `m_t`, `(k_c, d_c)`, rule.
type RefCase = (
    &'static str,
    (f64, f64, f64),
    f64,
    (f64, f64),
    SeparationRule,
);

#[test]
fn exact_engine_agrees_with_reference_integrator() {
    use SeparationRule::{Force, Penetration};
    #[rustfmt::skip]
    let cases: [RefCase; 12] = [
        ("Fig. 5, penetration",            (10.0, 300.0, 50.0),  50.0,   (5e4, 30.0),    Penetration),
        ("Fig. 5, force",                  (10.0, 300.0, 50.0),  50.0,   (5e4, 30.0),    Force),
        ("under-damped hand",              (10.0, 5.0, 500.0),   50.0,   (5e4, 30.0),    Force),
        ("over-damped hand, k_c/k_i=1e2",  (10.0, 2000.0, 500.0), 50.0,  (5e4, 10.0),    Penetration),
        ("k_c/k_i = 1e6",                  (2.0, 3.0, 1.0),      5.0,    (1e6, 5.0),     Penetration),
        ("k_c/k_i = 1e2, soft contact",    (1.0, 0.5, 1.0),      1.0,    (100.0, 0.0),   Penetration),
        ("pure mass, d_c > 0",             (10.0, 0.0, 0.0),     50.0,   (5e4, 30.0),    Penetration),
        ("heavy target",                   (10.0, 100.0, 50.0),  5000.0, (1e5, 50.0),    Penetration),
        ("light target",                   (10.0, 300.0, 50.0),  0.5,    (5e3, 1.0),     Force),
        ("over-damped contact, force",     (10.0, 300.0, 50.0),  50.0,   (5e4, 3000.0),  Force),
        ("Fig. 9, d_i = 50",               (10.0, 50.0, 50.0),   50.0,   (5e3, 0.0),     Penetration),
        ("sticky (m_i = 2.5)",             (2.5, 300.0, 50.0),   50.0,   (5e4, 30.0),    Penetration),
    ];
    for (name, (mi, di, ki), mt, (kc, dc), rule) in cases {
        let v0 = 0.1;
        let s = scenario((mi, di, ki), (mt, v0), (kc, dc), rule);
        let c = first(&s);
        let r = reference_first_contact(
            &RefScenario {
                mi,
                di,
                ki,
                mt,
                v0,
                kc,
                dc,
                rule: match rule {
                    Penetration => RefRule::Penetration,
                    Force => RefRule::Force,
                },
            },
            1e-13,
            1e-13,
            100.0,
        )
        .expect("the reference sees the contact end");
        let (er, t) = (c.e_r.unwrap(), c.duration.unwrap());
        eprintln!(
            "{name:32} e_R = {er:+.12} (ref {:+.12}, Δ {:.1e}), T = {t:.9} s (Δ {:.1e}), {} steps",
            r.e_r,
            (er - r.e_r).abs(),
            rel(t, r.end),
            r.steps
        );
        assert!((er - r.e_r).abs() < 1e-9, "{name}: {er} vs {}", r.e_r);
        assert!(rel(t, r.end) < 1e-9, "{name}: {t} vs {}", r.end);
        let vh = c.hand_velocity_after.unwrap();
        assert!(
            (vh - r.state_at_end[2]).abs() < 1e-9 * v0,
            "{name}: hand velocity"
        );
        // The record's extremes, located independently on the reference's dense output.
        assert!(
            rel(c.max_penetration, r.max_penetration) < 1e-9,
            "{name}: largest penetration {} vs {}",
            c.max_penetration,
            r.max_penetration
        );
        assert!(
            rel(c.peak_force, r.peak_force) < 1e-9,
            "{name}: peak force {} vs {}",
            c.peak_force,
            r.peak_force
        );
        assert_eq!(c.sticky, r.sticky, "{name}: sticky");
    }
}

// ---------------------------------------------------------------------------------------
// Equilibrium point velocity, trace
// ---------------------------------------------------------------------------------------

#[test]
fn equilibrium_velocity_is_galilean() {
    for base in [Scenario::paper_fig5(), fig5_scaled(10.0), {
        let mut s = Scenario::paper_fig5();
        s.contact.separation = SeparationRule::Force;
        s
    }] {
        let sim0 = run(&base);
        for u in [0.05, -0.3, 1.0] {
            let sim = run(&base.with_equilibrium_velocity(u));
            assert_eq!(sim.contacts.len(), sim0.contacts.len(), "u = {u}");
            for (a, b) in sim.contacts.iter().zip(&sim0.contacts) {
                assert!((a.e_r.unwrap() - b.e_r.unwrap()).abs() < 1e-12);
                assert!((a.start - b.start).abs() < 1e-12 * b.start.max(1.0));
                assert!(rel(a.duration.unwrap(), b.duration.unwrap()) < 1e-12);
                let pairs = [
                    (a.target_velocity_before, b.target_velocity_before),
                    (
                        a.target_velocity_after.unwrap(),
                        b.target_velocity_after.unwrap(),
                    ),
                    (a.hand_velocity_before, b.hand_velocity_before),
                    (
                        a.hand_velocity_after.unwrap(),
                        b.hand_velocity_after.unwrap(),
                    ),
                ];
                for (va, vb) in pairs {
                    assert!((va - (vb + u)).abs() < 1e-12, "u = {u}: {va} vs {vb} + u");
                }
                assert!(rel(a.peak_force, b.peak_force) < 1e-12);
            }
            assert_eq!(sim.outcome(), sim0.outcome());
            assert!(
                (sim.final_target_velocity() - (sim0.final_target_velocity() + u)).abs() < 1e-12
            );
            // Positions in the trace move with the equilibrium point.
            let (ta, tb) = (sim.trace(0.01).unwrap(), sim0.trace(0.01).unwrap());
            assert_eq!(ta.len(), tb.len());
            for (ra, rb) in ta.iter().zip(&tb).take(50) {
                assert_eq!(ra.t, rb.t);
                assert!((ra.x_h - (rb.x_h + u * rb.t)).abs() < 1e-12);
                assert!((ra.x_t - (rb.x_t + u * rb.t)).abs() < 1e-12);
                assert!((ra.v_t - (rb.v_t + u)).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn trace_includes_exact_event_times_in_order() {
    let sim = run(&Scenario::paper_fig5());
    assert!(sim.contacts.len() >= 2);
    let step = 1.0 / 997.0;
    let rows = sim.trace(step).unwrap();
    for w in rows.windows(2) {
        assert!(
            w[1].t >= w[0].t,
            "rows out of order: {} then {}",
            w[0].t,
            w[1].t
        );
    }
    assert_eq!(rows[0].t, 0.0);
    assert_eq!(rows[0].v_t, 0.1);
    assert_eq!(rows.last().unwrap().t, sim.final_time);
    for c in &sim.contacts {
        let end = c.end.unwrap();
        // A contact end appears in contact, then apart.
        let at: Vec<_> = rows.iter().filter(|r| r.t == end).collect();
        assert!(at.iter().any(|r| r.in_contact), "end {end} in contact");
        assert!(at.iter().any(|r| !r.in_contact), "end {end} apart");
        assert!(rows.iter().any(|r| r.t == c.start && r.in_contact));
        // At the end δ = 0 and, under the penetration rule, F = d_c·δ̇ < 0.
        let r = at.iter().find(|r| r.in_contact).unwrap();
        assert!((r.x_t - r.x_h).abs() < 1e-12);
        let want = c.target_velocity_after.unwrap();
        assert!((r.v_t - want).abs() < 1e-15);
    }
    // Grid rows sit on multiples of the step; apart, the force is 0.
    let on_grid = rows
        .iter()
        .filter(|r| ((r.t / step).round() * step - r.t).abs() < 1e-12)
        .count();
    assert!(on_grid as f64 >= sim.final_time / step - 1.0);
    assert!(
        rows.iter()
            .filter(|r| !r.in_contact)
            .all(|r| r.force == 0.0)
    );
    // Each contact row agrees with the exact state of the first contact.
    let d = Dynamics::new(&sim.scenario);
    for r in rows
        .iter()
        .filter(|r| r.in_contact && r.t <= sim.contacts[0].end.unwrap())
    {
        let x = sim.first_contact_state(r.t).unwrap();
        assert!((r.force - d.contact_force(&x)).abs() < 1e-9);
    }
    assert!(sim.trace(0.0).is_err());
    assert!(sim.trace(f64::NAN).is_err());
}

// ---------------------------------------------------------------------------------------
// More: the prediction's ingredients, the sticky regime, validation
// ---------------------------------------------------------------------------------------

#[test]
fn contact_frequency_is_the_higher_undamped_eigenfrequency() {
    for (mi, ki, mt, kc) in [
        (10.0, 50.0, 50.0, 5000.0),
        (10.0, 50.0, 50.0, 50_000.0),
        (1.0, 1e4, 3.0, 1e4),
        (100.0, 0.0, 1.0, 1e3),
    ] {
        // det(K − ω²M) = 0, M = diag(m_i, m_t), K = [[k_i + k_c, −k_c], [−k_c, k_c]].
        let (a, b, c): (f64, f64, f64) = (mi * mt, -(mt * (ki + kc) + mi * kc), ki * kc);
        let w2 = (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
        let w = contact_frequency(&Impedance::new(mi, 0.0, ki), mt, kc);
        assert!(rel(w, w2.sqrt()) < 1e-12, "{w} vs {}", w2.sqrt());
        let s = scenario(
            (mi, 0.0, ki),
            (mt, 0.1),
            (kc, 0.0),
            SeparationRule::Penetration,
        );
        let p = predict(&s);
        assert_eq!(p.omega, w);
        assert!(rel(p.duration, PI / w) < 1e-15);
        assert!(rel(p.omega_free_end, (kc / s.reduced_mass()).sqrt()) < 1e-15);
    }
}

/// The half-sine prediction (Eqs. 14, 17, 18) by brute force: classical RK4 on
/// `m·ẍ + d·ẋ + k·x = sin(ωt)` from rest, with the work `W = ∫ẋ·F` as a third state,
/// and trapezoidal outer averages (both integrands tend to `m` at `t = 0`).
/// `None` if the hand velocity is not positive somewhere in the half sine.
fn brute_force_prediction(m: f64, d: f64, k: f64, w: f64) -> Option<(f64, f64)> {
    let n = 40_000;
    let t_end = PI / w;
    let h = t_end / n as f64;
    let f = |t: f64, y: [f64; 3]| {
        let force = (w * t).sin();
        [y[1], (force - d * y[1] - k * y[0]) / m, y[1] * force]
    };
    let add =
        |y: [f64; 3], a: f64, k: [f64; 3]| [y[0] + a * k[0], y[1] + a * k[1], y[2] + a * k[2]];
    let mut y = [0.0; 3];
    let (mut imp_sum, mut en_sum) = (0.0, 0.0);
    let (mut prev_imp, mut prev_en) = (m, m);
    for i in 0..n {
        let t = i as f64 * h;
        let k1 = f(t, y);
        let k2 = f(t + 0.5 * h, add(y, 0.5 * h, k1));
        let k3 = f(t + 0.5 * h, add(y, 0.5 * h, k2));
        let k4 = f(t + h, add(y, h, k3));
        for j in 0..3 {
            y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        let tn = t + h;
        let v = y[1];
        if i + 1 < n && v <= 0.0 {
            return None;
        }
        let impulse = (1.0 - (w * tn).cos()) / w;
        let (ii, ei) = if v > 0.0 {
            (impulse / v, 2.0 * y[2] / (v * v))
        } else {
            return None;
        };
        imp_sum += 0.5 * h * (prev_imp + ii);
        en_sum += 0.5 * h * (prev_en + ei);
        prev_imp = ii;
        prev_en = ei;
    }
    Some((imp_sum / t_end, en_sum / t_end))
}

#[test]
fn half_sine_prediction_against_brute_force() {
    let (mt, kc) = (50.0, 50_000.0);
    for (mi, di, ki) in [
        (10.0, 5.0, 50.0),                 // under-damped
        (10.0, 2.0 * 500f64.sqrt(), 50.0), // critically damped
        (10.0, 300.0, 50.0),               // over-damped
        (10.0, 300.0, 0.0),                // damper and mass
        (4.0, 40.0, 3000.0),               // under-damped, stiff hand
    ] {
        let s = scenario(
            (mi, di, ki),
            (mt, 0.1),
            (kc, 0.0),
            SeparationRule::Penetration,
        );
        let p = predict(&s);
        let (bi, be) = brute_force_prediction(mi, di, ki, p.omega).expect("hand keeps moving");
        let (pi, pe) = (p.impulse.unwrap(), p.energy.unwrap());
        eprintln!("prediction m_i={mi} d_i={di:.3} k_i={ki}: {pi:.9}/{bi:.9}, {pe:.9}/{be:.9}");
        assert!(rel(pi, bi) < 1e-8, "impulse {pi} vs {bi}");
        assert!(rel(pe, be) < 1e-8, "energy {pe} vs {be}");
    }
    // A hand stiff enough to turn back inside the half sine: undefined, never a number.
    // A nearly massless hand is a damper and a spring: v = (F − k_i·x)/d_i < 0 as F → 0.
    let s = scenario(
        (0.1, 100.0, 5e4),
        (1.0, 0.1),
        (1e4, 0.0),
        SeparationRule::Penetration,
    );
    let p = predict(&s);
    assert!(brute_force_prediction(0.1, 100.0, 5e4, p.omega).is_none());
    assert_eq!(p.impulse, Err(Undefined::HandReverses));
    assert_eq!(p.energy, Err(Undefined::HandReverses));
}

#[test]
fn sticky_regime_is_detected_and_averages_are_undefined() {
    let sticky = run(&fig5_mass_scaled(0.25));
    let c = sticky.first_contact();
    assert!(c.sticky);
    // The hand reversed inside the contact: it moves back out at the end.
    assert!(c.hand_velocity_after.unwrap() < 0.0);
    let regular = first(&Scenario::paper_fig5());
    assert!(!regular.sticky);
    assert!(c.duration.unwrap() > 10.0 * regular.duration.unwrap());
    let avg = sticky.first_contact_averages();
    assert_eq!(avg.impulse, Err(Undefined::HandReverses));
    assert_eq!(avg.energy, Err(Undefined::HandReverses));
}

#[test]
fn invalid_inputs_name_the_field() {
    let base = Scenario::paper_fig5();
    let cases: [(Scenario, &str); 6] = [
        (
            base.with_hand(Impedance::new(f64::NAN, 300.0, 50.0)),
            "hand_mass",
        ),
        (
            base.with_hand(Impedance::new(10.0, -1.0, 50.0)),
            "hand_damping",
        ),
        (
            base.with_hand(Impedance::new(10.0, 300.0, f64::INFINITY)),
            "hand_stiffness",
        ),
        (
            Scenario {
                target: Target::new(1e300, 0.1),
                ..base
            },
            "target_mass",
        ),
        (
            Scenario {
                target: Target::new(50.0, 0.0),
                ..base
            },
            "approach_speed",
        ),
        (
            Scenario {
                contact: Contact::new(0.0, 30.0, SeparationRule::Penetration),
                ..base
            },
            "contact_stiffness",
        ),
    ];
    for (s, field) in cases {
        let err = simulate(&s, &SimulationSettings::default()).unwrap_err();
        assert!(err.to_string().contains(field), "{err}");
    }
    let err = simulate(&base, &SimulationSettings::default().horizon(Some(-1.0))).unwrap_err();
    assert!(err.to_string().contains("horizon"), "{err}");
}

/// The first contact's watched extremes — peak force, maximum penetration — and the
/// sticky flag are those of the exact motion: no sample of the contact (20 001 evenly
/// spaced, 20 000 log-spaced toward its start) exceeds them, and a golden-section search around the best sample reaches them
/// to 1e-9. Over 1000 random scenarios (log-uniform masses, dampings, stiffnesses; both
/// end-of-contact rules), so that the engine's sampling steps cannot skip a global
/// extreme between two of its samples (they once skipped the whole transient of a heavily
/// damped contact). The motion sampled is the phase's closed form in relative
/// coordinates (`PhaseSolution`, checked against `exp(A·t)` and the reference integrator
/// elsewhere): `x_t − x_h` of `exp(A·t)·x0` is only good to about 1e-8 of `δ` here.
#[test]
fn first_contact_extremes_are_those_of_a_dense_sampling() {
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    // Largest value of f on [a, b] by golden-section search (f unimodal there).
    let golden_max = |f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64| {
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let (c, d) = (b - g * (b - a), a + g * (b - a));
            if f(c) > f(d) {
                b = d;
            } else {
                a = c;
            }
        }
        f(0.5 * (a + b))
    };
    let mut checked = 0;
    for i in 0..1000 {
        let mut log = |lo: f64, hi: f64| (lo.ln() + (hi.ln() - lo.ln()) * uniform()).exp();
        let mut s = Scenario::new(
            Impedance::new(log(0.1, 1e3), log(0.1, 1e4), log(0.1, 1e5)),
            Target::new(log(0.1, 1e4), log(1e-3, 1.0)),
            Contact::new(log(1e2, 1e7), log(0.1, 1e4), SeparationRule::Penetration),
        );
        if i % 2 == 1 {
            s.contact.separation = SeparationRule::Force;
        }
        let sim = simulate(&s, &SimulationSettings::default().max_contacts(1)).unwrap();
        let c = sim.first_contact();
        let Some(end) = c.end else { continue };
        let y0 = RelativeState::new(0.0, 0.0, 0.0, s.target.approach_speed);
        let sol = PhaseSolution::new(&s, true, &y0);
        let (kc, dc) = (s.contact.stiffness, s.contact.damping);
        let force = |t: f64| {
            let y = sol.state(t);
            kc * y[1] + dc * y[3]
        };
        let pen = |t: f64| sol.state(t)[1];
        // 20 001 even samples, and 20 000 log-spaced over 12 decades before the end for
        // the early transients of stiff contacts.
        let n = 20_000;
        let mut times: Vec<f64> = (0..=n).map(|k| end * k as f64 / n as f64).collect();
        times.extend((0..n).map(|k| end * 10f64.powf(-12.0 * (1.0 - k as f64 / n as f64))));
        times.sort_by(f64::total_cmp);
        let (mut best_f, mut best_p) = ((0.0_f64, 0), (0.0_f64, 0));
        let (mut pushed, mut sticky) = (false, false);
        for (k, &t) in times.iter().enumerate() {
            let x = sol.state(t);
            if force(t) > best_f.0 {
                best_f = (force(t), k);
            }
            if x[1] > best_p.0 {
                best_p = (x[1], k);
            }
            pushed |= x[2] > 1e-9 * s.target.approach_speed;
            sticky |= pushed && x[2] < -1e-9 * s.target.approach_speed;
        }
        let around = |k: usize| {
            (
                times[k.saturating_sub(1)],
                times[(k + 1).min(times.len() - 1)],
            )
        };
        let (fa, fb) = around(best_f.1);
        let (pa, pb) = around(best_p.1);
        let (f_ref, p_ref) = (
            golden_max(&force, fa, fb).max(best_f.0),
            golden_max(&pen, pa, pb).max(best_p.0),
        );
        let ctx = format!("{s:?}: {c:?}");
        // The samples carry the closed form's rounding (about 1e-11 of F where large
        // residues cancel, as at t → 0 of a stiff contact): 1e-9 is far below any skipped
        // extreme and far above that rounding.
        for (what, got, sampled, searched) in [
            ("peak force", c.peak_force, best_f.0, f_ref),
            ("penetration", c.max_penetration, best_p.0, p_ref),
        ] {
            assert!(
                got >= sampled * (1.0 - 1e-9),
                "{what} {got} < sampled {sampled}; {ctx}"
            );
            assert!(
                rel(got, searched) < 1e-9,
                "{what} {got} vs searched {searched}; {ctx}"
            );
        }
        if sticky {
            assert!(c.sticky, "the hand reverses in the samples; {ctx}");
        }
        checked += 1;
    }
    assert!(checked > 700, "{checked} contacts ended");
}

/// The first-contact averages of Eqs. (14) and (17) against a 30-digit integration of the
/// same contact, its inner integrals as states (`python3 benches/averages_reference.py
/// problems/FILE.json`, mpmath's Taylor-series solver and tanh-sinh quadrature; no code
/// shared): the shipped Figs. 5, 9 and 10 cases. The adaptive rule's impulse averages are
/// within 1e-15 of it, its energy averages within 1.1e-13 (held here to 2e-13: a tenth
/// of the rule's own 1e-11 tolerance, the measured error doubled).
#[test]
// The reference's own 20 digits, as the script prints them.
#[allow(clippy::excessive_precision)]
fn first_contact_averages_match_a_thirty_digit_integration() {
    for (file, impulse, energy) in [
        (
            "paper-fig5.json",
            14.351310545167062334,
            17.005275664697687411,
        ),
        (
            "paper-fig9.json",
            10.032626478844307584,
            10.050058315521727656,
        ),
        (
            "paper-fig10.json",
            10.003223401371282788,
            10.004931903322946333,
        ),
    ] {
        let avg = run(&problem(file)).first_contact_averages();
        let (i, e) = (avg.impulse.unwrap(), avg.energy.unwrap());
        assert!(rel(i, impulse) < 1e-15, "{file}: impulse {i} vs {impulse}");
        assert!(rel(e, energy) < 2e-13, "{file}: energy {e} vs {energy}");
    }
}

/// A creeping contact whose energy decays to the rest level (1e-24 of the initial) before
/// its penetration returns to 0 ends at rest, whatever step of the sampling holds both:
/// a heavily damped contact on a light target (found by a differential test, where one
/// sampling grid ended it at 30.6 s by "separation" and another at rest at 29.9 s). The
/// energy at the end is the rest level, on the state the run reports.
#[test]
fn a_contact_that_decays_to_rest_before_it_separates_ends_at_rest() {
    let (mi, di, ki) = (94.19556710720612, 150.68003016823522, 141.86390255821854);
    let (mt, v0) = (0.030486486720263984, 0.005731428612922703);
    let (kc, dc) = (8234.438447821974, 7618.04424514104);
    let sim = run(&scenario(
        (mi, di, ki),
        (mt, v0),
        (kc, dc),
        SeparationRule::Penetration,
    ));
    assert_eq!(sim.stop_reason, vmitune::simulation::StopReason::AtRest);
    assert_eq!(sim.contacts.len(), 1);
    assert!(sim.first_contact().end.is_none());
    let x = sim.final_state;
    let (delta, rate) = (x[1] - x[0], x[3] - x[2]);
    assert!(delta > 0.0, "still in contact: δ = {delta:e}");
    // The relative-frame energy of the contact phase, as at its start (½·m_t·v0² there).
    let energy = 0.5 * mi * x[2] * x[2]
        + 0.5 * ki * x[0] * x[0]
        + 0.5 * mt * (x[2] + rate) * (x[2] + rate)
        + 0.5 * kc * delta * delta;
    let e0 = 0.5 * mt * v0 * v0;
    assert!(
        (energy / e0 / 1e-24 - 1.0).abs() < 1e-6,
        "E/e0 = {:e}",
        energy / e0
    );
    assert!(
        sim.final_time > 29.0 && sim.final_time < 30.0,
        "{}",
        sim.final_time
    );
}

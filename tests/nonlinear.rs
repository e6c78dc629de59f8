//! The Runge–Kutta engine (non-linear contact laws) and its free collisions
//! (`vmitune::collision`) against independent references:
//! - the linear law through the Runge–Kutta engine against the exact `exp(A·t)` engine;
//! - the Hertz contact time of two free bodies against its closed form, with the
//!   constant derived from the energy integral (Gamma functions computed here);
//! - Hunt–Crossley and Lankarani–Nikravesh: the restitution their damping was built from.

mod common;
use common::cli::{json_of, root, vmitune};

use vmitune::collision::{
    self, free_collision, matching_boundary, restitution_at_speed, restitution_at_speed_under,
};
use vmitune::contact_law::ContactLaw;
use vmitune::{
    Contact, Impedance, Outcome, Scenario, SeparationRule, SimulationSettings, StopReason, Target,
    contact_restitution, simulate,
};

fn scenario(
    (mi, di, ki): (f64, f64, f64),
    mt: f64,
    v0: f64,
    (kc, dc): (f64, f64),
    rule: SeparationRule,
) -> Scenario {
    Scenario::new(
        Impedance::new(mi, di, ki),
        Target::new(mt, v0),
        Contact::new(kc, dc, rule),
    )
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Lanczos approximation of Γ(x) for x > 0 (g = 7, 9 terms; ~1e-15 relative), with the
/// reflection formula below 1/2. Independent of the library.
fn gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        std::f64::consts::PI / ((std::f64::consts::PI * x).sin() * gamma(1.0 - x))
    } else {
        let x = x - 1.0;
        let mut a = C[0];
        let t = x + G + 0.5;
        for (i, c) in C.iter().enumerate().skip(1) {
            a += c / (x + i as f64);
        }
        (2.0 * std::f64::consts::PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
    }
}

/// The undamped power-law impact duration `T = C_n·(m̃/k)^(1/(n+1))·v0^((1−n)/(n+1))`
/// (Hertz, n = 1.5: `T = 3.218065·(m̃/k)^(2/5)·v0^(−1/5)`).
///
/// Energy: `½m̃δ̇² + kδ^(n+1)/(n+1) = ½m̃v0²`, so `δ* = ((n+1)m̃v0²/(2k))^(1/(n+1))` and
/// `T = 2∫₀^δ* dδ/δ̇ = 2(δ*/v0)∫₀¹ dx/sqrt(1 − x^(n+1))`; with `y = x^(n+1)` the integral is
/// `B(1/(n+1), 1/2)/(n+1)`. Hence `C_n = 2·((n+1)/2)^(1/(n+1))·B(1/(n+1), 1/2)/(n+1)`.
fn impact_constant(n: f64) -> f64 {
    let a = 1.0 / (n + 1.0);
    let beta = gamma(a) * gamma(0.5) / gamma(a + 0.5);
    2.0 * ((n + 1.0) / 2.0).powf(a) * beta * a
}

#[test]
fn impact_constant_is_the_known_one() {
    // n = 1: π (the linear spring's half period); n = 1.5: 3.218065459719043
    // (= 2.943275184324705 · (5/4)^(2/5), the Hertz value, from mpmath to 30 digits).
    assert!(rel(impact_constant(1.0), std::f64::consts::PI) < 1e-13);
    assert!(rel(impact_constant(1.5), 3.218_065_459_719_043) < 1e-13);
    assert!(rel(impact_constant(2.0), 3.210_195_653_238_927) < 1e-13);
}

#[test]
fn hertz_contact_time_matches_the_closed_form() {
    // Two free bodies, undamped Hertz (n = 1.5) and other exponents, several masses and
    // speeds: T = C_n·(m̃/k)^(1/(n+1))·v0^((1−n)/(n+1)), restitution 1.
    for &(n, k, m, v) in &[
        (1.5, 2.0e8, 10.0, 0.1),
        (1.5, 5.0e9, 150.0, 0.02),
        (1.5, 1.0e6, 0.5, 1.5),
        (1.0, 5.0e4, 8.0, 0.1),
        (2.0, 1.0e10, 40.0, 0.05),
        (2.7, 3.0e12, 3.0, 0.3),
    ] {
        let law = ContactLaw::Hertz {
            stiffness: k,
            exponent: n,
        }
        .resolve(v)
        .unwrap();
        let c = free_collision(&law, SeparationRule::Penetration, m, v).unwrap();
        let t = impact_constant(n) * (m / k).powf(1.0 / (n + 1.0)) * v.powf((1.0 - n) / (n + 1.0));
        let d = c.duration.unwrap();
        assert!(rel(d, t) < 1e-6, "n={n} k={k} m={m} v={v}: {d} vs {t}");
        assert!((c.restitution - 1.0).abs() < 1e-8, "{c:?}");
        let dmax = ((n + 1.0) * m * v * v / (2.0 * k)).powf(1.0 / (n + 1.0));
        assert!(rel(c.max_penetration, dmax) < 1e-9, "{c:?} vs {dmax}");
        assert!(rel(c.peak_force, k * dmax.powf(n)) < 1e-8, "{c:?}");
    }
}

#[test]
fn linear_law_agrees_with_the_exact_engine() {
    let cases = [
        // The paper's Fig. 5 case.
        scenario(
            (10.0, 300.0, 50.0),
            50.0,
            0.1,
            (50_000.0, 30.0),
            SeparationRule::Penetration,
        ),
        // A light, stiff hand bouncing the target.
        scenario(
            (40.0, 800.0, 2000.0),
            50.0,
            0.1,
            (50_000.0, 30.0),
            SeparationRule::Penetration,
        ),
        // Heavy target, soft contact, strongly damped contact.
        scenario(
            (5.0, 60.0, 20.0),
            400.0,
            0.03,
            (5_000.0, 400.0),
            SeparationRule::Penetration,
        ),
        // The force rule (no adhesion).
        scenario(
            (10.0, 300.0, 50.0),
            50.0,
            0.1,
            (50_000.0, 300.0),
            SeparationRule::Force,
        ),
        // Free hand (pure mass), undamped contact.
        scenario(
            (10.0, 0.0, 0.0),
            50.0,
            0.2,
            (50_000.0, 0.0),
            SeparationRule::Penetration,
        ),
        // Moving equilibrium point.
        scenario(
            (12.0, 150.0, 80.0),
            30.0,
            0.05,
            (20_000.0, 10.0),
            SeparationRule::Penetration,
        )
        .with_equilibrium_velocity(0.02),
        // Force rule, impedance-matched region of Fig. 6.
        scenario(
            (30.0, 300.0, 50.0),
            50.0,
            0.1,
            (50_000.0, 30.0),
            SeparationRule::Force,
        ),
        // Twelve pushes, then a sticky contact of 4.4 s whose δ creeps back to 0.
        scenario(
            (10.0, 300.0, 0.01),
            50.0,
            0.1,
            (1e6, 30.0),
            SeparationRule::Penetration,
        ),
        // A hand 1e5 times lighter than the target through a stiff contact (a stiff ODE).
        scenario(
            (1e-3, 0.0, 100.0),
            100.0,
            0.1,
            (1e6, 20.0),
            SeparationRule::Force,
        ),
    ];
    let settings = SimulationSettings::default().max_contacts(50);
    for s in &cases {
        let exact = simulate(s, &settings).unwrap();
        let law = ContactLaw::from_contact(&s.contact);
        let rk =
            vmitune::simulate_with(vmitune::EngineKind::RungeKutta, &s.with_law(law), &settings)
                .unwrap();
        let (a, b) = (exact.first_contact(), rk.first_contact());
        let (ea, eb) = (a.e_r.unwrap(), b.e_r.unwrap());
        assert!((ea - eb).abs() < 1e-9, "{s:?}: e_R {ea} vs {eb}");
        assert!(
            rel(b.duration.unwrap(), a.duration.unwrap()) < 1e-9,
            "{a:?} vs {b:?}"
        );
        assert!(rel(b.peak_force, a.peak_force) < 1e-8, "{a:?} vs {b:?}");
        assert!(
            rel(b.max_penetration, a.max_penetration) < 1e-8,
            "{a:?} vs {b:?}"
        );
        assert!(
            (b.hand_velocity_after.unwrap() - a.hand_velocity_after.unwrap()).abs()
                < 1e-9 * s.target.approach_speed,
        );
        assert_eq!(a.sticky, b.sticky);
        // The whole run: same contacts, outcome and stop reason.
        let (ra, rb) = (&exact, &rk);
        assert_eq!(ra.stop_reason, rb.stop_reason, "{s:?}");
        assert_eq!(ra.outcome(), rb.outcome(), "{s:?}");
        assert_eq!(ra.contacts.len(), rb.contacts.len(), "{s:?}");
        assert_eq!(ra.segments.len(), rb.segments.len(), "{s:?}");
        for (ca, cb) in ra.contacts.iter().zip(&rb.contacts) {
            assert!(
                (ca.start - cb.start).abs() < 1e-9 * ra.final_time,
                "{ca:?} vs {cb:?}"
            );
            if let (Some(x), Some(y)) = (ca.e_r, cb.e_r) {
                assert!((x - y).abs() < 1e-8, "later contact e_R {x} vs {y}");
            }
            // (`sticky` of later contacts is not compared: the exact engine looks at a
            // step's end before the stationary points inside it, so a hand velocity
            // rising through 0 can be flagged there; this engine samples in time order.)
        }
        assert!(
            rel(rb.final_time, ra.final_time) < 1e-7,
            "{} vs {}",
            rb.final_time,
            ra.final_time
        );
        if let (Some(x), Some(y)) = (ra.stroke, rb.stroke) {
            assert!(rel(y, x) < 1e-8, "stroke {x} vs {y}");
        }
    }
}

#[test]
fn the_first_contact_averages_match_the_linear_ones() {
    let s = scenario(
        (10.0, 30.0, 50.0),
        50.0,
        0.1,
        (5_000.0, 0.0),
        SeparationRule::Penetration,
    );
    let settings = SimulationSettings::default();
    let exact = simulate(&s, &settings).unwrap();
    let rk = vmitune::simulate_with(
        vmitune::EngineKind::RungeKutta,
        &s.with_law(ContactLaw::from_contact(&s.contact)),
        &settings,
    )
    .unwrap();
    let a = exact.first_contact_averages();
    let b = rk.first_contact_averages();
    assert!(
        rel(b.impulse.unwrap(), a.impulse.unwrap()) < 1e-8,
        "{a:?} {b:?}"
    );
    assert!(
        rel(b.energy.unwrap(), a.energy.unwrap()) < 1e-8,
        "{a:?} {b:?}"
    );
    // The trace: same rows (times, states) as the exact engine's.
    let ta = exact.trace(1e-3).unwrap();
    let tb = rk.trace(1e-3).unwrap();
    assert_eq!(ta.len(), tb.len());
    for (p, q) in ta.iter().zip(&tb) {
        assert!((p.t - q.t).abs() < 1e-10, "{p:?} {q:?}");
        assert!(
            (p.v_t - q.v_t).abs() < 1e-10 * s.target.approach_speed,
            "{p:?} {q:?}"
        );
        assert_eq!(p.in_contact, q.in_contact);
    }
}

#[test]
fn linear_restitution_by_simulation_matches_the_closed_forms() {
    for &(k, d, m) in &[
        (50_000.0, 30.0, 8.0),
        (5_000.0, 150.0, 4.0),
        (2.0e4, 900.0, 10.0),
    ] {
        let law = ContactLaw::Linear {
            stiffness: k,
            damping: d,
        };
        for rule in [SeparationRule::Penetration, SeparationRule::Force] {
            let e = restitution_at_speed_under(&law, rule, m, 0.1).unwrap();
            let exact = contact_restitution(&Contact::new(k, d, rule), m);
            assert!(
                (e - exact).abs() < 1e-9,
                "{k} {d} {m} {rule:?}: {e} vs {exact}"
            );
        }
    }
}

/// The restitution of `F = k·δⁿ·(1 + α·δ̇)` between free bodies, in closed form: in the
/// phase plane `m·δ̇·dδ̇/dδ = −k·δⁿ·(1 + α·δ̇)`, so `∫ v dv/(1 + αv)` vanishes from `v0` to
/// `−e·v0` (the δ side integrates to zero over the loop), which with `a = α·v0` reads
/// `ln((1 + a)/(1 − a·e)) = a·(1 + e)` (Marhefka & Orin 1999), independent of `n`, `k`
/// and `m̃`. Solved here by bisection.
fn hysteresis_restitution(a: f64) -> f64 {
    let g = |e: f64| ((1.0 + a) / (1.0 - a * e)).ln() - a * (1.0 + e);
    let (mut lo, mut hi) = (1e-12, (1.0 - 1e-15f64).min(0.999_999_999 / a));
    assert!(g(lo) < 0.0 && g(hi) > 0.0, "a = {a}");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

#[test]
fn hysteresis_laws_restitution_is_exact_and_close_to_the_one_they_were_built_from() {
    for &e in &[0.99, 0.95, 0.9, 0.8, 0.7, 0.5] {
        for (n, m, v, k) in [
            (1.5, 20.0, 0.1, 1e8),
            (1.5, 300.0, 0.02, 5e9),
            (1.0, 5.0, 0.5, 1e5),
        ] {
            let hc = ContactLaw::HuntCrossley {
                stiffness: k,
                exponent: n,
                restitution: e,
                reference_speed: None,
            };
            let ln = ContactLaw::LankaraniNikravesh {
                stiffness: k,
                exponent: n,
                restitution: e,
                reference_speed: None,
            };
            let e_hc = restitution_at_speed(&hc, m, v).unwrap();
            let e_ln = restitution_at_speed(&ln, m, v).unwrap();
            // The simulation against the exact phase-plane relation.
            let x_hc = hysteresis_restitution(1.5 * (1.0 - e));
            let x_ln = hysteresis_restitution(0.75 * (1.0 - e * e));
            assert!(
                (e_hc - x_hc).abs() < 1e-9,
                "HC e={e} n={n}: {e_hc} vs {x_hc}"
            );
            assert!(
                (e_ln - x_ln).abs() < 1e-9,
                "LN e={e} n={n}: {e_ln} vs {x_ln}"
            );
            // Both laws are first-order approximations in 1 − e: they dissipate less
            // than asked, by about (1 − e)² (Hunt–Crossley: 0.76–1.0·(1 − e)² for
            // e ≥ 0.7) and 1.5·(1 − e)² (Lankarani–Nikravesh: 1.07–1.5·(1 − e)²); at
            // e = 0.5 they give 0.663 and 0.725.
            let q = (1.0 - e) * (1.0 - e);
            assert!(e_hc > e && e_hc - e <= 1.0 * q, "HC e={e}: {e_hc}");
            assert!(e_ln > e && e_ln - e <= 1.5 * q, "LN e={e}: {e_ln}");
            if e >= 0.95 {
                assert!(
                    (e_hc - e).abs() < 2.5e-3 && (e_ln - e).abs() < 4e-3,
                    "{e_hc} {e_ln}"
                );
            }
        }
    }
}

#[test]
fn a_fixed_hysteresis_factor_makes_restitution_depend_on_speed() {
    // With v_ref fixed, 1 − e(v) ≈ (2/3)·α·v for HC: faster impacts lose more.
    let law = ContactLaw::HuntCrossley {
        stiffness: 2e8,
        exponent: 1.5,
        restitution: 0.95,
        reference_speed: Some(0.05),
    };
    let e = |v: f64| restitution_at_speed(&law, 20.0, v).unwrap();
    let (slow, at, fast) = (e(0.025), e(0.05), e(0.1));
    assert!(slow > at && at > fast, "{slow} {at} {fast}");
    // First order: 1 − e scales with v.
    assert!(
        rel((1.0 - fast) / (1.0 - at), 2.0) < 0.05,
        "{slow} {at} {fast}"
    );
    assert!(
        rel((1.0 - at) / (1.0 - slow), 2.0) < 0.05,
        "{slow} {at} {fast}"
    );
    // With the power-law spring and damping, e does not depend on the reduced mass.
    let other = restitution_at_speed(&law, 700.0, 0.05).unwrap();
    assert!((other - at).abs() < 1e-9, "{other} vs {at}");
}

#[test]
fn hertz_runs_with_a_hand_and_the_boundary_is_consistent() {
    // A free (pure-mass) hand through an undamped Hertz contact is an elastic two-body
    // collision: e_R = (e·m_i − m_t)/(m_i + m_t) with e = 1 (docs/physics.md section 4).
    let s = scenario(
        (10.0, 0.0, 0.0),
        50.0,
        0.1,
        (1.0, 0.0),
        SeparationRule::Penetration,
    );
    let law = ContactLaw::Hertz {
        stiffness: 2e8,
        exponent: 1.5,
    };
    let sim = vmitune::simulate_with(
        vmitune::EngineKind::RungeKutta,
        &s.with_law(law),
        &SimulationSettings::default(),
    )
    .unwrap();
    let e_r = sim.first_contact().e_r.unwrap();
    assert!((e_r - (10.0 - 50.0) / 60.0).abs() < 1e-10, "{e_r}");
    assert_eq!(sim.stop_reason, StopReason::Separated);
    assert_eq!(sim.outcome(), Outcome::Pushing);
    // With Hunt–Crossley damping the free hand gives e_R = (e·m_i − m_t)/(m_i + m_t),
    // e the simulated restitution at m̃ = m_i·m_t/(m_i + m_t).
    let hc = ContactLaw::HuntCrossley {
        stiffness: 2e8,
        exponent: 1.5,
        restitution: 0.8,
        reference_speed: None,
    };
    let e = restitution_at_speed(&hc, 10.0 * 50.0 / 60.0, 0.1).unwrap();
    let sim = vmitune::simulate_with(
        vmitune::EngineKind::RungeKutta,
        &s.with_law(hc),
        &SimulationSettings::default(),
    )
    .unwrap();
    let e_r = sim.first_contact().e_r.unwrap();
    assert!(
        (e_r - (e * 10.0 - 50.0) / 60.0).abs() < 1e-9,
        "{e_r} vs e = {e}"
    );
    // The matching boundary: e is a fixed point at m̃ = m_t/(1 + e).
    let b = matching_boundary(&hc, SeparationRule::Penetration, 50.0, 0.1).unwrap();
    let again = restitution_at_speed(&hc, 50.0 / (1.0 + b.restitution), 0.1).unwrap();
    assert!((again - b.restitution).abs() < 1e-9, "{b:?} {again}");
    // A hand with m_i = m_t/e (pure mass) then stops the target: e_R = 0.
    let matched = s.with_hand(Impedance::new(50.0 / b.restitution, 0.0, 0.0));
    let sim = vmitune::simulate_with(
        vmitune::EngineKind::RungeKutta,
        &matched.with_law(hc),
        &SimulationSettings::default(),
    )
    .unwrap();
    assert!(
        sim.first_contact().e_r.unwrap().abs() < 1e-9,
        "{:?}",
        sim.first_contact()
    );
}

#[test]
fn bad_laws_are_refused_naming_the_field() {
    let s = scenario(
        (10.0, 300.0, 50.0),
        50.0,
        0.1,
        (50_000.0, 30.0),
        SeparationRule::Penetration,
    );
    let law = ContactLaw::Hertz {
        stiffness: -1.0,
        exponent: 1.5,
    };
    let err = vmitune::simulate_with(
        vmitune::EngineKind::RungeKutta,
        &s.with_law(law),
        &SimulationSettings::default(),
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("contact.law.hertz.stiffness"),
        "{err}"
    );
    let law = ContactLaw::Hertz {
        stiffness: 1e8,
        exponent: 0.5,
    };
    let err = restitution_at_speed(&law, 5.0, 0.1).unwrap_err();
    assert!(
        err.to_string().contains("contact.law.hertz.exponent"),
        "{err}"
    );
}

#[test]
fn clamping_the_linear_form_is_the_force_rule() {
    // The general law with n = 1, p = 0, q = 1 is the linear one clamped at 0 (no
    // adhesion). Between free bodies, clamping under the penetration rule gives the
    // force rule's restitution (Schwager & Pöschel's closed form), in all three regimes.
    for &(k, d, m) in &[(5e4, 30.0, 8.0), (5e4, 700.0, 8.0), (5e4, 1500.0, 8.0)] {
        let general = ContactLaw::General {
            stiffness: k,
            exponent: 1.0,
            damping: d,
            penetration_exponent: 0.0,
            rate_exponent: 1.0,
        };
        let exact = contact_restitution(&Contact::new(k, d, SeparationRule::Force), m);
        for rule in [SeparationRule::Penetration, SeparationRule::Force] {
            let e = restitution_at_speed_under(&general, rule, m, 0.1).unwrap();
            assert!(
                (e - exact).abs() < 1e-9,
                "{k} {d} {m} {rule:?}: {e} vs {exact}"
            );
        }
    }
    // With a hand: under the force rule it is the exact engine's force rule; under the
    // penetration rule the first contact goes on force-free until δ = 0, so its e_R (the
    // target's velocity does not change while F = 0) is the same and it lasts longer.
    let s = scenario(
        (10.0, 300.0, 50.0),
        50.0,
        0.1,
        (50_000.0, 300.0),
        SeparationRule::Force,
    );
    let general = ContactLaw::General {
        stiffness: 50_000.0,
        exponent: 1.0,
        damping: 300.0,
        penetration_exponent: 0.0,
        rate_exponent: 1.0,
    };
    let settings = SimulationSettings::default();
    let exact = simulate(&s, &settings).unwrap();
    let forced = vmitune::first_contact_with(
        vmitune::EngineKind::RungeKutta,
        &s.with_law(general),
        &settings,
    )
    .unwrap();
    let a = exact.first_contact();
    assert!(
        (a.e_r.unwrap() - forced.e_r.unwrap()).abs() < 1e-9,
        "{a:?} {forced:?}"
    );
    assert!(rel(forced.duration.unwrap(), a.duration.unwrap()) < 1e-9);
    let mut pen = s;
    pen.contact.separation = SeparationRule::Penetration;
    let clamped = vmitune::first_contact_with(
        vmitune::EngineKind::RungeKutta,
        &pen.with_law(general),
        &settings,
    )
    .unwrap();
    assert!(
        (a.e_r.unwrap() - clamped.e_r.unwrap()).abs() < 1e-9,
        "{a:?} {clamped:?}"
    );
    assert!(
        clamped.duration.unwrap() > a.duration.unwrap() * (1.0 + 1e-6),
        "{clamped:?}"
    );
}

#[test]
fn a_free_hand_has_its_own_mass_as_every_virtual_mass_through_a_hertz_contact() {
    // A pure-mass hand: ẋ_h = ∫F dt/m_i and 2∫ẋ_h·F dt = m_i·ẋ_h², so both averages of
    // Eqs. (14) and (17) equal m_i whatever the force's shape (docs/physics.md section 4).
    // (The engine evaluates them through these identities, so this checks the plumbing
    // and that ẋ_h stays positive at every node from t = 0 on; the identities themselves
    // are checked against the exact engine's direct quadrature in
    // `the_first_contact_averages_match_the_linear_ones`.)
    for law in [
        ContactLaw::Hertz {
            stiffness: 2e7,
            exponent: 1.5,
        },
        ContactLaw::HuntCrossley {
            stiffness: 2e7,
            exponent: 1.5,
            restitution: 0.6,
            reference_speed: None,
        },
    ] {
        let s = scenario(
            (25.0, 0.0, 0.0),
            145.0,
            0.05,
            (1.0, 0.0),
            SeparationRule::Penetration,
        );
        let sim = vmitune::simulate_with(
            vmitune::EngineKind::RungeKutta,
            &s.with_law(law),
            &SimulationSettings::default(),
        )
        .unwrap();
        let avg = sim.first_contact_averages();
        assert!(rel(avg.impulse.unwrap(), 25.0) < 1e-9, "{law:?}: {avg:?}");
        assert!(rel(avg.energy.unwrap(), 25.0) < 1e-9, "{law:?}: {avg:?}");
    }
    // An impedance hand: the averages exist and lie near the hand's mass scale.
    let s = scenario(
        (60.0, 300.0, 50.0),
        145.0,
        0.05,
        (1.0, 0.0),
        SeparationRule::Penetration,
    );
    let law = ContactLaw::Hertz {
        stiffness: 2e7,
        exponent: 1.5,
    };
    let sim = vmitune::simulate_with(
        vmitune::EngineKind::RungeKutta,
        &s.with_law(law),
        &SimulationSettings::default(),
    )
    .unwrap();
    let avg = sim.first_contact_averages();
    let (i, e) = (avg.impulse.unwrap(), avg.energy.unwrap());
    assert!(i > 60.0 && e > 60.0 && i < 200.0 && e < 200.0, "{avg:?}");
    // The dense output reproduces the record: δ = 0 at the contact's end.
    let c = sim.first_contact();
    let x = sim.first_contact_state(c.end.unwrap()).unwrap();
    assert!((x[1] - x[0]).abs() < 1e-12 * c.max_penetration, "{x}");
}

// ---------------------------------------------------------------------------------------
// The law in problem files and on the command line.

const HERTZ_GEOMETRY: &str = "problems/hertz-geometry.json";
const FIG5: &str = "problems/paper-fig5.json";

fn temp_problem(name: &str, text: &str) -> std::path::PathBuf {
    let p = std::env::temp_dir().join(format!("vmitune-nl-{}-{name}.json", std::process::id()));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn simulate_runs_the_shipped_nonlinear_problem() {
    let v = json_of(&["simulate", "--problem", HERTZ_GEOMETRY, "--json"]);
    let file = vmitune::problem::ProblemFile::load(&root().join(HERTZ_GEOMETRY)).unwrap();
    let law = file.contact.law.expect("the problem gives contact.law");
    assert_eq!(v["contact_law"]["name"], "hunt_crossley");
    assert_eq!(v["contact_law"]["law"], serde_json::to_value(law).unwrap());
    // The report's run is the library's nonlinear run of the problem's scenario.
    let o = Default::default();
    let scenario = file.scenario(&o).unwrap();
    let sim = vmitune::simulate_with(
        vmitune::EngineKind::RungeKutta,
        &scenario.with_law(law),
        &file.settings(&o).unwrap(),
    )
    .unwrap();
    let e_r = v["first_contact"]["e_r"].as_f64().expect("a finite e_R");
    assert!(e_r.is_finite() && e_r < 0.0, "{e_r}");
    assert_eq!(e_r, sim.first_contact().e_r.unwrap());
    assert_eq!(
        v["final"]["contacts"].as_u64().unwrap() as usize,
        sim.contacts.len()
    );
    let b = matching_boundary(
        &law,
        SeparationRule::Penetration,
        scenario.target.mass,
        scenario.target.approach_speed,
    )
    .unwrap();
    assert_eq!(
        v["boundary"]["restitution"].as_f64().unwrap(),
        b.restitution
    );
    // The averages are the simulated motion's (the linear engine's would be wrong here).
    let avg = sim.first_contact_averages();
    assert_eq!(
        v["virtual_mass"]["impulse"].as_f64().unwrap(),
        avg.impulse.unwrap()
    );
    // The prediction uses the law's equivalent stiffness, echoed as contact_stiffness.
    let k_eq = v["contact_law"]["equivalent_stiffness"].as_f64().unwrap();
    assert_eq!(v["scenario"]["contact_stiffness"].as_f64().unwrap(), k_eq);
    assert_eq!(v["scenario"]["contact_damping"].as_f64().unwrap(), 0.0);
    let expected = collision::equivalent_stiffness(&law, scenario.reduced_mass(), 0.05).unwrap();
    assert_eq!(k_eq, expected);
    assert!(
        v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("equivalent linear stiffness")),
        "{}",
        v["warnings"]
    );
    // The target's geometry: its effective mass is the run's m_t, and a spin vector.
    let g = &v["target_geometry"];
    let target =
        vmitune::geometry::RigidTarget::new(200.0, file.target_geometry().unwrap()).unwrap();
    let m_eff = target.effective_mass().unwrap();
    assert_eq!(g["effective_mass"].as_f64().unwrap(), m_eff);
    assert_eq!(g["body_mass"].as_f64().unwrap(), 200.0);
    assert_eq!(v["scenario"]["target_mass"].as_f64().unwrap(), m_eff);
    let spin: Vec<f64> = g["spin_imparted"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(spin.len(), 3);
    let rate = g["spin_rate"].as_f64().unwrap();
    assert!(rate > 0.0 && rel(spin.iter().map(|w| w * w).sum::<f64>().sqrt(), rate) < 1e-12);
    let c = sim.first_contact();
    let imp = target
        .imparted(c.target_velocity_before, c.target_velocity_after.unwrap())
        .unwrap();
    assert_eq!(g["impulse"].as_f64().unwrap(), imp.impulse);
    // The text summary names the law and the effective mass.
    let (code, text, err) = vmitune(&["simulate", "--problem", HERTZ_GEOMETRY]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("law        hunt_crossley"), "{text}");
    assert!(text.contains("effective mass"), "{text}");
    assert!(err.is_empty(), "nothing on stderr: {err}");
}

#[test]
fn simulate_writes_a_nonlinear_trace() {
    let csv = std::env::temp_dir().join(format!("vmitune-nl-trace-{}.csv", std::process::id()));
    let cs = csv.to_str().unwrap();
    let (code, _, err) = vmitune(&[
        "simulate",
        "--problem",
        HERTZ_GEOMETRY,
        "--trace",
        cs,
        "--trace-step",
        "1e-3",
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let _ = std::fs::remove_file(&csv);
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,x_h,x_t,v_h,v_t,force,in_contact"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    assert!(rows.len() > 100, "{}", rows.len());
    // A clamped law never pulls; the force acts only in contact; time never goes back.
    assert!(
        rows.iter()
            .all(|r| r[5] >= 0.0 && (r[6] == 1.0 || r[5] == 0.0))
    );
    assert!(rows.windows(2).all(|w| w[1][0] >= w[0][0]));
    assert!(rows.iter().any(|r| r[5] > 100.0));
}

#[test]
fn the_linear_pictures_refuse_a_nonlinear_law_naming_it() {
    // simulate, sweep, recommend, validate and plot trace run the law
    // (tests/nonlinear_design.rs); the paper's figures and the design map are linear.
    let p = HERTZ_GEOMETRY;
    for (command, args) in [
        (
            "plot map",
            vec!["plot", "map", "--problem", p, "--out", "/dev/null"],
        ),
        (
            "plot fig5",
            vec!["plot", "fig5", "--problem", p, "--out", "/dev/null"],
        ),
        (
            "plot fig6",
            vec!["plot", "fig6", "--problem", p, "--out", "/dev/null"],
        ),
        (
            "plot fig9",
            vec!["plot", "fig9", "--problem", p, "--out", "/dev/null"],
        ),
    ] {
        let (code, out, err) = vmitune(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?}: {out}");
        assert!(
            err.starts_with(&format!(
                "vmitune: contact.law = hunt_crossley: expected the linear law for {command}: "
            )),
            "{args:?}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    // The flag too.
    let (code, _, err) = vmitune(&[
        "plot",
        "fig10",
        "--contact-law",
        "hertz:2e8",
        "--out",
        "/dev/null",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.starts_with("vmitune: contact.law = hertz: expected the linear law for plot fig10: "),
        "{err}"
    );
    // The library builds a design problem for the Runge–Kutta engine.
    let file = vmitune::problem::ProblemFile::load(&root().join(p)).unwrap();
    let problem =
        vmitune::design::DesignProblem::from_file(&file, &Default::default(), &Default::default())
            .unwrap();
    assert_eq!(problem.law.map(|l| l.name()), Some("hunt_crossley"));
    assert_eq!(problem.nominal.contact.stiffness, 2e7);
}

#[test]
fn the_contact_law_flag() {
    // The linear law through the flag is the exact engine's run of the same contact.
    let plain = json_of(&["simulate", "--problem", FIG5, "--json"]);
    let flagged = json_of(&[
        "simulate",
        "--problem",
        FIG5,
        "--contact-law",
        "linear:50000:30",
        "--json",
    ]);
    assert!(plain.get("contact_law").is_none() && plain.get("target_geometry").is_none());
    assert_eq!(flagged["contact_law"]["name"], "linear");
    for key in [
        "scenario",
        "first_contact",
        "boundary",
        "virtual_mass",
        "final",
    ] {
        assert_eq!(plain[key], flagged[key], "{key}");
    }
    let json_form = json_of(&[
        "simulate",
        "--problem",
        FIG5,
        "--contact-law",
        r#"{"linear": {"stiffness": 50000, "damping": 30}}"#,
        "--json",
    ]);
    assert_eq!(json_form, flagged);
    // Hertz through the flag replaces the file's linear contact.
    let hertz = json_of(&[
        "simulate",
        "--problem",
        FIG5,
        "--contact-law",
        "hertz:2e8",
        "--json",
    ]);
    assert_eq!(
        hertz["contact_law"]["law"],
        serde_json::json!({"hertz": {"stiffness": 2e8, "exponent": 1.5}})
    );
    let s = scenario(
        (10.0, 300.0, 50.0),
        50.0,
        0.1,
        (1.0, 0.0),
        SeparationRule::Penetration,
    );
    let law = ContactLaw::Hertz {
        stiffness: 2e8,
        exponent: 1.5,
    };
    let sim = vmitune::simulate_with(
        vmitune::EngineKind::RungeKutta,
        &s.with_law(law),
        &SimulationSettings::default(),
    )
    .unwrap();
    assert_eq!(
        hertz["first_contact"]["e_r"].as_f64().unwrap(),
        sim.first_contact().e_r.unwrap()
    );
    let n2 = json_of(&[
        "simulate",
        "--problem",
        FIG5,
        "--contact-law",
        "hertz:2e8:2",
        "--json",
    ]);
    assert_eq!(n2["contact_law"]["law"]["hertz"]["exponent"], 2.0);
    // A flag stiffness beside a non-linear law is refused naming both.
    let (code, _, err) = vmitune(&[
        "simulate",
        "--problem",
        FIG5,
        "--contact-law",
        "hertz:2e8",
        "--contact-stiffness",
        "5",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--contact-stiffness") && err.contains("--contact-law = hertz"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    // Malformed values exit 2 on one line.
    for bad in [
        "foo:1",
        "hertz",
        "hertz:x",
        "hertz:1:2:3",
        r#"{"hertz": {"stifness": 1}}"#,
    ] {
        let (code, _, err) = vmitune(&["simulate", "--problem", FIG5, "--contact-law", bad]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert_eq!(err.lines().count(), 1, "{bad}: {err}");
        assert!(err.contains("--contact-law"), "{bad}: {err}");
    }
    // An out-of-range value names the law's field.
    let (code, _, err) = vmitune(&["simulate", "--problem", FIG5, "--contact-law", "hertz:-1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("contact.law.hertz.stiffness"), "{err}");
}

#[test]
fn problem_file_law_beside_a_linear_contact() {
    let base = r#""hand": {"mass": 10, "damping": 300, "stiffness": 50},
                  "target": {"mass": 50, "approach_speed": 0.1}"#;
    // A non-linear law needs no contact.stiffness, and refuses one beside it.
    let ok = temp_problem(
        "hertz",
        &format!(r#"{{{base}, "contact": {{"law": {{"hertz": {{"stiffness": 2e8}}}}}}}}"#),
    );
    let v = json_of(&["simulate", "--problem", ok.to_str().unwrap(), "--json"]);
    assert_eq!(v["contact_law"]["name"], "hertz");
    for (key, extra) in [
        ("contact.stiffness", r#""stiffness": 50000"#),
        ("contact.damping", r#""damping": 30"#),
    ] {
        let p = temp_problem(
            "both",
            &format!(
                r#"{{{base}, "contact": {{{extra}, "law": {{"hertz": {{"stiffness": 2e8}}}}}}}}"#
            ),
        );
        let (code, _, err) = vmitune(&["simulate", "--problem", p.to_str().unwrap()]);
        let _ = std::fs::remove_file(&p);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains(key) && err.contains("contact.law = hertz"),
            "{key}: {err}"
        );
    }
    // The linear law beside the same k_c, d_c is the same contact; different is refused.
    let same = temp_problem(
        "same",
        &format!(
            r#"{{{base}, "contact": {{"stiffness": 50000, "damping": 30,
                "law": {{"linear": {{"stiffness": 50000, "damping": 30}}}}}}}}"#
        ),
    );
    let v = json_of(&["simulate", "--problem", same.to_str().unwrap(), "--json"]);
    let plain = json_of(&["simulate", "--problem", FIG5, "--json"]);
    assert_eq!(v["first_contact"], plain["first_contact"]);
    let differ = temp_problem(
        "differ",
        &format!(
            r#"{{{base}, "contact": {{"stiffness": 60000,
                "law": {{"linear": {{"stiffness": 50000, "damping": 30}}}}}}}}"#
        ),
    );
    let (code, _, err) = vmitune(&["simulate", "--problem", differ.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("contact.stiffness = 60000") && err.contains("contact.law"),
        "{err}"
    );
    // A linear law works in recommend (it is the linear model).
    let (code, _, err) = vmitune(&[
        "recommend",
        "--problem",
        same.to_str().unwrap(),
        "--grid",
        "6",
        "--samples",
        "8",
    ]);
    assert_eq!(code, 0, "{err}");
    for p in [ok, same, differ] {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn the_runge_kutta_report_of_the_linear_law_is_the_exact_engines() {
    let s = scenario(
        (10.0, 300.0, 50.0),
        50.0,
        0.1,
        (50_000.0, 30.0),
        SeparationRule::Penetration,
    );
    let law = ContactLaw::from_contact(&s.contact);
    let settings = SimulationSettings::default();
    let nl = vmitune::report::SimulateReport::from_simulation(
        &vmitune::simulate_with(vmitune::EngineKind::RungeKutta, &s.with_law(law), &settings)
            .unwrap(),
    )
    .unwrap();
    let exact = vmitune::report::SimulateReport::new(&s, &settings).unwrap();
    assert_eq!(nl.scenario, exact.scenario);
    assert_eq!(nl.boundary, exact.boundary);
    assert_eq!(nl.prediction, exact.prediction);
    assert_eq!(nl.warnings, exact.warnings);
    assert!(
        nl.contact_law
            .as_ref()
            .unwrap()
            .equivalent_stiffness
            .is_none()
    );
    let (a, b) = (
        nl.first_contact.e_r.unwrap(),
        exact.first_contact.e_r.unwrap(),
    );
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    let (a, b) = (
        nl.virtual_mass.impulse.unwrap(),
        exact.virtual_mass.impulse.unwrap(),
    );
    assert!(rel(a, b) < 1e-8, "{a} vs {b}");
}

/// The reduced mass of a hand and a target each within [1e-6, 1e8] kg can be just under
/// 1e-6 kg; it is no reason to refuse the pair, and the refusal must never name a
/// quantity the user did not give.
#[test]
fn a_light_hand_on_a_heavy_target_is_not_refused_for_its_reduced_mass() {
    let (code, _, stderr) = common::cli::vmitune(&[
        "simulate",
        "--problem",
        "problems/paper-fig5.json",
        "--contact-law",
        "hertz:1e6",
        "--mt",
        "1e8",
        "--mi",
        "1e-6",
        "--di",
        "0",
        "--ki",
        "0",
        "--v0",
        "1e-3",
    ]);
    assert!(!stderr.contains("reduced_mass"), "{stderr}");
    assert_eq!(code, 0, "{stderr}");
}

/// A refused trace step gives the run's length as a person reads it (13.4…, not 1.34…e1).
#[test]
fn a_refused_trace_step_prints_the_run_length_readably() {
    let dir = common::tempdir::TempDir::new("tracestep");
    let trace = dir.path("t.csv");
    let (code, _, stderr) = common::cli::vmitune(&[
        "simulate",
        "--problem",
        "problems/paper-fig5.json",
        "--trace",
        &trace,
        "--trace-step",
        "1e-300",
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("the run lasts 13.4158538338"), "{stderr}");
}

#[test]
fn a_scenario_with_a_law_picks_its_engine_and_the_exact_one_refuses_it() {
    let s = scenario(
        (10.0, 300.0, 50.0),
        50.0,
        0.1,
        (50_000.0, 30.0),
        SeparationRule::Penetration,
    );
    let hertz = s.with_law(ContactLaw::Hertz {
        stiffness: 2e8,
        exponent: 1.5,
    });
    let settings = SimulationSettings::default();
    assert_eq!(vmitune::EngineKind::of(&s), vmitune::EngineKind::Exact);
    assert_eq!(
        vmitune::EngineKind::of(&hertz),
        vmitune::EngineKind::RungeKutta
    );
    // The linear law is the linear contact: the exact engine, whatever the law says.
    let linear = s.with_law(ContactLaw::from_contact(&s.contact));
    assert_eq!(
        simulate(&linear, &settings).unwrap().engine(),
        vmitune::EngineKind::Exact
    );
    let sim = simulate(&hertz, &settings).unwrap();
    assert_eq!(sim.engine(), vmitune::EngineKind::RungeKutta);
    assert!(sim.force_law().is_some());
    // A linear law is the linear contact: one that says otherwise is refused.
    let other = s.with_law(ContactLaw::Linear {
        stiffness: 2.0 * s.contact.stiffness,
        damping: s.contact.damping,
    });
    let e = simulate(&other, &settings).unwrap_err().to_string();
    assert!(
        e.starts_with("contact.law = linear: expected the linear contact's own k_c = 50000 N/m"),
        "{e}"
    );
    // A design problem's nominal scenario under a law is the search's linear stand-in:
    // no law of its own (the placeholder linear law of the parsing is not left on it).
    let file = vmitune::problem::ProblemFile::load(&root().join(HERTZ_GEOMETRY)).unwrap();
    let p =
        vmitune::design::DesignProblem::from_file(&file, &Default::default(), &Default::default())
            .unwrap();
    assert!(p.law.is_some() && p.nominal.law.is_none());
    let err = vmitune::simulate_with(vmitune::EngineKind::Exact, &hertz, &settings).unwrap_err();
    assert_eq!(
        err.to_string(),
        "engine = exact: expected a linear contact: the exact engine cannot simulate contact \
         law hertz (use runge-kutta)"
    );
}

/// With the damping term at the spring's power (`p = n`) the free collision scales out the
/// reduced mass (docs/physics.md section 4), so `e` is the same at every `m̃` — what lets
/// the matching boundary skip its fixed-point search — while a law with `p ≠ n` does
/// depend on it (and keeps the search).
#[test]
fn restitution_through_a_law_with_p_equal_to_n_does_not_depend_on_the_mass() {
    let hc = ContactLaw::HuntCrossley {
        stiffness: 2e7,
        exponent: 1.5,
        restitution: 0.8,
        reference_speed: Some(0.05),
    };
    let es: Vec<f64> = [1e-3, 0.7, 66.0, 5e4]
        .iter()
        .map(|&m| restitution_at_speed(&hc, m, 0.05).unwrap())
        .collect();
    for e in &es {
        assert!((e - es[0]).abs() < 1e-11, "{es:?}");
    }
    let general = ContactLaw::General {
        stiffness: 2e7,
        exponent: 1.5,
        damping: 1e5,
        penetration_exponent: 0.5,
        rate_exponent: 1.0,
    };
    let (a, b) = (
        restitution_at_speed(&general, 0.7, 0.05).unwrap(),
        restitution_at_speed(&general, 66.0, 0.05).unwrap(),
    );
    assert!((a - b).abs() > 1e-3, "{a} vs {b}");
    // Both boundaries are fixed points e = e_law(m_t/(1 + e)).
    for law in [hc, general] {
        let b = matching_boundary(&law, SeparationRule::Penetration, 145.0, 0.05).unwrap();
        let again = restitution_at_speed(&law, 145.0 / (1.0 + b.restitution), 0.05).unwrap();
        assert!(
            (again - b.restitution).abs() < 1e-11,
            "{law:?}: {b:?} {again}"
        );
    }
}

/// A law whose exponents are not multiples of 1/2 is integrated in time at a contact's
/// start (docs/physics.md section 8): integrated in `σ = sqrt(τ)`, the long first step's
/// interpolant dipped below the hand's vanishing velocity near the start, and the
/// first contact's averages came out undefined (a reversal) where they are defined.
#[test]
fn a_law_rough_in_sigma_too_keeps_its_first_contact_averages() {
    let file = vmitune::problem::ProblemFile::load(&root().join(HERTZ_GEOMETRY)).unwrap();
    let o = Default::default();
    let scenario = file.scenario(&o).unwrap();
    let settings = file.settings(&o).unwrap();
    for p in [0.7, 0.9] {
        let law = vmitune::ContactLaw::General {
            stiffness: 2e6,
            exponent: 1.3,
            damping: 1e6,
            penetration_exponent: p,
            rate_exponent: 1.0,
        };
        assert!(!law.resolve(0.05).unwrap().rough_at_contact());
        let sim = vmitune::simulate_with(
            vmitune::EngineKind::RungeKutta,
            &scenario.with_law(law),
            &settings,
        )
        .unwrap();
        let avg = sim.first_contact_averages();
        let (imp, en) = (avg.impulse.unwrap(), avg.energy.unwrap());
        assert!(
            imp > 100.0 && en > 100.0 && imp.is_finite(),
            "p = {p}: {imp}, {en}"
        );
    }
    // The Hertz exponent and Hunt–Crossley's p = n = 3/2 are smooth in σ.
    let hunt_crossley = file.contact.law.unwrap().resolve(0.05).unwrap();
    assert!(hunt_crossley.rough_at_contact());
}

/// A free hand (`d_i = k_i = 0`) from rest through a law whose force rises from a contact's
/// start as `τ^2.5` (docs/physics.md section 8): every virtual mass is `m_i` (section 4's
/// exact check). Integrated from `σ = sqrt(τ)`, the hand's velocity, rising as `σ^7`, dipped
/// below 0 at the first Gauss node of the first step's interpolant, and the averages said the
/// hand reverses; the first contact integrated in time decides then (found by a
/// differential test of random scenarios against the previous build).
#[test]
fn a_free_hand_keeps_its_virtual_mass_where_the_start_in_sigma_dips() {
    let mi = 5.181_486_433_032_334;
    let law = vmitune::ContactLaw::General {
        stiffness: 1_127_634_282.171_051,
        exponent: 3.0,
        damping: 9_409.888_481_878_905,
        penetration_exponent: 2.5,
        rate_exponent: 1.5,
    };
    assert!(law.resolve(0.1).unwrap().rough_at_contact());
    let s = scenario(
        (mi, 0.0, 0.0),
        1.134_242_556_526_936_7,
        0.109_540_941_626_156_2,
        (5e4, 0.0),
        SeparationRule::Force,
    )
    .with_law(law);
    let settings = SimulationSettings::default();
    let sim = vmitune::simulate_with(vmitune::EngineKind::RungeKutta, &s, &settings).unwrap();
    let avg = sim.first_contact_averages();
    for m in [avg.impulse.unwrap(), avg.energy.unwrap()] {
        assert!(rel(m, mi) < 1e-12, "{m} vs {mi}");
    }
    // The first contact alone gives the same, to the bit.
    let (_, alone) = vmitune::simulation::law_first_contact(&s, &settings).unwrap();
    assert_eq!(alone.impulse, avg.impulse);
    assert_eq!(alone.energy, avg.energy);
}

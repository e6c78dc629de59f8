//! A non-linear contact law from Rust: the same hand and target as
//! `examples/simulate_capture.rs`, touching through a Hunt–Crossley contact
//! (`F = k·δ^1.5·(1 + 3(1−e)/2·δ̇/v_ref)`, docs/contact-laws.md) instead of the linear
//! spring–dashpot.
//!
//! A scenario carries its contact model: [`vmitune::Scenario::with_law`] makes
//! [`vmitune::simulate`] run the Runge–Kutta engine. Through a non-linear law the
//! restitution of the free collision depends on the impact speed, and so does the
//! boundary `m_t/e(v)`; [`vmitune::collision`] gives `e(v)`. Run it with
//!
//! ```text
//! cargo run --release --example custom_contact_law
//! ```

use vmitune::collision::restitution_at_speed;
use vmitune::{
    Contact, ContactLaw, EngineKind, Impedance, Scenario, SeparationRule, SimulationSettings,
    Target, boundary_of, simulate,
};

fn main() -> vmitune::Result<()> {
    let law = ContactLaw::HuntCrossley {
        stiffness: 2e7,             // k, N/m^1.5
        exponent: 1.5,              // n
        restitution: 0.6,           // e at the reference speed
        reference_speed: Some(0.1), // v_ref, m/s
    };
    // Of the linear contact only the end-of-contact rule counts under a law.
    let scenario = Scenario::new(
        Impedance::new(10.0, 300.0, 50.0),
        Target::new(50.0, 0.1),
        Contact::new(50_000.0, 30.0, SeparationRule::Penetration),
    )
    .with_law(law);
    let sim = simulate(&scenario, &SimulationSettings::default())?;
    assert_eq!(sim.engine(), EngineKind::RungeKutta);
    let first = sim.first_contact();
    println!(
        "Hunt–Crossley: e_R = {:.4}, {:.4} s, peak force {:.1} N, {} contact(s)",
        first.e_r.unwrap_or(f64::NAN),
        first.duration.unwrap_or(f64::NAN),
        first.peak_force,
        sim.contacts.len()
    );
    // The free collision's restitution at the reduced mass of hand and target, at a few
    // impact speeds: e(v) falls as v grows (the damping term grows with δ̇).
    let m = scenario.reduced_mass();
    for v in [0.05, 0.1, 0.2] {
        println!("e({v} m/s) = {:.4}", restitution_at_speed(&law, m, v)?);
    }
    let b = boundary_of(&scenario)?;
    println!(
        "boundary at v0: e = {:.4}, m_t/e = {:.2} kg",
        b.restitution,
        b.virtual_mass_limit.unwrap_or(f64::INFINITY)
    );
    Ok(())
}

//! Simulate one capture from Rust: a 50 kg target arriving at 0.1 m/s on a hand under
//! impedance control, the paper's Figs. 5 and 6 case (problems/paper-fig5.json).
//!
//! It prints the first contact's restitution coefficient of impedance `e_R` (Eq. 9), the
//! simulated virtual mass `m_v` (Eq. 11 inverted) beside the matching boundary `m_t/e`
//! (Eqs. 28–29), and how the run ended. Run it with
//!
//! ```text
//! cargo run --release --example simulate_capture
//! ```

use vmitune::{
    Contact, Impedance, Scenario, SeparationRule, SimulationSettings, Target, boundary_of, simulate,
};

fn main() -> vmitune::Result<()> {
    // The hand's impedance (m_i kg, d_i N·s/m, k_i N/m), the target (m_t kg, v0 m/s) and
    // the contact surface (k_c N/m, d_c N·s/m), all SI.
    let scenario = Scenario::new(
        Impedance::new(10.0, 300.0, 50.0),
        Target::new(50.0, 0.1),
        Contact::new(50_000.0, 30.0, SeparationRule::Penetration),
    );
    let sim = simulate(&scenario, &SimulationSettings::default())?;
    let first = sim.first_contact();
    let e_r = first.e_r.expect("the first contact ends");
    println!(
        "first contact: e_R = {e_r:.4}, {:.4} s, peak force {:.1} N",
        first.duration.unwrap_or(f64::NAN),
        first.peak_force
    );
    // The boundary of impedance matching, m_v <= m_t/e.
    let boundary = boundary_of(&scenario)?;
    let limit = boundary.virtual_mass_limit.expect("a contact with e > 0");
    match sim.first_contact_virtual_mass(boundary.restitution) {
        Ok(m_v) => println!(
            "virtual mass m_v = {m_v:.2} kg, boundary m_t/e = {limit:.2} kg: {}",
            if m_v <= limit {
                "the target keeps contact"
            } else {
                "the target bounces off"
            }
        ),
        Err(why) => println!("virtual mass undefined: {why}"),
    }
    println!(
        "{} contact(s); the run ended {:?} ({:?}) at t = {:.3} s",
        sim.contacts.len(),
        sim.outcome(),
        sim.stop_reason,
        sim.final_time
    );
    Ok(())
}

use vmitune::*;
fn main() {
    for kc in [5000.0, 50000.0] {
        println!("kc={kc}");
        for di in [0.0, 10.0, 20.0, 50.0, 100.0, 200.0, 300.0, 500.0, 1000.0] {
            let s = Scenario::new(Impedance::new(10.0, di, 50.0), Target::new(50.0, 0.1), Contact::new(kc, 0.0, SeparationRule::Penetration));
            let sim = simulate(&s, &Default::default()).unwrap();
            let b = matching_boundary(&s.contact, 50.0);
            let mv = virtual_mass::first_contact_virtual_mass(&sim, b.restitution);
            let av = virtual_mass::simulated_averages(&sim);
            let p = predict(&s);
            println!("di={di:6} e_r={:+.5} T={:.5} mv={:?} sim_imp={:?} sim_en={:?} pred_imp={:?} pred_en={:?} Tp={:.5}", sim.contacts[0].e_r.unwrap(), sim.contacts[0].duration.unwrap(), mv, av.impulse, av.energy, p.impulse, p.energy, p.duration);
        }
    }
}

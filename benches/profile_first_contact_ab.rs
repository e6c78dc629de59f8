//! Wall time of `PhaseSolution::new` and of one first contact of the paper's Fig. 5
//! case, each the fastest of 10 rounds (1 000 000 and 300 000 calls): an A/B aid for
//! changes of 1–2 %, run alternately on two builds, `cargo bench --bench profile_first_contact_ab`
//! (not the figure of record, which is `cargo bench --bench engine -- first_contact`).
use std::hint::black_box;
use vmitune::internals::PhaseSolution;
use vmitune::simulation::first_contact;
use vmitune::{Scenario, SimulationSettings};

fn main() {
    let s = Scenario::paper_fig5();
    let settings = SimulationSettings::default();
    let y0 = nalgebra::Vector4::new(0.0, 0.0, 0.0, s.target.approach_speed);
    let (mut new, mut contact) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..10 {
        let t = std::time::Instant::now();
        for _ in 0..1_000_000 {
            black_box(PhaseSolution::new(black_box(&s), true, black_box(&y0)));
        }
        new = new.min(t.elapsed().as_secs_f64() / 1e6 * 1e9);
        let t = std::time::Instant::now();
        for _ in 0..300_000 {
            black_box(first_contact(black_box(&s), &settings).unwrap());
        }
        contact = contact.min(t.elapsed().as_secs_f64() / 3e5 * 1e9);
    }
    println!("PhaseSolution::new {new:.1} ns, first contact {contact:.1} ns");
}

//! Wall time of the parts of one first contact of the paper's Fig. 5 case (validation,
//! `Dynamics::new`, `PhaseSolution::new`, its exact state), a profiling aid (not the
//! figure of record, which is `cargo bench --bench engine -- first_contact`):
//! `cargo bench --bench profile_first_contact_parts`. Each line is the mean over 200 000
//! calls, repeated three times.
use std::hint::black_box;
use std::time::Instant;
use vmitune::internals::Dynamics;
use vmitune::internals::PhaseSolution;
use vmitune::simulation::first_contact;
use vmitune::{Scenario, SimulationSettings};

/// Mean wall time of `f` over `n` calls, ns.
fn mean_ns(n: usize, mut f: impl FnMut(usize)) -> f64 {
    let t = Instant::now();
    for i in 0..n {
        f(i);
    }
    t.elapsed().as_secs_f64() / n as f64 * 1e9
}

fn main() {
    let s = Scenario::paper_fig5();
    let settings = SimulationSettings::default();
    let n = 200_000;
    let y0 = nalgebra::Vector4::new(0.0, 0.0, 0.0, s.target.approach_speed);
    let sol = PhaseSolution::new(&s, true, &y0);
    let p = sol.phasors(0.01).expect("the Fig. 5 contact is modal");
    for _ in 0..3 {
        let rows = [
            (
                "first_contact",
                mean_ns(n, |_| {
                    black_box(first_contact(black_box(&s), &settings).unwrap());
                }),
            ),
            (
                "Scenario::validate",
                mean_ns(n, |_| {
                    black_box(black_box(&s).validate()).unwrap();
                }),
            ),
            (
                "Dynamics::new",
                mean_ns(n, |_| {
                    black_box(Dynamics::new(black_box(&s)));
                }),
            ),
            (
                "PhaseSolution::new (roots, residues)",
                mean_ns(n, |_| {
                    black_box(PhaseSolution::new(black_box(&s), true, &y0));
                }),
            ),
            (
                "PhaseSolution::state (exact state)",
                mean_ns(n, |i| {
                    black_box(sol.state(0.01 + (i % 1000) as f64 * 1e-5));
                }),
            ),
            (
                "PhaseSolution::state_of_phasors",
                mean_ns(n, |_| {
                    black_box(sol.state_of_phasors(black_box(&p)));
                }),
            ),
        ];
        for (name, ns) in rows {
            println!("{name:40} {ns:8.1} ns");
        }
        println!();
    }
}

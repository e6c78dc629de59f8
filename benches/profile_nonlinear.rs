//! The Runge–Kutta engine on `problems/hertz-geometry.json` (Hunt–Crossley contact), mean
//! wall time of N calls each (default 2000; `-- N` for another): one first contact, one
//! whole run, the first contact's VMI averages of a run, one boundary `e(v0)`. A quick A/B aid and a target for `perf record`
//! (criterion's `nonlinear/*` benches in `benches/engine.rs` give the reported figures).
use std::path::Path;
use std::time::Instant;
use vmitune::problem::{ProblemFile, ScenarioOverrides};
use vmitune::{EngineKind, SimulationSettings};

fn main() {
    let n: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(2000);
    let file = ProblemFile::load(Path::new("problems/hertz-geometry.json")).unwrap();
    let o = ScenarioOverrides::default();
    let s = file.scenario(&o).unwrap();
    let law = file.contact_law(&o).expect("a contact law");
    let sl = s.with_law(law);
    let settings = SimulationSettings::default();
    let only: Option<String> = std::env::args()
        .skip(1)
        .find(|a| a.parse::<usize>().is_err() && !a.starts_with('-'));
    let time = |name: &str, f: &dyn Fn()| {
        if only.as_deref().is_some_and(|o| o != name) {
            return;
        }
        let t0 = Instant::now();
        for _ in 0..n {
            f();
        }
        println!(
            "{name:14} {:10.3} µs",
            t0.elapsed().as_secs_f64() * 1e6 / n as f64
        );
    };
    time("first_contact", &|| {
        std::hint::black_box(
            vmitune::first_contact_with(EngineKind::RungeKutta, &sl, &settings).unwrap(),
        );
    });
    time("full_run", &|| {
        std::hint::black_box(
            vmitune::simulate_with(EngineKind::RungeKutta, &sl, &settings).unwrap(),
        );
    });
    let sim = vmitune::simulate_with(EngineKind::RungeKutta, &sl, &settings).unwrap();
    println!("first-contact averages: {:?}", sim.first_contact_averages());
    time("averages", &|| {
        std::hint::black_box(sim.first_contact_averages());
    });
    time("boundary", &|| {
        std::hint::black_box(
            vmitune::collision::matching_boundary(
                &law,
                s.contact.separation,
                s.target.mass,
                s.target.approach_speed,
            )
            .unwrap(),
        );
    });
}

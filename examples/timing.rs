use std::time::Instant;
use vmitune::*;
fn main() {
    let s = Scenario::paper_fig5();
    let n = 2000;
    let t = Instant::now();
    for _ in 0..n {
        std::hint::black_box(simulate(&s, &Default::default()).unwrap());
    }
    println!(
        "simulate full: {:.1} us",
        t.elapsed().as_secs_f64() / n as f64 * 1e6
    );
    let t = Instant::now();
    for _ in 0..n {
        std::hint::black_box(predict(&s));
    }
    println!(
        "predict: {:.1} us",
        t.elapsed().as_secs_f64() / n as f64 * 1e6
    );
    let a = vmitune::simulation::Dynamics::new(&s).contact;
    let t = Instant::now();
    for i in 0..n * 10 {
        std::hint::black_box((a * (0.01 + i as f64 * 1e-9)).exp());
    }
    println!(
        "exp4: {:.2} us",
        t.elapsed().as_secs_f64() / (n * 10) as f64 * 1e6
    );
    let t = Instant::now();
    for _ in 0..n * 10 {
        std::hint::black_box(std::hint::black_box(a).complex_eigenvalues());
    }
    println!(
        "eig4: {:.2} us",
        t.elapsed().as_secs_f64() / (n * 10) as f64 * 1e6
    );
    let d = vmitune::simulation::Dynamics::new(&s);
    let x0 = vmitune::simulation::State::new(0.0, 0.0, 0.0, 0.1);
    let t = Instant::now();
    for _ in 0..n * 10 {
        std::hint::black_box(vmitune::phase::PhaseSolution::new(&d, true, &x0));
    }
    println!(
        "phase new: {:.2} us",
        t.elapsed().as_secs_f64() / (n * 10) as f64 * 1e6
    );
    let sol = vmitune::phase::PhaseSolution::new(&d, true, &x0);
    let t = Instant::now();
    for i in 0..n * 10 {
        std::hint::black_box(sol.state(i as f64 * 1e-6));
    }
    println!(
        "phase state: {:.3} us",
        t.elapsed().as_secs_f64() / (n * 10) as f64 * 1e6
    );
    let one = SimulationSettings::default();
    let t = Instant::now();
    for _ in 0..n {
        std::hint::black_box(vmitune::simulation::first_contact(&s, &one).unwrap());
    }
    println!(
        "first_contact: {:.1} us",
        t.elapsed().as_secs_f64() / n as f64 * 1e6
    );
    let s2 = s.with_hand(Impedance::new(40.0, 40.0, 1000.0));
    let t = Instant::now();
    for _ in 0..n {
        std::hint::black_box(simulate(&s2, &Default::default()).unwrap());
    }
    let sim = simulate(&s2, &Default::default()).unwrap();
    println!(
        "simulate pusher: {:.1} us, contacts {}",
        t.elapsed().as_secs_f64() / n as f64 * 1e6,
        sim.contacts.len()
    );
}
#[allow(dead_code)]
fn extra() {}

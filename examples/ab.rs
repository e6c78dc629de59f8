fn main() {
    let s = vmitune::Scenario::paper_fig5();
    let d = vmitune::simulation::Dynamics::new(&s);
    let x0 = vmitune::simulation::State::new(0.0, 0.0, 0.0, 0.1);
    for _ in 0..20000 {
        std::hint::black_box(vmitune::phase::PhaseSolution::new(
            &d,
            true,
            std::hint::black_box(&x0),
        ));
    }
}

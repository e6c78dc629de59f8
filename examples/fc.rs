fn main() {
    let s = vmitune::Scenario::paper_fig5();
    let st = vmitune::SimulationSettings::default();
    for _ in 0..2000 {
        std::hint::black_box(vmitune::simulation::first_contact(&s, &st).unwrap());
    }
}

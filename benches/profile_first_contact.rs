//! Profiling target: 2000 first contacts of the paper's Fig. 5 case in a loop, single
//! thread, for instruction counts (callgrind) of `vmitune::simulation::first_contact`
//! ("Where the time goes" in BENCHMARKS.md; the wall-time figure of record is criterion's
//! `cargo bench --bench engine -- first_contact`). Run it under callgrind with
//! `CARGO_TARGET_X86_64_UNKNOWN_LINUX_GNU_RUNNER="valgrind --tool=callgrind" cargo bench --bench profile_first_contact`,
//! or plainly with `cargo bench --bench profile_first_contact` (it prints nothing).
fn main() {
    let s = vmitune::Scenario::paper_fig5();
    let st = vmitune::SimulationSettings::default();
    for _ in 0..2000 {
        std::hint::black_box(vmitune::simulation::first_contact(&s, &st).unwrap());
    }
}

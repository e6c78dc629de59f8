//! The parts of a linear `sweep` row, on the rows of `sweep --problem
//! problems/paper-fig5.json --param all --scale --from 0.5 --to 5 --steps N` (N the first
//! argument, default 20000): the whole run, the first contact's averages, the prediction,
//! each timed over every row (single thread), then whole rows through `sweep` on one
//! thread. Prints the mean wall time per row of each part. For instruction counts run it
//! under callgrind with N and 2N rows and divide the difference of a part's inclusive
//! count by N: `cargo bench --bench profile_sweep_rows --no-run`, then
//! `valgrind --tool=callgrind target/release/deps/profile_sweep_rows-* 1000`.
use std::time::Instant;
use vmitune::{Scenario, SimulationSettings, SweepParam, SweepSpec, predict, simulate};

fn main() {
    // The first argument that is a number (`cargo bench` passes `--bench` first).
    let n: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(20000);
    let base = Scenario::paper_fig5();
    let settings = SimulationSettings::default();
    let spec = SweepSpec {
        param: SweepParam::All,
        from: 0.5,
        to: 5.0,
        steps: n,
        scale: true,
    };
    let scenarios: Vec<Scenario> = spec
        .values()
        .iter()
        .map(|&a| base.with_hand(spec.hand(&base.hand, a)))
        .collect();
    let per_row = |t: Instant| t.elapsed().as_secs_f64() / n as f64 * 1e6;
    let t = Instant::now();
    let sims: Vec<_> = scenarios
        .iter()
        .map(|s| simulate(s, &settings).unwrap())
        .collect();
    let run = per_row(t);
    let t = Instant::now();
    for s in &sims {
        std::hint::black_box(s.first_contact_averages());
    }
    let avg = per_row(t);
    let t = Instant::now();
    for s in &scenarios {
        std::hint::black_box(predict(s));
    }
    let pred = per_row(t);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let t = Instant::now();
    let report = pool.install(|| vmitune::sweep(&base, &settings, &spec).unwrap());
    let rows = per_row(t);
    let t = Instant::now();
    std::hint::black_box(report.to_json().unwrap());
    let json = per_row(t);
    println!(
        "us per row: run {run:.3}, averages {avg:.3}, prediction {pred:.3}, sweep row {rows:.3}, json {json:.3}"
    );
}

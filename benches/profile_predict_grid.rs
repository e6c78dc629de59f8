//! One VMI prediction (Eqs. 18–27) for every point of the default problem's 32³ grid, the
//! workload of `recommend`'s screening; prints the mean wall time per prediction. Run it
//! from the repository root with `cargo bench --bench profile_predict_grid`, or for
//! instruction counts under callgrind with
//! `CARGO_TARGET_X86_64_UNKNOWN_LINUX_GNU_RUNNER="valgrind --tool=callgrind" cargo bench --bench profile_predict_grid`.
use std::path::Path;
use std::time::Instant;
use vmitune::Impedance;
use vmitune::design::{DesignOverrides, DesignProblem};
use vmitune::problem::{ProblemFile, ScenarioOverrides};

fn main() {
    let file = ProblemFile::load(Path::new("problems/upper-stage-1500kg.json")).unwrap();
    let problem = DesignProblem::from_file(
        &file,
        &ScenarioOverrides::default(),
        &DesignOverrides::default(),
    )
    .unwrap();
    let n = 32;
    let bx = problem.bounds.log_box();
    let axis = |j: usize, i: usize| bx[j].0 + (bx[j].1 - bx[j].0) * i as f64 / (n - 1) as f64;
    let t = Instant::now();
    for idx in 0..n * n * n {
        let hand = Impedance::new(
            axis(0, idx / (n * n)).exp(),
            axis(1, (idx / n) % n).exp(),
            axis(2, idx % n).exp(),
        );
        std::hint::black_box(vmitune::predict(&problem.with_hand(hand)));
    }
    println!(
        "{:.2} us per prediction",
        t.elapsed().as_secs_f64() / (n * n * n) as f64 * 1e6
    );
}

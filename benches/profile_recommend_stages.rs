//! Wall time of each stage of `recommend` (screening, verifying, refining, validating) on
//! the rayon pool (`RAYON_NUM_THREADS`), for "Where the time goes" in BENCHMARKS.md. Run
//! from the repository root:
//! `RAYON_NUM_THREADS=2 cargo bench --bench profile_recommend_stages [-- problem.json]`
//! (default problems/upper-stage-1500kg.json).
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;
use vmitune::design::{DesignOverrides, DesignProblem, RecommendReport};
use vmitune::problem::{ProblemFile, ScenarioOverrides};
use vmitune::progress::Progress;

/// Records when each stage begins.
struct Stages {
    start: Instant,
    marks: Mutex<Vec<(String, u64, f64)>>,
}

impl Progress for Stages {
    fn stage(&self, name: &str, total: u64) {
        let t = self.start.elapsed().as_secs_f64();
        self.marks.lock().unwrap().push((name.into(), total, t));
    }
    fn advance(&self, _: u64) {}
}

fn main() {
    // `cargo bench` passes `--bench`: the problem is the first argument that is no flag.
    let path = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .unwrap_or("problems/upper-stage-1500kg.json".into());
    let file = ProblemFile::load(Path::new(&path)).unwrap();
    let problem = DesignProblem::from_file(
        &file,
        &ScenarioOverrides::default(),
        &DesignOverrides::default(),
    )
    .unwrap();
    let stages = Stages {
        start: Instant::now(),
        marks: Mutex::new(Vec::new()),
    };
    let report = RecommendReport::with_progress(&problem, Some(&stages)).unwrap();
    let end = stages.start.elapsed().as_secs_f64();
    let marks = stages.marks.into_inner().unwrap();
    for (i, (name, total, t)) in marks.iter().enumerate() {
        let next = marks.get(i + 1).map_or(end, |m| m.2);
        println!("{name:12} {total:6} items {:8.3} s", next - t);
    }
    println!(
        "{:12} {:>6}       {end:8.3} s ({} threads; {} passing of {} verified)",
        "total",
        "",
        rayon::current_num_threads(),
        report.search.passing,
        report.search.verified
    );
}

//! Criterion benchmarks of the exact engine against the integrator people would use
//! otherwise, and of the commands built on it. Run all with `bash benches/run_all.sh`
//! (figures in BENCHMARKS.md).
//!
//! - `first_contact/exact`: one first contact of the paper's Fig. 5 case, single thread;
//! - `first_contact/dopri5`: the same contact by an adaptive Dormand–Prince 5(4) with
//!   dense-output event location (tests/common/reference.rs, written independently of the
//!   engine) at the loosest tolerance that matches the exact `e_R` to 1e-9, locating what
//!   the exact record holds: the end, the largest penetration, the peak force and the
//!   sticky test; `first_contact/dopri5_end_only`: the same, locating the end alone;
//! - `full_run/exact`: every contact of the Fig. 5 case; `full_run/realized`: the same
//!   scenario's realized run with a 500 Hz controller, one period of delay, a servo and
//!   the arm's mass (docs/physics.md section 11), and its loop's spectral radii;
//! - `prediction`: one VMI prediction (Eqs. 18–27); `prediction_impulse`: its impulse
//!   average alone (what `recommend` screens and verifies by);
//! - `sweep_1000/threads=N`: a 1000-row sweep of `m_i` (Fig. 6) on N rayon threads;
//! - `recommend/threads=N`: `recommend` on problems/upper-stage-1500kg.json (grid 32³,
//!   1000 Monte Carlo samples) on N threads;
//! - `nonlinear/*`: the Runge–Kutta engine on problems/hertz-geometry.json (a
//!   Hunt–Crossley contact): one first contact, one whole run, and the matching boundary
//!   `e(v0)` by simulated free collisions.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;
use vmitune::design::{DesignOverrides, DesignProblem, RecommendReport};
use vmitune::problem::{ProblemFile, ScenarioOverrides};
use vmitune::simulation::first_contact;
use vmitune::sweep::{SweepParam, SweepSpec, sweep};
use vmitune::virtual_mass::predict_impulse;
use vmitune::{Scenario, SimulationSettings, predict, simulate};

#[path = "../tests/common/reference.rs"]
mod reference;
use reference::{RefOutputs, RefRule, RefScenario, reference_first_contact_with};

fn paper() -> (Scenario, RefScenario) {
    let s = Scenario::paper_fig5();
    let r = RefScenario {
        mi: s.hand.mass,
        di: s.hand.damping,
        ki: s.hand.stiffness,
        mt: s.target.mass,
        v0: s.target.approach_speed,
        kc: s.contact.stiffness,
        dc: s.contact.damping,
        rule: RefRule::Penetration,
    };
    (s, r)
}

/// The loosest tolerance (from 1e-4 down by half decades) at which Dormand–Prince matches
/// the exact e_R to 1e-9.
fn matched_tolerance(exact: f64, r: &RefScenario) -> f64 {
    let mut tol = 1e-4;
    while tol > 1e-14 {
        let c =
            reference_first_contact_with(r, tol, tol, 10.0, RefOutputs::End).expect("contact ends");
        if (c.e_r - exact).abs() <= 1e-9 {
            return tol;
        }
        tol /= 10f64.sqrt();
    }
    tol
}

fn first_contact_benches(c: &mut Criterion) {
    let (s, r) = paper();
    let settings = SimulationSettings::default();
    let record = first_contact(&s, &settings).unwrap();
    let exact = record.e_r.unwrap();
    let tol = matched_tolerance(exact, &r);
    let dp = reference_first_contact_with(&r, tol, tol, 10.0, RefOutputs::Record).unwrap();
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    eprintln!(
        "dopri5 matched tolerance: rtol = atol = {tol:.3e}, {} steps, |Δe_R| = {:.2e}, \
         peak force {:.1e} and largest penetration {:.1e} relative off, sticky {} (exact {})",
        dp.steps,
        (dp.e_r - exact).abs(),
        rel(dp.peak_force, record.peak_force),
        rel(dp.max_penetration, record.max_penetration),
        dp.sticky,
        record.sticky,
    );
    let mut g = c.benchmark_group("first_contact");
    g.bench_function("exact", |b| {
        b.iter(|| first_contact(black_box(&s), &settings).unwrap())
    });
    for (name, outputs) in [
        ("dopri5", RefOutputs::Record),
        ("dopri5_end_only", RefOutputs::End),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| reference_first_contact_with(black_box(&r), tol, tol, 10.0, outputs).unwrap())
        });
    }
    g.finish();
    c.bench_function("full_run/exact", |b| {
        b.iter(|| simulate(black_box(&s), &settings).unwrap())
    });
    // The same run with a gripper (docs/physics.md section 10): the window and the
    // closing from side propagations of the run's phases, the held phase in closed form.
    let grasped = s.with_grasp(Some(vmitune::Grasp::new(0.5, 0.02)));
    c.bench_function("full_run/exact_with_grasp", |b| {
        b.iter(|| simulate(black_box(&grasped), &settings).unwrap())
    });
    // The realized hand (docs/physics.md section 11): the Fig. 5 case at 500 Hz with one
    // period of delay, a 300 rad/s servo and a 4 kg arm, the whole realized run and the
    // one-period maps' spectral radii.
    let realized = s.with_controller(Some(
        vmitune::Controller::new(500.0).delay(1).servo(300.0, 4.0),
    ));
    c.bench_function("full_run/realized", |b| {
        b.iter(|| vmitune::realize(black_box(&realized), &settings).unwrap())
    });
    c.bench_function("prediction", |b| b.iter(|| predict(black_box(&s))));
    c.bench_function("prediction_impulse", |b| {
        b.iter(|| predict_impulse(black_box(&s)))
    });
}

fn nonlinear_benches(c: &mut Criterion) {
    let file = ProblemFile::load(Path::new("problems/hertz-geometry.json")).unwrap();
    let o = ScenarioOverrides::default();
    let s = file.scenario(&o).unwrap();
    let law = file
        .contact_law(&o)
        .expect("the problem gives a contact law");
    let sl = s.with_law(law);
    let settings = SimulationSettings::default();
    let mut g = c.benchmark_group("nonlinear");
    g.bench_function("first_contact", |b| {
        b.iter(|| {
            vmitune::first_contact_with(vmitune::EngineKind::RungeKutta, black_box(&sl), &settings)
                .unwrap()
        })
    });
    g.bench_function("full_run", |b| {
        b.iter(|| {
            vmitune::simulate_with(vmitune::EngineKind::RungeKutta, black_box(&sl), &settings)
                .unwrap()
        })
    });
    g.bench_function("boundary", |b| {
        b.iter(|| {
            vmitune::collision::matching_boundary(
                &law,
                s.contact.separation,
                black_box(s.target.mass),
                s.target.approach_speed,
            )
            .unwrap()
        })
    });
    g.finish();
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
}

fn sweep_benches(c: &mut Criterion) {
    let (s, _) = paper();
    let spec = SweepSpec {
        param: SweepParam::Mi,
        from: 0.5,
        to: 10.0,
        steps: 1000,
        scale: true,
    };
    let settings = SimulationSettings::default();
    let mut g = c.benchmark_group("sweep_1000");
    g.sample_size(10);
    for n in [1, 2] {
        let p = pool(n);
        g.bench_with_input(BenchmarkId::new("threads", n), &n, |b, _| {
            b.iter(|| p.install(|| sweep(black_box(&s), &settings, &spec).unwrap()))
        });
    }
    g.finish();
}

fn recommend_benches(c: &mut Criterion) {
    let file = ProblemFile::load(Path::new("problems/upper-stage-1500kg.json")).unwrap();
    let problem = DesignProblem::from_file(
        &file,
        &ScenarioOverrides::default(),
        &DesignOverrides::default(),
    )
    .unwrap();
    let mut g = c.benchmark_group("recommend");
    g.sample_size(10).measurement_time(Duration::from_secs(60));
    for n in [1, 2] {
        let p = pool(n);
        g.bench_with_input(BenchmarkId::new("threads", n), &n, |b, _| {
            b.iter(|| p.install(|| RecommendReport::new(black_box(&problem)).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    first_contact_benches,
    nonlinear_benches,
    sweep_benches,
    recommend_benches
);
criterion_main!(benches);

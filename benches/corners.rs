//! Criterion benchmark of a whole `simulate` (every contact, automatic horizon) over the
//! corners of the README's valid ranges (issue 15, item 7): `m_i, m_t ∈ {1e-6, 1e8}` kg,
//! `k_c ∈ {1e-6, 1e12}` N/m, `d_i, k_i, d_c ∈ {0, 1e12}`, `v0 ∈ {1e-9, 1e3}` m/s — 128
//! scenarios, all valid (`d_i = k_i = 0` is a free hand).
//!
//! Before the measurements one timed pass over every corner prints each time, the
//! outcome (or the refusal) and the slowest corner; the target is 50 ms each. Then
//! criterion measures the whole set (`corners/all`) and the five slowest corners one by
//! one (`corners/slowest/<i>`). Corners listed in [`OVER_BUDGET`] are known to exceed
//! the target by far (an undamped oscillation at up to 1e9 rad/s that lives for
//! minutes: millions of sampling steps): they are timed in the survey pass only when
//! `VMITUNE_BENCH_ALL_CORNERS` is set, and never measured by criterion.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::{Duration, Instant};
use vmitune::model::{Contact, Impedance, SeparationRule, Target};
use vmitune::{Scenario, SimulationSettings, simulate};

/// One corner: `(m_i, d_i, k_i, m_t, v0, k_c, d_c)`.
type Corner = [f64; 7];

/// Every corner of the valid ranges.
fn corners() -> Vec<Corner> {
    let mut out = Vec::new();
    for mi in [1e-6, 1e8] {
        for mt in [1e-6, 1e8] {
            for kc in [1e-6, 1e12] {
                for di in [0.0, 1e12] {
                    for ki in [0.0, 1e12] {
                        for dc in [0.0, 1e12] {
                            for v0 in [1e-9, 1e3] {
                                out.push([mi, di, ki, mt, v0, kc, dc]);
                            }
                        }
                    }
                }
            }
        }
    }
    out
}

/// Corners known to be far over the 50 ms target (`m_i, d_i, k_i, m_t, k_c, d_c`, any
/// `v0`; refused after 2 to 5 s by the run's sampling budget): a stiff hand spring (`k_i = 1e12`) without hand damping behind a contact whose
/// huge damper (`d_c = 1e12`) locks hand and target together, so that the pair
/// oscillates at up to 1e9 rad/s, dissipating only through the damper's tiny relative
/// motion, for minutes. The sampling follows the oscillation's stationary points (the
/// stroke, the peak force) until it has decayed: more than the run's 5e6 sampling steps.
const OVER_BUDGET: [[f64; 6]; 3] = [
    [1e-6, 0.0, 1e12, 1e-6, 1e-6, 1e12],
    [1e-6, 0.0, 1e12, 1e-6, 1e12, 1e12],
    [1e8, 0.0, 1e12, 1e-6, 1e-6, 1e12],
];

fn over_budget(c: &Corner) -> bool {
    let key = [c[0], c[1], c[2], c[3], c[5], c[6]];
    OVER_BUDGET.contains(&key)
}

fn scenario(c: &Corner) -> Scenario {
    let [mi, di, ki, mt, v0, kc, dc] = *c;
    Scenario::new(
        Impedance::new(mi, di, ki),
        Target::new(mt, v0),
        Contact::new(kc, dc, SeparationRule::Penetration),
    )
}

/// One whole run, its outcome or its refusal as text.
fn run(c: &Corner) -> String {
    match simulate(&scenario(c), &SimulationSettings::default()) {
        Ok(sim) => format!(
            "{} contacts, e_R {:?}, stop {:?}",
            sim.contacts.len(),
            sim.first_contact().e_r,
            sim.stop_reason
        ),
        Err(e) => format!("refused: {e}"),
    }
}

fn survey() -> Vec<(Corner, Duration)> {
    let all = std::env::var_os("VMITUNE_BENCH_ALL_CORNERS").is_some();
    let mut times = Vec::new();
    for c in corners() {
        if over_budget(&c) && !all {
            println!("corner {c:?}: skipped (known over budget)");
            continue;
        }
        let start = Instant::now();
        let what = run(&c);
        let dt = start.elapsed();
        println!("corner {c:?}: {:.3} ms, {what}", dt.as_secs_f64() * 1e3);
        times.push((c, dt));
    }
    times.sort_by_key(|t| std::cmp::Reverse(t.1));
    if let Some((c, dt)) = times.first() {
        println!(
            "slowest corner {c:?}: {:.3} ms (target 50 ms); {} corners over 50 ms",
            dt.as_secs_f64() * 1e3,
            times
                .iter()
                .filter(|(_, d)| *d > Duration::from_millis(50))
                .count()
        );
    }
    times
}

fn bench_corners(cr: &mut Criterion) {
    let times = survey();
    let mut g = cr.benchmark_group("corners");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(5));
    let measured: Vec<Corner> = times.iter().map(|(c, _)| *c).collect();
    g.bench_function("all", |b| {
        b.iter(|| {
            for c in &measured {
                black_box(run(black_box(c)));
            }
        })
    });
    for (i, (c, _)) in times.iter().take(5).enumerate() {
        g.bench_with_input(BenchmarkId::new("slowest", i), c, |b, c| {
            b.iter(|| black_box(run(black_box(c))))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_corners);
criterion_main!(benches);

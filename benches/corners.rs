//! Criterion benchmark of a whole `simulate` (every contact, automatic horizon) over the
//! corners of the README's valid ranges (issue 15, item 7): `m_i, m_t ∈ {1e-6, 1e8}` kg,
//! `k_c ∈ {1e-6, 1e12}` N/m, `d_i, k_i, d_c ∈ {0, 1e12}`, `v0 ∈ {1e-9, 1e3}` m/s — 128
//! scenarios, all valid (`d_i = k_i = 0` is a free hand).
//!
//! Before the measurements one timed pass over every corner prints each time, the
//! outcome and the slowest corner; the target is 50 ms each. Then criterion measures the
//! whole set (`corners/all`) and the five slowest corners one by one
//! (`corners/slowest/<i>`). Every corner is measured: the six once refused after 2 to 5 s
//! (an undamped stiff hand spring behind a locking contact damper, `k_i = 1e12, d_i = 0,
//! d_c = 1e12`, the pair oscillating at up to 7e8 rad/s for minutes) are answered since
//! the sampling skips what a decaying oscillation's envelope cannot change.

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
    let mut times = Vec::new();
    for c in corners() {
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

//! Flight dynamics + environment + autopilot + guidance at 100 Hz, truth
//! navigation (target: ≥ 1 million steps per second per core).
//! Run: `cargo bench -p insloop-core --bench flight`.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use insloop_core::control::Waypoint;
use insloop_core::environment::Severity;
use insloop_core::flight::{Flight, FlightConfig};
use std::hint::black_box;

const STEPS: u64 = 10_000;

fn cfg(sev: Severity) -> FlightConfig {
    let mut c = FlightConfig::default();
    c.turbulence.severity = sev;
    c.turbulence.angular = true;
    c.mission.waypoints = vec![
        Waypoint::ne(2000.0, 0.0, 300.0, 25.0),
        Waypoint::ne(2000.0, 2000.0, 300.0, 25.0),
    ];
    c
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("flight_step_100hz");
    g.throughput(Throughput::Elements(STEPS));
    for (name, sev) in [
        ("calm", Severity::None),
        ("moderate_dryden", Severity::Moderate),
    ] {
        let base = Flight::new(&cfg(sev), 0, 0).unwrap();
        g.bench_function(name, |b| {
            b.iter_batched_ref(
                || base.clone(),
                |f| {
                    for _ in 0..STEPS {
                        black_box(f.step());
                    }
                },
                BatchSize::LargeInput,
            )
        });
    }
    // Plus the full truth sample every step (what the IMU stage consumes).
    let base = Flight::new(&cfg(Severity::Moderate), 0, 0).unwrap();
    g.bench_function("moderate_dryden_with_truth_sample", |b| {
        b.iter_batched_ref(
            || base.clone(),
            |f| {
                for _ in 0..STEPS {
                    f.step();
                    black_box(f.truth());
                }
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);

//! SINS replay speed (the core's share of the Python target of ≥ 5 M steps/s
//! end to end, single core, linear in duration). Input: ideal IMU data of the
//! 30-min S-turn flight at 100 Hz, replayed for 10 and 60 minutes (tiled) to
//! show the cost per step is constant, with a 10 Hz output and (`*_all`) with
//! every state kept.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
#[path = "../tests/common/trajectories.rs"]
mod trajectories;

use insloop_core::earth::Earth;
use insloop_core::ins::{Algorithm, VerticalChannel};
use insloop_core::replay::{replay, ImuLog, ReplayOptions};
use insloop_core::trajectory::{Trajectory, TrajectorySpec};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let earth = Earth::krasovsky();
    let spec = TrajectorySpec::from_toml(&trajectories::s_turns_climbing(12, 0.0)).unwrap();
    let data = Trajectory::new(earth, &spec)
        .unwrap()
        .generate(100.0, 4)
        .unwrap();
    let mut g = c.benchmark_group("ins_replay_100hz");
    g.sample_size(10);
    for minutes in [10usize, 60] {
        let n = minutes * 60 * 100;
        let idx: Vec<usize> = (0..n).map(|k| 1 + k % (data.len() - 1)).collect();
        let t: Vec<f64> = (1..=n).map(|k| k as f64 * 0.01).collect();
        let mut t_rates = vec![0.0];
        t_rates.extend_from_slice(&t);
        let gyro: Vec<_> = std::iter::once(data.omega_ib_b[0])
            .chain(idx.iter().map(|&i| data.omega_ib_b[i]))
            .collect();
        let accel: Vec<_> = std::iter::once(data.f_b[0])
            .chain(idx.iter().map(|&i| data.f_b[i]))
            .collect();
        let dth: Vec<_> = idx.iter().map(|&i| data.dtheta_b[i]).collect();
        let dv: Vec<_> = idx.iter().map(|&i| data.dv_b[i]).collect();
        g.throughput(Throughput::Elements(n as u64));
        // 10 Hz output, as a user would record a long log
        for (every, tag) in [(10usize, ""), (1, "_all")] {
            g.bench_with_input(
                BenchmarkId::new(format!("increments{tag}"), format!("{minutes}min")),
                &n,
                |b, _| {
                    b.iter(|| {
                        let opt = ReplayOptions {
                            algorithm: Algorithm::Increments,
                            vertical: VerticalChannel::Inertial,
                            every,
                        };
                        let log = ImuLog::Increments {
                            dtheta: &dth,
                            dv: &dv,
                        };
                        black_box(replay(earth, data.truth[0], 0.0, &t, log, None, opt).unwrap())
                    })
                },
            );
            g.bench_with_input(
                BenchmarkId::new(format!("seed_rates{tag}"), format!("{minutes}min")),
                &n,
                |b, _| {
                    b.iter(|| {
                        let opt = ReplayOptions {
                            algorithm: Algorithm::Seed,
                            vertical: VerticalChannel::Inertial,
                            every,
                        };
                        let log = ImuLog::Rates {
                            gyro: &gyro,
                            accel: &accel,
                        };
                        black_box(
                            replay(earth, data.truth[0], 0.0, &t_rates, log, None, opt).unwrap(),
                        )
                    })
                },
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

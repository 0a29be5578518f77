//! One replay of the 30-min S-turn flight's ideal IMU (100 Hz, tiled to
//! MINUTES), for profilers and bit-identity checks:
//! `cargo build --release -p insloop-core --example profile_replay` then
//! `valgrind --tool=callgrind --toggle-collect='*replay_aided*' target/release/examples/profile_replay MINUTES [ALG [EVERY [EARTH]]]`.
//! ALG is `increments` (default) or `seed`; EVERY the output decimation
//! (default 10); EARTH an Earth-model name (default `krasovsky`). Prints the
//! wall time and the bits of the last state, so two builds can be compared.

#[path = "../tests/common/trajectories.rs"]
mod trajectories;

use insloop_core::earth::Earth;
use insloop_core::ins::{Algorithm, VerticalChannel};
use insloop_core::replay::{replay, ImuLog, ReplayOptions};
use insloop_core::trajectory::{Trajectory, TrajectorySpec};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = || -> ! {
        eprintln!("usage: profile_replay MINUTES [increments|seed [EVERY [EARTH]]]");
        std::process::exit(2)
    };
    let minutes: usize = args
        .get(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| usage());
    let algorithm = match args.get(2).map_or("increments", |s| s.as_str()) {
        "increments" => Algorithm::Increments,
        "seed" => Algorithm::Seed,
        _ => usage(),
    };
    let every: usize = args
        .get(3)
        .map_or(Some(10), |s| s.parse().ok())
        .unwrap_or_else(|| usage());
    let earth =
        Earth::by_name(args.get(4).map_or("krasovsky", |s| s.as_str())).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(2)
        });
    let spec = TrajectorySpec::from_toml(&trajectories::s_turns_climbing(12, 0.0)).expect("spec");
    let data = Trajectory::new(earth, &spec)
        .expect("trajectory")
        .generate(100.0, 4)
        .expect("generate");
    let n = minutes * 60 * 100;
    let idx = |k: usize| 1 + k % (data.len() - 1);
    let t: Vec<f64> = (0..=n).map(|k| k as f64 * 0.01).collect();
    let opt = ReplayOptions {
        algorithm,
        vertical: VerticalChannel::Inertial,
        every,
    };
    let (a, b): (Vec<_>, Vec<_>) = match algorithm {
        Algorithm::Increments => (0..n)
            .map(|k| (data.dtheta_b[idx(k)], data.dv_b[idx(k)]))
            .unzip(),
        Algorithm::Seed => std::iter::once((data.omega_ib_b[0], data.f_b[0]))
            .chain((0..n).map(|k| (data.omega_ib_b[idx(k)], data.f_b[idx(k)])))
            .unzip(),
    };
    let (log, t) = match algorithm {
        Algorithm::Increments => (ImuLog::Increments { dtheta: &a, dv: &b }, &t[1..]),
        Algorithm::Seed => (
            ImuLog::Rates {
                gyro: &a,
                accel: &b,
            },
            &t[..],
        ),
    };
    let t0 = std::time::Instant::now();
    let out = replay(earth, data.truth[0], 0.0, t, log, None, opt).expect("replay");
    let sec = t0.elapsed().as_secs_f64();
    let s = out.states.last().expect("a state");
    let bits: Vec<String> = [s.lat, s.lon, s.alt_m, s.v_n.x, s.v_n.y, s.v_n.z]
        .iter()
        .chain(s.c_nb.iter())
        .map(|x| format!("{:016x}", x.to_bits()))
        .collect();
    println!(
        "{n} steps in {:.1} ms ({:.2} M steps/s), {} states kept",
        sec * 1e3,
        n as f64 / sec / 1e6,
        out.states.len()
    );
    println!("last state bits: {}", bits.join(" "));
}

//! IMU corruption throughput (target: ≥ 10 M samples/s/core at
//! 100 Hz, both triads, all terms on). One "epoch" = one 6-axis sample
//! (3 gyro + 3 accel axes); criterion's throughput counts epochs.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use insloop_core::attitude::V3;
use insloop_core::imu::{Axes, Imu, ImuConfig, SensorPerturbation};
use rand::Rng;
use rand_distr::StandardNormal;
use std::hint::black_box;

/// Every term on: the tactical preset plus the seed's terms, AR(1), a single
/// Gauss–Markov bias, installation misalignment, quantisation and saturation.
fn all_terms() -> ImuConfig {
    let mut c = ImuConfig::preset("tactical").unwrap();
    c.install_misalignment_deg = Axes::from([0.1, -0.2, 0.3]);
    c.install_misalignment_sigma_deg = Axes::One(0.05);
    for (g, u) in [(true, 1e-3), (false, 2e-3)] {
        if g {
            let t = &mut c.gyro;
            t.bias_deg_h = Axes::One(3.0);
            t.scale_factor_ppm = Axes::One(100.0);
            t.cross_axis_skew_mrad = Axes::One(0.5);
            t.misalignment_mrad = Axes::One(0.2);
            t.gm_sigma_deg_h = Axes::One(0.3);
            t.gm_tau_s = Axes::One(300.0);
            t.ar1_sigma_rad_s = Axes::One(u);
            t.ar1_f_hz = Axes::One(5.0);
            t.quantisation_lsb_rad_s = Axes::One(1e-6);
        } else {
            let t = &mut c.accel;
            t.bias_mg = Axes::One(1.0);
            t.scale_factor_ppm = Axes::One(100.0);
            t.cross_axis_skew_mrad = Axes::One(0.5);
            t.misalignment_mrad = Axes::One(0.2);
            t.gm_sigma_ug = Axes::One(30.0);
            t.gm_tau_s = Axes::One(300.0);
            t.ar1_sigma_m_s2 = Axes::One(u);
            t.ar1_f_hz = Axes::One(5.0);
            t.quantisation_lsb_m_s2 = Axes::One(1e-5);
        }
    }
    c
}

fn bench(c: &mut Criterion) {
    const N: u64 = 100_000;
    let cfg = all_terms();
    let w = V3::new(0.01, -0.02, 0.03);
    let f = V3::new(0.1, 0.2, -9.8);
    let pert = SensorPerturbation::default();
    let mut g = c.benchmark_group("imu");
    g.throughput(Throughput::Elements(N));
    g.bench_function("step_rates_all_terms_100hz", |b| {
        let mut imu = Imu::new(&cfg.params("imu").unwrap(), 100.0, 1, 0).unwrap();
        b.iter(|| {
            let mut acc = V3::zeros();
            for _ in 0..N {
                acc += imu.step_rates(black_box(&w), black_box(&f), &pert).gyro;
            }
            acc
        })
    });
    g.bench_function("step_increments_all_terms_100hz", |b| {
        let mut imu = Imu::new(&cfg.params("imu").unwrap(), 100.0, 1, 0).unwrap();
        let (dw, df) = (w * 0.01, f * 0.01);
        b.iter(|| {
            let mut acc = V3::zeros();
            for _ in 0..N {
                acc += imu
                    .step_increments(black_box(&dw), black_box(&df), &pert)
                    .gyro;
            }
            acc
        })
    });
    g.bench_function("step_rates_thesis_100hz", |b| {
        let thesis = ImuConfig::preset("thesis").unwrap().params("imu").unwrap();
        let mut imu = Imu::new(&thesis, 100.0, 1, 0).unwrap();
        b.iter(|| {
            let mut acc = V3::zeros();
            for _ in 0..N {
                acc += imu.step_rates(black_box(&w), black_box(&f), &pert).gyro;
            }
            acc
        })
    });
    // The floor: one ChaCha8 standard-normal draw (elements = draws).
    g.bench_function("chacha8_standard_normal_draw", |b| {
        let mut rng = insloop_core::rng::stream(1, 0, "bench");
        b.iter(|| {
            let mut s = 0.0;
            for _ in 0..N {
                s += rng.sample::<f64, _>(StandardNormal);
            }
            s
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);

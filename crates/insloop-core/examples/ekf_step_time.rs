//! Time of one EKF covariance step and of the scalar (baro) and 6-dof (GNSS)
//! updates, fast path and dense reference, at 15 states (white-noise IMU
//! model) and 33 (the tactical preset: three Gauss–Markov triads per
//! sensor): `cargo run --release -p insloop-core --example ekf_step_time`.

use insloop_core::attitude::{c_nb_from_euler, Euler, V3};
use insloop_core::earth::Earth;
use insloop_core::imu::ImuConfig;
use insloop_core::nav::NavState;
use insloop_core::navigator::filter::{Ekf, EkfConfig};
use insloop_core::sensors::gnss::GnssMeasurement;
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let earth = Earth::krasovsky();
    let mut nav = NavState {
        lat: 55.75f64.to_radians(),
        lon: 37.62f64.to_radians(),
        alt_m: 500.0,
        v_n: V3::new(10.0, 20.0, 0.5),
        c_nb: c_nb_from_euler(&Euler {
            heading: 0.4,
            pitch: 0.05,
            roll: 0.2,
        }),
    };
    let (w, f) = (V3::new(0.01, -0.02, 0.1), V3::new(0.3, -0.1, -9.8));
    for (imu, label) in [("thesis", "thesis"), ("tactical", "tactical")] {
        let p = ImuConfig::preset(imu).unwrap().params("imu").unwrap();
        for dense in [false, true] {
            let cfg = EkfConfig {
                covariance_hz: 100.0,
                dense_reference: dense,
                ..EkfConfig::default()
            };
            let mut ekf = Ekf::new(&cfg, &p, 0.01);
            let n = ekf.covariance().nrows();
            let reps = if dense { 2_000 } else { 50_000 };
            let t = Instant::now();
            for _ in 0..reps {
                ekf.accumulate(&earth, &nav, &w, &f, 0.01);
            }
            let prop = t.elapsed().as_secs_f64() / reps as f64;
            let nv = nav;
            let t = Instant::now();
            for _ in 0..reps {
                ekf.update_height(&earth, &mut nav, &nv, 0.0, nv.alt_m + 0.1, 0.5, 0.0);
                nav = nv;
            }
            let baro = t.elapsed().as_secs_f64() / reps as f64;
            let g = GnssMeasurement {
                t_valid_s: 0.0,
                lat: nav.lat,
                lon: nav.lon,
                alt_m: nav.alt_m + 0.1,
                v_n: nav.v_n,
                pos_sd_m: [0.5; 3],
                vel_sd_m_s: [0.05; 3],
            };
            let t = Instant::now();
            for _ in 0..reps / 10 {
                ekf.update_gnss(&earth, &mut nav, &nv, 0.0, &w, &V3::zeros(), &g);
                nav = nv;
                ekf.accumulate(&earth, &nav, &w, &f, 0.01);
            }
            let gnss = t.elapsed().as_secs_f64() / (reps / 10) as f64 - prop;
            black_box(&ekf);
            println!(
                "{label:<8} n = {n:2} {}: covariance step {:6.2} µs, baro update {:5.2} µs, GNSS update {:5.2} µs",
                if dense { "dense" } else { "fast " },
                prop * 1e6,
                baro * 1e6,
                gnss * 1e6
            );
        }
    }
}

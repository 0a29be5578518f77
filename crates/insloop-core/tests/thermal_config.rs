//! Thermal configuration: serde with unknown keys refused, errors naming the
//! key path, presets valid, tables round-trip through TOML.

use insloop_core::scenario::from_toml;
use insloop_core::thermal::{
    CompensationConfig, CompensationTable, ThermalConfig, ThermalParams, ThermalStage,
    THESIS_REFERENCE_FLIGHT,
};

#[test]
fn unknown_and_bad_keys_are_named_with_their_path() {
    let v: toml::Value = toml::from_str("[model]\ntau = 5.0\n").unwrap();
    let e = ThermalParams::from_toml_value(v, "imu.thermal")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("imu.thermal.model"), "{e}");
    assert!(e.contains("tau"), "{e}");

    let v: toml::Value = toml::from_str("[model]\ntau_s = -5.0\n").unwrap();
    let e = ThermalParams::from_toml_value(v, "imu.thermal")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("imu.thermal.model.tau_s"), "{e}");

    let v: toml::Value =
        toml::from_str("[accel]\nbias_poly_m_s2_per_c = [[1, 2, 3], [1, 2], [0, 0, 0]]\n").unwrap();
    let e = ThermalParams::from_toml_value(v, "imu.thermal")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("imu.thermal.accel.bias_poly_m_s2_per_c[1]"),
        "{e}"
    );

    let v: toml::Value = toml::from_str("[sensor]\nnoise_c = \"a lot\"\n").unwrap();
    let e = ThermalParams::from_toml_value(v, "t")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("t.sensor.noise_c"), "{e}");
}

#[test]
fn presets_validate_and_thesis_has_errors() {
    ThermalConfig::default().params("t").unwrap();
    let t = ThermalConfig::preset("thesis").unwrap();
    t.params("t").unwrap();
    assert_eq!(ThermalParams::preset("thesis").unwrap().config(), &t);
    assert!(t.accel.bias_poly_m_s2_per_c[1][0] > 0.0);
    assert!(ThermalConfig::preset("nope")
        .unwrap_err()
        .to_string()
        .contains("thesis"));
}

#[test]
fn compensation_table_round_trips_through_toml() {
    let t = CompensationTable::from_truth(&ThermalConfig::thesis());
    let text = toml::to_string(&t).unwrap();
    let back = CompensationTable::from_toml_str(&text, "table").unwrap();
    assert_eq!(t, back);
    let e = CompensationTable::from_toml_str("t_ref_c = 25\norder = 4\n", "table").unwrap_err();
    assert!(e.to_string().starts_with("table: order: "), "{e}");
    let e = CompensationTable::from_toml_str("t_ref_c = 25\nordre = 2\n", "t.toml").unwrap_err();
    assert!(
        e.to_string().starts_with("t.toml: ordre: unknown field"),
        "{e}"
    );
}

#[test]
fn compensation_switch_needs_a_table_when_source_is_table() {
    let c: CompensationConfig =
        from_toml("enabled = true\nsource = \"table\"\n", "compensation").unwrap();
    let e = c.validate("compensation").unwrap_err().to_string();
    assert!(e.starts_with("compensation.table"), "{e}");
    let c: CompensationConfig = from_toml("enabled = false\n", "compensation").unwrap();
    let thesis = ThermalParams::preset("thesis").unwrap();
    assert!(!c.build(&thesis, 0, 0).unwrap().enabled());
}

/// The `thesis` preset is set so that over its reference flight the range of
/// the temperature-induced bias (polynomial part) equals the thesis's POST
/// figures (DESIGN.md §2: 0.014649 / 0.024414 / 0.012878 m/s², 2.4e-8 / 2.7e-8
/// / 5e-9 rad/s). 1 % tolerance: the preset rounds the swing to 4 digits.
#[test]
fn thesis_preset_reproduces_post_over_its_reference_flight() {
    // The polynomial part is designed on the reference flight; the dT/dt
    // (thermal-gradient) part is tuned on the closed-loop thesis scenario
    // (tests/test_sim.py), so it is left out here.
    let mut cfg = ThermalConfig::thesis();
    cfg.accel.dtdt_bias_m_s2_per_c_s = [0.0; 3];
    let dt = 0.01;
    let mut stage = ThermalStage::new(&cfg.params("thermal").unwrap(), dt, 0.0, 0, 0).unwrap();
    let alt = |t: f64| {
        let w = THESIS_REFERENCE_FLIGHT;
        let i = w.windows(2).position(|p| t < p[1].0).unwrap_or(w.len() - 2);
        let ((t0, h0), (t1, h1)) = (w[i], w[i + 1]);
        if t1 > t0 {
            h0 + (h1 - h0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
        } else {
            h1
        }
    };
    let (mut lo, mut hi) = ([f64::MAX; 6], [f64::MIN; 6]);
    for k in 1..=(3600.0 / dt) as usize {
        let o = stage.step(alt(k as f64 * dt));
        let p = o.perturbation;
        let v = [
            p.accel_bias_m_s2.x,
            p.accel_bias_m_s2.y,
            p.accel_bias_m_s2.z,
            p.gyro_bias_rad_s.x,
            p.gyro_bias_rad_s.y,
            p.gyro_bias_rad_s.z,
        ];
        for i in 0..6 {
            lo[i] = lo[i].min(v[i]);
            hi[i] = hi[i].max(v[i]);
        }
    }
    let thesis = [0.014_649, 0.024_414, 0.012_878, 2.4e-8, 2.7e-8, 5e-9];
    for i in 0..6 {
        let r = hi[i] - lo[i];
        assert!(
            (r / thesis[i] - 1.0).abs() < 0.01,
            "channel {i}: range {r:e} vs {:e}",
            thesis[i]
        );
    }
}

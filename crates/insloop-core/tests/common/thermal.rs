//! Helpers shared by the thermal tests.

use insloop_core::thermal::{ChamberConfig, ChamberParams, ThermalConfig, ThermalParams};

/// `t` checked (a test's config must be valid).
pub fn tp(t: &ThermalConfig) -> ThermalParams {
    t.params("thermal").expect("valid thermal config")
}

/// `c` checked (a test's chamber must be valid).
pub fn cp(c: &ChamberConfig) -> ChamberParams {
    c.params("chamber").expect("valid chamber config")
}

/// A third-order thermal IMU: cubic bias and scale polynomials on every axis,
/// of the size of MEMS parts (~1 mg/°C, ~20 ppm/°C, gyros ~1e-5 rad/s/°C), no
/// dT/dt or hysteresis term; dynamics and sensor as `ThermalConfig::default`.
pub fn third_order_imu() -> ThermalConfig {
    let mut t = ThermalConfig::default();
    t.accel.bias_poly_m_s2_per_c = [
        [1.0e-3, 2.0e-5, -3.0e-7],
        [-8.0e-4, -1.0e-5, 4.0e-7],
        [5.0e-4, 3.0e-5, 1.0e-7],
    ];
    t.accel.scale_poly_ppm_per_c = [[20.0, 0.5, -0.01], [-15.0, 0.3, 0.02], [10.0, -0.4, 0.01]];
    t.gyro.bias_poly_rad_s_per_c = [
        [2.0e-5, 3.0e-7, -1.0e-8],
        [-1.0e-5, 2.0e-7, 2.0e-8],
        [1.5e-5, -4.0e-7, 1.0e-8],
    ];
    t.gyro.scale_poly_ppm_per_c = [[30.0, 0.6, -0.02], [-20.0, 0.2, 0.01], [25.0, -0.5, 0.03]];
    t
}

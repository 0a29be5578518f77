//! The scenario head shared by the closed-loop tests.

/// `schema_version`, `name`, `duration_s`, 100-Hz IMU and 10-Hz output, the
/// start at 55.75° N 37.62° E, 300 m, heading north at 25 m/s, and the
/// `waypoints` (north m, east m, altitude m) flown at 25 m/s. The caller
/// appends its `[imu]`, `[navigation]`, sensor tables.
pub fn mission_head(name: &str, duration_s: f64, waypoints: &[(f64, f64, f64)]) -> String {
    let mut s = format!(
        "\nschema_version = 1\nname = \"{name}\"\nduration_s = {duration_s:?}\n\
         [rates]\nimu_hz = 100.0\noutput_hz = 10.0\n\
         [flight.initial]\nlat_deg = 55.75\nlon_deg = 37.62\nalt_m = 300.0\n\
         heading_deg = 0.0\nairspeed_m_s = 25.0\n"
    );
    for (n, e, alt) in waypoints {
        s += &format!(
            "[[flight.mission.waypoints]]\nnorth_m = {n:?}\neast_m = {e:?}\nalt_m = {alt:?}\nairspeed_m_s = 25.0\n"
        );
    }
    s
}

/// The 1.5 km box at 300–320 m of the EKF tests.
pub const BOX_1500: [(f64, f64, f64); 4] = [
    (1500.0, 0.0, 320.0),
    (1500.0, 1500.0, 300.0),
    (0.0, 1500.0, 320.0),
    (0.0, 0.0, 300.0),
];

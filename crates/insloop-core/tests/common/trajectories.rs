//! Trajectory specs shared by the SINS tests, the replay benchmark and the
//! replay profiler (benches and examples include this file by path).
#![allow(dead_code)] // each includer uses a subset

/// ±30° S-turns at 50 m/s from 55° N, 37° E, 1000 m, heading `heading_deg`:
/// `cycles` × 150 s (turn right climbing at 2 m/s, straight, turn left
/// descending, straight; 5-s transitions).
pub fn s_turns_climbing(cycles: usize, heading_deg: f64) -> String {
    let mut s = format!(
        "[start]\nlat_deg = 55.0\nlon_deg = 37.0\nalt_m = 1000.0\nspeed_m_s = 50.0\nheading_deg = {heading_deg:.1}\n"
    );
    for _ in 0..cycles {
        s.push_str("[[segment]]\nkind = \"turn\"\nduration_s = 60.0\ntransition_s = 5.0\nbank_deg = 30.0\nclimb_rate_m_s = 2.0\n");
        s.push_str("[[segment]]\nkind = \"straight\"\nduration_s = 15.0\nclimb_rate_m_s = 0.0\n");
        s.push_str("[[segment]]\nkind = \"turn\"\nduration_s = 60.0\ntransition_s = 5.0\nbank_deg = -30.0\nclimb_rate_m_s = -2.0\n");
        s.push_str("[[segment]]\nkind = \"straight\"\nduration_s = 15.0\nclimb_rate_m_s = 0.0\n");
    }
    s
}

/// 5 min of level ±30° S-turns at 50 m/s (heading 30°, 5-s transitions).
pub fn s_turns_level_5min() -> String {
    let mut s = String::from(
        "[start]\nlat_deg = 55.0\nlon_deg = 37.0\nalt_m = 1000.0\nspeed_m_s = 50.0\nheading_deg = 30.0\n",
    );
    for _ in 0..2 {
        s.push_str("[[segment]]\nkind = \"turn\"\nduration_s = 60.0\ntransition_s = 5.0\nbank_deg = 30.0\n");
        s.push_str("[[segment]]\nkind = \"straight\"\nduration_s = 15.0\n");
        s.push_str("[[segment]]\nkind = \"turn\"\nduration_s = 60.0\ntransition_s = 5.0\nbank_deg = -30.0\n");
        s.push_str("[[segment]]\nkind = \"straight\"\nduration_s = 15.0\n");
    }
    s
}

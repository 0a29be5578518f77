//! The ISA above the tropopause against the U.S. Standard Atmosphere 1976.
//!
//! Reference values: U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562), Table I
//! (geometric altitude, SI units), temperature T (K), pressure P (Pa), density
//! ρ (kg/m³) as printed (5 significant digits; T to 3 decimals).

use insloop_core::environment::atmosphere::{self, Isa};

/// z (m) → (T K, P Pa, ρ kg/m³), USSA 1976 Table I.
const USSA_1976: [(f64, f64, f64, f64); 5] = [
    (12_000.0, 216.650, 1.9399e4, 3.1194e-1),
    (15_000.0, 216.650, 1.2112e4, 1.9476e-1),
    (20_000.0, 216.650, 5.5293e3, 8.8910e-2),
    (25_000.0, 221.552, 2.5492e3, 4.0084e-2),
    (32_000.0, 228.490, 8.8906e2, 1.3555e-2),
];

/// Within half a unit of the 5th significant digit of the printed value.
fn agrees_5_digits(x: f64, reference: f64) -> bool {
    let half_unit = 0.5 * 10f64.powi(reference.abs().log10().floor() as i32 - 4);
    (x - reference).abs() <= half_unit
}

#[test]
fn stratosphere_matches_the_1976_table() {
    let isa = Isa {
        temperature_offset_k: 0.0,
    };
    for (z, t, p, rho) in USSA_1976 {
        let s = isa.sample(z);
        assert!(
            (s.temperature_k - t).abs() <= 5e-4,
            "{z} m: T {}",
            s.temperature_k
        );
        assert!(
            agrees_5_digits(s.pressure_pa, p),
            "{z} m: P {}",
            s.pressure_pa
        );
        assert!(
            agrees_5_digits(s.density_kg_m3, rho),
            "{z} m: ρ {}",
            s.density_kg_m3
        );
    }
}

#[test]
fn pressure_is_continuous_and_hydrostatic_across_layer_bases() {
    // dP/dz = −ρ g(z) with g = g0 (r0/(r0 + z))² (USSA 1976 eqs. 2, 17), on
    // both sides of the layer bases 11, 20, 32 km geopotential.
    let isa = Isa {
        temperature_offset_k: 0.0,
    };
    for h_base in [11_000.0, 20_000.0, 32_000.0] {
        let zb = atmosphere::geometric_m(h_base);
        for zc in [zb - 50.0, zb + 50.0] {
            let dz = 0.5;
            let dp = isa.sample(zc + dz).pressure_pa - isa.sample(zc - dz).pressure_pa;
            let r = atmosphere::R0_M / (atmosphere::R0_M + zc);
            let want = -isa.sample(zc).density_kg_m3 * atmosphere::G0 * r * r;
            assert!(((dp / (2.0 * dz)) / want - 1.0).abs() < 1e-6, "{zc} m");
        }
        let below = isa.sample(zb - 1e-6).pressure_pa;
        let above = isa.sample(zb + 1e-6).pressure_pa;
        assert!(((above - below) / below).abs() < 1e-9, "jump at {h_base} m");
    }
}

#[test]
fn heights_outside_the_model_are_a_config_error() {
    let top = atmosphere::geometric_m(atmosphere::H_MAX_M);
    assert!(atmosphere::check_altitude(top, "initial.alt_m").is_ok());
    let e = atmosphere::check_altitude(top + 10.0, "initial.alt_m").unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("initial.alt_m:"), "{msg}");
    assert!(msg.contains("Standard Atmosphere"), "{msg}");
}

#[test]
fn a_waypoint_above_the_model_is_rejected_by_the_mission_check() {
    use insloop_core::control::guidance::{MissionConfig, Waypoint};
    let mut m = MissionConfig {
        waypoints: vec![
            Waypoint::ne(0.0, 0.0, 1000.0, 25.0),
            Waypoint::ne(2000.0, 0.0, 60_000.0, 25.0),
        ],
        ..MissionConfig::default()
    };
    let e = m.validate("mission").unwrap_err().to_string();
    assert!(e.starts_with("mission.waypoints[1].alt_m:"), "{e}");
    m.waypoints[1].alt_m = 30_000.0;
    assert!(m.validate("mission").is_ok());
}

//! Scenario validation: bad values are refused before the run, and the
//! message names the file and the full key path a user writes.

use insloop_core::sim::{run, Scenario};

const BASE: &str = r#"
schema_version = 1
name = "t"
duration_s = 5.0
[rates]
imu_hz = 100.0
output_hz = 10.0
[flight]
ground_alt_m = 100.0
[flight.initial]
lat_deg = 55.75
lon_deg = 37.62
alt_m = 300.0
heading_deg = 0.0
airspeed_m_s = 25.0
[[flight.mission.waypoints]]
north_m = 2000.0
east_m = 0.0
alt_m = 320.0
airspeed_m_s = 25.0
[imu]
preset = "tactical"
"#;

fn err_of(text: &str) -> String {
    match Scenario::from_toml(text, "t.toml") {
        Err(e) => e.to_string(),
        Ok(sc) => match run(&sc, 0) {
            Err(e) => e.in_source("t.toml").to_string(),
            Ok(out) => panic!("accepted; run ended {:?}", out.status),
        },
    }
}

fn with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

#[test]
fn bad_values_are_refused_naming_the_key() {
    let cases = [
        // The dynamics step is 1 / imu_hz; the user's key is the rate.
        (
            with("imu_hz = 100.0", "imu_hz = 10.0"),
            "t.toml: rates.imu_hz: 10 must be in [20, 2000] Hz",
        ),
        (
            with("lat_deg = 55.75", "lat_deg = 89.5"),
            "t.toml: flight.initial.lat_deg: must be within ±89°",
        ),
        (
            with("lon_deg = 37.62", "lon_deg = 400.0"),
            "t.toml: flight.initial.lon_deg: 400 must be within ±180° (it is not wrapped)",
        ),
        (
            with("north_m = 2000.0", "north_m = nan"),
            "t.toml: flight.mission.waypoints[0].north_m: must be finite",
        ),
        (
            with("east_m = 0.0", "east_m = inf"),
            "t.toml: flight.mission.waypoints[0].east_m: must be finite",
        ),
        (
            with(
                "north_m = 2000.0\neast_m = 0.0",
                "lat_deg = 55.8\nlon_deg = -190.0",
            ),
            "t.toml: flight.mission.waypoints[0].lon_deg: -190 must be within ±180°",
        ),
        (
            with("alt_m = 320.0", "alt_m = 50.0"),
            "t.toml: flight.mission.waypoints[0].alt_m: 50 m is at or below the ground (ground_alt_m = 100 m)",
        ),
        // Aerosonde (B&M data): V_s = √(2 m g / (ρ S (C_L0 + C_Lα α0)))
        // = √(2·11·9.80665 / (1.19·0.55·2.867)) ≈ 10.7 m/s at 300 m (ISA ρ).
        (
            with("airspeed_m_s = 25.0\n[[", "airspeed_m_s = 8.0\n[["),
            "t.toml: flight.initial.airspeed_m_s: 8 m/s is below the airframe's stall speed 10.7 m/s",
        ),
        (
            with("airspeed_m_s = 25.0\n[imu]", "airspeed_m_s = 9.0\n[imu]"),
            "t.toml: flight.mission.waypoints[0].airspeed_m_s: 9 m/s is below the airframe's stall speed",
        ),
        (
            with("preset = \"tactical\"", "preset = \"tactical\"\n[imu.accel]\nbias_mg = 1e18"),
            "t.toml: imu.accel.bias_mg: beyond any real sensor",
        ),
        (
            with("preset = \"tactical\"", "preset = \"tactical\"\n[imu.gyro]\nbias_deg_h = 1e12"),
            "t.toml: imu.gyro.bias_deg_h: beyond any real sensor",
        ),
    ];
    for (text, want) in cases {
        let got = err_of(&text);
        assert!(got.starts_with(want), "\n got: {got}\nwant: {want}…");
    }
}

#[test]
fn the_base_scenario_is_valid() {
    let sc = Scenario::from_toml(BASE, "t.toml").unwrap();
    assert!(run(&sc, 0).unwrap().status.unwrap().is_ok());
}

#[test]
fn an_airframe_file_is_found_next_to_the_scenario_and_its_errors_name_it() {
    let dir = std::env::temp_dir().join(format!("insloop-airframe-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = include_str!("../data/airframes/aerosonde.toml");
    std::fs::write(dir.join("plane.toml"), good).unwrap();
    let bad = good.replacen("mass_kg = 11.0", "mass_kg = -1.0", 1);
    std::fs::write(dir.join("bad.toml"), bad).unwrap();
    std::fs::write(dir.join("junk.toml"), format!("{good}\nmass_kg = = 3\n")).unwrap();
    let src = dir.join("s.toml").to_string_lossy().into_owned();
    let text = |f: &str| with("[flight]\n", &format!("[flight]\nairframe = \"{f}\"\n"));
    // Relative to the scenario's folder, not to the current one.
    let sc = Scenario::from_toml(&text("plane.toml"), &src).unwrap();
    assert!(sc.flight.airframe.starts_with(dir.to_str().unwrap()));
    let e = Scenario::from_toml(&text("bad.toml"), &src)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!(
            "{src}: flight.airframe: {}",
            dir.join("bad.toml").display()
        )) && e.contains("mass.mass_kg: must be > 0"),
        "{e}"
    );
    let e = Scenario::from_toml(&text("junk.toml"), &src)
        .unwrap_err()
        .to_string();
    assert!(e.contains("junk.toml: line "), "{e}");
    // One line: toml's excerpt of the file is not echoed.
    assert!(!e.contains('\n') && e.len() < 300, "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

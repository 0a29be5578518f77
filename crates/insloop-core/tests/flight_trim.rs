//! Trim: level flight on the rotating ellipsoid. Reference: the equations of
//! motion themselves — at the trim point every acceleration must vanish (the
//! requirement: residual ≤ 1e-6 in the accelerations).

use insloop_core::aircraft::{trim, Airframe, RigidBody, TrimCondition};
use insloop_core::attitude::V3;
use insloop_core::earth::Earth;
use insloop_core::environment::{AtmosphereConfig, Isa};

fn body() -> RigidBody {
    RigidBody::new(Airframe::aerosonde(), Earth::krasovsky(), V3::zeros())
}

fn cond(va: f64, alt: f64, lat_deg: f64, course_deg: f64) -> TrimCondition {
    let isa = Isa::new(&AtmosphereConfig::default());
    TrimCondition {
        lat: lat_deg.to_radians(),
        lon: 0.6,
        alt_m: alt,
        course: course_deg.to_radians(),
        airspeed_m_s: va,
        density_kg_m3: isa.density(alt),
    }
}

#[test]
fn trim_residual_below_1e_6_over_the_envelope() {
    let rb = body();
    for va in [18.0, 25.0, 30.0] {
        for (lat, course) in [(0.0, 0.0), (55.75, 0.0), (55.75, 90.0), (-40.0, 225.0)] {
            let c = cond(va, 300.0, lat, course);
            let t = trim(&rb, &c).unwrap();
            // Independent re-evaluation of the derivative at the returned state.
            let (ds, _, _, aux) = rb.derivative(
                &t.state,
                &insloop_core::aircraft::StepInput::calm(t.controls, c.density_kg_m3),
            );
            assert!(ds.v_n.amax() <= 1e-6, "va {va} lat {lat}: dv/dt {}", ds.v_n);
            assert!(ds.omega_ib_b.amax() <= 1e-6, "dω/dt {}", ds.omega_ib_b);
            // … and it is the flight condition asked for.
            assert!((aux.air.va - va).abs() < 1e-9);
            assert!(t.state.v_n.z.abs() < 1e-12);
            let course_got = t.state.v_n.x.atan2(t.state.v_n.y);
            assert!(
                insloop_core::attitude::angle_diff(course_got, course.to_radians()).abs() < 1e-12
            );
            // Plausible Aerosonde trim (B&M ch. 5: a few degrees α, elevator up).
            assert!(t.alpha > 0.0 && t.alpha < 0.2, "α {}", t.alpha);
            assert!(t.controls.throttle > 0.0 && t.controls.throttle < 1.0);
        }
    }
}

#[test]
fn trim_lift_balances_weight() {
    // Closure against the aerodynamics: in level trim L cos α + (T + ...) sin α ≈ m g
    // up to Coriolis terms — checked through |f_b| ≈ g (the accelerometer of a
    // trimmed aircraft reads gravity's reaction, Coriolis 2Ωv ≈ 4e-3 m/s²).
    let rb = body();
    let c = cond(25.0, 300.0, 55.75, 0.0);
    let t = trim(&rb, &c).unwrap();
    let (_, _, f_b, _) = rb.derivative(
        &t.state,
        &insloop_core::aircraft::StepInput::calm(t.controls, c.density_kg_m3),
    );
    let g = Earth::krasovsky().gravity(c.lat, c.alt_m);
    assert!((f_b.norm() - g).abs() < 5e-3, "{} vs {g}", f_b.norm());
}

#[test]
fn infeasible_trim_is_an_error_not_a_panic() {
    let rb = body();
    // 60 m/s needs more thrust than the 12-cell motor gives; 8 m/s is below stall.
    for va in [60.0, 8.0] {
        let e = trim(&rb, &cond(va, 300.0, 55.0, 0.0)).unwrap_err();
        assert!(e.to_string().contains("initial.airspeed_m_s"), "{e}");
    }
}

#[test]
fn user_airframe_file_is_loaded_and_checked() {
    // A user airframe: the built-in file with a heavier mass. Heavier → more lift
    // needed → larger trim α at the same airspeed (L = W).
    let dir = std::env::temp_dir().join(format!("insloop-flight-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("heavy.toml");
    let text = insloop_core::aircraft::airframe::AEROSONDE_TOML
        .replace("mass_kg = 11.0", "mass_kg = 13.0")
        .replace("name = \"aerosonde\"", "name = \"heavy\"");
    std::fs::write(&path, &text).unwrap();
    let heavy = Airframe::by_name_or_path(path.to_str().unwrap()).unwrap();
    assert_eq!(heavy.name, "heavy");
    let c = cond(25.0, 300.0, 55.0, 0.0);
    let a0 = trim(&body(), &c).unwrap().alpha;
    let a1 = trim(&RigidBody::new(heavy, Earth::krasovsky(), V3::zeros()), &c)
        .unwrap()
        .alpha;
    assert!(a1 > a0);
    // A misspelt key is named; a bad value names its key path.
    std::fs::write(&path, text.replace("oswald = 0.9", "oswald_e = 0.9")).unwrap();
    let e = Airframe::by_name_or_path(path.to_str().unwrap()).unwrap_err();
    assert!(e.to_string().contains("oswald_e"), "{e}");
    std::fs::write(&path, text.replace("chord_m = 0.18994", "chord_m = -1.0")).unwrap();
    let e = Airframe::by_name_or_path(path.to_str().unwrap()).unwrap_err();
    // The message names the file and the key inside it.
    assert!(
        e.to_string()
            .starts_with(&format!("airframe: {}: geometry.chord_m", path.display())),
        "{e}"
    );
    let e = Airframe::by_name_or_path("/nonexistent/x.toml").unwrap_err();
    assert!(e.to_string().starts_with("airframe"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

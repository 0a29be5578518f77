"""Truth-navigation flight through the Python API (the Rust tests check the
physics in depth; here: the API contract, units in names, errors)."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import insloop


def test_trim_residual_and_values() -> None:
    t = insloop.trim(airspeed_m_s=25.0, alt_m=300.0)
    # Issue 5: trim residual ≤ 1e-6 in the accelerations.
    assert t["residual_accel_m_s2"] <= 1e-6
    assert t["residual_ang_accel_rad_s2"] <= 1e-6
    # Level flight: pitch = α (flight-path angle zero), wings level.
    assert t["pitch_rad"] == pytest.approx(t["alpha_rad"], abs=1e-9)
    assert abs(t["roll_rad"]) < 1e-9
    assert 0.0 < t["throttle"] < 1.0


def test_default_config_round_trips() -> None:
    text = insloop.flight_config_default()
    cfg = tomllib.loads(text)
    assert cfg["initial"]["airspeed_m_s"] == 25.0
    out = insloop.simulate_flight(text, duration_s=5.0)
    assert out["status"] == "ok"


def test_level_flight_and_mission() -> None:
    out = insloop.simulate_flight(None, duration_s=60.0, record_every=10)
    assert out["status"] == "ok" and out["status_t_s"] is None
    assert out["t_s"][-1] == pytest.approx(60.0)
    assert np.ptp(out["true_alt_m"]) < 1.0
    assert np.all(np.abs(out["airspeed_m_s"] - 25.0) < 0.5)
    cfg = {
        "mission": {
            "waypoints": [
                {"north_m": 1500.0, "east_m": 0.0, "alt_m": 300.0, "airspeed_m_s": 25.0},
                {"north_m": 1500.0, "east_m": 1500.0, "alt_m": 300.0, "airspeed_m_s": 25.0},
            ],
        },
        "turbulence": {"severity": "light"},
        "seed": 4,
    }
    out = insloop.simulate_flight(cfg, duration_s=200.0)
    assert out["status"] == "ok"
    assert out["true_v_east_m_s"][-1] ** 2 + out["true_v_north_m_s"][-1] ** 2 > 20.0**2
    assert np.max(np.abs(out["true_roll_deg"])) < 35.0


def test_ground_impact_is_a_status() -> None:
    # A downdraft stronger than the climb performance (a waypoint below the
    # ground is refused up front) sinks the aircraft into the ground.
    cfg = {
        "ground_alt_m": 200.0,
        "wind": {"vertical_m_s": -12.0},
        "mission": {
            "waypoints": [{"north_m": 3000.0, "east_m": 0.0, "alt_m": 300.0, "airspeed_m_s": 25.0}]
        },
    }
    out = insloop.simulate_flight(cfg, duration_s=300.0)
    assert out["status"] == "ground_impact"
    assert 1.0 < out["status_t_s"] < 300.0
    assert out["t_s"][-1] == pytest.approx(out["status_t_s"])


@pytest.mark.parametrize(
    "cfg,key",
    [
        ({"wind": {"speed_m_s": -1.0}}, "wind.speed_m_s"),
        ({"initial": {"airspeed_m_s": 80.0}}, "initial.airspeed_m_s"),
        ({"autopilot": {"roll_max_deg": 0.0}}, "autopilot.roll_max_deg"),
        (
            {"mission": {"waypoints": [{"north_m": 1.0, "alt_m": 100.0, "airspeed_m_s": 25.0}]}},
            "mission.waypoints[0]",
        ),
        ({"bogus_key": 1}, "bogus_key"),
    ],
)
def test_bad_config_names_the_key(cfg, key) -> None:
    with pytest.raises(insloop.ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        insloop.simulate_flight(cfg, duration_s=1.0)

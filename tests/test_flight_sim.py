"""Flight with truth navigation through the Python API: a scenario whose
autopilot is fed by the truth (``[navigation] source = "truth"``) flown by
``insloop.run``. The Rust tests check the physics in depth; here: the API
contract, units in names, how a run ends, errors naming the key."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import insloop
from insloop.tables import to_toml_text

# Keys FlightConfig has that a scenario sets elsewhere (rates, top-level seed).
# Keys of the flight section that the scenario sets elsewhere (rates, seed).
SET_ELSEWHERE = ("dt_s", "control_divisor")


def truth_fed(
    tmp_path: Path, flight: dict[str, Any], duration_s: float, seed: int = 1
) -> insloop.Scenario:
    """A scenario flying `flight` with truth navigation (ideal IMU, no thermal)."""
    doc = {
        "schema_version": 1,
        "seed": seed,
        "duration_s": duration_s,
        "navigation": {"source": "truth"},
        "flight": flight,
    }
    path = tmp_path / "truth_fed.toml"
    path.write_text(to_toml_text(doc), encoding="utf-8")
    return insloop.load_scenario(path)


def test_trim_residual_and_values() -> None:
    t = insloop.trim(airspeed_m_s=25.0, alt_m=300.0)
    # The trim's Newton iteration converges to residuals ≤ 1e-6 (docs/arch-flight.md).
    assert t["residual_accel_m_s2"] <= 1e-6
    assert t["residual_ang_accel_rad_s2"] <= 1e-6
    # Level flight: pitch = α (flight-path angle zero), wings level.
    assert t["pitch_rad"] == pytest.approx(t["alpha_rad"], abs=1e-9)
    assert abs(t["roll_rad"]) < 1e-9
    assert 0.0 < t["throttle"] < 1.0


def test_default_config_round_trips(tmp_path: Path) -> None:
    cfg = tomllib.loads(insloop.flight_config_default())
    assert cfg["initial"]["airspeed_m_s"] == 25.0
    for k in SET_ELSEWHERE:
        cfg.pop(k)
    r = insloop.run(truth_fed(tmp_path, cfg, 5.0))
    assert r.status == "ok"
    assert r.dataset.attrs["status_kind"] == "ok"


def test_level_flight_and_mission(tmp_path: Path) -> None:
    r = insloop.run(truth_fed(tmp_path, {}, 60.0))
    assert r.status == "ok" and "status_t_s" not in r.dataset.attrs
    assert float(r["t_s"][-1]) == pytest.approx(60.0)
    assert np.ptp(r["true_alt_m"].values) < 1.0
    assert np.all(np.abs(r["airspeed_m_s"].values - 25.0) < 0.5)
    flight = {
        "mission": {
            "waypoints": [
                {"north_m": 1500.0, "east_m": 0.0, "alt_m": 300.0, "airspeed_m_s": 25.0},
                {"north_m": 1500.0, "east_m": 1500.0, "alt_m": 300.0, "airspeed_m_s": 25.0},
            ],
        },
        "turbulence": {"severity": "light"},
    }
    r = insloop.run(truth_fed(tmp_path, flight, 200.0, seed=4))
    assert r.status == "ok"
    v_e, v_n = float(r["true_v_east_m_s"][-1]), float(r["true_v_north_m_s"][-1])
    assert v_e**2 + v_n**2 > 20.0**2
    assert np.max(np.abs(r["true_roll_deg"].values)) < 35.0


def test_ground_impact_is_a_status(tmp_path: Path) -> None:
    # A downdraft stronger than the climb performance (a waypoint below the
    # ground is refused up front) sinks the aircraft into the ground.
    flight = {
        "ground_alt_m": 200.0,
        "wind": {"vertical_m_s": -12.0},
        "mission": {
            "waypoints": [{"north_m": 3000.0, "east_m": 0.0, "alt_m": 300.0, "airspeed_m_s": 25.0}]
        },
    }
    r = insloop.run(truth_fed(tmp_path, flight, 300.0))
    assert r.dataset.attrs["status_kind"] == "ground_impact"
    t_end = r.dataset.attrs["status_t_s"]
    assert 1.0 < t_end < 300.0
    # The record stops at the end of the flight (within one output interval).
    assert float(r["t_s"][-1]) == pytest.approx(t_end, abs=0.1)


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
def test_bad_config_names_the_key(tmp_path: Path, cfg, key) -> None:
    with pytest.raises(insloop.ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        insloop.run(truth_fed(tmp_path, cfg, 1.0))

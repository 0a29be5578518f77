"""The JSON Schema of scenario files (``insloop schema``), checked both ways
against the core's parser: every variant the core accepts validates, and every
variant the schema refuses the core refuses too (``insloop.load_scenario``)."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import jsonschema
import pytest

import insloop
from insloop.commands.schema import scenario_schema

HEAD = "schema_version = 1\nduration_s = 10.0\n"

# Scenario texts the core accepts (each is HEAD + the snippet).
ACCEPTED = {
    "minimal": "",
    "integer duration": "schema_version = 1\nduration_s = 10\n",
    "per-axis array": "[imu]\npreset = 'thesis'\ngyro = {arw_deg_rt_h = [0.1, 0.1, 0.2]}\n",
    "scalar form": "[imu.gyro]\narw_deg_rt_h = 0.1\nbias_deg_h = 2\n",
    "six non-orthogonality terms": "[imu.accel]\nmisalignment_mrad = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]\n",
    "MATLAB aliases": (
        "[imu]\npreset = 'ideal'\n"
        "accel = {ConstantBias = [0.01, 0.0, -0.02], NoiseDensity = 1e-3}\n"
        "gyro = {BiasInstability = 1e-6, RandomWalk = 1e-7}\n"
    ),
    "installation": "[imu]\ninstall_misalignment_deg = [0.1, 0.0, 0.0]\n",
    "thermal preset and override": "[thermal]\npreset = 'thesis'\nmodel = {tau_s = 500.0, start_temp_c = 10.0}\n",
    "compensation table": (
        "[compensation]\nenabled = true\nsource = 'table'\n"
        "[compensation.table]\nt_ref_c = 25.0\norder = 2\n"
        "accel_bias_poly_m_s2 = [[0.0, 1e-3, 0.0, 0.0], [0.0, 2e-3, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]\n"
        "gyro_bias_poly_sigma_rad_s = [[0.0, 1e-9, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]\n"
    ),
    "compensation chamber": "[compensation]\nenabled = true\nchamber = {order = 2}\n",
    "dispersion": (
        "[dispersion]\n"
        '"flight.wind.speed_m_s" = { sigma = 1.0 }\n'
        '"flight.wind.from_deg" = { low = 0.0, high = 360.0 }\n'
        '"ins.init_attitude_error_deg" = { sigma = [0.05, 0.05, 0.3] }\n'
    ),
    "flight sections": (
        "[flight]\nearth = 'wgs84'\nground_alt_m = 10.0\nimu_lever_arm_m = [0.1, 0.0, 0.0]\n"
        "turbulence = {severity = 'moderate', w20_m_s = 12.0}\n"
        "wind = {speed_m_s = 5.0, from_deg = 270.0}\n"
        "[[flight.mission.waypoints]]\nnorth_m = 1000.0\neast_m = 0.0\nalt_m = 300.0\nairspeed_m_s = 25.0\n"
    ),
    "rates, SINS, navigation": (
        "[rates]\nimu_hz = 200.0\ncontrol_divisor = 2\noutput_hz = 10.0\n"
        "[ins]\nalgorithm = 'seed'\nvertical = 'fixed'\ninit_attitude_error_deg = [0.1, 0.0, 0.0]\n"
        "[navigation]\nsource = 'truth'\n"
    ),
}

# Scenario texts the core refuses, with the reason.
REJECTED = {
    "unknown top-level key": "what = 1\n",
    "unknown key in flight": "[flight]\nbogus = 1\n",
    "unknown key three deep": "[flight.wind]\nbogus_m_s = 1.0\n",
    "unknown key in a waypoint": (
        "[[flight.mission.waypoints]]\nnorth_m = 1.0\neast_m = 0.0\nalt_m = 300.0\n"
        "airspeed_m_s = 25.0\nspeed = 1\n"
    ),
    "unknown IMU key": "[imu.gyro]\narw_deg_h = 0.1\n",
    "unknown thermal key": "[thermal.sensor]\nnoise_k = 0.1\n",
    "unknown table key": (
        "[compensation]\nsource = 'table'\n[compensation.table]\nt_ref_c = 25.0\nbogus = 1.0\n"
    ),
    "unknown dispersion key": '[dispersion]\n"flight.wind.speed_m_s" = { sigma = 1.0, mean = 0.0 }\n',
    "sigma and bounds": '[dispersion]\n"flight.wind.speed_m_s" = { sigma = 1.0, low = 0.0, high = 1.0 }\n',
    "dispersion not a table": '[dispersion]\n"flight.wind.speed_m_s" = 1.0\n',
    "flight.dt_s is set by rates": "[flight]\ndt_s = 0.01\n",
    "flight.seed is top-level": "[flight]\nseed = 3\n",
    "wrong type: number": "schema_version = 1\nduration_s = 'long'\n",
    "wrong type: nested number": "[flight.wind]\nspeed_m_s = 'x'\n",
    "wrong type: per-axis value": "[imu.gyro]\narw_deg_rt_h = 'x'\n",
    "wrong type: integer": "[rates]\ncontrol_divisor = 'two'\n",
    "wrong type: table": "flight = 3\n",
    "unknown enum value": "[navigation]\nsource = 'gps'\n",
    "unknown ellipsoid": "[flight]\nearth = 'mars'\n",
    "unknown IMU preset": "[imu]\npreset = 'bogus'\n",
    "thermal preset not a name": "[thermal]\npreset = 3\n",
    "schema version": "schema_version = 2\nduration_s = 10.0\n",
    "missing duration": "schema_version = 1\n",
}


def _text(name: str, table: dict[str, str]) -> str:
    snippet = table[name]
    # Snippets that restate the head replace it.
    return snippet if snippet.startswith("schema_version") else HEAD + snippet


@pytest.fixture(scope="module")
def validator() -> jsonschema.Draft202012Validator:
    s = scenario_schema()
    jsonschema.Draft202012Validator.check_schema(s)
    return jsonschema.Draft202012Validator(s)


def _core_accepts(tmp_path: Path, text: str) -> bool:
    p = tmp_path / "s.toml"
    p.write_text(text, encoding="utf-8")
    try:
        insloop.load_scenario(p)
    except insloop.ConfigError:
        return False
    return True


@pytest.mark.parametrize("name", sorted(ACCEPTED))
def test_accepted_variants_validate(tmp_path, validator, name) -> None:
    text = _text(name, ACCEPTED)
    assert _core_accepts(tmp_path, text), "the core must accept this variant"
    errors = [e.message for e in validator.iter_errors(tomllib.loads(text))]
    assert not errors, errors


@pytest.mark.parametrize("name", sorted(REJECTED))
def test_rejected_variants_fail_both(tmp_path, validator, name) -> None:
    text = _text(name, REJECTED)
    assert not _core_accepts(tmp_path, text), "the core must refuse this variant"
    assert not validator.is_valid(tomllib.loads(text)), "the schema must refuse it too"


@pytest.mark.parametrize("name", insloop.scenarios.names())
def test_built_in_scenarios_validate(validator, name) -> None:
    text = insloop.scenarios.path(name).read_text(encoding="utf-8")
    validator.validate(tomllib.loads(text))
    # The resolved form (presets expanded, every key written out) is a valid
    # scenario as well: it is what a report stores for reproducing a run.
    validator.validate(insloop.load_scenario(name).resolved)


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "insloop.cli", *args], capture_output=True, text=True
    )


def test_cli_prints_the_schema_and_scenarios_show_validates(validator) -> None:
    r = _cli("schema")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == scenario_schema()
    for name in insloop.scenarios.names():
        shown = _cli("scenarios", "--show", name)
        assert shown.returncode == 0, shown.stderr
        validator.validate(tomllib.loads(shown.stdout))


def test_the_schema_lists_the_core_names(validator) -> None:
    p = scenario_schema()["properties"]
    assert p["flight"]["properties"]["earth"]["enum"] == insloop._core.ELLIPSOIDS
    assert set(p["imu"]["properties"]["preset"]["enum"]) == set(insloop._core.imu_presets())
    for k in ("dt_s", "seed", "run", "control_divisor"):
        assert k not in p["flight"]["properties"]

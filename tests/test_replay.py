"""Replay of IMU logs: exact file round trips and rejection of every
kind of bad file with a message naming the row/column."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import insloop
from insloop.errors import ConfigError, InputError
from insloop.tables import write_table


def _same(a, b):
    a, b = a.dataset, b.dataset
    assert list(a.data_vars) == list(b.data_vars)
    for v in a.data_vars:
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)
    np.testing.assert_array_equal(a.t_s.values, b.t_s.values)


@pytest.mark.parametrize("fmt", ["csv", "npz", "parquet"])
@pytest.mark.parametrize("kind,algorithm", [("increments", "increments"), ("rates", "seed")])
def test_file_replays_bit_identical_to_memory(tmp_path, turn_data, fmt, kind, algorithm):
    files = turn_data.write(tmp_path, kind=kind, fmt=fmt)
    from_file = insloop.replay(
        files["imu"], files["init"], truth=files["truth"], algorithm=algorithm
    )
    in_memory = insloop.replay(
        turn_data.imu(kind), turn_data.init, truth=turn_data.truth(), algorithm=algorithm
    )
    _same(from_file, in_memory)
    # and the solution is a real one: closure over 30 s of manoeuvre (the
    # requirement allows 5 m over 30 min for increments; 30 s must be far inside)
    s = from_file.summary()
    assert s["err_horizontal_m_max"] < 0.5


def test_result_has_contract_names_and_units(turn_data):
    res = insloop.replay(turn_data.imu(), turn_data.init, truth=turn_data.truth())
    ds = res.dataset
    for group in (insloop.names.INS_VARS, insloop.names.TRUTH_VARS[:9], insloop.names.ERR_VARS):
        for v in group:
            assert v in ds, v
            assert ds[v].attrs["units"]
    assert ds.t_s.attrs["units"] == "s"
    df = res.to_dataframe()
    assert df.index.name == "t_s" and "err_north_m" in df


def test_netcdf_round_trip(tmp_path, turn_data):
    res = insloop.replay(
        turn_data.imu(), turn_data.init, truth=turn_data.truth(), output_rate_hz=10
    )
    assert res.dataset.sizes["t_s"] == 301  # 30 s at 10 Hz plus the initial state
    back = insloop.load_result(res.to_netcdf(tmp_path / "r.nc"))
    _same(res, back)
    assert back.dataset.attrs["algorithm"] == "increments"


def test_fixed_vertical_follows_reference(turn_data):
    res = insloop.replay(turn_data.imu(), turn_data.init, truth=turn_data.truth(), vertical="fixed")
    np.testing.assert_allclose(res.dataset.err_up_m.values, 0.0, atol=1e-9)


# ---------------------------------------------------------------- bad files


def _log(turn_data, kind="rates"):
    return {k: v.copy() for k, v in turn_data.imu(kind).items()}


def _write_csv(tmp_path, cols, name="imu.csv"):
    return write_table(tmp_path / name, cols)


def _reject(tmp_path, turn_data, cols, *needles, kind="rates"):
    path = _write_csv(tmp_path, cols)
    with pytest.raises(InputError) as exc:
        insloop.replay(path, turn_data.init)
    msg = str(exc.value)
    for n in needles:
        assert n in msg, msg
    return msg


def test_unsorted_times(tmp_path, turn_data):
    c = _log(turn_data)
    c["t_s"][10], c["t_s"][11] = c["t_s"][11], c["t_s"][10]
    # data row 11 is CSV line 13 (header is line 1)
    _reject(tmp_path, turn_data, c, "line 13", "t_s", "0.1 is earlier than the previous time 0.11")


def test_repeated_time(tmp_path, turn_data):
    c = _log(turn_data)
    c["t_s"][20] = c["t_s"][19]
    _reject(tmp_path, turn_data, c, "line 22", "repeats")


def test_gap(tmp_path, turn_data):
    c = _log(turn_data)
    keep = np.ones(c["t_s"].size, bool)
    keep[100:110] = False
    c = {k: v[keep] for k, v in c.items()}
    _reject(tmp_path, turn_data, c, "line 102", "gap of 0.11 s")


def test_nan(tmp_path, turn_data):
    c = _log(turn_data)
    c["accel_y_m_s2"][5] = np.nan
    _reject(tmp_path, turn_data, c, "line 7", "accel_y_m_s2", "not finite")


def test_non_number_and_wrong_column_count(tmp_path, turn_data):
    path = _write_csv(tmp_path, _log(turn_data))
    original = path.read_text().splitlines()
    lines = list(original)
    lines[3] = lines[3].replace(",", ",abc,", 1).rsplit(",", 1)[0]  # same count, a word
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"line 4, column 'gyro_x_rad_s': 'abc' is not a number"):
        insloop.replay(path, turn_data.init)
    lines = list(original)
    lines[3] = lines[3] + ",1.0"  # one field too many
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match="wrong number of columns"):
        insloop.replay(path, turn_data.init)
    lines = list(original)
    lines[3] = ",".join(lines[3].split(",")[:4])  # too few
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match="line 4, column 'accel_x_m_s2': empty or missing value"):
        insloop.replay(path, turn_data.init)


def test_missing_columns(tmp_path, turn_data):
    c = _log(turn_data)
    del c["gyro_z_rad_s"]
    _reject(tmp_path, turn_data, c, "missing column(s) gyro_z_rad_s")
    c = {"t_s": c["t_s"], "foo": c["t_s"]}
    _reject(tmp_path, turn_data, c, "no IMU columns")
    c = _log(turn_data)
    c["time"] = c.pop("t_s")
    _reject(tmp_path, turn_data, c, "no 't_s' column")


def test_unit_hints(tmp_path, turn_data):
    c = _log(turn_data)
    c["gyro_x_deg_s"] = np.degrees(c.pop("gyro_x_rad_s"))
    _reject(tmp_path, turn_data, c, "gyro_x_deg_s", "deg/s")
    c = _log(turn_data)
    for ax in "xyz":
        c[f"accel_{ax}_m_s2"] = c[f"accel_{ax}_m_s2"] / 9.80665  # logged in g
    _reject(tmp_path, turn_data, c, "looks like g units")
    c = _log(turn_data)
    for ax in "xyz":
        c[f"gyro_{ax}_rad_s"] = np.degrees(c[f"gyro_{ax}_rad_s"]) * 50  # a spinning deg/s log
    _reject(tmp_path, turn_data, c, "deg/s")
    # rates written into the increment columns
    inc = _log(turn_data, "increments")
    rates = _log(turn_data, "rates")
    for ax in "xyz":
        inc[f"dv_{ax}_m_s"] = rates[f"accel_{ax}_m_s2"][1:]
    _reject(tmp_path, turn_data, inc, "look like rates")
    c = _log(turn_data)
    for ax in "xyz":
        c[f"accel_{ax}_m_s2"] = c[f"accel_{ax}_m_s2"] * 30  # median 294 m/s^2
    _reject(tmp_path, turn_data, c, "median specific force", "implausible")
    c = _log(turn_data)
    c["gyro_x_rad_s"][::500] = 20.0  # 0.2 % of the rows spin at 20 rad/s
    _reject(tmp_path, turn_data, c, "99.9th percentile rate 20")


def test_count_shortcuts_agree_with_the_order_statistics():
    # The input checks decide "median in [lo, hi]" and "99.9th percentile
    # ≤ 10" from counts; the decision must be np.median's / np.percentile's
    # wherever it claims certainty, including ties and thresholds on values.
    from insloop.replay import _median_within

    rng = np.random.default_rng(7)
    for trial in range(400):
        n = int(rng.integers(1, 40))
        x = rng.integers(0, 6, n).astype(float) if trial % 2 else rng.normal(size=n)
        lo, hi = np.sort(rng.choice(np.concatenate([x, rng.normal(size=2)]), 2))
        if _median_within(x, lo, hi):
            assert lo <= np.median(x) <= hi, (x, lo, hi)
    # Both middle order statistics inside: the count test must say so.
    x = np.array([1.0, 2.0, 3.0, 4.0])
    assert _median_within(x, 2.0, 3.0) and not _median_within(x, 2.5, 3.0)


def test_bad_files_of_other_formats(tmp_path, turn_data):
    p = tmp_path / "imu.npz"
    np.savez(p, t_s=np.arange(5.0), gyro_x_rad_s=np.zeros((5, 2)))
    with pytest.raises(InputError, match="shape"):
        insloop.replay(p, turn_data.init)
    p = tmp_path / "imu.txt"
    p.write_text("t_s\n")
    with pytest.raises(InputError, match="unknown file type"):
        insloop.replay(p, turn_data.init)
    p = tmp_path / "imu.parquet"
    p.write_bytes(b"not parquet")
    with pytest.raises(InputError, match="not a readable Parquet"):
        insloop.replay(p, turn_data.init)
    p = tmp_path / "empty.csv"
    p.write_text("")
    with pytest.raises(InputError, match="empty"):
        insloop.replay(p, turn_data.init)
    with pytest.raises(FileNotFoundError):
        insloop.replay(tmp_path / "nope.csv", turn_data.init)


def test_bad_init(tmp_path, turn_data):
    good = dict(turn_data.init)
    with pytest.raises(ConfigError, match="unknown key 'lat'"):
        insloop.replay(turn_data.imu(), {**good, "lat": 1.0})
    bad = dict(good)
    del bad["roll_deg"]
    with pytest.raises(ConfigError, match="missing key 'roll_deg'"):
        insloop.replay(turn_data.imu(), bad)
    with pytest.raises(ConfigError, match="'alt_m' must be a number"):
        insloop.replay(turn_data.imu(), {**good, "alt_m": "high"})
    with pytest.raises(ConfigError, match="'lat_deg' = 95.0 is out of range"):
        insloop.replay(turn_data.imu(), {**good, "lat_deg": 95.0})
    p = tmp_path / "init.toml"
    p.write_text("lat_deg = = 3\n")
    with pytest.raises(ConfigError, match="init.toml: not valid TOML"):
        insloop.replay(turn_data.imu(), p)
    with pytest.raises(InputError, match="must equal the initial-state t_s"):
        insloop.replay(turn_data.imu("rates"), {**good, "t_s": 5.0})


def test_bad_options_and_truth(turn_data):
    with pytest.raises(ConfigError, match="algorithm: 'rk4'"):
        insloop.replay(turn_data.imu(), turn_data.init, algorithm="rk4")
    with pytest.raises(ConfigError, match="earth: 'mars'"):
        insloop.replay(turn_data.imu(), turn_data.init, earth="mars")
    truth = turn_data.truth()
    del truth["pitch_deg"]
    with pytest.raises(InputError, match="lacks column.*pitch_deg"):
        insloop.replay(turn_data.imu(), turn_data.init, truth=truth)
    df = pd.DataFrame(turn_data.imu())
    assert insloop.replay(df, turn_data.init).dataset.sizes["t_s"] == len(df) + 1


def test_more_bad_logs(tmp_path, turn_data):
    c = _log(turn_data)
    c["gyro_y_rad_s"][40] = 1e6  # one corrupted sample
    _reject(
        tmp_path, turn_data, c, "line 42", "gyro_x_rad_s..gyro_z_rad_s", "beyond any IMU's range"
    )
    c = _log(turn_data)
    c["t_s"] = c["t_s"] * 1e3  # milliseconds
    _reject(tmp_path, turn_data, c, "t_s in milliseconds")
    path = _write_csv(tmp_path, _log(turn_data))
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0] + ",t_s", *(ln + ",0" for ln in lines[1:])]) + "\n")
    with pytest.raises(InputError, match="line 1: column.*t_s appear more than once"):
        insloop.replay(path, turn_data.init)
    lines.insert(5, "")  # a blank line is reported where it is
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match="line 6, column 't_s': empty"):
        insloop.replay(path, turn_data.init)
    with pytest.raises(InputError, match="columns differ in length"):
        insloop.replay({**_log(turn_data), "t_s": np.arange(3.0)}, turn_data.init)


def test_first_increment_interval_must_start_at_init(turn_data):
    # Increments row 0 covers (t_init, t_0]; an init time far before it would
    # integrate 10 ms of Δθ, Δv over 100 s.
    with pytest.raises(InputError, match="first increment row"):
        insloop.replay(turn_data.imu(), {**turn_data.init, "t_s": -100.0})


def test_divergence_is_a_status_and_keeps_the_past(turn_data):
    # Below the file checks (which reject such rows): the core stops at the
    # first non-finite state and returns what came before, with the reason.
    imu = turn_data.imu("increments")
    a = np.column_stack([imu[f"dtheta_{x}_rad"] for x in "xyz"])
    b = np.column_stack([imu[f"dv_{x}_m_s"] for x in "xyz"])
    b[1500, 0] = 1e300
    init = [
        np.radians(55.0),
        np.radians(37.0),
        500.0,
        *turn_data.nav[0, 3:6],
        *np.radians(turn_data.nav[0, 6:]),
    ]
    out = insloop._core.run_ins(np.ascontiguousarray(imu["t_s"]), a, b, "increments", init, 0.0)
    assert out["status"].startswith("diverged at t = 15.01 s")
    assert out["diverged_t_s"] == pytest.approx(15.01)
    assert out["t_s"].size == 1501 and np.isfinite(out["lat_rad"]).all()


def test_angles_are_in_contract_ranges(turn_data):
    # A 360° turn: headings stay in [0, 360), roll in (-180, 180].
    spec = {
        "start": {"lat_deg": 10.0, "lon_deg": 179.998, "speed_m_s": 50.0, "heading_deg": 90.0},
        "segment": [
            {"kind": "hold", "duration_s": 20.0},
            {"kind": "turn", "duration_s": 100.0, "bank_deg": 30.0},
        ],
    }
    d = insloop.generate_trajectory(spec, 50.0)
    ds = insloop.replay(d.imu(), d.init, truth=d.truth()).dataset
    for v in ("ins_heading_deg", "true_heading_deg"):
        assert (ds[v].values >= 0).all() and (ds[v].values < 360).all(), v
    for v in ("ins_lon_deg", "true_lon_deg"):
        assert (ds[v].values > -180).all() and (ds[v].values <= 180).all(), v
    assert (ds.ins_lon_deg.values < 0).any()  # the flight crossed the antimeridian
    assert np.abs(ds.err_east_m.values).max() < 0.1  # and the errors did not notice

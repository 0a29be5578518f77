"""ArduPilot DataFlash (.bin) → insloop streams (read with pymavlink's DFReader).

Message and field names, units and frames follow ArduPilot's log message
documentation (the ``@LoggerMessage``/``@Field`` blocks of the LogStructure.h
files, published as "Onboard Message Log Messages"); docs/arch-logs.md lists
each mapping with its source. DFReader applies the format multipliers
(``L`` = 1e-7 deg, ``c``/``e`` = 0.01, …), so values arrive in the units below.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np

from ..errors import InputError
from .common import RawLog, Stream, check_times, require
from .frames import ned_to_enu_velocity

US = 1e-6
TYPES = [
    "IMU",
    "IMU2",
    "IMU3",
    "ATT",
    "AHR2",
    "AHRS2",
    "POS",
    "XKF1",
    "GPS",
    "GPA",
    "BARO",
    "MAG",
    "ARSP",
]


def _read(path: Path) -> tuple[dict[str, list[dict]], float]:
    require("pymavlink", "pymavlink", "ArduPilot DataFlash logs")
    from pymavlink import DFReader

    err = io.StringIO()
    msgs: dict[str, list[dict]] = {}
    last = 0.0
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            r = DFReader.DFReader_binary(str(path), zero_time_base=False)
        except Exception as exc:
            raise InputError(f"{path}: not a readable DataFlash log ({exc})") from None
        if not r.formats or len(r.formats) <= 1:
            raise InputError(f"{path}: not a DataFlash log (no FMT messages found)")
        while True:
            try:
                m = r.recv_match(type=TYPES)
            except Exception as exc:
                raise InputError(
                    f"{path}: corrupt DataFlash data after t = {last:.6f} s ({exc})"
                ) from None
            if m is None:
                break
            d = m.to_dict()
            if "TimeUS" in d:
                last = d["TimeUS"] * US
            msgs.setdefault(m.get_type(), []).append(d)
        left = r.data_len - r.offset
    text = err.getvalue()
    if "Skipped" in text or "Failed to parse" in text:
        raise InputError(
            f"{path}: corrupt DataFlash data ({text.strip().splitlines()[0]}); "
            f"the last good message before it is at t = {last:.6f} s"
        )
    if left > 0:
        raise InputError(
            f"{path}: the log is truncated: {left} byte(s) of an incomplete message after t = {last:.6f} s"
        )
    return msgs, last


def _arr(rows: list[dict], key: str) -> np.ndarray:
    return np.array([r[key] for r in rows], dtype=np.float64)


def _t(rows: list[dict]) -> np.ndarray:
    return _arr(rows, "TimeUS") * US


def _instance(rows: list[dict], key: str = "I") -> dict[int, list[dict]]:
    out: dict[int, list[dict]] = {}
    for r in rows:
        out.setdefault(int(r.get(key, 0)), []).append(r)
    return out


def _first(msgs: dict, name: str, key: str = "I") -> list[dict] | None:
    rows = msgs.get(name)
    if not rows:
        return None
    inst = _instance(rows, key)
    return inst[min(inst)]


def read(path: Path, instance: int | None = None) -> RawLog:
    src = str(path)
    msgs, _ = _read(path)
    notes: list[str] = []
    # ---- IMU: one IMU message type with an instance field I (ArduPilot ≥ 4.0),
    # or IMU, IMU2, IMU3 (older logs).
    imus: dict[int, list[dict]] = {}
    if msgs.get("IMU") and "I" in msgs["IMU"][0]:
        imus = _instance(msgs["IMU"])
    else:
        for i, name in enumerate(("IMU", "IMU2", "IMU3")):
            if msgs.get(name):
                imus[i] = msgs[name]
    if not imus:
        raise InputError(f"{src}: no IMU message (IMU, IMU2) in the log")
    if instance is None:
        if len(imus) > 1:
            raise InputError(
                f"{src}: IMU has {len(imus)} instances ({', '.join(map(str, sorted(imus)))}); "
                "choose one with --instance"
            )
        instance = next(iter(imus))
    if instance not in imus:
        raise InputError(
            f"{src}: IMU: no instance {instance} (instances: {', '.join(map(str, sorted(imus)))})"
        )
    rows = imus[instance]
    # IMU: GyrX..GyrZ rad/s, AccX..AccZ m/s² (FRD body axes), T °C, TimeUS µs.
    cols = {f"gyro_{a}_rad_s": _arr(rows, f"Gyr{a.upper()}") for a in "xyz"}
    cols.update({f"accel_{a}_m_s2": _arr(rows, f"Acc{a.upper()}") for a in "xyz"})
    if "T" in rows[0]:
        cols["imu_temp_c"] = _arr(rows, "T")
        notes.append(f"imu_temp_c from IMU.T of instance {instance}")
    imu = Stream(f"IMU instance {instance}", _t(rows), cols)
    check_times(src, imu)
    # ---- the autopilot's estimate: attitude ATT (deg; AHR2 if no ATT),
    # position POS (Lat/Lng deg, Alt m AMSL), velocity XKF1 (VN, VE, VD m/s NED).
    att = pos = vel = None
    rows = msgs.get("ATT") or msgs.get("AHR2") or msgs.get("AHRS2")
    if rows:
        name = "ATT" if msgs.get("ATT") else "AHR2"
        att = Stream(
            name,
            _t(rows),
            {
                "heading_deg": _arr(rows, "Yaw") % 360.0,
                "pitch_deg": _arr(rows, "Pitch"),
                "roll_deg": _arr(rows, "Roll"),
            },
        )
        check_times(src, att)
    rows = msgs.get("POS")
    if rows:
        pos = Stream(
            "POS",
            _t(rows),
            {
                "lat_deg": _arr(rows, "Lat"),
                "lon_deg": _arr(rows, "Lng"),
                "alt_m": _arr(rows, "Alt"),
            },
        )
        check_times(src, pos)
    rows = _first(msgs, "XKF1", "C")
    if rows:
        e, n, u = ned_to_enu_velocity(_arr(rows, "VN"), _arr(rows, "VE"), _arr(rows, "VD"))
        vel = Stream("XKF1", _t(rows), {"v_east_m_s": e, "v_north_m_s": n, "v_up_m_s": u})
        check_times(src, vel)
    # ---- GNSS: GPS Status ≥ 3 (3-D fix), Lat/Lng deg, Alt m AMSL, Spd m/s
    # ground speed, GCrs deg course over ground, VZ m/s vertical speed (down
    # positive, NED); GPA HAcc/VAcc (m) and SAcc (m/s) where logged.
    gnss = None
    rows = _first(msgs, "GPS")
    if rows:
        fix = _arr(rows, "Status") >= 3
        spd, crs = _arr(rows, "Spd"), np.radians(_arr(rows, "GCrs"))
        vn, ve = spd * np.cos(crs), spd * np.sin(crs)
        e, n, u = ned_to_enu_velocity(vn, ve, _arr(rows, "VZ"))
        g = {
            "lat_deg": _arr(rows, "Lat"),
            "lon_deg": _arr(rows, "Lng"),
            "alt_m": _arr(rows, "Alt"),
            "v_east_m_s": e,
            "v_north_m_s": n,
            "v_up_m_s": u,
        }
        t = _t(rows)
        gpa = _first(msgs, "GPA")
        if gpa and len(gpa) == len(rows):
            g["pos_sd_east_m"] = g["pos_sd_north_m"] = _arr(gpa, "HAcc")
            g["pos_sd_up_m"] = _arr(gpa, "VAcc")
            g["vel_sd_m_s"] = _arr(gpa, "SAcc")
        gnss = Stream("GPS", t[fix], {k: v[fix] for k, v in g.items()})
        if gnss.t_s.size == 0:
            gnss = None
        else:
            check_times(src, gnss)
    # ---- baro: BARO Alt (m, relative to the boot level), Press (Pa).
    baro = None
    rows = _first(msgs, "BARO")
    if rows:
        baro = Stream(
            "BARO", _t(rows), {"baro_alt_m": _arr(rows, "Alt"), "pressure_pa": _arr(rows, "Press")}
        )
        check_times(src, baro)
        notes.append("baro_alt_m is ArduPilot's BARO.Alt: relative to the level at boot, not AMSL")
    mag = None
    rows = _first(msgs, "MAG")
    if rows:
        # MAG: MagX..MagZ in milligauss, body axes.
        mag = Stream(
            "MAG", _t(rows), {f"mag_{a}_gauss": _arr(rows, f"Mag{a.upper()}") * 1e-3 for a in "xyz"}
        )
    airspeed = None
    rows = _first(msgs, "ARSP")
    if rows:
        airspeed = Stream("ARSP", _t(rows), {"airspeed_meas_m_s": _arr(rows, "Airspeed")})
    return RawLog(
        source=src,
        fmt="dataflash",
        imu=imu,
        imu_kind="rates",
        attitude=att,
        velocity=vel,
        position=pos,
        local=None,
        gnss=gnss,
        baro=baro,
        mag=mag,
        airspeed=airspeed,
        alt_datum="AMSL",
        notes=notes,
    )

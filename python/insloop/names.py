"""The public names of result variables, IMU-file columns and initial-state keys.

DESIGN.md §8 fixes these names: users' scripts rely on them. Each result
variable carries its unit and a description into the dataset attributes.
"""

from __future__ import annotations

from . import _core

# The core's channel registry (crates/insloop-core/src/sim/channels.rs): the
# closed loop's recorded channels in row order, then the per-run statistics.
# Units and long names live there only.
CHANNELS: list[dict[str, str]] = list(_core.channels())

# name -> (units, long description)
VARIABLES: dict[str, tuple[str, str]] = {c["name"]: (c["unit"], c["long_name"]) for c in CHANNELS}

# name -> group ("truth", "sins", "error", "sensor_error", "thermal_error",
# "temperature", "environment", "control", "command", "air_data", "statistic")
GROUPS: dict[str, str] = {c["name"]: c["group"] for c in CHANNELS}


def in_group(*groups: str) -> list[str]:
    """Names of the registry's channels in any of `groups`, in registry order."""
    return [c["name"] for c in CHANNELS if c["group"] in groups]


TRUTH_VARS = [v for v in in_group("truth") if v.startswith("true_")]
INS_VARS = in_group("sins")
ERR_VARS = in_group("error")

# The nine navigation quantities in the order the core uses:
# lat, lon, alt, v_e, v_n, v_u, heading, pitch, roll.
NAV_SUFFIXES = [
    "lat_deg",
    "lon_deg",
    "alt_m",
    "v_east_m_s",
    "v_north_m_s",
    "v_up_m_s",
    "heading_deg",
    "pitch_deg",
    "roll_deg",
]
# The nine error channels in the core's order (NavError::row_deg).
ERR_NAMES = ERR_VARS

# Initial-state keys (CLI --init FILE.toml, or a dict in Python).
INIT_KEYS = ["t_s", *NAV_SUFFIXES]

# IMU-file columns.
RATE_COLUMNS = [
    "gyro_x_rad_s",
    "gyro_y_rad_s",
    "gyro_z_rad_s",
    "accel_x_m_s2",
    "accel_y_m_s2",
    "accel_z_m_s2",
]
INCREMENT_COLUMNS = [
    "dtheta_x_rad",
    "dtheta_y_rad",
    "dtheta_z_rad",
    "dv_x_m_s",
    "dv_y_m_s",
    "dv_z_m_s",
]

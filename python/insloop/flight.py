"""Flight models: ISA atmosphere, Dryden turbulence and trim.

A flight with truth navigation is a scenario with ``[navigation] source =
"truth"`` flown by :func:`insloop.run`.

Thin wrappers over the Rust core (``insloop._core``); all time stepping is in Rust.
Units are in the names: ``alt_m``, ``airspeed_m_s``, ``temperature_offset_k``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from .errors import InputError

__all__ = [
    "dryden_params",
    "dryden_series",
    "flight_config_default",
    "isa",
    "trim",
]


def isa(alt_m: Any, temperature_offset_k: float = 0.0) -> dict[str, Any]:
    """U.S. Standard Atmosphere 1976 (−5 … 47 km geopotential) at geometric altitude(s) ``alt_m``.

    Returns ``temperature_k``, ``pressure_pa``, ``density_kg_m3`` and
    ``speed_of_sound_m_s``: arrays for array input, floats for a scalar. The
    temperature offset shifts the temperature at constant pressure (ISA + ΔT).
    """
    a = np.asarray(alt_m, dtype=np.float64)
    if a.ndim > 1:
        raise InputError(f"alt_m must be a scalar or 1-D, got shape {a.shape}")
    out = _core.isa(np.ascontiguousarray(np.atleast_1d(a)), float(temperature_offset_k))
    if a.ndim == 0:
        return {k: float(v[0]) for k, v in out.items()}
    return out


def dryden_params(
    alt_m: float,
    severity: str = "moderate",
    w20_m_s: float | None = None,
    wingspan_m: float = 2.8956,
) -> dict[str, float]:
    """MIL-F-8785C Dryden intensities (``sigma_*``) and scales (``l_*_m``) at ``alt_m`` above ground.

    Low-altitude model below 1000 ft, medium/high-altitude (exceedance curves,
    L = 1750 ft) above 2000 ft, linear in height between.
    """
    return _core.dryden_params(float(alt_m), severity, w20_m_s, float(wingspan_m))


def dryden_series(
    n: int,
    dt_s: float,
    airspeed_m_s: float,
    alt_m: float,
    severity: str = "moderate",
    w20_m_s: float | None = None,
    wingspan_m: float = 2.8956,
    seed: int = 0,
    run: int = 0,
) -> dict[str, Any]:
    """``n`` steps of Dryden gusts (body axes) at constant height and airspeed.

    Keys ``u_m_s``, ``v_m_s``, ``w_m_s``, ``p_rad_s``, ``q_rad_s``, ``r_rad_s`` and
    ``params`` (the MIL-F-8785C parameters used).
    """
    if n < 0:
        raise InputError("n must be ≥ 0")
    return _core.dryden_series(
        int(n),
        float(dt_s),
        float(airspeed_m_s),
        float(alt_m),
        severity,
        w20_m_s,
        float(wingspan_m),
        int(seed),
        int(run),
    )


def trim(
    airspeed_m_s: float = 25.0,
    alt_m: float = 300.0,
    lat_deg: float = 55.75,
    heading_deg: float = 0.0,
    airframe: str = "aerosonde",
    earth: str = "krasovsky",
    temperature_offset_k: float = 0.0,
) -> dict[str, float]:
    """Trim for wings-level flight on the rotating ellipsoid (still air).

    ``airframe`` is ``"aerosonde"`` or the path of an airframe TOML file.
    """
    return _core.trim(
        float(airspeed_m_s),
        float(alt_m),
        float(lat_deg),
        float(heading_deg),
        airframe,
        earth,
        float(temperature_offset_k),
    )


def flight_config_default() -> str:
    """The default flight configuration as TOML text (every key, with its default)."""
    return _core.flight_config_default()

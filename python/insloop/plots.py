"""Figures of results: the thesis comparisons (truth vs SINS and SINS error
for velocity, altitude, pitch, heading, roll, latitude, longitude), the ground
track, wind and temperature histories.

Every function takes ``{label: Result}`` (one entry per experiment, e.g.
"no compensation" / "with compensation") and returns a matplotlib Figure; the
Agg backend is used so nothing opens a window.
"""

from __future__ import annotations

from collections.abc import Iterator

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .result import Result  # noqa: E402

# (title, truth var, SINS var, error var, unit label)
THESIS_QUANTITIES = [
    ("Velocity east", "true_v_east_m_s", "ins_v_east_m_s", "err_v_east_m_s", "m/s"),
    ("Velocity north", "true_v_north_m_s", "ins_v_north_m_s", "err_v_north_m_s", "m/s"),
    ("Altitude", "true_alt_m", "ins_alt_m", "err_up_m", "m"),
    ("Pitch", "true_pitch_deg", "ins_pitch_deg", "err_pitch_deg", "deg"),
    ("Heading", "true_heading_deg", "ins_heading_deg", "err_heading_deg", "deg"),
    ("Roll", "true_roll_deg", "ins_roll_deg", "err_roll_deg", "deg"),
    ("Latitude", "true_lat_deg", "ins_lat_deg", "err_north_m", "deg"),
    ("Longitude", "true_lon_deg", "ins_lon_deg", "err_east_m", "deg"),
]

_COLORS = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown"]


def _t_min(res: Result) -> np.ndarray:
    return res.dataset.t_s.values / 60.0


def quantity_figure(
    results: dict[str, Result], title: str, true_var: str, ins_var: str, err_var: str, unit: str
):
    """Top: truth and SINS; bottom: SINS − truth, for every experiment."""
    fig, (top, bot) = plt.subplots(2, 1, figsize=(8, 5.2), sharex=True, constrained_layout=True)
    for i, (label, res) in enumerate(results.items()):
        ds, t, c = res.dataset, _t_min(res), _COLORS[i % len(_COLORS)]
        if true_var in ds and i == 0:
            top.plot(t, ds[true_var].values, color="k", lw=1.2, label="truth")
        elif true_var in ds:
            top.plot(t, ds[true_var].values, color="k", lw=0.8, ls=":", label=f"truth ({label})")
        if ins_var in ds:
            top.plot(t, ds[ins_var].values, color=c, lw=0.9, ls="--", label=f"SINS, {label}")
        if err_var in ds:
            bot.plot(t, ds[err_var].values, color=c, lw=0.9, label=label)
    top.set_title(title)
    top.set_ylabel(unit)
    top.legend(fontsize=8, loc="best")
    top.grid(alpha=0.3)
    err_unit = results and next(iter(results.values())).dataset.get(err_var)
    bot.set_ylabel(
        f"error [{err_unit.attrs.get('units', '')}]" if err_unit is not None else "error"
    )
    bot.set_xlabel("time [min]")
    bot.axhline(0.0, color="k", lw=0.5)
    bot.grid(alpha=0.3)
    bot.legend(fontsize=8, loc="best")
    return fig


def ground_track(results: dict[str, Result]):
    """North vs east offset from the start, truth and SINS."""
    fig, ax = plt.subplots(figsize=(6.5, 6), constrained_layout=True)
    for i, (label, res) in enumerate(results.items()):
        ds, c = res.dataset, _COLORS[i % len(_COLORS)]
        lat0, lon0 = np.radians(ds.true_lat_deg.values[0]), np.radians(ds.true_lon_deg.values[0])
        r = 6.371e6
        for prefix, ls, name in (("true", "-", "truth"), ("ins", "--", "SINS")):
            if f"{prefix}_lat_deg" not in ds:
                continue
            n = (np.radians(ds[f"{prefix}_lat_deg"].values) - lat0) * r
            e = (np.radians(ds[f"{prefix}_lon_deg"].values) - lon0) * r * np.cos(lat0)
            ax.plot(
                e / 1e3,
                n / 1e3,
                ls=ls,
                color="k" if prefix == "true" else c,
                lw=1.0,
                label=f"{name}, {label}",
            )
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Ground track")
    return fig


def histories(results: dict[str, Result], names: list[tuple[str, str]], title: str):
    """Time histories of the given (variable, label) pairs where present; None if none is."""
    present = [(v, lab) for v, lab in names if any(v in r.dataset for r in results.values())]
    if not present:
        return None
    fig, ax = plt.subplots(figsize=(8, 3.4), constrained_layout=True)
    for i, (label, res) in enumerate(results.items()):
        for j, (v, lab) in enumerate(present):
            if v in res.dataset:
                ax.plot(
                    _t_min(res),
                    res.dataset[v].values,
                    lw=0.8,
                    color=_COLORS[(i * len(present) + j) % len(_COLORS)],
                    label=f"{lab}, {label}",
                )
    ax.set_title(title)
    ax.set_xlabel("time [min]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


# (title, error var, filter 1-sigma var, unit label) of the aided runs.
FILTER_ERRORS = [
    ("East position error", "err_east_m", "sd_east_m", "m"),
    ("North position error", "err_north_m", "sd_north_m", "m"),
    ("Up position error", "err_up_m", "sd_up_m", "m"),
    ("East velocity error", "err_v_east_m_s", "sd_v_east_m_s", "m/s"),
    ("North velocity error", "err_v_north_m_s", "sd_v_north_m_s", "m/s"),
    ("Heading error", "err_heading_deg", "sd_heading_deg", "deg"),
]


def _outages(res: Result) -> list[tuple[float, float]]:
    """Windows (min) in which the GNSS had no fix (gnss_ok == 0 after the first fix)."""
    ds = res.dataset
    if "gnss_ok" not in ds:
        return []
    ok = ds.gnss_ok.values > 0.5
    t = _t_min(res)
    if not ok.any():
        return []
    first = int(np.argmax(ok))
    out, start = [], None
    for k in range(first, t.size):
        if not ok[k] and start is None:
            start = t[k]
        elif ok[k] and start is not None:
            out.append((start, t[k]))
            start = None
    if start is not None:
        out.append((start, t[-1]))
    return out


def filter_error_figure(results: dict[str, Result], title: str, ev: str, sv: str, unit: str):
    """The true error with the filter's ±3σ envelope, GNSS outages shaded."""
    fig, ax = plt.subplots(figsize=(8, 3.4), constrained_layout=True)
    for i, (label, res) in enumerate(results.items()):
        ds = res.dataset
        if ev not in ds or sv not in ds:
            continue
        c = _COLORS[i % len(_COLORS)]
        t = _t_min(res)
        ax.plot(t, ds[ev].values, lw=0.8, color=c, label=f"error, {label}")
        ax.fill_between(
            t, -3 * ds[sv].values, 3 * ds[sv].values, color=c, alpha=0.15, label=f"±3σ, {label}"
        )
        for j, (a, b) in enumerate(_outages(res)):
            ax.axvspan(
                a, b, color="grey", alpha=0.2, label="GNSS outage" if (i == 0 and j == 0) else None
            )
    ax.set_title(f"{title} [{unit}]")
    ax.set_xlabel("time [min]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def innovations_figure(results: dict[str, Result]):
    """Normalised innovations squared of the GNSS (6 dof), baro and magnetometer (1 dof) updates."""
    fig, ax = plt.subplots(figsize=(8, 3.4), constrained_layout=True)
    for i, (label, res) in enumerate(results.items()):
        ds = res.dataset
        for j, (v, dof) in enumerate((("nis_gnss", 6), ("nis_baro", 1), ("nis_mag", 1))):
            if v in ds:
                x = ds[v].values
                ok = np.isfinite(x)
                if ok.any():
                    ax.plot(
                        _t_min(res)[ok],
                        x[ok],
                        ".",
                        ms=2,
                        color=_COLORS[(3 * i + j) % len(_COLORS)],
                        label=f"{v} ({dof} dof, mean {np.mean(x[ok]):.2f}), {label}",
                    )
    ax.set_yscale("log")
    ax.set_title("Normalised innovation squared (expected mean = dof)")
    ax.set_xlabel("time [min]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def all_figures(results: dict[str, Result]) -> Iterator[tuple[str, object]]:
    """(caption, figure) for every figure the data supports, one at a time: the
    report embeds and closes each before the next is drawn (an aided run has
    more than twenty, and pyplot keeps every open figure alive)."""
    for title, tv, iv, ev, unit in THESIS_QUANTITIES:
        if any(iv in r.dataset for r in results.values()):
            yield (title, quantity_figure(results, title, tv, iv, ev, unit))
    if all("true_lat_deg" in r.dataset for r in results.values()):
        yield ("Ground track", ground_track(results))
    wind = histories(
        results,
        [("wind_east_m_s", "east"), ("wind_north_m_s", "north"), ("wind_up_m_s", "up")],
        "Wind [m/s]",
    )
    if wind is not None:
        yield ("Wind", wind)
    temp = histories(
        results,
        [("imu_temp_c", "IMU"), ("imu_temp_meas_c", "sensor reading")],
        "IMU temperature [°C]",
    )
    if temp is not None:
        yield ("IMU temperature", temp)
    if any("sd_east_m" in r.dataset for r in results.values()):
        for title, ev, sv, unit in FILTER_ERRORS:
            if any(ev in r.dataset and sv in r.dataset for r in results.values()):
                yield (
                    f"{title} and the filter's ±3σ",
                    filter_error_figure(results, title, ev, sv, unit),
                )
        if any("nis_gnss" in r.dataset for r in results.values()):
            yield ("Normalised innovations", innovations_figure(results))

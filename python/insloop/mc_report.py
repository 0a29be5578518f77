"""Figures and the HTML report of a Monte Carlo statistics dataset
(``insloop.monte_carlo``): error envelopes (mean ± 1σ and ± 3σ) over time for
position, velocity and attitude, histograms of the final errors, and the
final horizontal scatter with its CEP50/CEP95 circles."""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from . import __version__  # noqa: E402

ENVELOPES = [
    ("err_east_m", "position error east", "m"),
    ("err_north_m", "position error north", "m"),
    ("err_up_m", "position error up", "m"),
    ("err_v_east_m_s", "velocity error east", "m/s"),
    ("err_v_north_m_s", "velocity error north", "m/s"),
    ("err_heading_deg", "heading error", "deg"),
    ("err_pitch_deg", "pitch error", "deg"),
    ("err_roll_deg", "roll error", "deg"),
]


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def envelope_figure(ds: xr.Dataset, var: str, title: str, unit: str):
    t = ds.t_s.values / 60.0
    m, s = ds[f"{var}_mean"].values, ds[f"{var}_std"].values
    fig, ax = plt.subplots(figsize=(7.5, 3.2), constrained_layout=True)
    ax.fill_between(t, m - 3 * s, m + 3 * s, color="tab:blue", alpha=0.15, label="mean ± 3σ")
    ax.fill_between(t, m - s, m + s, color="tab:blue", alpha=0.35, label="mean ± 1σ")
    ax.plot(t, m, color="tab:blue", lw=1.0, label="mean")
    if f"{var}_p95" in ds:
        ax.plot(
            t, ds[f"{var}_p95"].values, color="tab:red", lw=0.8, ls="--", label="95th percentile"
        )
    ax.set_title(f"{title} over {ds.attrs.get('runs_ok', '?')} runs")
    ax.set_xlabel("time [min]")
    ax.set_ylabel(unit)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def final_histograms(ds: xr.Dataset):
    names = [v for v, _, _ in ENVELOPES if f"{v}_final" in ds]
    if not names:
        return None
    cols = 3
    rows = -(-len(names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(9, 2.6 * rows), constrained_layout=True)
    for ax, v in zip(np.ravel(axes), names, strict=False):
        x = ds[f"{v}_final"].values
        ax.hist(x[np.isfinite(x)], bins=min(30, max(5, x.size // 5)), color="tab:blue", alpha=0.8)
        ax.set_title(f"final {v}", fontsize=9)
        ax.grid(alpha=0.3)
    for ax in np.ravel(axes)[len(names) :]:
        ax.axis("off")
    return fig


def cep_figure(ds: xr.Dataset):
    if "err_east_m_final" not in ds or "err_north_m_final" not in ds:
        return None
    e, n = ds.err_east_m_final.values, ds.err_north_m_final.values
    fig, ax = plt.subplots(figsize=(5.5, 5.5), constrained_layout=True)
    ax.scatter(e, n, s=8, color="tab:blue", alpha=0.7, label="final error of each run")
    th = np.linspace(0, 2 * np.pi, 200)
    for key, color in (("cep50_m", "tab:green"), ("cep95_m", "tab:red")):
        if key in ds:
            r = float(ds[key].values[-1])
            ax.plot(
                r * np.cos(th), r * np.sin(th), color=color, label=f"{key[:5].upper()} = {r:.4g} m"
            )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Final horizontal error")
    return fig


def sensor_stats_table(ds: xr.Dataset) -> str:
    """The thesis-style table (MO non-thermal, POST range of the temperature
    part, SIGMA of 1-s means) averaged over runs, as HTML rows; '' if absent."""
    rows = []
    for sensor, unit in (("accel", "m_s2"), ("gyro", "rad_s")):
        for stat in ("post", "sigma", "mo"):
            cells = []
            for ax in "xyz":
                name = f"stat_{sensor}_{stat}_{ax}_{unit}"
                if f"{name}_mean" not in ds:
                    return ""
                m, s = float(ds[f"{name}_mean"].values[-1]), float(ds[f"{name}_std"].values[-1])
                cells.append(f"{m:.4g} ± {s:.2g}")
            rows.append(
                f"<tr><td>{sensor} {stat.upper()} [{unit.replace('_', '/')}]</td>"
                + "".join(f"<td>{html.escape(c)}</td>" for c in cells)
                + "</tr>"
            )
    head = "<tr><td></td><td>x</td><td>y</td><td>z</td></tr>"
    return head + "".join(rows)


def write_mc_report(ds: xr.Dataset, path: str | Path, title: str = "insloop Monte Carlo") -> Path:
    """Self-contained HTML report of a Monte Carlo dataset."""
    path = Path(path)
    a = ds.attrs
    rows = [
        ("runs", f"{a.get('runs_ok')} ok, {a.get('runs_failed')} failed of {a.get('runs_total')}"),
        ("failures by kind", str(a.get("failures_by_kind", "none") or "none")),
        ("seed", str(a.get("seed", ""))),
    ]
    for key in ("cep50_m", "cep95_m", "two_drms_m"):
        if key in ds:
            rows.append((f"final {key}", f"{float(ds[key].values[-1]):.4g} m"))
    table = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>" for k, v in rows)
    stats = sensor_stats_table(ds)
    if stats:
        table += (
            "</table><h2>Sensor error statistics, averaged over runs (mean ± σ)</h2><table>" + stats
        )
    figs = []
    for var, what, unit in ENVELOPES:
        if f"{var}_mean" in ds:
            figs.append((what, envelope_figure(ds, var, what, unit)))
    for caption, fig in (("Final errors", final_histograms(ds)), ("CEP", cep_figure(ds))):
        if fig is not None:
            figs.append((caption, fig))
    body = "".join(
        f"<figure><img alt='{html.escape(c)}' src='data:image/png;base64,{_png(f)}'><figcaption>{html.escape(c)}</figcaption></figure>"
        for c, f in figs
    )
    doc = (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>body{{font-family:system-ui,sans-serif;max-width:62rem;margin:2rem auto;padding:0 1rem}}"
        "table{border-collapse:collapse}td{border:1px solid #ccc;padding:.25rem .6rem}img{max-width:100%}</style></head>"
        f"<body><h1>{html.escape(title)}</h1><p>insloop {__version__}</p><table>{table}</table>{body}</body></html>"
    )
    from .atomic import write_text

    return write_text(path, doc)

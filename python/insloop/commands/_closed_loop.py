"""Shared by ``run`` and ``compare``: run scenarios, save, report, summarise."""

from __future__ import annotations

from pathlib import Path
from typing import TextIO

from tqdm import tqdm

from ..report import error_metrics, write_report
from ..sim import Scenario, run
from ..thermal import thesis_table


def run_and_report(
    scs: list[Scenario],
    out: Path,
    title: str | None,
    report: bool,
    stream: TextIO,
    extra_tables: list[tuple[str, str]] | None = None,
    extra_notes: list[str] | None = None,
) -> int:
    results = {}
    for sc in tqdm(scs, desc="flying", unit="run", disable=len(scs) < 2 or None, file=stream):
        res = run(sc)
        results[sc.name] = res
        res.to_netcdf(out / f"{sc.name}.nc")
    width = max(len(n) for n in results)
    print(
        f"{'scenario':<{width}}  {'status':<14}{'horiz. RMS [m]':>15}{'horiz. max [m]':>15}{'alt RMS [m]':>12}{'heading RMS [deg]':>19}",
        file=stream,
    )
    for name, res in results.items():
        m = error_metrics(res)
        print(
            f"{name:<{width}}  {res.status[:14]:<14}{m['err_horizontal_m'][0]:>15.4g}{m['err_horizontal_m'][1]:>15.4g}"
            f"{m['err_up_m'][0]:>12.4g}{m['err_heading_deg'][0]:>19.4g}",
            file=stream,
        )
    notes, extra = list(extra_notes or []), list(extra_tables or [])
    names = list(results)
    comp = [
        n
        for n in names
        if results[n].dataset.attrs.get("scenario_toml", "").find("enabled = true") >= 0
    ]
    if len(names) == 2:
        a, b = (results[n] for n in names)
        ma, mb = error_metrics(a), error_metrics(b)
        for key, what in (
            ("err_horizontal_m", "horizontal position"),
            ("err_v_north_m_s", "north velocity"),
            ("err_heading_deg", "heading"),
        ):
            if key in ma and key in mb and mb[key][0] > 0:
                line = f"{what} error RMS: {names[0]} {ma[key][0]:.4g}, {names[1]} {mb[key][0]:.4g} — ratio {ma[key][0] / mb[key][0]:.2f}× (one pair)"
                notes.append(line)
                print(line, file=stream)
        if comp and len(comp) == 1:
            try:
                # MO as the thesis reads it: the non-thermal systematic part
                # (equal in both columns).
                table = thesis_table(
                    results[[n for n in names if n not in comp][0]].dataset,
                    results[comp[0]].dataset,
                    systematic="non_thermal",
                )
                extra.append(("Sensor error statistics (thesis table)", table.to_frame().to_html()))
                print(table.to_markdown(), file=stream)
            except Exception as exc:  # the table is a bonus; the runs stand
                print(f"(no sensor statistics table: {exc})", file=stream)
    if report:
        by_name = {s.name: s for s in scs}
        tables = {
            n: {k: v for k, v in by_name[n].summary().items() if k != "scenario"} for n in names
        }
        path = write_report(
            results,
            out / "report.html",
            title or f"insloop: {', '.join(names)}",
            extra_tables=extra,
            notes=notes,
            scenarios=tables,
        )
        print(f"report: {path}", file=stream)
    failed = [n for n, r in results.items() if r.status != "ok"]
    return 1 if failed else 0

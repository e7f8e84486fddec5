"""The analysis files of a study directory, rendered from its stored cases (nothing is computed here).

In: the directory, its ``study.json`` content and the stored records.
Out: ``results.nc`` (xarray), ``results.csv``, ``summary.json``,
``report.txt``, ``box_plots.png`` (the paper's Fig. 25, every factor) and
``level_means.png`` (the range analysis), all written atomically, and the
JSON-ready dict that ``railsim study`` prints.
"""

from __future__ import annotations

from pathlib import Path

from railsim.atomic import atomic_write
from railsim.jsonout import dumps
from railsim.studies.analysis import Factor, analyse, scaled_unit, sig
from railsim.studies.responses import response_spec

#: The case number of the nominal vehicle (every factor at its default value), computed beside the design.
NOMINAL_CASE = 0


def factors_of(meta: dict) -> list[Factor]:
    """The factors of a stored study (levels from its content, labels and units from its display data)."""
    display = {d["param"]: d for d in meta.get("display", [])}
    return [
        Factor(
            param=f["param"],
            levels=f["levels"],
            label=display.get(f["param"], {}).get("label"),
            unit=display.get(f["param"], {}).get("unit"),
        )
        for f in meta["study"]["factors"]
    ]


def render_report(out: str | Path, meta: dict, records: list[dict]) -> dict:
    """Analyse the stored records of ``out`` and write the analysis files; returns the command's JSON."""
    from railsim.studies.plots import plot_box_plots, plot_level_means

    out = Path(out)
    factors = factors_of(meta)
    response = response_spec(meta["study"])
    best = response.best_phrase()
    design = [r for r in records if r["case"] != NOMINAL_CASE]
    nominal_rec = next((r for r in records if r["case"] == NOMINAL_CASE), None)
    nominal = nominal_rec["response"] if nominal_rec and nominal_rec["status"] == "ok" else None
    result = {
        "study": meta.get("name") or meta.get("source"),
        "design": meta["study"]["design"],
        "response": meta["study"]["response"],
        "response_name": response.name,
        "unit": response.unit,
        "best": response.best,
        "best_means": best,
        "cases": [{k: r.get(k) for k in ("case", "levels", "params", "response", "status", "error")} for r in design],
        "nominal": None if nominal_rec is None else {k: nominal_rec.get(k) for k in ("response", "status", "error")},
        "variation_range": None,
        "variation_range_nominal": None,
        "files": [],
    }
    ok = [r for r in design if r["status"] == "ok"]
    if not ok:
        result["text"] = f"{len(design)} case(s) stored, none finished ok: nothing to analyse"
        return result
    analysis = analyse(design, factors, nominal=nominal, maximize=response.maximize)
    summary = analysis.summary()
    result.update(
        variation_range=summary["variation_range"],
        variation_range_nominal=summary["variation_range_nominal"],
        analysis=summary,
    )
    title = f"{result['study']}: {response.name} ({best})"
    files = [
        analysis.save_netcdf(out / "results.nc"),
        analysis.write_csv(out / "results.csv"),
        plot_box_plots(analysis, out / "box_plots.png", title=title),
        plot_level_means(analysis, out / "level_means.png", title=title, best=best),
    ]
    lines = [title, f"response {response.describe()}", best, "", analysis.format_levels(), ""]
    lines.append(analysis.format_table(best))
    if nominal is not None:
        unit = f" {scaled_unit(response.unit, 0)}".rstrip()
        lines.append(f"nominal vehicle (every factor at its default): {sig(nominal)}{unit}")
    text = "\n".join(lines)
    files.append(atomic_write(out / "report.txt", text + "\n"))
    result["files"] = [str(p) for p in files]
    result["text"] = text
    files.append(atomic_write(out / "summary.json", dumps({k: v for k, v in result.items() if k != "text"}, indent=1)))
    return result

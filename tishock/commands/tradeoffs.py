"""``tishock tradeoffs``: what each numerical choice costs and what it gets wrong.

    tishock tradeoffs [--out runs/tradeoffs] [--doc docs/tradeoffs.md] [--workers 2] [--quick]

Runs the 1D column and the 2D slab (6e12 W/cm^2, the paper's strength) over particle size D,
precision (f64/f32), CFL number, time integrator, kernel support (h_factor), the continuity form and
the contact states' order (first/second), through ``tishock sweep`` (each axis one sweep, each run its
own process, one CPU thread per run), and measures every run against the finest run of its dimension
and order (a second-order run against the finest second-order run: each scheme against its own limit):

- fronts: the largest distance between the run's and the finest run's elastic and plastic
  fronts at 5, 8 and 10 ns (um);
- speeds: the largest relative difference of the elastic speed and the plastic speeds at 5, 8,
  10 ns (%);
- states: the largest relative difference of u and P of both waves at 3, 5, 8, 10 ns (%);
- vanish: the difference of the time the plastic front vanishes (ns);
- and, for reference, the largest difference of u, rho, P from the paper's Table 1 (%).

It writes the table, a plot of wall time against the state error, and the presets (quick,
standard, paper: :data:`tishock.presets.PRESETS`) with what each costs and gets wrong, to the doc
(docs/tradeoffs.md), and the table as CSV (tishock/data/tradeoffs.csv, which ``tishock report``
reads to say what a run's D and contact-state order are measured to get wrong). ``--quick`` runs a tiny version (coarse, short) to check the machinery.
Wall times are the step loop's, on one thread, two runs at a time: compare them within one study.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

from tishock import io, presets
from tishock.commands.paths import output_file, output_folder

COMPARE_TIMES_NS = (5.0, 8.0, 10.0)


def _defaults():
    """The scene defaults (the runs with them are the presets' runs)."""
    from tishock.scenarios.diamond import DiamondScene

    return DiamondScene()
STATE_TIMES_NS = (3.0, 5.0, 8.0, 10.0)


@dataclasses.dataclass(frozen=True)
class Axis:
    """One sweep of the study: a base scene (dim and options), a grid over one option, a precision."""

    label: str
    dim: int
    base: dict
    grid: dict
    precision: str = "f64"


def study(quick: bool) -> list[Axis]:
    """The axes of the study. The first axis of each dimension holds its finest run (the first value)."""
    if quick:
        t = dict(t_end_ns=6.0, length_um=120.0)
        return [Axis("D", 1, t, {"D_um": [0.5, 1.0, 2.0]}), Axis("f32", 1, dict(t, D_um=1.0), {"cfl": [0.3]}, "f32"),
                Axis("CFL", 1, dict(t, D_um=1.0, integrator="heun"), {"cfl": [0.6]}),
                Axis("second order", 1, dict(t, reconstruction="second"), {"D_um": [0.5, 1.0]})]
    d1, d2 = dict(D_um=0.1), dict(D_um=1.5)
    return [
        Axis("D", 1, {}, {"D_um": [0.05, 0.1, 0.25, 0.5, 1.0]}),
        Axis("precision f32", 1, {}, {"D_um": [0.1, 0.5]}, "f32"),
        Axis("CFL", 1, d1, {"cfl": [0.15]}),
        Axis("integrator", 1, d1, {"integrator": ["heun"]}),
        Axis("CFL", 1, dict(d1, integrator="heun"), {"cfl": [0.15, 0.6]}),
        Axis("kernel support", 1, d1, {"h_factor": [1.0, 1.5]}),
        Axis("continuity", 1, d1, {"continuity": ["contact"]}),
        Axis("second order", 1, {"reconstruction": "second"}, {"D_um": [0.05, 0.1, 0.25, 0.5]}),
        Axis("D", 2, {}, {"D_um": [0.5, 1.0, 1.5, 2.0, 3.0]}),
        Axis("precision f32", 2, {}, {"D_um": [1.5, 2.0]}, "f32"),
        Axis("integrator", 2, d2, {"integrator": ["heun"]}),
        Axis("CFL", 2, dict(d2, integrator="heun"), {"cfl": [0.6]}),
        Axis("second order", 2, {"reconstruction": "second"}, {"D_um": [0.5, 1.0, 2.0]}),
    ]


def _waves(summary: dict) -> dict:
    return {(float(w["t_ns"]), k): w[k] for w in summary["waves"] for k in ("elastic", "plastic") if w[k]}


def _max_or_none(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    return max(values) if values else None


def errors(summary: dict, ref: dict) -> dict:
    """The run's differences from the reference run (see the module docstring)."""
    a, b = _waves(summary), _waves(ref)
    missing = sorted({k for k in set(a) ^ set(b) if k[0] in STATE_TIMES_NS})
    front = _max_or_none(abs(a[k]["y_um"] - b[k]["y_um"]) for k in a if k in b and k[0] in COMPARE_TIMES_NS)
    speeds = [(summary["speeds"]["elastic_kms"], ref["speeds"]["elastic_kms"])]
    speeds += [(a[k]["V_kms"], b[k]["V_kms"]) for k in a
               if k in b and k[1] == "plastic" and k[0] in COMPARE_TIMES_NS]
    speed = _max_or_none(100 * abs(x / y - 1) for x, y in speeds if x is not None and y)
    state = _max_or_none(100 * abs(a[k][q] / b[k][q] - 1) for k in a if k in b and k[0] in STATE_TIMES_NS
                         for q in ("u_kms", "P_GPa"))
    tv, tv_ref = summary["plastic_vanishes_ns"], ref["plastic_vanishes_ns"]
    return {"front_um": front, "speed_pct": speed, "state_pct": state,
            "vanish_ns": None if tv is None or tv_ref is None else abs(tv - tv_ref),
            "missing_waves": [f"{w} {t:g} ns" for t, w in missing]}


def table1_error_pct(summary: dict) -> float | None:
    """The largest |difference| of u, rho, P from the paper's Table 1 at 3-10 ns (%)."""
    from tishock import report

    return _max_or_none(100 * abs(r["rel_diff"]) for r in report.compare(summary)
                        if r["rel_diff"] is not None and r["quantity"] != "V_kms" and r["t_ns"] in STATE_TIMES_NS)


def run_study(axes: list[Axis], out: Path, workers: int | None, resume: bool, log=print) -> list[dict]:
    """Every axis as one sweep into out/<dim>d_<n>; returns one record per run, with its errors."""
    from tishock.commands import sweep
    from tishock.scenarios.diamond import DiamondScene

    records = []
    for n, axis in enumerate(axes):
        base = DiamondScene(dim=axis.dim, **axis.base)
        folder = out / f"{axis.dim}d_{n}"
        rows = sweep.run_sweep(base, axis.grid, folder, workers=workers, precision=axis.precision,
                               resume=resume or folder.exists(), log=log)
        for row in rows:
            if row["status"] != "done":
                raise RuntimeError(f"trade study: run {row['name']} of axis {axis.label!r} failed: {row['error']}")
            run_dir = folder / row["run_dir"]
            scene = DiamondScene.from_toml(run_dir / "scene.toml")
            records.append({"axis": axis.label, "dim": axis.dim, "precision": axis.precision,
                            "D_um": scene.D_um, "cfl": scene.cfl, "integrator": scene.integrator,
                            "h_factor": scene.h_factor, "reconstruction": scene.reconstruction,
                            "continuity": scene.continuity, "particles": row["particles"], "steps": row["steps"],
                            "wall_s": row["wall_s"], "summary": json.loads((run_dir / "summary.json").read_text())})
    for group in sorted({(r["dim"], r["reconstruction"]) for r in records}):
        members = [r for r in records if (r["dim"], r["reconstruction"]) == group]
        ref = min(members, key=lambda r: r["D_um"])  # the finest (the first such) of the dimension and order
        for r in members:
            r.update(errors(r["summary"], ref["summary"]), table1_pct=table1_error_pct(r["summary"]),
                     reference=r is ref)
    return records


def _fmt(v, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def markdown_table(records: list[dict]) -> str:
    head = ("| dim | axis | D um | prec | CFL | integrator | h/D | continuity | order | particles | steps | wall s "
            "| fronts um "
            "| speeds % | states % | vanish ns | vs Table 1 % |")
    lines = [head, "|" + "|".join("---" for _ in range(head.count("|") - 1)) + "|"]
    for r in records:
        name = f"{r['axis']}{' (reference)' if r['reference'] else ''}"
        miss = f" (no {', '.join(r['missing_waves'])})" if r["missing_waves"] else ""
        lines.append(f"| {r['dim']} | {name} | {r['D_um']:g} | {r['precision']} | {r['cfl']:g} | {r['integrator']} "
                     f"| {r['h_factor']:g} "
                     f"| {r['continuity']} | {r['reconstruction']} | {r['particles']} | {r['steps']} | {r['wall_s']:.1f} "
                     f"| {_fmt(r['front_um'], '.2f')} | {_fmt(r['speed_pct'], '.2f')} "
                     f"| {_fmt(r['state_pct'], '.2f')}{miss} | {_fmt(r['vanish_ns'], '.2f')} "
                     f"| {_fmt(r['table1_pct'], '.1f')} |")
    return "\n".join(lines) + "\n"


def plot(records: list[dict], path: Path) -> Path:
    """Wall time against the state error, one panel per dimension, each run labelled."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    defaults = _defaults()
    dims = sorted({r["dim"] for r in records})
    fig = Figure(figsize=(5.5 * len(dims), 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    for k, dim in enumerate(dims):
        ax = fig.add_subplot(1, len(dims), k + 1)
        for r in (r for r in records if r["dim"] == dim and not r["reference"]):
            err = max(r["state_pct"] or 0.0, 1e-3)
            ax.loglog(r["wall_s"], err, "o", color="tab:blue" if r["precision"] == "f64" else "tab:orange")
            ax.annotate(f"{r['axis']}: D {r['D_um']:g}, CFL {r['cfl']:g} {r['integrator']}, h {r['h_factor']:g}"
                        f"{', ' + r['continuity'] if r['continuity'] != defaults.continuity else ''}"
                        f"{', ' + r['reconstruction'] if r['reconstruction'] != defaults.reconstruction else ''}, "
                        f"{r['precision']}",
                        (r["wall_s"], err), fontsize=6, xytext=(3, 3), textcoords="offset points")
        ax.set_xlabel("wall time of the step loop (s, 1 thread)")
        ax.set_ylabel("largest state error vs the finest run (%)")
        ax.set_title(f"{dim}D diamond, 6e12 W/cm^2")
    with io.atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    return path


def presets_section(records: list[dict]) -> str:
    """What each preset costs and gets wrong, from the measured run with the preset's options."""
    defaults = _defaults()
    lines = ["## Presets", "", "`tishock run diamond-1d|diamond-2d --preset NAME` (explicit options win):", ""]
    for name, p in presets.PRESETS.items():
        lines.append(f"- **{name}** — {p['purpose']}")
        for dim in (1, 2):
            opts = p[dim]
            match = [r for r in records if r["dim"] == dim and r["D_um"] == opts["D_um"]
                     and r["precision"] == opts["precision"] and r["cfl"] == opts.get("cfl", defaults.cfl)
                     and r["h_factor"] == defaults.h_factor and r["continuity"] == defaults.continuity
                     and r["integrator"] == defaults.integrator and r["reconstruction"] == defaults.reconstruction]
            what = f"{dim}D: D = {opts['D_um']:g} um, {opts['precision']}, CFL {opts.get('cfl', defaults.cfl):g}"
            if match and match[0]["reference"]:
                r = match[0]
                lines.append(f"  - {what}: {r['particles']} particles, {r['wall_s']:.0f} s here (1 thread); the "
                             f"reference of the {dim}D study (no finer run to measure it against); vs Table 1 "
                             f"{_fmt(r['table1_pct'], '.1f')} %")
            elif match:
                r = match[0]
                lines.append(f"  - {what}: {r['particles']} particles, {r['wall_s']:.0f} s here (1 thread); "
                             f"vs the finest run: fronts {_fmt(r['front_um'], '.2f')} um, speeds "
                             f"{_fmt(r['speed_pct'], '.1f')} %, states {_fmt(r['state_pct'], '.1f')} %, vanishing "
                             f"time {_fmt(r['vanish_ns'], '.2f')} ns; vs Table 1 {_fmt(r['table1_pct'], '.1f')} %")
            else:
                lines.append(f"  - {what}: {p['cost'].get(dim, 'not measured here')}")
    return "\n".join(lines) + "\n"


#: the columns of the study's CSV (:func:`write_table`; read by :func:`tishock.report.resolution_note`)
TABLE_COLUMNS = ("dim", "axis", "reference", "D_um", "precision", "cfl", "integrator", "h_factor", "continuity",
                 "reconstruction", "particles", "steps", "wall_s", "front_um", "speed_pct", "state_pct", "vanish_ns",
                 "table1_pct", "reference_D_um")


def write_table(records: list[dict], path: Path) -> Path:
    """The study's table as CSV, one row per run (empty where a number is missing)."""
    import csv
    from io import StringIO

    buf = StringIO()
    w = csv.DictWriter(buf, TABLE_COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in records:
        ref = next(q for q in records if q["reference"] and (q["dim"], q["reconstruction"]) == (r["dim"], r["reconstruction"]))
        w.writerow({k: ("" if r.get(k) is None else r[k]) for k in TABLE_COLUMNS[:-1]} | {"reference_D_um": ref["D_um"]})
    io.atomic_write_bytes(path, buf.getvalue().encode())
    return path


def write_doc(records: list[dict], doc: Path, picture: Path) -> Path:
    text = ["# Speed against accuracy", "",
            "Written by `tishock tradeoffs` (see its docstring for what each column measures). The diamond "
            "scenes at 6e12 W/cm^2 (Y = 70 GPa, Poisson 0.15), each run against the finest run of its "
            "dimension and contact-state order (marked reference: a second-order run is measured against the "
            "finest second-order run). Wall time: the step loop on one CPU thread of this 2-core machine, "
            "two runs at a time. 'states' is the largest relative error of u and P of both waves at 3-10 ns; "
            "'fronts' the largest front-position difference at 5-10 ns; 'vs Table 1' the largest difference "
            "of u, rho, P from the paper's SPH (which is not an exact answer). Each wall time is one "
            "measurement on a shared machine (other jobs ran beside some of them): differences under "
            "~1.5x between small runs are noise; f32 against f64 and the CFL rows are measured side by "
            "side.", "",
            markdown_table(records), "", f"![wall time against state error]({picture.name})", "",
            "(The picture is written next to this file by `tishock tradeoffs`; it is not kept in the repository.)", "",
            "Contact-state order: 'first' takes the particles' own states into the contact Riemann problem; "
            "'second' (reconstruction = second) extrapolates each side's characteristic to the contact with "
            "limited gradients, and stays first order at pistons and across captured shocks "
            "(tishock.kernels.sph).", "", presets_section(records)]
    io.atomic_write_bytes(doc, "\n".join(text).encode())
    return doc


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="tishock tradeoffs", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=output_folder, default="runs/tradeoffs", help="folder of the study's sweeps (default runs/tradeoffs)")
    p.add_argument("--doc", type=output_file, default="docs/tradeoffs.md", help="the markdown written (default docs/tradeoffs.md)")
    p.add_argument("--table", type=output_file, default="tishock/data/tradeoffs.csv",
                   help="the table as CSV, which tishock report reads (default tishock/data/tradeoffs.csv)")
    p.add_argument("--workers", type=int, default=None, help="local Dask workers (default: one per core)")
    p.add_argument("--quick", action="store_true", help="a tiny study (coarse, short runs): checks the machinery")
    p.add_argument("--resume", action="store_true", help="go on with a stopped study in --out")
    args = p.parse_args(argv)
    try:
        records = run_study(study(args.quick), Path(args.out), args.workers, args.resume)
    except (ValueError, RuntimeError) as err:
        print(f"tishock tradeoffs: error: {err}", file=sys.stderr)
        return 2
    doc = Path(args.doc)
    picture = plot(records, doc.with_suffix(".png"))
    write_doc(records, doc, picture)
    write_table(records, Path(args.table))
    print(markdown_table(records))
    print(f"wrote {doc} and {picture}")
    return 0

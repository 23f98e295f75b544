"""A run's wave table next to the paper's Table 1 and the measured wave speeds, with the
differences (the ``tishock report RUN_DIR`` command writes it as report.txt and
renders/speeds.png).

The paper's numbers ship with tishock: tishock/data/table1_sph.csv (its SPH, Table 1) and
tishock/data/experiment_fronts.csv (the measured speeds).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"
TABLE1_KEYS = {"elastic": ("u1_kms", "V1_kms", "rho1_gcc", "P1_GPa"), "plastic": ("u2_kms", "V2_kms", "rho2_gcc", "P2_GPa")}
STATE_KEYS = ("u_kms", "V_kms", "rho_gcc", "P_GPa")


def _rows(path: Path) -> list[dict]:
    with open(path) as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def paper_table1() -> dict[float, dict]:
    """t_ns -> {"elastic": {u_kms, V_kms, rho_gcc, P_GPa} or None, "plastic": ...}."""
    out = {}
    for row in _rows(DATA / "table1_sph.csv"):
        entry = {}
        for wave, keys in TABLE1_KEYS.items():
            vals = [row[k] for k in keys]
            entry[wave] = None if not all(vals) else {s: float(v) for s, v in zip(STATE_KEYS, vals)}
        out[float(row["t_ns"])] = entry
    return out


def experiment() -> dict:
    """{(wave, quantity): (value_kms, error_kms)} of the measured fronts."""
    return {(r["wave"], r["quantity"]): (float(r["value_kms"]), float(r["error_kms"]))
            for r in _rows(DATA / "experiment_fronts.csv")}


def compare(summary: dict) -> list[dict]:
    """One row per (time, wave, quantity) that the run or the paper has: run, paper, difference."""
    paper = paper_table1()
    rows = []
    for w in summary["waves"]:
        t = float(w["t_ns"])
        ref = paper.get(t)
        for wave in ("elastic", "plastic"):
            ours, theirs = w[wave], (ref or {}).get(wave)
            for q in STATE_KEYS:
                a = None if ours is None else ours.get(q)
                b = None if theirs is None else theirs[q]
                diff = None if a is None or b is None else a / b - 1.0
                rows.append({"t_ns": t, "wave": wave, "quantity": q, "run": a, "paper": b, "rel_diff": diff})
    return rows


def measured_tradeoffs() -> list[dict]:
    """The trade study's rows (tishock/data/tradeoffs.csv, written by ``tishock tradeoffs``); [] if absent."""
    path = DATA / "tradeoffs.csv"
    if not path.exists():
        return []
    rows = _rows(path)
    for r in rows:
        for k, v in r.items():
            if k == "reference":
                r[k] = v == "True"
            elif k not in ("axis", "precision", "integrator", "continuity", "reconstruction"):
                r[k] = None if v == "" else float(v)
    return rows


def resolution_note(summary: dict) -> str | None:
    """What the trade study measured a run of this dimension, contact-state order and D (the
    nearest measured D, on a log scale) to get wrong: against the finest run of the same order and
    against Table 1 (at 6e12 W/cm^2, the scene's other options at their defaults)."""
    from tishock.scenarios.diamond import DiamondScene

    dim = summary.get("dim", 2 if str(summary.get("scene", "")).endswith("2d") else 1)
    order = summary.get("reconstruction", "first")
    d = DiamondScene()
    rows = [r for r in measured_tradeoffs() if int(r["dim"]) == dim and r["reconstruction"] == order
            and r["precision"] == "f64" and r["cfl"] == d.cfl and r["integrator"] == d.integrator
            and r["h_factor"] == d.h_factor and r["continuity"] == d.continuity]
    if not rows or not summary.get("D_um"):
        return None
    r = min(rows, key=lambda r: abs(math.log(r["D_um"] / summary["D_um"])))

    def g(v, unit):
        return "-" if v is None else f"{v:.3g} {unit}"

    same_D = math.isclose(r["D_um"], summary["D_um"])
    which = "this D" if same_D else f"the nearest measured D, {r['D_um']:g} um"
    if r["reference"]:
        against = f"it is the study's finest {order}-order run (nothing finer to measure it against)"
    else:
        against = (f"against the finest {order}-order run (D = {r['reference_D_um']:g} um): fronts {g(r['front_um'], 'um')}, "
                   f"wave speeds {g(r['speed_pct'], '%')}, states {g(r['state_pct'], '%')}")
    return (f"What this resolution gets wrong (docs/tradeoffs.md, {dim}D, {order}-order contact states, {which}, "
            f"at 6e12 W/cm^2): {against}; against Table 1 {g(r['table1_pct'], '%')}"
            + ("." if same_D else " at that D (this run's own differences are the table above)."))


def free_surface_lines(fs: dict) -> list[str]:
    """The rear free surface's block of the report: each reading, or in words why there is none
    (tishock.diagnostics.free_surface_summary's notes)."""
    def g(v, unit):
        return "-" if v is None else f"{v:.4g} {unit}"

    lines = ["Rear free surface (free_surface.csv):"]
    if fs.get("note"):
        return lines + [f"  {fs['note']}"]
    hel = (f"sigma_HEL {g(fs['sigma_HEL_GPa'], 'GPa')} (acoustic, c_l at rest: {g(fs['sigma_HEL_acoustic_GPa'], 'GPa')})"
           if not fs.get("hel_note") else f"no HEL read: {fs['hel_note']}")
    lines += [f"  elastic arrival {g(fs['elastic_arrival_ns'], 'ns')}, step u_fs {g(fs['u_fs_elastic_kms'], 'km/s')}, {hel}",
              f"  plastic arrival {g(fs['plastic_arrival_ns'], 'ns')}, peak u_fs {g(fs['u_fs_max_kms'], 'km/s')}"]
    if fs.get("delta_u_fs_kms") is None:
        return lines + ["  no pullback (the face never speeds up again after its peak)"]
    if fs.get("spall_note"):
        return lines + [f"  pullback {g(fs['delta_u_fs_kms'], 'km/s')} at {g(fs['pullback_ns'], 'ns')}: the sample held "
                        f"{g(fs['tension_held_GPa'], 'GPa')} ({fs['spall_note']})"]
    return lines + [f"  pullback {g(fs['delta_u_fs_kms'], 'km/s')} at {g(fs['pullback_ns'], 'ns')}: spall strength "
                    f"{g(fs['spall_strength_GPa'], 'GPa')} (1/2 rho0 c_b (du + delta), delta "
                    f"{g(fs['delta_kms'], 'km/s')}; elastic reading {g(fs['spall_strength_elastic_GPa'], 'GPa')})"]


def plateau_lines(summary: dict) -> list[str]:
    """A line for each time whose precursor state is not a plateau state: its plateau is shorter
    than 5 D (tishock.diagnostics.wave_structure), because a release has reached the front, so
    the state is the front's top and not the precursor's (or the HEL)."""
    out = []
    for w in summary["waves"]:
        el = w["elastic"]
        if el is not None and el.get("plateau_um") is not None and el["plateau_um"] < 5 * summary["D_um"]:
            out.append(f"  t = {w['t_ns']:g} ns: no precursor plateau ({el['plateau_um']:.2g} um behind the front): "
                       "a release has reached it; the elastic state is the front's top, not the precursor's")
    return out


def _ns(t_ns) -> str:
    """A time for the report: "11.65 ns", or "-" where there is none (the front never vanished)."""
    return "-" if t_ns is None else f"{t_ns:.4g} ns"


def format_target_report(summary: dict) -> str:
    """A layered target's report: it has no Table 1, so what it has: its layers, the wave
    states and speeds in its sample layer, every interface's history against the hydrodynamic
    impedance match where the target has one (and through a window, the apparent velocity), the
    rear free surface, the warnings, the books."""
    def g(v, fmt="{:.4g}"):
        return "-" if v is None else fmt.format(v)

    lines = [f"tishock run: {summary['scene']}, {summary['dim']}D ({summary['geometry']}), D = {summary['D_um']} um, to "
             f"{summary['t_end_ns']:.4g} ns", "", "Layers:"]
    for lay in summary["layers"]:
        lines.append(f"  {lay['name']:>10}: {lay['material']}, {lay['thickness_um']:g} um"
                     + (f", moving at {lay['velocity_kms']:g} km/s" if lay["velocity_kms"] else "")
                     + (f", {lay['interface_before']} to the layer before" if lay["interface_before"] else "")
                     + (" (the sample: the wave table below)" if lay["sample"] else "")
                     + f"; at the end {lay['u_mean_end_kms']:+.3f} km/s, P max {lay['P_max_end_GPa']:.3g} GPa")
    lines += ["", f"Waves in the sample ({summary['material']}):"]
    seen = False
    for w in summary["waves"]:
        for wave in ("elastic", "plastic"):
            st = w[wave]
            text = "-" if st is None else (f"y {st['y_um']:.1f} um, u {st['u_kms']:.3f} km/s, rho {st['rho_gcc']:.3f}, "
                                           f"P {st['P_GPa']:.3g} GPa, V {g(st['V_kms'], '{:.2f}')} km/s")
            lines.append(f"  t = {w['t_ns']:5.1f} ns {wave:>8}: {text}")
        if seen and w["elastic"] is None and w["plastic"] is None:
            lines.append(f"  t = {w['t_ns']:5.1f} ns: no front in the sample: the waves have left it")
        seen = seen or w["elastic"] is not None or w["plastic"] is not None
    lines += plateau_lines(summary)
    if summary.get("note"):
        lines.append(f"  {summary['note']}")
    if summary.get("interfaces"):
        lines += ["", "Interfaces (interfaces.csv; the match: hydrodynamic impedance matching, steady shocks):"]
        for f in summary["interfaces"]:
            if f["u_peak_kms"] is None:
                lines.append(f"  {f['interface']}: has not moved (no wave has reached it)")
                continue
            seen = (f"; through the window u_apparent {f['u_apparent_peak_kms']:.4g} km/s ({f['window_factor']:g} u)"
                    if f.get("window_factor") else "")
            lines.append(f"  {f['interface']}: moves at {f['arrival_ns']:.3g} ns, peak {f['u_peak_kms']:.4g} km/s "
                         f"(match {g(f['u_match_kms'])} km/s), {f['u_end_kms']:.4g} km/s at the end{seen}")
    fs = summary.get("free_surface")
    if fs is not None:
        lines += [""] + free_surface_lines(fs)
    if summary.get("warnings"):
        lines += [""] + [f"Warning: {w}" for w in summary["warnings"]]
    b = summary["books"]
    lines += ["", "Books: " + ("not judged yet (no work done, nothing moving)" if b["energy_error_rel"] is None else
                               f"energy {b['energy_error_rel']:+.2e}, momentum {g(b['momentum_error_rel'], '{:.1e}')}")]
    return "\n".join(lines) + "\n"


def format_report(summary: dict) -> str:
    if "layers" in summary:
        return format_target_report(summary)
    exp = experiment()
    geometry = {"planar": "planar (line spot)", "rz": "rz (round spot)"}.get(summary.get("geometry", "planar"))
    lines = [f"tishock run: {summary['scene']}, I0 = {summary['intensity_W_cm2']:.3g} W/cm^2, D = {summary['D_um']} um, "
             f"Y = {summary['Y_GPa']} GPa, EoS {summary['eos']}" + (f", {geometry}" if summary["dim"] == 2 else ""),
             "", f"{'t ns':>5} {'wave':>8} {'quantity':>8} {'run':>9} {'paper':>9} {'diff':>8}"]
    for r in compare(summary):
        def f(v, fmt="{:9.3f}"):
            return f"{'-':>9}" if v is None else fmt.format(v)
        d = "       -" if r["rel_diff"] is None else f"{100 * r['rel_diff']:+7.1f}%"
        lines.append(f"{r['t_ns']:5.1f} {r['wave']:>8} {r['quantity']:>8} {f(r['run'])} {f(r['paper'])} {d}")
    lines += plateau_lines(summary)
    note = resolution_note(summary)
    if note:
        lines += ["", note]
    if summary.get("geometry") == "rz":
        lines += ["", "The paper column is the paper's planar (line-spot) SPH: the round spot's edge release converges "
                  "on the axis, so the rz run leaves it once that release arrives (docs/rz.md)."]
    ve, err = exp[("elastic", "speed")]
    lines += ["", "Measured wave speeds (experiment):",
              f"  elastic {ve} +- {err} km/s; run: {summary['speeds']['elastic_kms'] and round(summary['speeds']['elastic_kms'], 2)}"]
    vp0, vp1 = exp[("plastic", "speed_start")], exp[("plastic", "speed_end")]
    run_pl = ", ".join(f"{t:g} ns: {v:.2f}" for t, v in summary["speeds"]["plastic_kms"])
    lines += [f"  plastic {vp0[0]} -> {vp1[0]} +- {vp0[1]} km/s; run: {run_pl or '-'}",
              f"  plastic front vanishes: run {_ns(summary['plastic_vanishes_ns'])}; experiment between 10 and 12 ns "
              "at 6 TW/cm^2 (still seen at 12 ns at 7, gone at 5.9)"]
    fs = summary.get("free_surface")
    if fs is not None:
        lines += [""] + free_surface_lines(fs)
    sp = summary.get("spall")
    if sp is not None:
        where = "" if sp["failed_y_um"] is None else f", now at y = {sp['failed_y_um'][0]:.1f}..{sp['failed_y_um'][1]:.1f} um"
        criterion = f", criterion {sp['spall_criterion']}" if "spall_criterion" in sp else ""
        lines += ["", f"Spall (strength {sp['spall_GPa']} GPa{criterion}): {sp['failed_particles']} particles failed"
                  + ("" if sp["first_seen_ns"] is None else f", first seen at {sp['first_seen_ns']:.1f} ns") + where]
    return "\n".join(lines) + "\n"

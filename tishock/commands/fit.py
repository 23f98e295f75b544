"""``tishock fit``: fit the yield strength Y and the Poisson ratio to measured wave fronts.

    tishock fit [DATA.csv] --out runs/fit1 [--base scene.toml] [--D-um 0.1]
                [--Y-GPa 40:100:7] [--poisson 0.05:0.25:5] [--workers N | --scheduler ADDRESS] ...

DATA.csv (default: the paper's measured speeds, tishock/data/experiment_fronts_fit.csv) holds one
measurement a row, ``#`` lines are comments::

    wave,quantity,t0_ns,t1_ns,value,error[,note]
    elastic,speed,4.0,11.0,19.0,0.5          the slope (km/s) of the front's position over t0..t1
    plastic,position,8.0,,109.0,1.0          the front's position (um from the driven face) at t0

wave is ``elastic`` or ``plastic``; error is one standard deviation, in the value's unit. The
model value of a run comes from its fronts.csv (positions every 0.1 ns): a speed is the
least-squares slope over the samples in [t0, t1] (at least 3), a position is interpolated
linearly at t0. A run without that front there cannot match the measurement (infinite misfit).

The grid of 1D runs (the base scene with each Y_GPa x poisson) goes through tishock.commands.sweep (same
folder layout, same --resume). For each run chi^2 = sum ((model - value) / error)^2. Each measured
quantity is then fitted across the grid by a polynomial in (Y, poisson) (degree up to 3, as the
grid allows), and chi^2 of that smooth model is minimised on a fine mesh inside the grid. The 1-sigma
interval of each parameter is where chi^2 - chi^2_min <= 1 (the profile over the other parameter);
the joint 68 % region of both is chi^2 - chi^2_min <= 2.30. A parameter whose interval reaches an
edge of the grid, or whose best value lies on one, is reported as not (or only one-sided)
constrained.

Writes into --out, besides the sweep's files: fit.json (the result), misfit.csv (each run's model
values and chi^2), fit_surface.png (the misfit surface), data.csv (a copy of the data fitted).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import itertools
import math
import sys
from io import StringIO
from pathlib import Path

import numpy as np

from tishock import diagnostics as dg
from tishock import io
from tishock.commands import sweep

DATA = Path(__file__).resolve().parent.parent / "data"  # tishock/data
PAPER_DATA = DATA / "experiment_fronts_fit.csv"
WAVES = ("elastic", "plastic")
QUANTITIES = {"speed": "kms", "position": "um"}
COLUMNS = ("wave", "quantity", "t0_ns", "t1_ns", "value", "error")
FIT_PARAMETERS = ("Y_GPa", "poisson")
#: chi^2 - chi^2_min of the 68 % region for 1 and 2 parameters
DELTA_CHI2_68 = {1: 1.0, 2: 2.30}
MAX_DEGREE = 3
FINE_POINTS = {1: 2001, 2: 241}  # mesh points per parameter on which the smooth chi^2 is minimised
FRONT_SAMPLE_NS = 0.1
#: particle size (um) of the default base scene: the 1D "standard" resolution, late fronts converged
DEFAULT_D_UM = 0.1


# ------------------------------------------------------------------------------------- the data


@dataclasses.dataclass(frozen=True)
class Observation:
    """One measured quantity of a front: a speed (km/s) over t0..t1 or a position (um) at t0."""

    wave: str
    quantity: str
    t0_ns: float
    t1_ns: float | None
    value: float
    error: float

    @property
    def unit(self) -> str:
        return QUANTITIES[self.quantity]

    @property
    def label(self) -> str:
        """e.g. ``elastic_speed_4-11ns_kms``, ``plastic_position_8ns_um`` (misfit.csv columns)."""
        times = f"{self.t0_ns:g}" + (f"-{self.t1_ns:g}" if self.t1_ns is not None else "")
        return f"{self.wave}_{self.quantity}_{times}ns_{self.unit}"

    @property
    def t_last_ns(self) -> float:
        return self.t0_ns if self.t1_ns is None else self.t1_ns


def _number(text: str, where: str, field: str, allow_empty: bool = False) -> float | None:
    if allow_empty and text.strip() == "":
        return None
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not math.isfinite(v):
        raise ValueError(f"{where}: {field}={text!r} is not allowed; it must be a number")
    return v


def parse_observation(row: dict, where: str) -> Observation:
    """An Observation from a CSV row (strings), every field checked (errors name the line and field)."""
    wave, quantity = row["wave"].strip(), row["quantity"].strip()
    if wave not in WAVES:
        raise ValueError(f"{where}: wave={wave!r} is not allowed; it must be one of {', '.join(WAVES)}")
    if quantity not in QUANTITIES:
        raise ValueError(f"{where}: quantity={quantity!r} is not allowed; it must be one of {', '.join(QUANTITIES)}")
    t0 = _number(row["t0_ns"], where, "t0_ns")
    t1 = _number(row["t1_ns"] or "", where, "t1_ns", allow_empty=True)
    value, error = _number(row["value"], where, "value"), _number(row["error"], where, "error")
    if t0 < 0:
        raise ValueError(f"{where}: t0_ns={t0:g} is not allowed; times count from the start of the pulse (>= 0)")
    if quantity == "speed" and (t1 is None or t1 < t0 + 2 * FRONT_SAMPLE_NS - 1e-9):
        raise ValueError(f"{where}: t1_ns={row['t1_ns']!r} is not allowed; a speed needs a window t0_ns..t1_ns "
                         f"at least {2 * FRONT_SAMPLE_NS:g} ns long (3 front samples)")
    if quantity == "position" and t1 is not None:
        raise ValueError(f"{where}: t1_ns={row['t1_ns']!r} is not allowed; a position is at t0_ns (leave t1_ns empty)")
    if not error > 0:
        raise ValueError(f"{where}: error={row['error']!r} is not allowed; it must be > 0 (one standard deviation)")
    return Observation(wave, quantity, t0, t1, value, error)


def read_data(path) -> list[Observation]:
    """The measurements of a fit data CSV (format in the module docstring)."""
    path = Path(path)
    with open(path, newline="") as fh:
        lines = [(n, ln) for n, ln in enumerate(fh, 1) if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise ValueError(f"{path}: no data; expected a header {','.join(COLUMNS)} and one row per measurement")
    reader = csv.DictReader([ln for _, ln in lines])
    missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)}; the header is {','.join(COLUMNS)}[,note]")
    data = [parse_observation(row, f"{path} line {n}") for (n, _), row in zip(lines[1:], reader)]
    if not data:
        raise ValueError(f"{path}: a header but no measurement")
    return data


def write_data(path, observations: list[Observation]) -> Path:
    """A fit data CSV of these measurements (atomically)."""
    buf = StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for o in observations:
        w.writerow([o.wave, o.quantity, repr(o.t0_ns), "" if o.t1_ns is None else repr(o.t1_ns), repr(o.value),
                    repr(o.error)])
    return io.atomic_write_bytes(path, buf.getvalue().encode())


# ------------------------------------------------------------------------------------- a run's model values


def read_fronts(run_dir) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t_ns, y_elastic_um, y_plastic_um) of a run's fronts.csv; NaN where a front does not exist."""
    f = io.read_fronts(Path(run_dir) / "fronts.csv")
    return tuple(f[c] for c in io.FRONT_COLUMNS)


def model_value(obs: Observation, fronts) -> float:
    """The run's value of a measured quantity (km/s or um); NaN when the run has no such front there."""
    t, y_el, y_pl = fronts
    y = y_el if obs.wave == "elastic" else y_pl
    if obs.quantity == "position":
        same = np.flatnonzero(np.abs(t - obs.t0_ns) < 1e-6)
        if len(same):
            return float(y[same[0]])
        i = int(np.searchsorted(t, obs.t0_ns)) - 1
        if i < 0 or i + 1 >= len(t) or not np.all(np.isfinite(y[i:i + 2])):
            return math.nan
        return float(np.interp(obs.t0_ns, t[i:i + 2], y[i:i + 2]))
    m = (t >= obs.t0_ns - 1e-9) & (t <= obs.t1_ns + 1e-9) & np.isfinite(y)
    return dg.fit_speed(t[m], y[m])[0] if np.count_nonzero(m) >= 3 else math.nan


def synthetic_data(run_dir, template: list[Observation]) -> list[Observation]:
    """The template's measurements (times, errors) with the values a run gives: fit data of known
    parameters, to check that a fit recovers them."""
    fronts = read_fronts(run_dir)
    return [dataclasses.replace(o, value=model_value(o, fronts)) for o in template]


def chi2(model: np.ndarray, data: list[Observation]) -> np.ndarray:
    """sum ((model - value) / error)^2 over the last axis; inf where a model value is missing."""
    value = np.array([o.value for o in data])
    error = np.array([o.error for o in data])
    c = np.sum(((model - value) / error) ** 2, axis=-1)
    return np.where(np.isfinite(c), c, np.inf)


# ------------------------------------------------------------------------------------- the misfit surface


def _exponents(k: int, degree: int) -> list[tuple[int, ...]]:
    return [e for d in range(degree + 1) for e in itertools.product(range(d + 1), repeat=k) if sum(e) == d]


def _design(x: np.ndarray, exponents) -> np.ndarray:
    return np.stack([np.prod(x ** np.array(e), axis=1) for e in exponents], axis=1)


def smooth_model(x_nodes: np.ndarray, y_nodes: np.ndarray, degree: int):
    """A least-squares polynomial (total degree <= degree, lowered until the finite nodes determine
    it) through a quantity at the grid nodes (x scaled to [-1, 1]); returns (predict(x), degree)."""
    ok = np.isfinite(y_nodes)
    while degree > 0 and len(_exponents(x_nodes.shape[1], degree)) > np.count_nonzero(ok):
        degree -= 1
    exps = _exponents(x_nodes.shape[1], degree)
    coef = np.linalg.lstsq(_design(x_nodes[ok], exps), y_nodes[ok], rcond=None)[0]
    return (lambda x: _design(x, exps) @ coef), degree


@dataclasses.dataclass
class Surface:
    """The misfit over the grid: measured at the runs, smooth on a fine mesh (parameters in their units)."""

    names: list[str]
    nodes: np.ndarray  # (n_runs, k) parameters of the runs
    chi2_nodes: np.ndarray  # (n_runs,) inf where a run lacks a measured front or failed
    axes: list[np.ndarray]  # the fine mesh along each parameter
    chi2_fine: np.ndarray  # (n1[, n2]) chi^2 of the smooth model, inf outside the runs' valid region
    best_model: np.ndarray  # (n_data,) the smooth model at the best fit
    degree: int
    max_residual_sigma: float  # largest |smooth - run| / error at the runs


def misfit_surface(names: list[str], nodes: np.ndarray, model: np.ndarray, data: list[Observation]) -> Surface:
    """Fit each measured quantity across the grid (model: (n_runs, n_data) run values, NaN when
    missing) and evaluate chi^2 of the smooth model on a fine mesh inside the grid. A mesh point
    counts only where its nearest run has every front the data need."""
    k = nodes.shape[1]
    if k not in DELTA_CHI2_68:
        raise ValueError(f"{k} fitted parameters ({', '.join(names)}) are not allowed; fit one or two")
    lo, hi = nodes.min(axis=0), nodes.max(axis=0)
    if np.any(hi <= lo):
        raise ValueError(f"every fitted parameter needs at least two values; {names} span {lo} .. {hi}")

    def scale(p):
        return 2.0 * (p - lo) / (hi - lo) - 1.0

    x_nodes = scale(nodes)
    distinct = min(len(np.unique(nodes[:, i])) for i in range(k))
    errors = np.array([o.error for o in data])
    predictors, degrees, resid = [], [], 0.0
    for j in range(len(data)):
        if not np.any(np.isfinite(model[:, j])):
            raise ValueError(f"no run of the grid has the {data[j].label} that the data hold (every run lacks "
                             "that front then): check the times against the runs' fronts.csv")
        f, d = smooth_model(x_nodes, model[:, j], min(MAX_DEGREE, distinct - 1))
        predictors.append(f)
        degrees.append(d)
        ok = np.isfinite(model[:, j])
        resid = max(resid, float(np.max(np.abs(f(x_nodes[ok]) - model[ok, j])) / errors[j]))
    axes = [np.linspace(lo[i], hi[i], FINE_POINTS[k]) for i in range(k)]
    mesh = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    x_mesh = scale(mesh)
    fine_model = np.stack([f(x_mesh) for f in predictors], axis=1)
    c = chi2(fine_model, data)
    chi2_nodes = chi2(model, data)
    c[~np.isfinite(chi2_nodes[_nearest(x_mesh, x_nodes)])] = np.inf
    best = int(np.argmin(c))
    return Surface(list(names), nodes, chi2_nodes, axes, c.reshape([len(a) for a in axes]), fine_model[best],
                   min(degrees), resid)


def _nearest(points: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """The index of the nearest node of each point."""
    dist = np.full(len(points), np.inf)
    nearest = np.zeros(len(points), dtype=int)
    for i, node in enumerate(nodes):
        d = np.sum((points - node) ** 2, axis=1)
        closer = d < dist
        dist[closer], nearest[closer] = d[closer], i
    return nearest


def _interval_status(lo, hi, best, a, b, step) -> str:
    at_lo, at_hi = lo <= a + 0.5 * step, hi >= b - 0.5 * step
    if at_lo and at_hi:
        return "unconstrained"
    if best <= a + 0.5 * step or best >= b - 0.5 * step:
        return "edge"
    return "lower_edge" if at_lo else "upper_edge" if at_hi else "constrained"


STATUS_NOTES = {
    "edge": "the best fit lies at the edge of the grid ({a:g} .. {b:g}): the grid does not bracket it; widen it",
    "unconstrained": "not constrained by the data over the grid {a:g} .. {b:g} (chi^2 changes by less than 1 "
                     "across it)",
    "lower_edge": "only an upper bound: the 1-sigma interval reaches the low end of the grid ({a:g})",
    "upper_edge": "only a lower bound: the 1-sigma interval reaches the high end of the grid ({b:g})",
    "constrained": "constrained by the data",
}


def best_fit(s: Surface) -> dict:
    """Best parameters, the 1-sigma interval of each (profile chi^2 - chi^2_min <= 1), the joint
    68 % region's extent, chi^2_min, and whether each parameter is constrained."""
    k = len(s.names)
    finite = np.isfinite(s.chi2_fine)
    if not np.any(finite):
        raise ValueError("no run of the grid has every front the data need: nothing to fit")
    c_min = float(s.chi2_fine[finite].min())
    idx = np.unravel_index(int(np.argmin(np.where(finite, s.chi2_fine, np.inf))), s.chi2_fine.shape)
    grids = np.meshgrid(*s.axes, indexing="ij")
    inside1 = s.chi2_fine <= c_min + 1.0
    inside68 = s.chi2_fine <= c_min + DELTA_CHI2_68[k]
    out = {"best": {}, "uncertainty": {}, "joint_68": {"delta_chi2": DELTA_CHI2_68[k]}}
    for i, name in enumerate(s.names):
        axis = s.axes[i]
        best = float(axis[idx[i]])
        lo, hi = float(grids[i][inside1].min()), float(grids[i][inside1].max())
        status = _interval_status(lo, hi, best, axis[0], axis[-1], axis[1] - axis[0])
        out["best"][name] = best
        out["uncertainty"][name] = {"minus": best - lo, "plus": hi - best, "lo": lo, "hi": hi, "status": status,
                                    "note": STATUS_NOTES[status].format(a=axis[0], b=axis[-1])}
        out["joint_68"][name] = [float(grids[i][inside68].min()), float(grids[i][inside68].max())]
    if k == 2:  # how the two trade against each other inside the joint region (scaled to the grid)
        a, b = (grids[i][inside68] / (s.axes[i][-1] - s.axes[i][0]) for i in range(2))
        out["joint_68"]["correlation"] = float(np.corrcoef(a, b)[0, 1]) if a.std() > 0 and b.std() > 0 else 0.0
    out["chi2_min"] = c_min
    return out


# ------------------------------------------------------------------------------------- the plot


DELTA_LEVELS = (0.0, 0.5, 1.0, 2.30, 4.0, 6.0, 9.0, 16.0, 25.0, 50.0, 100.0)


def plot_surface(path, s: Surface, result: dict, marks: dict[str, tuple]) -> Path:
    """The misfit surface as a PNG: chi^2 - chi^2_min of the smooth model against the parameters,
    the runs with their own chi^2, the 1-sigma and joint 68 % levels, the best fit and `marks`
    ({label: parameter values}, e.g. the base scene's)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 5.4))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(111)
    fig.subplots_adjust(bottom=0.26)
    best = [result["best"][n] for n in s.names]
    (_plot_line if len(s.names) == 1 else _plot_map)(fig, ax, s, result["chi2_min"], best, marks)
    ax.set_xlabel(s.names[0])
    ax.set_title(f"chi^2_min = {result['chi2_min']:.3g}; best "
                 + ", ".join(f"{n} = {v:.3g}" for n, v in zip(s.names, best)), fontsize=9)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    path = Path(path)
    with io.atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    return path


def _plot_line(fig, ax, s: Surface, c_min: float, best, marks) -> None:
    ok = np.isfinite(s.chi2_fine)
    ax.plot(s.axes[0][ok], s.chi2_fine[ok], "-", color="tab:blue", label="smooth model")
    fin = np.isfinite(s.chi2_nodes)
    ax.plot(s.nodes[fin, 0], s.chi2_nodes[fin], "o", color="k", label="runs")
    ax.axhline(c_min + 1.0, ls="--", color="gray", label="chi^2_min + 1 (1 sigma)")
    ax.axvline(best[0], color="tab:red", label="best fit")
    for label, (v,) in marks.items():
        ax.axvline(v, color="tab:orange", ls=":", label=label)
    ax.set_ylabel("chi^2")


def _plot_map(fig, ax, s: Surface, c_min: float, best, marks) -> None:
    from matplotlib.colors import BoundaryNorm

    X, Y = np.meshgrid(s.axes[0], s.axes[1], indexing="ij")
    delta = np.ma.masked_invalid(np.where(np.isfinite(s.chi2_fine), s.chi2_fine - c_min, np.nan))
    cf = ax.contourf(X, Y, delta, levels=DELTA_LEVELS, cmap="viridis_r", extend="max",
                     norm=BoundaryNorm(DELTA_LEVELS, 256, extend="max"))
    fig.colorbar(cf, ax=ax, label="chi^2 - chi^2_min", ticks=DELTA_LEVELS)
    ax.contour(X, Y, delta, levels=[1.0], colors="k", linestyles="--", linewidths=1)
    ax.contour(X, Y, delta, levels=[DELTA_CHI2_68[2]], colors="k", linestyles="-", linewidths=1)
    ax.set_facecolor("0.75")
    ax.plot(s.nodes[:, 0], s.nodes[:, 1], "k.", ms=4)
    top = s.nodes[:, 1].max()
    for (p0, p1), c in zip(s.nodes, s.chi2_nodes):
        ax.annotate("-" if not np.isfinite(c) else f"{c:.3g}", (p0, p1), fontsize=6,
                    xytext=(3, -8 if p1 == top else 2), textcoords="offset points")
    ax.plot(*best, "*", color="tab:red", ms=12, ls="none", label="best fit")
    for label, v in marks.items():
        ax.plot(*v, "P", color="tab:orange", ms=9, ls="none", label=label)
    ax.plot([], [], "k.", label="runs (their chi^2)")
    ax.plot([], [], "k--", lw=1, label="chi^2_min + 1 (1 sigma each)")
    ax.plot([], [], "k-", lw=1, label=f"chi^2_min + {DELTA_CHI2_68[2]} (joint 68 %)")
    if not np.all(np.isfinite(s.chi2_fine)):
        ax.fill([], [], color="0.75", label="runs lack a measured front")
    ax.set_ylabel(s.names[1])


# ------------------------------------------------------------------------------------- the fit


def fit_base(data: list[Observation], base=None, D_um: float | None = None):
    """The base scene of the fit: the given one (or a 1D column with tishock's defaults), D_um
    replaced when given, run until the last time the data need."""
    from tishock.scenarios.diamond import DiamondScene

    t_need = math.ceil(max(o.t_last_ns for o in data) / FRONT_SAMPLE_NS - 1e-6) * FRONT_SAMPLE_NS
    if base is None:
        base = DiamondScene(dim=1, D_um=D_um or DEFAULT_D_UM, t_end_ns=t_need)
    elif D_um is not None:
        base = dataclasses.replace(base, D_um=D_um)
    if base.t_end_ns < t_need - 1e-9:
        raise ValueError(f"the base scene's t_end_ns={base.t_end_ns:g} is not allowed; the data need the fronts "
                         f"until {t_need:g} ns")
    if base.G_GPa is not None:
        raise ValueError(f"the base scene's G_GPa={base.G_GPa:g} fixes the shear modulus, so the Poisson ratio "
                         "would not act; remove G_GPa to fit poisson")
    return base


def run_fit(data: list[Observation], base, grid: dict, out, log=print, **sweep_options) -> dict:
    """Run the grid through tishock.commands.sweep into `out`, fit the data and write fit.json, misfit.csv,
    data.csv and fit_surface.png there; returns fit.json's content."""
    rows = sweep.run_sweep(base, grid, out, log=log, **sweep_options)
    out = Path(out).resolve()
    names = [k for k, v in grid.items() if len(v) > 1]
    done = [r for r in rows if r["status"] == "done"]
    if not done:
        raise ValueError(f"no run of the sweep finished (logs in {out / 'logs'}): nothing to fit")
    nodes = np.array([[r[n] for n in names] for r in done], dtype=float).reshape(len(done), len(names))
    model = np.array([[model_value(o, fronts) for o in data]
                      for fronts in (read_fronts(out / r["run_dir"]) for r in done)])
    s = misfit_surface(names, nodes, model, data)
    result = best_fit(s)
    result.update(
        parameters=names, fixed={k: v[0] for k, v in grid.items() if len(v) == 1},
        grid={n: sorted({float(v) for v in grid[n]}) for n in names},
        base={k: getattr(base, k) for k in ("dim", "D_um", "intensity_W_cm2", "eos", "length_um", "t_end_ns")}
        | {"profiles": base.profiles or "tishock's own (tishock/data/ablator_profiles.csv)"},
        n_data=len(data), dof=len(data) - len(names),
        smooth_model={"degree": s.degree, "max_residual_sigma": s.max_residual_sigma},
        observations=[dataclasses.asdict(o) | {"label": o.label, "unit": o.unit, "best_fit_model": float(m)}
                      for o, m in zip(data, s.best_model)],
        runs=len(rows), failed_runs=[r["name"] for r in rows if r["status"] != "done"],
    )
    result["notes"] = fit_notes(result)
    write_data(out / "data.csv", data)
    _write_misfit(out / "misfit.csv", done, names, data, model, s.chi2_nodes)
    here = tuple(getattr(base, n) for n in names)
    marks = {"base scene (" + ", ".join(f"{n} {v:g}" for n, v in zip(names, here)) + ")": here}
    plot_surface(out / "fit_surface.png", s, result, marks)
    io.write_json_atomic(out / "fit.json", result)
    return result


def fit_notes(result: dict) -> list[str]:
    """Warnings worth reading next to the numbers."""
    notes = []
    r = result["joint_68"].get("correlation", 0.0)
    if abs(r) > 0.5:
        a, b = result["parameters"]
        notes.append(f"{a} and {b} are correlated in the joint 68 % region (r = {r:+.2f}): the data constrain "
                     f"a combination of them, a valley of low misfit, better than either alone")
    dof, c = result["dof"], result["chi2_min"]
    if dof > 0 and c > dof + 3 * math.sqrt(2 * dof):
        notes.append(f"chi^2_min = {c:.3g} for {dof} degree(s) of freedom: the model does not fit all the data "
                     "within their errors (the intervals are then too small)")
    if dof < 0:
        notes.append(f"{result['n_data']} data for {len(result['parameters'])} parameters: the fit is "
                     "underdetermined; expect a valley of equal misfit")
    if result["smooth_model"]["max_residual_sigma"] > 0.3:
        notes.append(f"the polynomial through the runs misses them by up to "
                     f"{result['smooth_model']['max_residual_sigma']:.2g} error bars: refine the grid")
    if result["failed_runs"]:
        notes.append(f"{len(result['failed_runs'])} run(s) failed and were left out: {', '.join(result['failed_runs'])}")
    return notes


def _write_misfit(path: Path, rows, names, data, model, chi2_nodes) -> None:
    buf = StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["name", *names, *(o.label for o in data), "chi2"])
    for r, m, c in zip(rows, model, chi2_nodes):
        w.writerow([r["name"], *(repr(float(r[n])) for n in names),
                    *("" if not np.isfinite(v) else repr(float(v)) for v in m), "" if not np.isfinite(c) else repr(float(c))])
    io.atomic_write_bytes(path, buf.getvalue().encode())


def format_result(result: dict) -> str:
    """The fit as text: best values with their 1-sigma intervals, the joint region, the notes."""
    lines = [f"best fit: chi^2_min = {result['chi2_min']:.3g} for {result['n_data']} data, "
             f"{len(result['parameters'])} parameter(s) (D = {result['base']['D_um']:g} um, "
             f"{result['runs']} runs)"]
    for name in result["parameters"]:
        u = result["uncertainty"][name]
        j = result["joint_68"][name]
        lines.append(f"  {name} = {result['best'][name]:.4g} +{u['plus']:.2g} -{u['minus']:.2g} (1 sigma: "
                     f"{u['lo']:.4g} .. {u['hi']:.4g}; joint 68 %: {j[0]:.4g} .. {j[1]:.4g}): {u['note']}")
    for o in result["observations"]:
        lines.append(f"  {o['label']}: measured {o['value']:.4g} +- {o['error']:.2g}, best fit model "
                     f"{o['best_fit_model']:.4g}")
    lines += [f"  note: {n}" for n in result["notes"]]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    """tishock fit: 0 when the fit is done, 2 on bad input, 130 when interrupted."""
    p = argparse.ArgumentParser(prog="tishock fit", description=__doc__.splitlines()[0],
                                epilog="Example: tishock fit --out runs/fit_paper --workers 2")
    p.add_argument("data", nargs="?", default=str(PAPER_DATA),
                   help="the measured fronts (CSV; default: the paper's speeds, tishock/data/experiment_fronts_fit.csv)")
    p.add_argument("--base", default=None, help="the base scene file (default: the 1D column, tishock's defaults)")
    p.add_argument("--D-um", type=float, default=None,
                   help=f"particle size of the runs, um (default: the base scene's, or {DEFAULT_D_UM} um)")
    p.add_argument("--Y-GPa", default="40:100:7",
                   help="the yield strengths: START:STOP:COUNT or a comma list (default 40:100:7)")
    p.add_argument("--poisson", default="0.05:0.25:5",
                   help="the Poisson ratios: START:STOP:COUNT or a comma list (default 0.05:0.25:5)")
    sweep.add_cluster_options(p)
    args = p.parse_args(argv)

    def job() -> int:
        from tishock.scenarios.diamond import DiamondScene

        data = read_data(args.data)
        base = fit_base(data, DiamondScene.from_toml(args.base) if args.base else None, args.D_um)
        grid = {"Y_GPa": sweep.parse_values(args.Y_GPa, "--Y-GPa"),
                "poisson": sweep.parse_values(args.poisson, "--poisson")}
        result = run_fit(data, base, grid, **sweep.cluster_kwargs(args))
        print(format_result(result), end="")
        print(f"wrote {Path(args.out) / 'fit.json'} and {Path(args.out) / 'fit_surface.png'}")
        return 0

    return sweep.guarded(job, f"the same command and --resume (--out {args.out})")


if __name__ == "__main__":
    sys.exit(main())

"""Measurement helpers shared by the run tests (fronts, speeds and plateau states of two-wave
1D runs; the piston's own is tishock.scenarios.piston.measure), and the paper's Table 1 read
straight from its CSV."""

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import tishock
from tishock import diagnostics as dg

TABLE1_CSV = Path(tishock.__file__).resolve().parent / "data" / "table1_sph.csv"
TABLE1_COLUMNS = {"elastic": ("u1_kms", "V1_kms", "rho1_gcc", "P1_GPa"),
                  "plastic": ("u2_kms", "V2_kms", "rho2_gcc", "P2_GPa")}
TABLE1_QUANTITIES = ("u_kms", "V_kms", "rho_gcc", "P_GPa")


#: the bound (s) on waiting for a subprocess or an event it should bring: generous enough that only
#: a hang reaches it (a cold kernel cache on a slow 2-core machine takes minutes), never a timing
HANG_S = 1800


#: the bound of the energy books of a run with the midpoint integrator (the default): it conserves
#: total energy to round-off; measured 0 to 3.3e-15 over the extremes' columns, the free surfaces,
#: the short runs and the pistons (a few thousand steps each), so 1e-12 leaves 300x for another
#: CPU's last digits and longer runs, and a broken balance (Heun's time error is 1e-4) fails it
MIDPOINT_BOOKS = 1e-12


def books_error(sim, start: dict) -> float:
    """Relative error of the energy books since `start`: |dE - W_piston| / |W_piston|."""
    end = sim.energy_books()
    work = end["piston_work"] - start["piston_work"]
    return abs((end["energy"] - start["energy"]) - work) / abs(work)


def lowest_released_e_MJkg(u_max_kms: float) -> float:
    """The lowest internal energy a particle released to P = 0 may show: -1e-4 u_max^2/2. The
    midpoint integrator books the kinetic energy's time-discretization error into e, so that
    total energy is exact; at a free surface that leaves e a little below 0 (measured on the 1e11
    column's free surface: -1.3e-5 u_max^2/2 at cfl 0.3, -1.4e-7 at 0.15, 0 at 0.075)."""
    return -1e-4 * 0.5 * u_max_kms ** 2


def paper_table1() -> dict:
    """The paper's Table 1 (tishock/data/table1_sph.csv), read here without tishock.report:
    t_ns -> {"elastic": {u_kms, V_kms, rho_gcc, P_GPa} or None (no such wave), "plastic": ...}."""
    with open(TABLE1_CSV) as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    return {float(r["t_ns"]): {wave: {q: float(r[c]) for q, c in zip(TABLE1_QUANTITIES, cols)} if r[cols[0]] else None
                               for wave, cols in TABLE1_COLUMNS.items()} for r in rows}






@dataclass
class TwoWaveRun:
    t_ns: np.ndarray
    elastic_um: np.ndarray
    plastic_um: np.ndarray
    V_elastic_kms: float
    V_plastic_kms: float
    precursor: dict  # u_kms, rho_gcc, P_GPa, sigma_yy_GPa between the fronts
    plastic: dict  # the same between the piston and the plastic front


STATE_KEYS = ("u_kms", "rho_gcc", "P_GPa", "sigma_yy_GPa")


def run_two_wave(sim, u_p_kms: float, u1_kms: float, t_end_ns: float, n_samples: int = 10,
                 x_window_um=None) -> TwoWaveRun:
    """Run an elastic-plastic piston scene and track both fronts: the elastic one where u crosses
    u1/2, the plastic one where it crosses (u1 + u_p)/2 (u1: the precursor velocity, used only to
    place the levels; a wrong level shifts a front by a constant and leaves its speed alone)."""
    ts, ye, yp = [], [], []
    for k in range(1, n_samples + 1):
        sim.run(t_end_ns * k / n_samples)
        prof = dg.axis_profile(sim.fields(), x_window_um)
        ts.append(sim.t_ns)
        ye.append(dg.front_position(prof.y_um, prof.u_kms, 0.5 * u1_kms))
        yp.append(dg.front_position(prof.y_um, prof.u_kms, 0.5 * (u1_kms + u_p_kms)))
    half = n_samples // 2
    Ve, _ = dg.fit_speed(ts[half:], ye[half:])
    Vp, _ = dg.fit_speed(ts[half:], yp[half:])
    y_piston = u_p_kms * sim.t_ns

    def window(lo, hi):
        return {q: dg.window_mean(prof.y_um, getattr(prof, q), lo, hi) for q in STATE_KEYS}

    gap = ye[-1] - yp[-1]
    pre = window(yp[-1] + 0.3 * gap, yp[-1] + 0.7 * gap)
    pla = window(y_piston + 0.3 * (yp[-1] - y_piston), y_piston + 0.7 * (yp[-1] - y_piston))
    return TwoWaveRun(np.array(ts), np.array(ye), np.array(yp), Ve, Vp, pre, pla)

"""Sod's shock tube (Sod, J. Comput. Phys. 27, 1 (1978)): the ideal-gas Riemann problem.

Left state rho 1, p 1; right state rho 0.125, p 0.1; gamma 1.4; diaphragm at x = 0 in a tube
[-0.5, 0.5] closed by walls (piston layers at rest). Numbers are read in tishock's units
(g/cm^3, GPa, um, ns), which form a consistent set. Particles sit on one lattice of spacing
1/n_cells; the density jump is carried by their masses. :func:`measure` runs it to t = 0.2 and
compares it with the exact solution (tishock.exact.riemann_ideal_gas).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tishock import diagnostics as dg
from tishock import exact
from tishock.materials import IdealGas, Material
from tishock.particles import ParticleSet
from tishock.simulation import PistonDrive, Simulation, SolverOptions

LEFT = dict(rho=1.0, p=1.0)
RIGHT = dict(rho=0.125, p=0.1)
GAMMA = 1.4


def setup(n_cells: int = 200, options: SolverOptions = SolverOptions(), n_wall_rows: int = 10) -> Simulation:
    """The tube with n_cells particles over [-0.5, 0.5] (D = 1/n_cells) and walls at both ends."""
    if not (isinstance(n_cells, int) and n_cells >= 20 and n_cells % 2 == 0):
        raise ValueError(f"n_cells={n_cells!r} is not allowed; it must be an even integer >= 20")
    D = 1.0 / n_cells
    half = n_cells // 2
    gas = Material("ideal_gas", IdealGas(gamma=GAMMA, rho0=LEFT["rho"]), None, source="Sod (1978)")

    def block(x0, n, state, drive=-1):
        e = state["p"] / ((GAMMA - 1.0) * state["rho"])
        part = ParticleSet.lattice(1, [x0], [n], D, state["rho"], e, drive=drive)
        part.mass[:] = state["rho"] * D
        return part

    particles = ParticleSet.concat(
        block(-0.5 - n_wall_rows * D, n_wall_rows, LEFT, drive=0), block(-0.5, half, LEFT),
        block(0.0, half, RIGHT), block(0.5, n_wall_rows, RIGHT, drive=0))
    return Simulation(particles, [gas], PistonDrive.constant(0.0), options, name="sod")


#: the time the tube is compared with the exact solution, and the window compared
T_COMPARE = 0.2
WINDOW = (-0.4, 0.4)


@dataclass(frozen=True)
class SodResult:
    """Sod's tube at T_COMPARE against the exact solution: the L1 density error over WINDOW, and
    the pressure and velocity between the rarefaction's tail and the contact (the star state)."""

    l1_rho: float
    p_star: float
    u_star: float


def measure(sim: Simulation) -> SodResult:
    """Run the tube to T_COMPARE and compare it with the exact Riemann solution."""
    sim.run(T_COMPARE)
    prof = dg.axis_profile(sim.fields())
    left, right = exact.GasState(LEFT["rho"], 0.0, LEFT["p"]), exact.GasState(RIGHT["rho"], 0.0, RIGHT["p"])
    rho_ex, _, _ = exact.riemann_ideal_gas(prof.y_um, sim.t_ns, left, right, GAMMA)
    inside = (prof.y_um > WINDOW[0]) & (prof.y_um < WINDOW[1])
    l1 = float(np.mean(np.abs(prof.rho_gcc[inside] - rho_ex[inside])) * (WINDOW[1] - WINDOW[0]))
    star = (prof.y_um > 0.0) & (prof.y_um < 0.15)  # between the fan tail and the contact
    return SodResult(l1, float(np.median(prof.P_GPa[star])), float(np.median(prof.u_kms[star])))

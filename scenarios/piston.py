"""A constant-velocity piston driven into a material at rest: the validation scene.

The sample occupies 0 <= y < length along the shock axis (x in 1D, y in 2D); below it a layer of
``n_piston_rows`` particle rows of the same material moves at u_p. In 2D the slab is periodic along
x with the given width, so a uniform piston gives the 1D problem. :func:`measure` runs it and
measures the shock's speed and plateau state (against tishock.exact.piston_shock).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from tishock import diagnostics as dg
from tishock.checks import check as _check

from tishock import materials as mat_lib
from tishock.materials import Material, Strength
from tishock.particles import ParticleSet
from tishock.simulation import PistonDrive, Simulation, SolverOptions


def setup(material: str | Material = "diamond", u_p_kms: float = 4.0, length_um: float = 40.0,
          D_um: float = 0.1, dim: int = 1, width_um: float | None = None, strength: Strength | None | str = "material",
          n_piston_rows: int = 10, options: SolverOptions = SolverOptions(), geometry: str = "planar") -> Simulation:
    """The piston scene, ready to run.

    material: a built-in name or a Material. strength: "material" (its own), None (hydro, Y = 0)
    or a Strength. width_um: the periodic width in 2D (default 16 D). geometry "rz" (2D): the
    slab as rings about the axis x = 0 out to a frictionless rigid wall at r = width_um (uniaxial
    strain, the 1D answer, at every r).
    """
    mat = mat_lib.get(material) if isinstance(material, str) else material
    if strength != "material":
        mat = mat.with_strength(strength)
    _check("D_um", D_um, D_um > 0 and math.isfinite(D_um), "a finite number > 0")
    _check("length_um", length_um, length_um >= 10 * D_um, f">= 10 D = {10 * D_um:g}")
    _check("dim", dim, dim in (1, 2), "1 or 2")
    _check("u_p_kms", u_p_kms, math.isfinite(u_p_kms), "a finite number")
    _check("n_piston_rows", n_piston_rows, isinstance(n_piston_rows, int) and n_piston_rows >= 3, "an integer >= 3")
    n_len = int(round(length_um / D_um))
    rho0, e0 = mat.rho0, mat.eos.e_ref
    if dim == 1:
        sample = ParticleSet.lattice(1, [0.0], [n_len], D_um, rho0, e0)
        piston = ParticleSet.lattice(1, [-n_piston_rows * D_um], [n_piston_rows], D_um, rho0, e0, drive=0)
        width = None
        drive = PistonDrive.constant(u_p_kms)
    else:
        width = 16 * D_um if width_um is None else width_um
        _check("width_um", width, width >= 8 * D_um, f">= 8 D = {8 * D_um:g}")
        n_w = int(round(width / D_um))
        width = n_w * D_um
        sample = ParticleSet.lattice(2, [0.0, 0.0], [n_w, n_len], D_um, rho0, e0)
        piston = ParticleSet.lattice(2, [0.0, -n_piston_rows * D_um], [n_w, n_piston_rows], D_um, rho0, e0,
                                     drive="column")
        # one column per x, each with its face particle (the sample follows the piston layer, x-major),
        # so that the piston_contact "slip" of the options can carry the columns with the face
        drive = replace(PistonDrive.constant(u_p_kms, n_columns=n_w),
                                    probe=tuple(n_w * n_piston_rows + np.arange(n_w) * n_len))
    particles = ParticleSet.concat(piston, sample)
    if geometry == "rz":
        _check("dim", dim, dim == 2, "2 with geometry 'rz'")
        return Simulation(particles.as_rings(), [mat], drive, options, mirror_x_um=(0.0, width), geometry="rz",
                          name="piston_rz")
    return Simulation(particles, [mat], drive, options, periodic_x_um=width, name=f"piston_{dim}d", geometry=geometry)


@dataclass
class PistonRun:
    """What :func:`measure` measured: the front's positions (um) at the sample times (ns), its
    speed, the plateau state behind it and the last profile."""

    t_ns: np.ndarray
    front_um: np.ndarray
    speed_kms: float
    plateau: dict | None  # u_kms, rho_gcc, P_GPa, e_MJkg between piston and front (None: no particle there yet)
    profile: dg.Profile


def measure(sim, u_p_kms: float, t_end_ns: float, n_samples: int = 10, x_window_um=None,
            callback=None) -> PistonRun:
    """Run a piston scene to t_end_ns, sampling the shock front (u = u_p/2) at n_samples times;
    the speed is the slope over the second half of the samples, the plateau state the mean over
    the middle 40 % between the piston face and the front. callback(sim) after each step."""
    ts, ys = [], []
    for k in range(1, n_samples + 1):
        sim.run(t_end_ns * k / n_samples, callback=callback)
        prof = dg.axis_profile(sim.fields(), x_window_um)
        ts.append(sim.t_ns)
        ys.append(dg.front_position(prof.y_um, prof.u_kms, 0.5 * u_p_kms))
    half = n_samples // 2
    speed, _ = dg.fit_speed(ts[half:], ys[half:])
    y_piston = u_p_kms * sim.t_ns
    lo = y_piston + 0.3 * (ys[-1] - y_piston)
    hi = y_piston + 0.7 * (ys[-1] - y_piston)
    in_window = (prof.y_um >= lo) & (prof.y_um <= hi)
    plateau = None if not np.any(in_window) else {  # a run too short to have a plateau has none
        q: dg.window_mean(prof.y_um, getattr(prof, q), lo, hi) for q in ("u_kms", "rho_gcc", "P_GPa", "e_MJkg")}
    return PistonRun(np.array(ts), np.array(ys), speed, plateau, prof)

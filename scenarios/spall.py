"""Acoustic spall: a plate driven by a pressure that falls linearly, with its exact answer.

A plate 0 <= x < L (1D) is pushed at x = 0 by p(t) = sigma0 (1 - t/tau) for 0 <= t <= tau (then
nothing): a compression pulse of length Lambda = c tau, its peak at the front, runs to the rear
free face x = L and reflects as tension. Where the reflected front has come back a distance x,
the tension there is the reflected peak sigma0 less what is left of the incident ramp,
sigma0 (1 - 2x/Lambda): 2 sigma0 x / Lambda. A material with spall strength sigma_sp fails first
where that reaches sigma_sp (a cutoff model; Kanel, Razorenov & Fortov (2004), sec. 6.1):

    scab thickness      x_s = Lambda sigma_sp / (2 sigma0)
    failure             x_s / c after the pulse reaches the face
    peak face velocity  2 sigma0 / (rho0 c)
    pullback            2 sigma_sp / (rho0 c)   (the face slows until the spall plane's signal,
                                                 2 x_s / c after arrival, when the ramp is down by sigma_sp)

These are exact for a linear acoustic material. :data:`LINEAR_DIAMOND` is one: diamond's density
and longitudinal sound speed at rest, a linear Us-up EoS with s = 0 and Gamma0 = 0, so that
P = rho0 c^2 (1 - rho0/rho) and the Lagrangian impedance rho c = rho0 c holds at any strain. A
pulse with a flat top gives no pullback under a cutoff model (the tension jumps to sigma0 at the
face), so the ramp matters. :func:`measure` runs the scene and reads the same four numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tishock import diagnostics as dg
from tishock import materials as mat_lib
from tishock.checks import check as _check
from tishock.eos import LinearUsUp
from tishock.materials import Material
from tishock.particles import ParticleSet
from tishock.simulation import PistonDrive, Simulation, SolverOptions


def sound_speeds(material: Material) -> tuple[float, float]:
    """(c_b, c_l) at rest (km/s): bulk and longitudinal, c_l^2 = c_b^2 + 4G/(3 rho0)."""
    B, G = (float(v) for v in material.moduli())
    return math.sqrt(B / material.rho0), math.sqrt((B + 4.0 * G / 3.0) / material.rho0)


#: a linear acoustic material with diamond's rho0, longitudinal speed at rest and spall strength
LINEAR_DIAMOND = Material(
    "linear_diamond", LinearUsUp(rho0=mat_lib.get("diamond").rho0, c0_kms=sound_speeds(mat_lib.get("diamond"))[1], s=0.0, gamma0=0.0), None,
    source="diamond's rho0 and c_l at rest (tishock.materials), s = 0, Gamma0 = 0: linear acoustics; "
           + mat_lib.DIAMOND_SPALL_SOURCE, spall_GPa=mat_lib.DIAMOND_SPALL_GPA)


@dataclass(frozen=True)
class SpallAnswer:
    """The four numbers of acoustic spall (see the module docstring)."""

    scab_um: float
    fail_after_arrival_ns: float
    u_fs_peak_kms: float
    pullback_kms: float


def exact(rho0: float, c_kms: float, sigma0_GPa: float, tau_ns: float, spall_GPa: float) -> SpallAnswer:
    """The exact acoustic answer for a linear material (module docstring)."""
    x_s = c_kms * tau_ns * spall_GPa / (2.0 * sigma0_GPa)
    Z = rho0 * c_kms
    return SpallAnswer(x_s, x_s / c_kms, 2.0 * sigma0_GPa / Z, 2.0 * spall_GPa / Z)


def setup(material: Material = LINEAR_DIAMOND, sigma0_GPa: float = 40.0, tau_ns: float = 1.0,
          length_um: float = 30.0, D_um: float = 0.1, n_piston_rows: int = 10,
          options: SolverOptions = SolverOptions()) -> Simulation:
    """The plate, its pressure drive (sampled every tau/200) and a piston layer that applies it."""
    _check("D_um", D_um, math.isfinite(D_um) and D_um > 0, "a finite number > 0")
    _check("length_um", length_um, length_um >= 20 * D_um, f">= 20 D = {20 * D_um:g}")
    _check("sigma0_GPa", sigma0_GPa, math.isfinite(sigma0_GPa) and sigma0_GPa > 0, "a finite number > 0")
    _check("tau_ns", tau_ns, math.isfinite(tau_ns) and tau_ns > 0, "a finite number > 0")
    n = int(round(length_um / D_um))
    rho0, e0 = material.rho0, material.eos.e_ref
    piston = ParticleSet.lattice(1, [-n_piston_rows * D_um], [n_piston_rows], D_um, rho0, e0, drive=0)
    plate = ParticleSet.lattice(1, [0.0], [n], D_um, rho0, e0)
    dt = tau_ns / 200
    t = np.arange(0, 401) * dt
    drive = PistonDrive(values=(sigma0_GPa * np.clip(1.0 - t / tau_ns, 0.0, 1.0))[None, :], t0_ns=0.0, dt_ns=dt,
                        mode="pressure", probe=(n_piston_rows,))  # the plate's first particle
    return Simulation(ParticleSet.concat(piston, plate), [material], drive, options, name="spall")


@dataclass
class SpallRun:
    """What :func:`measure` read: the four numbers, the free-surface history, the failed
    particles' starting positions and the pulse's arrival at the face."""

    answer: SpallAnswer | None  # None where no particle failed
    t_ns: np.ndarray
    u_fs_kms: np.ndarray
    arrival_ns: float
    failed_x0_um: np.ndarray
    pullback: dict
    x0_um: np.ndarray  # every particle's starting position (stored order)


def measure(sim: Simulation, length_um: float, t_end_ns: float) -> SpallRun:
    """Run to t_end_ns, recording at every step the rear face's velocity (the particles within
    h of it, mass-weighted) and the first failure (time, starting position of the particle that
    failed first). The scab thickness is the rear face's distance to that particle; the arrival
    is where the face velocity first reaches half its peak."""
    from tishock.kernels.probes import WeightedVelocity

    f0 = sim.fields()
    x0 = f0["x"][:, 0]
    D_um = float(f0["mass"][-1] / f0["rho"][-1])
    near = np.flatnonzero((f0["drive"] < 0) & (x0 > length_um - sim.options.h_factor * D_um))
    probe = WeightedVelocity(near, f0["mass"][near] / f0["mass"][near].sum(), 0)
    rows, first = [], {}

    def record(s):
        rows.append((s.t_ns, probe.value(s.state.U)))
        if not first:
            failed = np.flatnonzero(s.state.download(["failed"])["failed"])
            if len(failed):
                first.update(t_ns=s.t_ns, k=failed)

    sim.run(t_end_ns, callback=record)
    t, u = np.array(rows).T
    arrival = float(t[np.flatnonzero(u >= 0.5 * u.max())[0]])
    mat = sim.materials[0]
    pb = dg.pullback(t, u, mat.rho0, *sound_speeds(mat))
    answer = None
    if first:
        x_fail = x0[first["k"]]
        answer = SpallAnswer(length_um - float(np.max(x_fail)), first["t_ns"] - arrival, float(u.max()),
                             pb["delta_u_fs_kms"] if pb["delta_u_fs_kms"] is not None else float("nan"))
    failed_now = np.flatnonzero(sim.state.download(["failed"])["failed"])
    return SpallRun(answer, t, u, arrival, x0[failed_now], pb, x0)

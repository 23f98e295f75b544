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


def from_gauge(t_ns, p_GPa, gauge_um: float, length_um: float, rho0: float, c_kms: float,
               spall_GPa: float, dx_um: float = 0.005) -> SpallAnswer:
    """The acoustic answer for the pulse a run itself delivers: p(t), the compression (GPa,
    -sigma_xx) recorded at a Lagrangian gauge at X_g (um, a starting position) before the spall
    plane, carried to the rear free face X = L by linear acoustics in the Lagrangian frame (exact
    for :data:`LINEAR_DIAMOND`, whose Lagrangian impedance is rho0 c at any strain):

        tension   T(X, t) = p(t - (2L - X - X_g)/c) - p(t - (X - X_g)/c)   (incident + reflected)
        face      u_fs(t) = 2 p(t - (L - X_g)/c) / (rho0 c)

    The spall plane X_s and time t_s are the first place and time where T reaches the spall
    strength (the cutoff model of the module docstring); the scab is L - X_s, the failure time
    counts from the arrival (where u_fs first reaches half its peak, as :func:`measure` reads it),
    the pullback is the peak u_fs less u_fs when the spall plane's signal reaches the face,
    t_s + (L - X_s)/c. Only the incident pulse is used: the record up to the time the face's
    reflection comes back to the gauge, 2 (L - X_g)/c after the pulse's front (its first 1 % of
    the peak) passed it. The spall must happen inside that window (an error otherwise)."""
    t = np.asarray(t_ns, dtype=np.float64)
    p = np.asarray(p_GPa, dtype=np.float64)
    Z = rho0 * c_kms
    front = t[np.flatnonzero(p >= 0.01 * p.max())[0]]
    clean_end = front + 2.0 * (length_um - gauge_um) / c_kms
    keep = t < clean_end
    t, p = t[keep], p[keep]

    def p_in(tau):
        return np.interp(tau, t, p, left=0.0, right=np.nan)

    X = np.arange(gauge_um, length_um, dx_um)[:, None]
    # the tension at X and t reads p at gauge times up to t - (X - X_g)/c: those past the clean
    # record are NaN, and no failure is taken from them
    times = np.linspace(front + (length_um - gauge_um) / c_kms, clean_end + (length_um - gauge_um) / c_kms, 4000)[None, :]
    tension = p_in(times - (2 * length_um - X - gauge_um) / c_kms) - p_in(times - (X - gauge_um) / c_kms)
    over = np.nan_to_num(tension, nan=-np.inf) >= spall_GPa
    if not over.any():
        raise ValueError("the gauge's pulse does not reach the spall strength at the face before its record "
                         "meets the reflection: put the gauge farther from the rear face")
    first_t = np.where(over.any(axis=0))[0][0]
    X_s = float(X[np.flatnonzero(over[:, first_t])[-1], 0])  # the plane nearest the face that fails first
    t_s = float(times[0, first_t])

    def u_fs(tau):
        return 2.0 * p_in(tau - (length_um - gauge_um) / c_kms) / Z

    tt = np.linspace(front, clean_end + (length_um - gauge_um) / c_kms, 20000)
    u = np.nan_to_num(u_fs(tt), nan=0.0)
    arrival = float(tt[np.flatnonzero(u >= 0.5 * u.max())[0]])
    peak = float(u[tt <= t_s + (length_um - X_s) / c_kms].max())
    return SpallAnswer(length_um - X_s, t_s - arrival, peak, peak - float(u_fs(t_s + (length_um - X_s) / c_kms)))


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
    gauge_um: float | None = None  # the gauge's starting position (None: no gauge)
    gauge_p_GPa: np.ndarray | None = None  # the compression -sigma_xx there at each of t_ns


def measure(sim: Simulation, length_um: float, t_end_ns: float, gauge_um: float | None = None) -> SpallRun:
    """Run to t_end_ns, recording at every step the rear face's velocity (the particles within
    h of it, mass-weighted), the first failure (time, starting position of the particle that
    failed first) and, with gauge_um, the compression -sigma_xx of the particle that starts
    nearest gauge_um (a Lagrangian gauge, for :func:`from_gauge`). The scab thickness is the rear
    face's distance to the particle that failed first; the arrival is where the face velocity
    first reaches half its peak."""
    from tishock.kernels.probes import WeightedVelocity

    f0 = sim.fields()
    x0 = f0["x"][:, 0]
    D_um = float(f0["mass"][-1] / f0["rho"][-1])
    near = np.flatnonzero((f0["drive"] < 0) & (x0 > length_um - sim.options.h_factor * D_um))
    probe = WeightedVelocity(near, f0["mass"][near] / f0["mass"][near].sum(), 0)
    rows, first, gauge = [], {}, []
    k_gauge = None if gauge_um is None else int(np.argmin(np.where(f0["drive"] < 0, np.abs(x0 - gauge_um), np.inf)))

    def record(s):
        rows.append((s.t_ns, probe.value(s.state.U)))
        if k_gauge is not None:
            g = s.state.download(["P"] + (["S"] if s.strength else []))
            gauge.append(float(g["P"][k_gauge]) - (float(g["S"][k_gauge, 0]) if s.strength else 0.0))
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
    return SpallRun(answer, t, u, arrival, x0[failed_now], pb, x0, None if k_gauge is None else float(x0[k_gauge]),
                    None if k_gauge is None else np.array(gauge))

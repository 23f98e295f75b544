"""A smooth acoustic pulse: the scene that measures a scheme's order of convergence.

A plate 0 <= X < L (1D) of a linear acoustic material (:data:`tishock.scenarios.spall.LINEAR_DIAMOND`:
diamond's rho0 and c_l at rest, s = 0, Gamma0 = 0, so P = rho0 c^2 (1 - V/V0) and the wave equation
is linear in the Lagrangian coordinate X at any amplitude) is pushed at X = 0 by a piston whose
velocity is one smooth bump,

    v_P(t) = v0 sin^2(pi t / tau)   (0 <= t <= tau; 0 after),

continuous with its first derivative. Its exact answer is the bump carried at the sound speed c:
the particle that starts at X has u(X, t) = v_P(t - X/c). The error of a run is the L1 norm of
u - u_exact over the particles whose X lies in [x_min, c t] (away from the piston's face, whose
wall contact is first order in every scheme), in units of the bump's own L1 norm there. A scheme
of order p gives errors falling as D^p; the pulse is resolved by c tau / D particles.
"""

from __future__ import annotations

import math

import numpy as np

from tishock.checks import check as _check
from tishock.particles import ParticleSet
from tishock.scenarios.spall import LINEAR_DIAMOND, sound_speeds
from tishock.simulation import PistonDrive, Simulation, SolverOptions


def piston_velocity_kms(t_ns, v0_kms: float, tau_ns: float):
    """v_P(t) = v0 sin^2(pi t/tau) on [0, tau], 0 elsewhere (km/s)."""
    t = np.asarray(t_ns, dtype=np.float64)
    return np.where((t >= 0) & (t <= tau_ns), v0_kms * np.sin(np.pi * t / tau_ns) ** 2, 0.0)


def exact_velocity_kms(x0_um, t_ns: float, v0_kms: float, tau_ns: float, c_kms: float):
    """u(X, t) = v_P(t - X/c): the exact particle velocity of the particle starting at X (km/s)."""
    return piston_velocity_kms(t_ns - np.asarray(x0_um) / c_kms, v0_kms, tau_ns)


def setup(D_um: float, v0_kms: float = 0.5, tau_ns: float = 0.4, length_um: float = 30.0,
          n_piston_rows: int = 10, options: SolverOptions = SolverOptions()) -> Simulation:
    """The plate, its piston layer and the bump's velocity table (sampled every tau/400)."""
    _check("D_um", D_um, math.isfinite(D_um) and D_um > 0, "a finite number > 0")
    _check("length_um", length_um, length_um >= 20 * D_um, f">= 20 D = {20 * D_um:g}")
    _check("tau_ns", tau_ns, math.isfinite(tau_ns) and tau_ns > 0, "a finite number > 0")
    material = LINEAR_DIAMOND.with_spall(None)
    rho0, e0 = material.rho0, material.eos.e_ref
    piston = ParticleSet.lattice(1, [-n_piston_rows * D_um], [n_piston_rows], D_um, rho0, e0, drive=0)
    plate = ParticleSet.lattice(1, [0.0], [int(round(length_um / D_um))], D_um, rho0, e0)
    dt = tau_ns / 400
    t = np.arange(0, 402) * dt
    drive = PistonDrive(values=piston_velocity_kms(t, v0_kms, tau_ns)[None, :], t0_ns=0.0, dt_ns=dt)
    return Simulation(ParticleSet.concat(piston, plate), [material], drive, options, name="pulse")


def l1_error(D_um: float, t_ns: float = 1.2, x_min_um: float = 3.0, v0_kms: float = 0.5, tau_ns: float = 0.4,
             options: SolverOptions = SolverOptions()) -> float:
    """Run the pulse to t_ns; the relative L1 error of u over the particles starting in
    [x_min, c t] (module docstring)."""
    c = sound_speeds(LINEAR_DIAMOND)[0]
    _check("t_ns", t_ns, tau_ns + x_min_um / c < t_ns, f"> tau + x_min/c = {tau_ns + x_min_um / c:.3g} ns "
           "(the whole bump past x_min)")
    sim = setup(D_um, v0_kms, tau_ns, length_um=c * t_ns + 3.0, options=options)
    x0 = sim.fields()["x"][:, 0]
    sim.run(t_ns)
    f = sim.fields()
    keep = (f["drive"] < 0) & (x0 >= x_min_um) & (x0 <= c * t_ns)
    exact = exact_velocity_kms(x0[keep], t_ns, v0_kms, tau_ns, c)
    return float(np.sum(np.abs(f["U"][keep, 0] - exact)) / np.sum(np.abs(exact)))

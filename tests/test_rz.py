"""The axisymmetric (r, z) geometry (tishock.kernels.sph, PHYSICS.md section 10) against exact
answers: a uniform stress at rest, homologous radial expansion (below and past yield), Noh's
implosion (cylindrical and spherical), Sedov's spherical blast, the 1D diamond two-wave states in
a wide rz slab, and the checks that refuse what rz cannot take."""

import math

import numpy as np
import pytest

from tishock import materials as M
from tishock.eos import IdealGas
from tishock.materials import Material, Strength
from tishock.particles import ParticleSet
from tishock.simulation import Simulation, SolverOptions

ALUMINIUM = M.get("aluminium")


def rz_lattice(nr: int, nz: int, D: float, rho: float, e: float = 0.0, z0: float = 0.0) -> ParticleSet:
    """Rings on the square lattice r = (i + 1/2) D, z = z0 + (k + 1/2) D."""
    return ParticleSet.lattice(2, [0.0, z0], [nr, nz], D, rho, e).as_rings()


def test_a_uniform_stress_stays_at_rest_axis_rows_included(f64):
    """sigma_rr = sigma_tt (the only uniform stress in equilibrium in rz: (sigma_rr - sigma_tt)/r
    and sigma_rz/r must vanish), with a deviator S_zz = -2 S_rr: no particle away from the free
    z faces accelerates, the two rows at the axis and the rows at the outer wall included."""
    mat = ALUMINIUM.with_strength(Strength(Y_GPa=10.0, G_GPa=27.6))
    D, nr, nz = 1.0, 12, 30
    rho = 1.01 * mat.rho0
    sim = Simulation(rz_lattice(nr, nz, D, rho), [mat], options=SolverOptions(skip_at_rest=False),
                     geometry="rz", mirror_x_um=(0.0, nr * D))
    s = 0.5  # GPa
    sim.state.upload({"S": np.tile([s, -2.0 * s, 0.0], (sim.n, 1))})
    sim._evaluate(0.0)
    f = sim.state.download(["x", "dU", "de", "theta_dot", "P"])
    sig_scale = float(np.max(f["P"])) + 3 * s
    interior = np.abs(f["x"][:, 1] - 0.5 * nz * D) < 0.5 * nz * D - 3 * 2.4 * D  # three supports from the faces
    assert np.sum(interior & (f["x"][:, 0] < 2 * D)) >= 2 * 15  # the two axis rows are among them
    a_scale = sig_scale / (rho * D)
    assert np.max(np.abs(f["dU"][interior])) < 1e-12 * a_scale
    assert np.max(np.abs(f["de"][interior])) == 0.0 and np.max(np.abs(f["theta_dot"][interior])) == 0.0


def _homologous_expansion(mat: Material, a_per_ns: float, t_end_ns: float, D: float = 1.0, nr: int = 16, nz: int = 12):
    """Every ring moving at U_r = a r0 (held: the velocities and their rates are reset after each
    step), r = r0 (1 + a t): the fields at t_end."""
    p = rz_lattice(nr, nz, D, mat.rho0, mat.eos.e_ref)
    U = np.stack([a_per_ns * p.x[:, 0], np.zeros(p.n)], axis=1)
    p.U = U
    sim = Simulation(p, [mat], options=SolverOptions(skip_at_rest=False), geometry="rz")
    U_held = sim.state.download(["U"])["U"]
    held = {"U": U_held, "dU": np.zeros_like(U_held)}  # (the midpoint rule's predictor reads the last dU)
    sim.state.upload(held)
    while sim.t_ns < t_end_ns * (1 - 1e-12):
        sim.step(dt_max_ns=min(0.02, t_end_ns - sim.t_ns))
        sim.state.upload(held)
    return sim.fields(), U_held


@pytest.mark.parametrize("where", ["elastic", "plastic"])
def test_homologous_radial_expansion(f64, where):
    """rho = rho0/(1 + a t)^2 everywhere (axis rows and free faces included: the B-corrected
    velocity gradient is exact for a linear field); below yield with a constant G,
    S_rr = S_tt = (2/3) G ln(1 + a t), S_zz = -(4/3) G ln(1 + a t), S_rz = 0; past yield the von
    Mises invariant with S_tt in it, sqrt(3/2 (S_rr^2 + S_zz^2 + S_tt^2 + 2 S_rz^2)), is Y."""
    Y = 1e4 if where == "elastic" else 0.29
    G = 27.6
    mat = ALUMINIUM.with_strength(Strength(Y_GPa=Y, G_GPa=G))
    a, t_end = 0.02, 2.0
    f, U = _homologous_expansion(mat, a, t_end)
    growth = 1.0 + a * t_end
    assert np.allclose(f["rho"], mat.rho0 / growth ** 2, rtol=2e-5)
    assert np.allclose(f["x"][:, 0], U[:, 0] / a * growth, rtol=1e-12)
    S = f["S"]
    S_tt = -(S[:, 0] + S[:, 1])
    if where == "elastic":
        strain = math.log(growth)
        assert np.allclose(S[:, 0], 2 / 3 * G * strain, rtol=1e-4)
        assert np.allclose(S_tt, 2 / 3 * G * strain, rtol=1e-4)
        assert np.allclose(S[:, 1], -4 / 3 * G * strain, rtol=1e-4)
        assert np.max(np.abs(S[:, 2])) < 1e-9 * G * strain
    else:
        sigma_e = np.sqrt(1.5 * (S[:, 0] ** 2 + S[:, 1] ** 2 + S_tt ** 2 + 2 * S[:, 2] ** 2))
        assert np.allclose(sigma_e, Y, rtol=1e-9)
        assert np.allclose(S[:, 0], S_tt, rtol=1e-9)  # the flow keeps S_rr = S_tt

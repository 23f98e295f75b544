"""Issue 14, lever 1: the one-evaluation midpoint integrator against Heun (tishock.kernels.sph):
the same waves, energy conserved to round-off, second order in time."""

import numpy as np
import pytest

from tishock import exact
from tishock import diagnostics as dg
from tishock.scenarios import diamond, piston
from tishock.simulation import SolverOptions


@pytest.mark.parametrize("u_p", [4.0, 6.0])
def test_midpoint_piston_matches_rankine_hugoniot_with_exact_books(f64, u_p):
    """A hydrodynamic piston into diamond (D = 0.1 um, 2 ns): the midpoint integrator's shock
    state is within the RH tolerance of test_piston_hydro (0.25 %; measured as Heun's to 0.005 %
    in Us, rho, P), its e closer to RH than Heun's (measured +0.001 % against +0.043 % at 6 km/s),
    in half the rates evaluations; the energy books balance to round-off (the kinetic energy's
    change is booked against the work it was evaluated with)."""
    runs = {}
    for integrator in ("heun", "midpoint"):
        sim = piston.setup("diamond", u_p_kms=u_p, length_um=50.0, D_um=0.1, strength=None,
                           options=SolverOptions(integrator=integrator))
        start = sim.energy_books()
        run = piston.measure(sim, u_p, 2.0)
        end = sim.energy_books()
        books = abs(end["energy"] - start["energy"] - end["piston_work"]) / end["piston_work"]
        runs[integrator] = (run, books)
    ex = exact.piston_shock(sim.materials[0].eos, u_p)
    (heun, heun_books), (mid, mid_books) = runs["heun"], runs["midpoint"]
    print(f"u_p {u_p}: books heun {heun_books:.2e} midpoint {mid_books:.2e}")
    for q, exact_value in (("rho_gcc", ex.rho_gcc), ("P_GPa", ex.P_GPa), ("e_MJkg", ex.e_MJkg)):
        err = mid.plateau[q] / exact_value - 1
        print(f"  {q}: midpoint {100 * err:+.4f} %, heun {100 * (heun.plateau[q] / exact_value - 1):+.4f} %")
        assert abs(err) < 0.0025, q
    assert mid.speed_kms == pytest.approx(ex.Us_kms, rel=0.0025)
    assert abs(mid.plateau["e_MJkg"] / ex.e_MJkg - 1) <= abs(heun.plateau["e_MJkg"] / ex.e_MJkg - 1) + 1e-4
    assert mid_books < 1e-12 < heun_books


def _column_u(cfl: float, integrator: str = "midpoint", t_ns: float = 5.0):
    """u(x) of the 6e12 column (D = 0.5 um) at t_ns on the initial lattice's positions' grid."""
    sim = diamond.setup(diamond.DiamondScene(dim=1, D_um=0.5, t_end_ns=t_ns, cfl=cfl, integrator=integrator))
    sim.run(t_ns)
    prof = dg.axis_profile(sim.fields())
    grid = np.linspace(0.0, 120.0, 1201)
    return np.interp(grid, prof.y_um, prof.u_kms), sim.steps


def test_midpoint_is_second_order_in_time(f64):
    """The laser-driven column (elastic precursor, plastic shock, release) at 5 ns: the L1
    difference of u(x) from a run at a quarter of the smallest time step falls as dt^p with
    p >= 1.7 between cfl 0.3 and 0.15 (the predictor's O(dt^2) error keeps the midpoint rule
    second order); Heun's at the same cfl is of the same size (measured: order 1.94; 8.6e-4 km/s
    against Heun's 4.4e-4)."""
    ref, _ = _column_u(0.0375)
    err = {cfl: np.mean(np.abs(_column_u(cfl)[0] - ref)) for cfl in (0.3, 0.15)}
    heun = np.mean(np.abs(_column_u(0.3, "heun")[0] - ref))
    order = np.log2(err[0.3] / err[0.15])
    print(f"L1 error of u: cfl 0.3 {err[0.3]:.3e}, 0.15 {err[0.15]:.3e} km/s: order {order:.2f}; heun 0.3 {heun:.3e}")
    assert order >= 1.7
    assert err[0.3] < 3.0 * heun

"""Issue 2, must-show 1 and 3: a piston into diamond (Y = 0) against Rankine-Hugoniot, and the
conservation books."""

import numpy as np
import pytest

from helpers import MIDPOINT_BOOKS
from tishock import exact
from tishock.scenarios import piston

T_END_NS = 2.0


def relative_errors(u_p, D, material="diamond"):
    sim = piston.setup(material, u_p_kms=u_p, length_um=20.0 * T_END_NS + 10.0, D_um=D, strength=None)
    run = piston.measure(sim, u_p, T_END_NS)
    ex = exact.piston_shock(sim.materials[0].eos, u_p)
    return {
        "Us": run.speed_kms / ex.Us_kms - 1,
        "rho": run.plateau["rho_gcc"] / ex.rho_gcc - 1,
        "P": run.plateau["P_GPa"] / ex.P_GPa - 1,
        "e": run.plateau["e_MJkg"] / ex.e_MJkg - 1,
        "u": run.plateau["u_kms"] / u_p - 1,
    }


@pytest.mark.parametrize("material", ["diamond", "diamond_gmg"])
@pytest.mark.parametrize("u_p", [2.0, 4.0, 6.0])
def test_piston_matches_rankine_hugoniot_at_two_resolutions(f64, u_p, material):
    """Linear Us-up and the fitted generalized Mie-Grüneisen EoS (issue 4, must-show 5): the plateau
    within 0.25 % of Rankine-Hugoniot at D = 0.1 and 0.05 um. The state is not shown to converge:
    its error is at a floor that does not depend on D (below), so halving D is held to leave it
    where it was (within 5 %), not to shrink it."""
    coarse = relative_errors(u_p, 0.1, material)
    fine = relative_errors(u_p, 0.05, material)
    print(f"{material} u_p={u_p}: D=0.1 {coarse}\n        D=0.05 {fine}")
    # the issue asks 2 %, the README says 0.2 %: measured at most 0.16 % (P at 6 km/s: +0.158 % with
    # the linear Us-up EoS, +0.141 % with the generalized MG, at both D; every other error < 0.08 %)
    for q in ("Us", "rho", "P", "e"):
        assert abs(coarse[q]) < 0.0025, (q, coarse)
        assert abs(fine[q]) < 0.0025, (q, fine)
    # halving D does not make the state worse: at D = 0.1 um the errors are already at their
    # D-independent floor (P +0.16 % / +0.14 % at 6 km/s at both D; at 2 km/s P < 0.002 %, e 0.06 %
    # at D = 0.1 and 0.0006 % at 0.05)
    fine_total, coarse_total = sum(abs(v) for v in fine.values()), sum(abs(v) for v in coarse.values())
    assert fine_total < 1.05 * coarse_total + 1e-4


def test_conservation_books(f64):
    """The momentum and energy in the particles equal what the piston put in (mass is exact by
    construction: particle masses are constants), and the particle volumes add up to the
    compressed column's length."""
    sim = piston.setup("diamond", u_p_kms=4.0, length_um=30.0, D_um=0.1, strength=None)
    books0 = sim.energy_books()
    sim.run(1.0)
    books = sim.energy_books()
    f = sim.fields()
    free = f["drive"] < 0
    volume = np.sum(f["mass"][free] / f["rho"][free])
    length = 30.0 - 4.0 * sim.t_ns  # the piston face moved 4 km/s x t into the 30 um column
    assert volume == pytest.approx(length, rel=2e-3)
    dp = books["momentum"] - books0["momentum"]
    assert np.allclose(dp, books["piston_impulse"], rtol=1e-9)
    dE = books["energy"] - books0["energy"]
    print(f"books: energy {abs(dE / books['piston_work'] - 1):.2e}")
    # the midpoint integrator books the kinetic energy's time error into e: the residual is
    # round-off (measured 1.1e-16)
    assert dE == pytest.approx(books["piston_work"], rel=MIDPOINT_BOOKS)
    assert books["piston_work"] > 0

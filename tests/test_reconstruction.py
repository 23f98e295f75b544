"""Issue 15: second-order contact states (reconstruction = "second"): the formulas, the order of
convergence on a smooth pulse, Rankine-Hugoniot and conservation, and the options."""

import numpy as np
import pytest

from tishock import exact
from tishock.kernels import riemann
from tishock.scenarios import diamond, piston, pulse
from tishock.simulation import SolverOptions

SECOND = SolverOptions(reconstruction="second")


def test_minmod():
    a = np.array([1.0, -2.0, 3.0, 0.0, -1.0])
    b = np.array([2.0, -1.0, -1.0, 5.0, -1.0])
    assert np.array_equal(riemann.minmod(a, b), [1.0, -1.0, 0.0, 0.0, -1.0])
    assert np.array_equal(riemann.minmod(-a, -b), -riemann.minmod(a, b))  # odd: both sides of a pair agree


def _contact(u_i, u_j, s_i, s_j, Z_i, Z_j, slopes):
    s_ip, s_jp = riemann.characteristic_states(u_i, u_j, s_i, s_j, Z_i, Z_j, *slopes)
    return riemann.contact_state(u_i, u_j, s_ip, s_jp, Z_i, Z_j)


def test_characteristic_states_are_exact_for_linear_fields():
    """u and s linear along the pair (their slopes over the separation equal their jumps): the
    contact gets the midpoint's values, u* = (u_i + u_j)/2, s* = (s_i + s_j)/2, which first order
    misses by the Riemann solver's dissipation."""
    u_i, u_j, s_i, s_j, Z = 1.0, 1.2, -40.0, -44.0, 67.0
    du, ds = u_j - u_i, s_j - s_i
    u_star, s_star = _contact(u_i, u_j, s_i, s_j, Z, Z, (du, du, ds, ds))
    assert u_star == pytest.approx(0.5 * (u_i + u_j), rel=1e-12)
    assert s_star == pytest.approx(0.5 * (s_i + s_j), rel=1e-12)
    u1, s1 = riemann.contact_state(u_i, u_j, s_i, s_j, Z, Z)
    assert abs(s1 - 0.5 * (s_i + s_j)) > 1.0  # first order: Z (u_j - u_i)/2 = 6.7 GPa of dissipation
    assert _contact(u_i, u_j, s_i, s_j, Z, Z, (0.0, 0.0, 0.0, 0.0)) == (u1, s1)  # zero slopes: first order


def test_characteristic_states_are_antisymmetric_and_bounded():
    """Seen from j (separation reversed: normal velocities and slopes change sign, tractions keep
    theirs), the pair gets the same traction and the opposite velocity, bit for bit; each side's
    characteristic stays between its values at the two particles (no new extremum), whatever the
    slopes."""
    rng = np.random.default_rng(3)
    u_i, u_j, s_i, s_j = rng.normal(size=(4, 200))
    Z_i, Z_j = rng.uniform(0.5, 2.0, size=(2, 200))
    du_i, du_j, ds_i, ds_j = 5.0 * rng.normal(size=(4, 200))
    u_star, s_star = _contact(u_i, u_j, s_i, s_j, Z_i, Z_j, (du_i, du_j, ds_i, ds_j))
    u_back, s_back = _contact(-u_j, -u_i, s_j, s_i, Z_j, Z_i, (du_j, du_i, -ds_j, -ds_i))
    assert np.array_equal(s_star, s_back) and np.array_equal(u_star, -u_back)
    s_ip, s_jp = riemann.characteristic_states(u_i, u_j, s_i, s_j, Z_i, Z_j, du_i, du_j, ds_i, ds_j)
    w_i = s_ip - Z_i * u_i  # the outgoing characteristic of i at the contact
    lo, hi = np.minimum(s_i - Z_i * u_i, s_j - Z_i * u_j), np.maximum(s_i - Z_i * u_i, s_j - Z_i * u_j)
    assert np.all((w_i >= lo - 1e-12) & (w_i <= hi + 1e-12))
    w_j = s_jp + Z_j * u_j
    lo, hi = np.minimum(s_i + Z_j * u_i, s_j + Z_j * u_j), np.maximum(s_i + Z_j * u_i, s_j + Z_j * u_j)
    assert np.all((w_j >= lo - 1e-12) & (w_j <= hi + 1e-12))


def test_order_of_convergence_on_a_smooth_pulse(f64):
    """The smooth pulse (scenarios.pulse, exact: the bump carried at c): the L1 error falls as D^p
    with p >= 1.7 for second order and ~1 for first (measured from D = 0.1 to 0.05 um: 1.85 and
    0.83; from 0.2 to 0.1: 1.72 and 0.74), and second order at 0.2 um beats first order at 0.05."""
    Ds = (0.2, 0.1, 0.05)
    first = [pulse.l1_error(D) for D in Ds]
    second = [pulse.l1_error(D, options=SECOND) for D in Ds]
    order = lambda e: np.log(e[-2] / e[-1]) / np.log(Ds[-2] / Ds[-1])  # noqa: E731
    print("first", first, order(first), "second", second, order(second))
    assert order(second) >= 1.7
    assert 0.6 <= order(first) <= 1.3
    assert second[0] < first[-1]


def test_the_pulse_answer_is_the_carried_bump():
    c, v0, tau = 18.0, 0.5, 0.4
    x0 = np.array([0.0, 0.5 * c * tau, c * 1.0])
    assert np.allclose(pulse.exact_velocity_kms(x0, 0.2, v0, tau, c), [v0, 0.0, 0.0])
    assert pulse.exact_velocity_kms(c * 0.1, 0.3, v0, tau, c) == pytest.approx(v0)
    with pytest.raises(ValueError, match="t_ns"):
        pulse.l1_error(0.1, t_ns=0.3)


@pytest.mark.parametrize("u_p", [2.0, 4.0, 6.0])
def test_second_order_piston_matches_rankine_hugoniot(f64, u_p):
    """Within the first-order scheme's tolerance, 0.25 % (measured at D = 0.1: at most P +0.152 %
    at 6 km/s, as first order: the shock's own pairs take first-order states), and the books at
    round-off."""
    sim = piston.setup("diamond", u_p_kms=u_p, length_um=50.0, D_um=0.1, strength=None, options=SECOND)
    books0 = sim.energy_books()
    run = piston.measure(sim, u_p, 2.0)
    ex = exact.piston_shock(sim.materials[0].eos, u_p)
    errors = {"Us": run.speed_kms / ex.Us_kms - 1, "rho": run.plateau["rho_gcc"] / ex.rho_gcc - 1,
              "P": run.plateau["P_GPa"] / ex.P_GPa - 1, "e": run.plateau["e_MJkg"] / ex.e_MJkg - 1}
    print(u_p, errors)
    assert max(abs(v) for v in errors.values()) < 0.0025, errors
    books = sim.energy_books()
    assert (books["energy"] - books0["energy"]) == pytest.approx(books["piston_work"], rel=1e-12)
    assert np.allclose(books["momentum"] - books0["momentum"], books["piston_impulse"], rtol=1e-9)


def test_reconstruction_is_validated():
    with pytest.raises(ValueError, match="reconstruction='third'"):
        SolverOptions(reconstruction="third")
    with pytest.raises(ValueError, match="reconstruction"):
        diamond.DiamondScene(reconstruction="linear")
    assert diamond.DiamondScene(reconstruction="second").solver_options().reconstruction == "second"


def test_second_order_costs_two_gradients_per_particle(f64):
    """The gradients (velocity dim x dim, stress components x dim) are the only added fields:
    +80 bytes per particle in 2D f64, +16 in 1D."""
    import taichi as ti

    from tishock.kernels.state import ParticleState

    for dim, extra in ((1, 2 * 8), (2, 10 * 8)):
        first, second = (ParticleState(100, dim, ti.f64, strength=True, gradients=g) for g in (False, True))
        assert second.bytes_per_particle() - first.bytes_per_particle() == extra


def test_report_says_what_the_run_s_resolution_gets_wrong():
    """tishock report reads the trade study's table (tishock/data/tradeoffs.csv): for a run's
    dimension, order and D (or the nearest measured D) it quotes the measured errors."""
    from tishock import report

    rows = report.measured_tradeoffs()
    row = next(r for r in rows if r["dim"] == 2 and r["reconstruction"] == "first" and r["D_um"] == 2.0
               and r["axis"] == "D")
    note = report.resolution_note({"scene": "diamond_2d", "dim": 2, "reconstruction": "first", "D_um": 2.0})
    assert "this D" in note and f"states {row['state_pct']:.3g} %" in note and f"Table 1 {row['table1_pct']:.3g} %" in note
    near = report.resolution_note({"scene": "diamond_1d", "dim": 1, "reconstruction": "second", "D_um": 0.3})
    assert "the nearest measured D, 0.25 um" in near and "second-order" in near
    ref = report.resolution_note({"scene": "diamond_1d", "D_um": 0.05})  # an older summary: first order, 1D
    assert "finest first-order run (nothing finer" in ref

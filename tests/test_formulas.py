"""Pure physics functions against analytic values: EoS, Riemann contact state, kernel, yield."""

import math

import numpy as np
import pytest
import taichi as ti

from tishock import exact
from tishock import materials as M
from tishock.kernels import eos, riemann, smoothing
from tishock.kernels import strength as st


def isentrope_c2(eos_obj, rho, e, drho=1e-6):
    """c^2 = dP/drho along de = P/rho^2 drho, by central differences (host side, tests only)."""
    P = eos_obj.pressure(rho, e)
    hi = eos_obj.pressure(rho + drho, e + P / rho**2 * drho)
    lo = eos_obj.pressure(rho - drho, e - P / rho**2 * drho)
    return (hi - lo) / (2 * drho)


@pytest.mark.parametrize("name", ["diamond", "polystyrene", "copper"])
def test_linear_usup_reference_state_and_sound_speed(name):
    mat = M.get(name)
    P0, c2 = mat.eos.state(mat.rho0, 0.0)
    assert abs(P0) < 1e-12
    assert math.sqrt(c2) == pytest.approx(mat.eos.c0_kms, rel=1e-12)
    for rho, e in [(1.05 * mat.rho0, 0.3), (1.3 * mat.rho0, 5.0), (0.95 * mat.rho0, 0.1)]:
        assert mat.eos.state(rho, e)[1] == pytest.approx(isentrope_c2(mat.eos, rho, e), rel=1e-6)


def test_linear_usup_hugoniot_is_linear():
    """The principal Hugoniot of the EoS is Us = c0 + s up (the form the EoS is built on)."""
    d = M.get("diamond").eos
    for up in (0.5, 2.0, 4.0, 6.0):
        shock = exact.piston_shock(d, up)
        assert shock.Us_kms == pytest.approx(d.c0_kms + d.s * up, rel=1e-9)
        assert shock.e_MJkg == pytest.approx(0.5 * up**2, rel=1e-9)


def test_diamond_moduli_from_the_paper():
    B, G = M.get("diamond").moduli()
    assert B == pytest.approx(481.0, rel=1e-12)
    assert G == pytest.approx(439.0, rel=1e-3)  # 3/2 (1 - 2 eta)/(1 + eta) B with eta = 0.15
    cl = math.sqrt((B + 4 * G / 3) / 3.51)
    assert cl == pytest.approx(17.4, abs=0.05)  # PHYSICS.md section 1


def test_ideal_gas():
    P, c2 = eos.ideal_gas(2.0, 3.0, [1.4])
    assert P == pytest.approx(0.4 * 2.0 * 3.0)
    assert c2 == pytest.approx(1.4 * P / 2.0)


def test_sod_star_state_published():
    """Toro (2009) table 4.2, test 1: p* = 0.30313, u* = 0.92745."""
    p, u = exact.riemann_star(exact.GasState(1, 0, 1), exact.GasState(0.125, 0, 0.1), 1.4)
    assert p == pytest.approx(0.30313, abs=5e-6)
    assert u == pytest.approx(0.92745, abs=5e-6)


def test_riemann_contact_state():
    # equal states: nothing happens
    u, s = riemann.contact_state(1.0, 1.0, -5.0, -5.0, 3.0, 7.0)
    assert (u, s) == pytest.approx((1.0, -5.0))
    # acoustic collision of equal impedances: u* = mean, s* = mean - Z du/2 ... closing at 2 km/s
    u, s = riemann.contact_state(1.0, -1.0, 0.0, 0.0, 10.0, 10.0)
    assert u == pytest.approx(0.0)
    assert s == pytest.approx(-10.0)  # compression: P* = Z u = 10
    # hydro limit formula of PHYSICS.md
    Zi, Zj, Pi, Pj, ui, uj = 40.0, 60.0, 30.0, 10.0, 0.5, 0.2
    u, s = riemann.contact_state(ui, uj, -Pi, -Pj, Zi, Zj)
    assert -s == pytest.approx((Zi * Pj + Zj * Pi - Zi * Zj * (uj - ui)) / (Zi + Zj))
    # swapping the two sides (normal reversed) gives the same contact
    u2, s2 = riemann.contact_state(-uj, -ui, -Pj, -Pi, Zj, Zi)
    assert (u2, s2) == pytest.approx((-u, s))
    # a wall is the limit of infinite impedance on its side
    uw, sw = riemann.contact_state_wall(ui, uj, -Pi, -Pj, Zi, Zj, 0.0, 1.0)
    ul, sl = riemann.contact_state(ui, uj, -Pi, -Pj, Zi, 1e12)
    assert (uw, sw) == pytest.approx((ul, sl), rel=1e-9)
    # a wall receding faster than the sample can follow does not pull: the contact opens
    uw, sw = riemann.contact_state_wall(ui, 5.0, -Pi, -Pj, Zi, Zj, 0.0, 1.0)
    assert sw == 0.0 and uw == pytest.approx(ui + Pi / Zi)
    # ... but a shear traction keeps its sign (tangential problem)
    ut, st = riemann.contact_state_wall(ui, 5.0, 3.0, -Pj, Zi, Zj, 0.0, 1.0, normal=False)
    assert st == pytest.approx(3.0 + Zi * (5.0 - ui)) and ut == 5.0


def pair_heats(u_i, u_j, s_i, s_j, Z_i, Z_j):
    """The 1D contact's dissipation D, exchange X, the share of it kept and each side's heat under
    the pair-average work (riemann.heat_exchange_kept's notation): dU = (u_j - u_i)/2 per side."""
    _, s_star = riemann.contact_state(u_i, u_j, s_i, s_j, Z_i, Z_j)
    dU = 0.5 * (u_j - u_i)
    diss = (2.0 * s_star - (s_i + s_j)) * dU
    exch = 0.5 * (s_j - s_i) * dU
    kept = riemann.heat_exchange_kept(diss, exch)
    beta = np.where(exch != 0.0, kept / np.where(exch != 0.0, exch, 1.0), 1.0)
    return diss, exch, beta, 0.5 * diss + kept, 0.5 * diss - kept


def test_heat_exchange_kept_keeps_the_even_split_in_waves_and_no_side_below_zero():
    Z = 40.0
    # a simple compression wave (j ahead at rest, i behind at u = 1 km/s, s = -Z u): the even split,
    # all of the pair's heat on the particle being compressed, none on the one behind
    diss, exch, beta, h_i, h_j = pair_heats(1.0, 0.0, -Z * 1.0, 0.0, Z, Z)
    assert beta == 1.0 and diss == pytest.approx(Z * 0.5) and h_i == pytest.approx(0.0, abs=1e-12)
    # a compressed particle (40 GPa) closing slowly on one at zero stress (a crushed, failed
    # neighbour): the even split would cool the compressed side; capped, it keeps zero heat and
    # the other side takes the pair's whole dissipation
    diss, exch, beta, h_i, h_j = pair_heats(0.1, 0.0, -40.0, 0.0, Z, Z)
    h_even_i = 0.5 * diss + exch
    assert diss > 0.0 and h_even_i < 0.0
    assert 0.0 < beta < 1.0 and h_i == pytest.approx(0.0, abs=1e-12) and h_j == pytest.approx(diss)
    # impedances that differ across a strong shock can give a cooling pair (D < 0): even split
    diss, exch, beta, h_i, h_j = pair_heats(0.5, 0.0, -120.0, 0.0, 40.0, 10.0)
    assert diss < 0.0 and beta == 1.0
    # any pair: the two heats sum to D; where D >= 0 neither is below zero, and beta < 1 only
    # where the even split would have left one below zero
    rng = np.random.default_rng(7)
    u_i, u_j = rng.uniform(-2, 2, 2000), rng.uniform(-2, 2, 2000)
    s_i, s_j = rng.uniform(-100, 20, 2000), rng.uniform(-100, 20, 2000)
    Z_i, Z_j = rng.uniform(5, 80, 2000), rng.uniform(5, 80, 2000)
    diss, exch, beta, h_i, h_j = pair_heats(u_i, u_j, s_i, s_j, Z_i, Z_j)
    assert np.all((beta >= 0.0) & (beta <= 1.0))
    np.testing.assert_allclose(h_i + h_j, diss, rtol=1e-12, atol=1e-12)
    heating = diss >= 0.0
    assert np.all(np.minimum(h_i, h_j)[heating] >= -1e-9 * np.abs(diss[heating]).max())
    even_ok = np.minimum(0.5 * diss + exch, 0.5 * diss - exch) >= 0.0
    assert np.all(beta[even_ok | ~heating] == 1.0) and np.any(beta < 1.0)


@pytest.mark.parametrize("dim", [1, 2])
def test_cubic_spline_normalised_and_derivative(dim):
    h = 0.7
    r = np.linspace(0, 2 * h, 20001)
    W = smoothing.cubic_spline(r, h, dim)
    integral = np.trapezoid(2 * W, r) if dim == 1 else np.trapezoid(2 * np.pi * r * W, r)
    assert integral == pytest.approx(1.0, rel=1e-7)
    mid = r[1:-1]
    fd = -(W[2:] - W[:-2]) / (r[2] - r[0])
    assert np.max(np.abs(fd - smoothing.cubic_spline_dwdr_abs(mid, h, dim))) < 1e-5 / h ** (dim + 1)
    assert smoothing.cubic_spline(2 * h, h, dim) == 0.0


def test_von_mises_and_radial_return():
    # uniaxial strain: S_yy = S_zz = -S_xx/2 -> sigma_e = 3/2 |S_xx|
    assert st.von_mises_uniaxial(-4.0) == pytest.approx(6.0)
    # plane strain with S_zz = -(S_xx + S_yy): the full 3D formula of the paper
    sxx, syy, sxy = 3.0, -1.0, 2.0
    szz = -(sxx + syy)
    full = math.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (sxx - szz) ** 2 + 6 * sxy**2))
    assert st.von_mises_plane(sxx, syy, sxy) == pytest.approx(full)
    # radial return scales by Y / sigma_e (not sigma_e / Y)
    assert st.yield_scale(10.0, 7.0) == pytest.approx(0.7)
    assert st.yield_scale(5.0, 7.0) == 1.0
    assert st.shear_modulus(481.0, 0.0, 0.15, 1.0) == pytest.approx(1.5 * 0.7 / 1.15 * 481.0)
    assert st.shear_modulus(481.0, 100.0, 0.15, 0.0) == 100.0


def test_formulas_agree_in_taichi_kernels(f64):
    """The same formula text evaluated inside a kernel matches numpy to round-off."""
    d = M.get("diamond").eos
    rho = np.linspace(3.0, 6.0, 64)
    e = np.linspace(0.0, 30.0, 64)
    p = ti.types.vector(4, ti.f64)(list(d.params()))
    out = ti.Vector.field(2, ti.f64, 64)
    rr = ti.field(ti.f64, 64)
    ee = ti.field(ti.f64, 64)
    rr.from_numpy(rho)
    ee.from_numpy(e)

    @ti.kernel
    def k(par: ti.types.vector(4, ti.f64)):
        for i in range(64):
            P, c2 = eos.linear_usup(rr[i], ee[i], [par[0], par[1], par[2], par[3]])
            out[i] = ti.Vector([P, c2])

    k(p)
    P_np, c2_np = d.state(rho, e)
    got = out.to_numpy()
    assert np.allclose(got[:, 0], P_np, rtol=1e-12, atol=1e-10)
    assert np.allclose(got[:, 1], c2_np, rtol=1e-12)

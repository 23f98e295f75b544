"""The generalized Mie-Grüneisen EoS and its diamond parameter set (issue 4).

Numbered items of the issue:
1. P(rho0, e0) = 0 at the reference state; B at rho0 = 481 GPa within 1 %.
2. P_c = rho^2 de_c/drho across 0.5 rho0 .. 2 rho0.
3. c^2 > 0 over rho in [0.5, 2] rho0, e <= 100 MJ/kg, except where the EoS cannot describe the
   state (stretched past the cold-curve spinodal at low energy), which is refused with an error.
4. The principal Hugoniot reproduces the paper's Table 1 states within 5 %; the plot command runs.
Plus: c^2 against a finite difference along an isentrope, the formula inside a Taichi kernel,
input validation, the stored set against a refit, the scene's EoS choice.
"""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from tishock import io, materials
from tishock.commands import eos as de
from tishock.eos import GeneralizedMG
from tishock.exact import hugoniot_at_density, piston_shock
from tishock.kernels import eos as F

RHO0 = 3.51


@pytest.fixture(scope="module")
def eos():
    return materials.load_gmg()


# ---- 1. reference state -------------------------------------------------------------------

def test_reference_state(eos):
    assert eos.rho_ref == RHO0
    assert eos.kind == "generalized_mg"
    assert len(eos.params()) == F.GMG_NPARAMS <= 24
    assert abs(float(eos.pressure(RHO0, eos.e_ref))) < 1e-9  # GPa
    B = float(eos.bulk_modulus())
    assert abs(B / 481.0 - 1.0) < 0.01, B
    assert abs(B / 481.0 - 1.0) < 1e-6, B  # the fit makes it exact; the issue asks for 1 %
    # the reference energy is the 298 K thermal energy (Debye) above the cold curve, e = 0 at rho0c
    assert 0.0 < eos.e_ref < 0.1
    assert RHO0 < eos.rho0c < RHO0 * 1.001
    G0 = float(eos.gamma(RHO0, eos.e_ref))
    assert abs(G0 - 0.9) < 1e-3
    assert 3.0 <= eos.bprime_compression <= 4.5


# ---- 2. thermodynamic consistency of the cold curve -----------------------------------------

def test_cold_pressure_is_rho2_dec_drho(eos):
    rho = np.linspace(0.5, 2.0, 301) * RHO0
    rho = rho[np.abs(rho / eos.rho0c - 1.0) > 1e-3]  # the stencil must not straddle the branch joint
    h = 1e-4 * rho
    Pc = eos.cold(rho)[0]
    ec_p = eos.cold(rho + h)[1]
    ec_m = eos.cold(rho - h)[1]
    P_fd = rho ** 2 * (ec_p - ec_m) / (2 * h)
    err = np.abs(P_fd - Pc) / np.maximum(np.abs(Pc), 1.0)
    assert err.max() < 1e-6, (rho[err.argmax()], err.max())
    # dP_c/drho, the third output, against a difference of P_c
    dP_fd = (eos.cold(rho + h)[0] - eos.cold(rho - h)[0]) / (2 * h)
    dpc = eos.cold(rho)[2]
    assert np.max(np.abs(dP_fd - dpc) / np.maximum(np.abs(dpc), 10.0)) < 1e-6
    # the full EoS on the zero isotherm is the cold pressure
    P_on = eos.pressure(rho, eos.cold(rho)[1])
    assert np.max(np.abs(P_on - Pc) / np.maximum(np.abs(Pc), 1.0)) < 1e-12


def test_cold_curve_joins_smoothly_at_rho0c(eos):
    r0c = eos.rho0c
    lo, hi = r0c * (1 - 1e-9), r0c * (1 + 1e-9)
    (Pl, el, dl), (Ph, eh, dh) = [tuple(map(float, eos.cold(r))) for r in (lo, hi)]
    assert abs(el) < 1e-12 and abs(eh) < 1e-12  # e_c(rho0c) = 0 on both sides
    assert abs(Pl) < 1e-6 and abs(Ph) < 1e-6  # P_c(rho0c) = 0
    assert abs(dl * r0c / eos.b0c - 1) < 1e-6 and abs(dh * r0c / eos.b0c - 1) < 1e-6  # B continuous
    assert float(eos.cold(1e-5 * r0c)[1]) == pytest.approx(eos.e_sub, rel=1e-3)  # e_c -> E_sub
    assert eos.e_sub == pytest.approx(7.37 * 96485.33212 / 12.011e-3 / 1e6, rel=1e-9)


# ---- 3. the sound speed is real, or refused ---------------------------------------------------

def test_sound_speed_over_the_grid(eos):
    R, E = np.meshgrid(np.linspace(0.5, 2.0, 61) * RHO0, np.linspace(0.0, 100.0, 51), indexing="ij")
    P, c2 = eos.state(R, E)
    assert np.all(np.isfinite(P)) and np.all(np.isfinite(c2))
    bad = ~(c2 > 0)
    # achieved: c^2 > 0 everywhere at rho >= 0.75 rho0 and everywhere at e >= 40 MJ/kg
    assert not np.any(bad & (R >= 0.75 * RHO0))
    assert not np.any(bad & (E >= 40.0))
    # the rest is the stretched, cold corner: it exists (no EoS with a finite cohesive energy avoids
    # it) and every state in it is refused with a message, not a NaN
    assert np.any(bad)
    assert np.all(np.sqrt(c2[~bad]) > 0)
    assert np.all(eos.sound_speed(R[~bad], E[~bad]) > 0)
    for k in np.flatnonzero(bad.ravel())[::7]:
        with pytest.raises(ValueError, match=r"sound speed is not real at rho=.*stretched.*spinodal"):
            eos.sound_speed(R.ravel()[k], E.ravel()[k])


def test_zero_isotherm_sound_speed_is_cold_slope(eos):
    """On the zero isotherm c^2 = dP_c/drho exactly: it is > 0 above the spinodal and < 0 below."""
    rho = np.linspace(0.5, 2.0, 121) * RHO0
    Pc, ec, dpc = eos.cold(rho)
    c2 = eos.state(rho, ec)[1]
    assert np.max(np.abs(c2 - dpc) / np.maximum(np.abs(dpc), 1.0)) < 1e-10
    rs = eos.spinodal_x * eos.rho0c
    assert 0.6 * RHO0 < rs < 0.75 * RHO0
    assert np.all(c2[rho > rs * 1.001] > 0) and np.all(c2[rho < rs * 0.999] < 0)
    assert float(eos.cold(rs)[2]) == pytest.approx(0.0, abs=1e-9)


def test_sound_speed_refusals_are_clear(eos):
    with pytest.raises(ValueError, match=r"generalized_mg: the sound speed is not real at rho=2\.0 g/cm\^3, "
                                         r"e=0\.0 MJ/kg .*stretched.*below the zero isotherm"):
        eos.sound_speed(2.0, 0.0)
    with pytest.raises(ValueError, match="rho must be > 0"):
        eos.sound_speed(np.array([3.5, -1.0]), np.array([0.0, 0.0]))
    # the base-class path (materials.EoS.sound_speed) refuses the same state
    with pytest.raises(ValueError, match="not real"):
        super(GeneralizedMG, eos).sound_speed(2.0, 0.0)
    assert float(eos.sound_speed(RHO0, eos.e_ref)) == pytest.approx(math.sqrt(481.0 / RHO0), rel=1e-6)


# ---- c^2 against a finite difference along an isentrope --------------------------------------

@pytest.mark.parametrize("rho,e", [
    (3.3, 0.5), (3.51, 0.0272), (3.9, 2.0), (4.4, 6.0), (4.9, 12.0), (5.5, 30.0), (6.5, 80.0),
    (7.0, 100.0), (2.2, 60.0), (3.0, 20.0), (4.5, 0.0), (6.0, 10.0),  # the last two below e_c
])
def test_sound_speed_matches_isentrope_difference(eos, rho, e):
    ec = float(eos.cold(rho)[1])
    h = 1e-5 * rho
    assert abs(rho - eos.rho0c) > 10 * h and abs(e - ec) > 1e-3  # the stencil stays off the two joints
    P0, c2 = map(float, eos.state(rho, e))
    # de = P/rho^2 drho; midpoint steps keep the stencil on the isentrope to O(h^3)
    Pp = float(eos.pressure(rho + h, e + h * P0 / rho ** 2))
    Pm = float(eos.pressure(rho - h, e - h * P0 / rho ** 2))
    c2_fd = (Pp - Pm) / (2 * h)
    assert abs(c2_fd / c2 - 1) < 1e-5, (c2, c2_fd)


# ---- 4. the paper's states on the principal Hugoniot -----------------------------------------

@pytest.mark.parametrize("rho,P", de.PAPER_STATES)
def test_hugoniot_reproduces_paper_state(eos, rho, P):
    st = hugoniot_at_density(eos, rho)
    assert abs(st.P_GPa / P - 1) < 0.05, (rho, st.P_GPa, P)
    # the same state from the project's Rankine-Hugoniot solver, driven by the piston speed. Two
    # bisections (tol 1e-15 in P, 1e-14 in rho) of well-conditioned residuals, no optimiser, no BLAS:
    # they agree to 2e-14 (measured); the last bits of libm move either by ~1e-13 at most (4 ulp in
    # every parameter moves the Hugoniot P by 6e-14), so 1e-9 / 1e-8 hold on any machine
    ps = piston_shock(eos, st.u_kms, e0=eos.e_ref)
    assert ps.rho_gcc == pytest.approx(rho, rel=1e-9)
    assert ps.P_GPa == pytest.approx(st.P_GPa, rel=1e-8)
    assert ps.Us_kms == pytest.approx(st.Us_kms, rel=1e-8)


def test_achieved_hugoniot_residuals_are_the_stored_ones(eos):
    """The residuals the JSON records are those the stored set gives (within the 5 % of the issue).

    The JSON's numbers were computed on the machine that ran the fit, from the very parameter values
    it stores (JSON floats round-trip exactly): what differs between machines is only libm's last
    bits, carried through a bisection of a well-conditioned residual (dP_H/dP = 0.8) to ~1e-13
    (4 ulp in every parameter moves the Hugoniot P by 6e-14, measured); 1e-10 holds anywhere."""
    doc = io.read_json(materials.GMG_DATA_PATH)
    stored = {r["target"]: r for r in doc["residuals"]}
    for rho, P in de.PAPER_STATES:
        r = stored[f"Hugoniot P at rho = {rho}"]
        got = hugoniot_at_density(eos, rho).P_GPa
        assert got == pytest.approx(r["got"], rel=1e-10)
        assert abs(r["residual"]) < 0.05


def test_plot_command(tmp_path, capsys):
    out = tmp_path / "diamond_eos.png"
    assert de.main(["plot", str(out)]) == 0
    assert out.stat().st_size > 10_000
    text = capsys.readouterr().out
    for rho, _ in de.PAPER_STATES:
        assert f"Hugoniot P at rho = {rho}" in text


# ---- the formula inside a Taichi kernel ------------------------------------------------------

@pytest.mark.filterwarnings("ignore:.*Calling non-taichi function:SyntaxWarning")
def test_formula_in_taichi_kernel_matches_numpy(eos):
    import taichi as ti

    from tishock import runtime

    runtime.init(arch="cpu", precision="f64")
    R, E = np.meshgrid(np.linspace(0.5, 2.0, 41) * RHO0, np.linspace(0.0, 100.0, 26), indexing="ij")
    R, E = R.ravel(), E.ravel()
    n = R.size
    rho_f, e_f, P_f, c2_f = (ti.field(ti.f64, shape=n) for _ in range(4))
    rho_f.from_numpy(R)
    e_f.from_numpy(E)
    p = eos.params()
    vec = ti.types.vector(len(p), ti.f64)

    @ti.kernel
    def evaluate(pv: vec):
        for i in rho_f:
            params = [pv[q] for q in ti.static(range(F.GMG_NPARAMS))]  # as kernels/sph.py passes them
            P, c2 = F.generalized_mg(rho_f[i], e_f[i], params)
            P_f[i] = P
            c2_f[i] = c2

    evaluate(vec(*p))
    P, c2 = eos.state(R, E)
    P_ti, c2_ti = P_f.to_numpy(), c2_f.to_numpy()
    # relative to the size of the terms that are summed (P crosses zero on this grid)
    assert np.max(np.abs(P_ti - P) / np.maximum(np.abs(P), 1.0)) < 1e-12
    assert np.max(np.abs(c2_ti - c2) / np.maximum(np.abs(c2), 1.0)) < 1e-12


# ---- validation --------------------------------------------------------------------------------

@pytest.mark.parametrize("field,value,message", [
    ("rho0", -1.0, r"rho0=-1\.0 is not allowed; it must be a finite number > 0"),
    ("rho0", 3.6, r"rho0=3\.6 is not allowed; the ambient density must not exceed the T = 0 density"),
    ("b0c", 500.0, r"b0c=500\.0 is not allowed; continuity of the bulk modulus at rho0c needs b0c = "),
    ("m", 1.0, r"m=1\.0 is not allowed; the rarefaction branch needs m > n"),
    ("e_sub", 40.0, r"e_sub=40\.0 is not allowed; continuity of e_c at rho0c needs e_sub = "),
    ("e_a", 0.0, r"e_a=0\.0 is not allowed; it must be a finite number > 0"),
    ("sigma_n", float("nan"), r"sigma_n=nan is not allowed; it must be a finite number"),
    ("a", (1.0, 2.0), r"a=\(1\.0, 2\.0\) is not allowed; P_c\(rho0c\) = 0 needs sum\(a\) = 0"),
    ("a", tuple([1.0] * 10), r"a=.* is not allowed; give 2 to 9 coefficients"),
])
def test_validation_names_field_value_and_rule(eos, field, value, message):
    with pytest.raises(ValueError, match=r"GeneralizedMG: " + message):
        replace(eos, **{field: value})


def test_fit_rejects_bad_N():
    with pytest.raises(ValueError, match=r"N=12 is not allowed; choose 2 <= N <= 9"):
        de.fit_diamond(N=12)


# ---- the stored set is the fit's output; every input has a source -----------------------------

#: what the refit may differ by from the stored set, relative, in pressures and in the EoS's
#: properties. The one fitted number, B'v, comes from a golden-section search (tolerance 1e-7) on
#: a flat objective (it rises by 6e-12 over 1e-7 in B'v), so the last bits of the LAPACK solve
#: and of libm move it by a few 1e-7 from machine to machine (measured: 2.2e-7 between the stored
#: set and a refit on another CPU; up to 2.5e-7 with a QR solve or 1-ulp changes of the matrix),
#: and the ill-conditioned a_i (|a_i| ~ 2e4 GPa) follow by ~2e-7. Pressures move by 0.46 x that
#: change of B'v at 3 rho0c, the end of the fit range, 0.17 x on the Hugoniot (measured): 1e-6
#: allows 2e-6 in B'v, 8x the spread seen, while a real change of an input moves them by far more
#: (10 % on one target's sigma: 5e-4 on the Hugoniot, 1.4e-3 on the cold curve).
REFIT_RTOL = 1e-6


def test_stored_set_is_reproduced_by_the_fit(eos):
    """Refitting gives the stored EoS: the same pressures at the fit points, on a (rho, e) grid and
    on the Hugoniot, and the same residual table, within REFIT_RTOL. The a_i themselves are not
    compared: they are the solution of an ill-conditioned least-squares problem (see REFIT_RTOL)."""
    refit, report = de.fit_diamond()
    doc = io.read_json(materials.GMG_DATA_PATH)
    # the parameters the exact conditions fix at rho0 (on the rarefaction branch, which the a_i do
    # not enter) or that are inputs: independent of B'v, equal to round-off (measured 7.5e-15)
    for k, v in eos.to_dict().items():
        if k != "a":
            assert getattr(refit, k) == pytest.approx(v, rel=1e-9), k
    # the cold curve at the points the a_i were fitted on (the Vinet image, rho0c..3 rho0c)
    cs = doc["inputs"]["cold_shape"]
    rho = np.linspace(*cs["x_range"], cs["points"])[1:] * eos.rho0c
    np.testing.assert_allclose(refit.cold(rho)[0], eos.cold(rho)[0], rtol=REFIT_RTOL, atol=0)
    # the whole EoS over the range the scenes use (relative to |P|, at least 1 GPa: P crosses zero)
    R, E = np.meshgrid(np.linspace(0.75, 2.0, 26) * RHO0, np.linspace(0.0, 100.0, 21), indexing="ij")
    P0, P1 = eos.pressure(R, E), refit.pressure(R, E)
    assert np.max(np.abs(P1 - P0) / np.maximum(np.abs(P0), 1.0)) < REFIT_RTOL
    # the residual table: every target's achieved value, the Hugoniot pressures at the paper's states
    # among them (P(rho0, e_ref) is 0 to round-off: absolute, GPa)
    assert [r["target"] for r in report["rows"]] == [r["target"] for r in doc["residuals"]]
    for got, want in zip(report["rows"], doc["residuals"]):
        if want["target"].startswith("P("):
            assert abs(got["got"] - want["got"]) < 1e-9, got["target"]
        else:
            assert got["got"] == pytest.approx(want["got"], rel=REFIT_RTOL), got["target"]
    for rho_k, _ in de.PAPER_STATES:
        assert hugoniot_at_density(refit, rho_k).P_GPa == pytest.approx(
            hugoniot_at_density(eos, rho_k).P_GPa, rel=REFIT_RTOL)
    # and the fit's one free number, to the same allowance (2e-6, see REFIT_RTOL)
    assert report["fit"]["bprime_vinet"] == pytest.approx(doc["fit"]["bprime_vinet"], abs=2e-6)
    assert doc["generated_by"] == "tishock eos fit"
    for name, item in doc["inputs"].items():
        assert "value" in item and item.get("source"), name
    for name in ("rho0", "B", "Bprime", "gamma0c", "E_sub", "paper_states"):
        assert name in doc["inputs"]
    json.dumps(report)  # the report is plain data


# ---- a scene chooses the EoS ------------------------------------------------------------------

def test_diamond_material_choice():
    gmg = materials.diamond_material("generalized_mg")
    lin = materials.diamond_material("linear_usup")
    assert gmg.eos.kind == "generalized_mg" and lin.eos.kind == "linear_usup"
    assert gmg.rho0 == lin.rho0 == RHO0
    assert gmg.has_strength and lin.has_strength
    B_g = float(gmg.eos.bulk_modulus())
    B_l = float(RHO0 * lin.eos.state(RHO0, 0.0)[1])
    assert B_g == pytest.approx(B_l, rel=1e-6)  # both 481 GPa at rest
    with pytest.raises(ValueError, match=r"eos='tillotson' is not allowed; choose one of linear_usup, generalized_mg"):
        materials.diamond_material("tillotson")


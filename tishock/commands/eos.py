"""``tishock eos``: the diamond generalized Mie-Grüneisen parameter set, fitted and written.

The seed paper's diamond EoS (KEOS5 of the Russian shock-wave database) is of the generalized
Mie-Grüneisen form (:class:`tishock.eos.GeneralizedMG`), but the paper prints no coefficients.
This tool fits a diamond parameter set (:func:`fit_diamond`, numpy only) to B = 481 GPa, B' ~ 4,
Gamma0 ~ 0.9, the cohesive energy and the paper's Table 1 states, and writes it with the sources
of every input to ``tishock/data/diamond_gmg.json``, which :func:`tishock.materials.load_gmg`
reads.

Commands::

    tishock eos fit [--N 5] [--out PATH]   # refit, rewrite the JSON, print residuals
    tishock eos plot OUT.png               # Hugoniot + zero isotherm, print residuals
    tishock eos table                      # print the residual table of the stored set

Units: g/cm^3, km/s, GPa, MJ/kg.

The fit: exact conditions fix rho0c (ambient state at 298 K), B0c (B = 481 GPa at the ambient
state), gamma_c (gamma0c = 0.9, -dln gamma_c/dln rho = 1), E_sub, gamma_i, e_a and m - n. The a_i
are the least-squares image (numpy.linalg, linear in the a_i) of a Vinet-shaped cold curve; its
one free number B'v is chosen by a golden-section search against the paper's four states (3 %
each) and B' = 4 +- 0.5. Fitting the a_i to the four states directly over-fits them (see
``default_inputs()["cold_shape"]``). The functional form and its sources: :mod:`tishock.eos`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from tishock.eos import GeneralizedMG, secant_root
from tishock.exact import hugoniot_at_density, isentrope
from tishock.kernels import eos as eos_formulas
from tishock.materials import DIAMOND_LINEAR, GMG_DATA_PATH as DATA_PATH, load_gmg as diamond_gmg
from tishock.commands.paths import output_file

#: The paper's Table 1 plastic-wave states (rho g/cm^3, P GPa), t = 3, 5, 8, 10 ns.
PAPER_STATES = ((4.91, 300.0), (4.38, 162.0), (4.0, 83.0), (3.85, 55.0))

_R = 8.314462618  # J/(mol K), CODATA 2018
_EV_PER_ATOM_TO_J_PER_MOL = 96485.33212  # Faraday constant, C/mol
_M_C = 12.011e-3  # kg/mol, standard atomic weight of carbon (IUPAC)













# ---- Hugoniot and isentrope on the host -----------------------------------------------------





def bprime_isentropic(eos: GeneralizedMG, dx: float = 1e-3) -> float:
    """(dB_S/dP)_S at the ambient state, on the compression side of rho0c (the side shocks see).

    B_S = rho c^2 is taken along the isentrope at rho0c (1 + dx) and rho0c (1 + 3 dx) (both above
    the kink of the cold curve at rho0c) and the slope dB/dP between them extrapolated to the
    ambient pressure with a third point at 1 + 5 dx (quadratic in P).
    """
    rhos = eos.rho0c * (1.0 + dx * np.array([1.0, 3.0, 5.0]))
    es = isentrope(eos, eos.rho0, eos.e_ref, rhos)
    P, c2 = eos.state(rhos, es)
    B = rhos * c2
    coef = np.polyfit(P, B, 2)
    P_amb = float(eos.pressure(eos.rho0, eos.e_ref))
    return float(2 * coef[0] * P_amb + coef[1])


# ---- the diamond inputs and their sources ---------------------------------------------------

def debye_energy(T: float, theta: float, molar_mass: float) -> float:
    """Thermal (Debye) energy above the T = 0 state, MJ/kg: 3 R T D3(theta/T) / M."""
    y = theta / T
    t = np.linspace(0.0, y, 20001)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(t > 0, t ** 3 / np.expm1(t), 0.0)
    integral = float(np.sum((f[1:] + f[:-1]) * np.diff(t)) / 2.0)
    D3 = 3.0 / y ** 3 * integral
    return 3.0 * _R * T * D3 / molar_mass / 1e6


def default_inputs() -> dict:
    """Every input of the diamond fit: value, unit, source, and how the fit uses it."""
    e_sub = 7.37 * _EV_PER_ATOM_TO_J_PER_MOL / _M_C / 1e6
    e_th = debye_energy(298.15, 2230.0, _M_C)
    return {
        "rho0": {"value": 3.51, "unit": "g/cm^3", "use": "exact: the ambient reference density, P(rho0, e_ref) = 0",
                 "source": "the seed paper, Table 1 caption (rho0 = 3.51); single-crystal diamond 3.515"},
        "B": {"value": 481.0, "unit": "GPa", "use": "exact: isentropic bulk modulus rho c^2 at (rho0, e_ref)",
              "source": "the seed paper, Table 1 caption (B = 481 GPa); PHYSICS.md section 1"},
        "Bprime": {"value": 4.0, "unit": "-", "sigma": 0.5,
                   "use": "least-squares target for dB_c/dP of the cold curve at rho0c (compression side), "
                          "residual (B' - 4)/sigma",
                   "source": "issue 4 / PHYSICS.md section 3 ('near 4'); measured 3.0 +- 0.1 (Occelli, Loubeyre "
                             "& LeToullec, Nature Mater. 2, 151 (2003), DAC to 140 GPa) to ~4 (McSkimin & "
                             "Andreatch, J. Appl. Phys. 43, 2944 (1972), ultrasonic); sigma = 0.5 spans them"},
        "paper_states": {"value": [list(s) for s in PAPER_STATES], "unit": "(g/cm^3, GPa)", "sigma": 0.03,
                         "use": "least-squares targets: principal-Hugoniot pressure at these densities, "
                                "residual (P/P_paper - 1)/sigma",
                         "source": "the seed paper, Table 1, plastic wave at t = 3, 5, 8, 10 ns (its SPH with "
                                   "KEOS5 and Y = 70 GPa). sigma = 3 %: the densities are printed to 2-3 digits "
                                   "(+-0.005 is +-1.3 % in P at 3.85) and these are mean-stress states of an "
                                   "elastic-plastic flow behind a 40 GPa precursor, not of a hydrostatic shock"},
        "cold_shape": {"value": "vinet", "x_range": [1.0, 3.0], "points": 201,
                       "use": "exact: the compression cold curve is the N-term form above, least-squares "
                              "(numpy.linalg) to a Vinet curve P = 3 B0c (1 - y)/y^2 exp(1.5 (B'v - 1)(1 - y)), "
                              "y = x^(-1/3), on rho0c <= rho <= 3 rho0c; B'v is the one fitted number",
                       "source": "Vinet, Ferrante, Rose & Smith, J. Geophys. Res. 92, 9319 (1987). Fitting the "
                                 "a_i to the four states directly (3 free a_i for N = 5) over-fits them: "
                                 "|a_i| ~ 1e5 GPa and a negative bulk modulus at 2 rho0"},
        "gamma0c": {"value": 0.9, "unit": "-", "use": "exact: the lattice Grüneisen parameter gamma_c(rho0c)",
                    "source": "PHYSICS.md section 3: Grüneisen parameter of diamond 0.85 +- 0.15; the value 0.9 "
                              "of the project's linear Us-up stand-in (materials.DIAMOND_LINEAR)"},
        "q": {"value": 1.0, "unit": "-", "use": "exact: -dln gamma_c/dln rho at rho0c (fixes sigma_m, sigma_n "
              "with the choice sigma_n = ln(1/sigma_m))",
              "source": "assumption: Gamma rho = const near ambient, the usual Mie-Grüneisen choice (McQueen et "
                        "al., in High-Velocity Impact Phenomena, ed. Kinslow, 1970) and that of the linear "
                        "Us-up stand-in; no diamond value was at hand (see 'sensitivity')"},
        "E_sub": {"value": e_sub, "unit": "MJ/kg", "use": "exact: e_c(rho -> 0) of the rarefaction branch",
                  "source": "cohesive energy of diamond 7.37 eV/atom = 711 kJ/mol (Kittel, Introduction to "
                            "Solid State Physics, 8th ed., ch. 3, Table 1), / M(C) = 12.011 g/mol"},
        "m_minus_n": {"value": 1.0, "unit": "-", "use": "exact: the free exponent of the rarefaction branch "
                      "(m n = B0c/(rho0c E_sub) is fixed by continuity)",
                      "source": "modelling choice: m n = 2.31 for diamond, so the rarefaction side has dB/dP = "
                                "m + n + 2 >= 2 + 2 sqrt(m n) = 5.04 whatever m - n is (B' cannot be continuous "
                                "at rho0c with this E_sub); m - n = 1 keeps it near that minimum (5.2) and away "
                                "from the 0/0 of m = n"},
        "gamma_i": {"value": 2.0 / 3.0, "unit": "-", "use": "exact: Gamma of the hot limit",
                    "source": "ideal monatomic gas / plasma limit used by Bushman, Lomonosov & Fortov (1992)"},
        "e_a": {"value": e_sub, "unit": "MJ/kg", "use": "exact: energy of anharmonicity",
                "source": "no diamond value at hand; set to the cohesive energy, the scale at which thermal "
                          "motion unbinds the lattice (the Table 1 states move by < 0.2 % between "
                          "e_a = E_sub/10 and 10 E_sub, see 'sensitivity')"},
        "E_th298": {"value": e_th, "unit": "MJ/kg", "use": "exact: thermal energy of the ambient state, "
                    "e_ref - e_c(rho0); fixes rho0c through P(rho0, e_ref) = 0",
                    "source": "Debye model at 298.15 K with theta_D = 2230 K (Kittel, ISSP, ch. 5, Table 1); "
                              "a calorimetric H(298)-H(0) of ~0.52 kJ/mol (0.043 MJ/kg) would move rho0c by "
                              "1e-4 relative and no target visibly"},
    }


# ---- the fit --------------------------------------------------------------------------------

def _gamma_shape(gamma0c: float, q: float) -> tuple[float, float]:
    """(sigma_m, sigma_n) with sigma_n = ln(1/sigma_m) and -dln gamma_c/dln x = q at x = 1."""
    # -dln gc/dln x at 1 = 2 (g0 - 2/3) L0 / ((sn^2 + L0^2) g0), L0 = ln(1/sm); sn = L0 gives L0 = (g0-2/3)/(q g0)
    if not gamma0c > 2.0 / 3.0:
        raise ValueError(f"gamma0c={gamma0c!r} is not allowed for this gamma_c shape; it must be > 2/3")
    if not q > 0:
        raise ValueError(f"q={q!r} is not allowed; it must be > 0")
    L0 = (gamma0c - 2.0 / 3.0) / (q * gamma0c)
    return math.exp(-L0), L0


def _q_of(eos: GeneralizedMG) -> float:
    L0 = -math.log(eos.sigma_m)
    return 2.0 * (eos.gamma0c - 2.0 / 3.0) * L0 / ((eos.sigma_n ** 2 + L0 ** 2) * eos.gamma0c)


def vinet_pressure(x, B0, Bp):
    """Vinet et al. (1987): P = 3 B0 (1 - y)/y^2 exp(1.5 (B' - 1)(1 - y)), y = x^(-1/3), x = rho/rho0."""
    y = np.asarray(x, dtype=np.float64) ** (-1.0 / 3.0)
    return 3.0 * B0 * (1.0 - y) / y ** 2 * np.exp(1.5 * (Bp - 1.0) * (1.0 - y))


def cold_coefficients(N: int, bp_v: float, x_range=(1.0, 3.0), points: int = 201):
    """a_1..a_N per unit B0c: least squares of x sum a_i x^(i/3) to the Vinet curve (relative), with
    sum a_i = 0 and sum a_i (1 + i/3) = 1 exact. Returns (a, max relative deviation)."""
    idx = np.arange(1, N + 1, dtype=np.float64)
    C = np.vstack([np.ones(N), 1.0 + idx / 3.0])
    d = np.array([0.0, 1.0])
    a_p = np.linalg.lstsq(C, d, rcond=None)[0]
    Z = np.linalg.svd(C)[2][2:].T  # null space of the constraints
    x = np.linspace(x_range[0], x_range[1], points)[1:]  # P = 0 at x = 1 on both
    target = vinet_pressure(x, 1.0, bp_v)
    A = x[:, None] ** (1.0 + idx / 3.0) / target[:, None]
    b = np.ones_like(x)
    if Z.shape[1]:
        a = a_p + Z @ np.linalg.lstsq(A @ Z, b - A @ a_p, rcond=None)[0]
    else:
        a = a_p
    a[0] = -np.sum(a[1:])  # sum a_i = 0 to the last bit
    return a, float(np.max(np.abs(A @ a - b)))


def _build(inp, rho0c, a_unit, b0c, sigma_m, sigma_n) -> GeneralizedMG:
    a = b0c * np.asarray(a_unit)
    a[0] = -np.sum(a[1:])
    b0c = float(np.sum(a * (1.0 + np.arange(1, len(a) + 1) / 3.0)))
    d = inp["m_minus_n"]["value"]
    mn = b0c / (rho0c * inp["E_sub"]["value"])
    m = 0.5 * (d + math.sqrt(d * d + 4.0 * mn))
    n = m - d
    return GeneralizedMG(rho0=inp["rho0"]["value"], rho0c=rho0c, a=tuple(float(v) for v in a), b0c=b0c, m=m, n=n,
                         e_sub=b0c / (rho0c * m * n), gamma0c=inp["gamma0c"]["value"], sigma_m=sigma_m,
                         sigma_n=sigma_n, gamma_i=inp["gamma_i"]["value"], e_a=inp["e_a"]["value"])


def eos_for_bprime(bp_v: float, inputs: dict | None = None, N: int = 5) -> GeneralizedMG:
    """The GeneralizedMG with a Vinet-shaped cold curve of slope bp_v that meets every exact condition.

    Fixed point over (rho0c, B0c): rho0c from P(rho0, e_c(rho0) + E_th298) = 0, B0c scaled until
    rho0 c^2 = B at that state.
    """
    inp = default_inputs() if inputs is None else inputs
    rho0 = inp["rho0"]["value"]
    B_t = inp["B"]["value"]
    e_th = inp["E_th298"]["value"]
    sigma_m, sigma_n = _gamma_shape(inp["gamma0c"]["value"], inp["q"]["value"])
    cs = inp["cold_shape"]
    a_unit, _ = cold_coefficients(N, bp_v, tuple(cs["x_range"]), cs["points"])
    rho0c, b0c = rho0 * (1.0 + 1e-4), B_t
    for _ in range(100):
        def amb(r0c):
            trial = _build(inp, r0c, a_unit, b0c, sigma_m, sigma_n)
            return float(trial.pressure(rho0, float(trial.cold(rho0)[1]) + e_th))

        rho0c_new = secant_root(amb, rho0c, rho0c * (1.0 + 1e-5), rho0 * (1.0 + 1e-12), rho0 * 1.01)
        eos = _build(inp, rho0c_new, a_unit, b0c, sigma_m, sigma_n)
        e0 = float(eos.cold(rho0)[1]) + e_th
        b0c_new = b0c * B_t / float(rho0 * eos.state(rho0, e0)[1])
        done = abs(rho0c_new / rho0c - 1.0) < 1e-15 and abs(b0c_new / b0c - 1.0) < 1e-15
        rho0c, b0c = rho0c_new, b0c_new
        if done:
            break
    return _build(inp, rho0c, a_unit, b0c, sigma_m, sigma_n)


def _objective(eos: GeneralizedMG, inp: dict) -> float:
    sh = inp["paper_states"]["sigma"]
    J = sum(((hugoniot_at_density(eos, r).P_GPa / P - 1.0) / sh) ** 2 for r, P in inp["paper_states"]["value"])
    return J + ((eos.bprime_compression - inp["Bprime"]["value"]) / inp["Bprime"]["sigma"]) ** 2


def golden_min(f, lo: float, hi: float, tol: float = 1e-7) -> float:
    """Minimum of a unimodal f on [lo, hi] by golden-section search."""
    g = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = hi - g * (hi - lo), lo + g * (hi - lo)
    fc, fd = f(c), f(d)
    while hi - lo > tol:
        if fc < fd:
            hi, d, fd = d, c, fc
            c = hi - g * (hi - lo)
            fc = f(c)
        else:
            lo, c, fc = c, d, fd
            d = lo + g * (hi - lo)
            fd = f(d)
    return 0.5 * (lo + hi)


def fit_diamond(inputs: dict | None = None, N: int = 5, bp_range=(3.0, 5.0)) -> tuple[GeneralizedMG, dict]:
    """Fit the diamond GeneralizedMG to ``inputs`` (default :func:`default_inputs`); numpy only.

    Exact: P(rho0, e_ref) = 0 with e_ref - e_c(rho0) = E_th298 (fixes rho0c), rho0 c^2 = B there
    (fixes B0c), gamma_c(rho0c) = gamma0c and its slope q, E_sub, gamma_i, e_a, m - n, continuity
    of e_c, P_c, B_c at rho0c. The a_i are the N-term least-squares (numpy.linalg) image of a Vinet
    cold curve; its B'v is found by golden-section search minimising
      sum_k ((P_H(rho_k)/P_k - 1)/sigma_H)^2 + ((B'_c - B')/sigma_B')^2
    over the paper's four states. Returns (eos, report).
    """
    inp = default_inputs() if inputs is None else inputs
    if not 2 <= N <= eos_formulas.GMG_NA:
        raise ValueError(f"N={N!r} is not allowed; choose 2 <= N <= {eos_formulas.GMG_NA} (the paper: 2, 5 or 9)")
    if N == 2:  # no freedom: B' = 3 for N = 2 whatever the target
        bp = 3.0
    else:
        bp = golden_min(lambda b: _objective(eos_for_bprime(b, inp, N), inp), *bp_range)
    eos = eos_for_bprime(bp, inp, N)
    cs = inp["cold_shape"]
    _, dev = cold_coefficients(N, bp, tuple(cs["x_range"]), cs["points"])
    report = residuals(eos, inp)
    report["fit"] = {"N": N, "bprime_vinet": bp, "vinet_max_rel_deviation": dev, "objective": _objective(eos, inp),
                     "method": "golden-section search over B'v; a_i by constrained linear least squares"}
    return eos, report


def residuals(eos: GeneralizedMG, inputs: dict | None = None) -> dict:
    """The targets, what the EoS gives, and the relative residuals."""
    inp = default_inputs() if inputs is None else inputs
    e0 = eos.e_ref
    rows = []
    P_amb = float(eos.pressure(eos.rho0, e0))
    rows.append({"target": "P(rho0, e_ref)", "want": 0.0, "got": P_amb, "unit": "GPa", "residual": P_amb,
                 "kind": "exact (absolute residual, GPa)"})
    B = float(eos.bulk_modulus())
    rows.append({"target": "B = rho0 c^2 at (rho0, e_ref)", "want": inp["B"]["value"], "got": B, "unit": "GPa",
                 "residual": B / inp["B"]["value"] - 1, "kind": "exact"})
    bp_t = inp["Bprime"]["value"]
    bpc = eos.bprime_compression
    rows.append({"target": "B' cold (rho0c, compression side)", "want": bp_t, "got": bpc, "unit": "-",
                 "residual": bpc / bp_t - 1, "kind": "fitted (sigma %.2g)" % inp["Bprime"]["sigma"]})
    bps = bprime_isentropic(eos)
    rows.append({"target": "B' isentropic (ambient, compression side)", "want": bp_t, "got": bps, "unit": "-",
                 "residual": bps / bp_t - 1, "kind": "result"})
    rows.append({"target": "B' cold (rho0c, rarefaction side) = m + n + 2", "want": bp_t,
                 "got": eos.bprime_rarefaction, "unit": "-", "residual": eos.bprime_rarefaction / bp_t - 1,
                 "kind": "result (>= 5.04 with this E_sub)"})
    G0 = float(eos.gamma(eos.rho0, e0))
    rows.append({"target": "Gamma(rho0, e_ref)", "want": inp["gamma0c"]["value"], "got": G0, "unit": "-",
                 "residual": G0 / inp["gamma0c"]["value"] - 1, "kind": "result (gamma_c(rho0c) = 0.9 exact)"})
    ec_far = float(eos.cold(1e-5 * eos.rho0c)[1])
    rows.append({"target": "E_sub: e_c at rho = 1e-5 rho0c", "want": inp["E_sub"]["value"], "got": ec_far,
                 "unit": "MJ/kg", "residual": ec_far / inp["E_sub"]["value"] - 1, "kind": "exact (limit rho -> 0)"})
    for rho, Pt in inp["paper_states"]["value"]:
        st = hugoniot_at_density(eos, rho)
        rows.append({"target": f"Hugoniot P at rho = {rho}", "want": Pt, "got": st.P_GPa, "unit": "GPa",
                     "residual": st.P_GPa / Pt - 1, "kind": "fitted (sigma %.2g)" % inp["paper_states"]["sigma"],
                     "u_p_kms": st.u_kms, "Us_kms": st.Us_kms, "e_MJkg": st.e_MJkg})
    return {"rows": rows, "e_ref": e0, "spinodal_rho": eos.spinodal_x * eos.rho0c}


def sensitivity(eos: GeneralizedMG) -> dict:
    """Relative change of the Hugoniot pressure at the paper's densities when one input changes."""
    from dataclasses import replace

    base = [hugoniot_at_density(eos, r).P_GPa for r, _ in PAPER_STATES]
    q0 = _q_of(eos)
    variants = {}
    for g0 in (0.75, 1.0):
        sm, sn = _gamma_shape(g0, q0)
        variants[f"gamma0c {g0}"] = dict(gamma0c=g0, sigma_m=sm, sigma_n=sn)
    for q in (0.5, 1.5):
        sm, sn = _gamma_shape(eos.gamma0c, q)
        variants[f"q {q}"] = dict(sigma_m=sm, sigma_n=sn)
    variants["e_a / 10"] = dict(e_a=eos.e_a / 10)
    variants["e_a * 10"] = dict(e_a=eos.e_a * 10)
    out = {}
    for name, kw in variants.items():
        alt = replace(eos, **kw)
        P = [hugoniot_at_density(alt, r, e0=eos.e_ref).P_GPa for r, _ in PAPER_STATES]
        out[name] = [p1 / p0 - 1 for p1, p0 in zip(P, base)]
    return out


# ---- the stored parameter set ---------------------------------------------------------------

def write_json(eos: GeneralizedMG, report: dict, inputs: dict, path: Path = DATA_PATH) -> None:
    doc = {
        "material": "diamond",
        "eos": "generalized_mg",
        "generated_by": "tishock eos fit",
        "units": "rho g/cm^3, P and a_i GPa, e MJ/kg",
        "form": ("e_c = (3/rho0c) sum_i (a_i/i)(x^(i/3) - 1) for x = rho/rho0c >= 1; "
                 "e_c = b0c/(rho0c (m-n)) (x^m/m - x^n/n) + e_sub for x < 1; P_c = rho^2 de_c/drho; "
                 "gamma_c = 2/3 + (gamma0c - 2/3)(sigma_n^2 + ln^2 sigma_m)/(sigma_n^2 + ln^2(x/sigma_m)); "
                 "Gamma = gamma_i + (gamma_c - gamma_i)/(1 + x^(-2/3) max(e - e_c, 0)/e_a); "
                 "P = P_c + Gamma rho (e - e_c). See tishock.kernels.eos.generalized_mg."),
        "parameters": eos.to_dict(),
        "e_ref": report["e_ref"],
        "derived": {"N": eos.N, "bprime_compression": eos.bprime_compression,
                    "bprime_rarefaction": eos.bprime_rarefaction,
                    "spinodal_rho": report["spinodal_rho"],
                    "cold_min_pressure_GPa": float(eos.cold(eos.spinodal_x * eos.rho0c)[0])},
        "fit": report.get("fit", {}),
        "inputs": inputs,
        "residuals": report["rows"],
        "sensitivity": {"what": "relative change of the Hugoniot P at the paper's four densities",
                        "states": [list(s) for s in PAPER_STATES], **sensitivity(eos)},
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")










# ---- output ---------------------------------------------------------------------------------

def format_table(report: dict) -> str:
    lines = [f"{'target':<48} {'want':>10} {'got':>12} {'residual':>10}  kind"]
    for r in report["rows"]:
        res = r["residual"]
        res_s = f"{res:+.2e}" if r["target"].startswith("P(") else f"{100 * res:+.3f} %"
        lines.append(f"{r['target']:<48} {r['want']:>10.4g} {r['got']:>12.6g} {res_s:>10}  {r['kind']}")
    lines.append(f"e_ref = {report['e_ref']:.6g} MJ/kg; cold-curve spinodal at rho = {report['spinodal_rho']:.4g} g/cm^3")
    return "\n".join(lines)


def format_params(eos: GeneralizedMG) -> str:
    a = ", ".join(f"{v:.6g}" for v in eos.a)
    return (f"rho0 = {eos.rho0}, rho0c = {eos.rho0c:.7g}, N = {eos.N}, a_i = [{a}] GPa\n"
            f"b0c = {eos.b0c:.6g} GPa, m = {eos.m:.6g}, n = {eos.n:.6g}, e_sub = {eos.e_sub:.6g} MJ/kg\n"
            f"gamma0c = {eos.gamma0c}, sigma_m = {eos.sigma_m:.6g}, sigma_n = {eos.sigma_n:.6g}, "
            f"gamma_i = {eos.gamma_i:.6g}, e_a = {eos.e_a:.6g} MJ/kg")


def plot(out: str, eos: GeneralizedMG | None = None) -> None:
    """The principal Hugoniot and the zero isotherm (P vs rho) with the paper's Table 1 states."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    eos = diamond_gmg() if eos is None else eos
    rho_h = np.linspace(eos.rho0 * 1.0005, 2.0 * eos.rho0, 160)
    P_h = np.array([hugoniot_at_density(eos, r).P_GPa for r in rho_h])
    P_lin = np.array([hugoniot_at_density(DIAMOND_LINEAR, r).P_GPa for r in rho_h])
    rho_c = np.linspace(0.6 * eos.rho0c, 2.0 * eos.rho0, 300)
    P_c = eos.cold(rho_c)[0]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    for ax, (xlim, ylim) in zip(axes, (((2.0, 7.1), (-100, 1600)), ((3.4, 5.1), (-20, 360)))):
        ax.plot(rho_h, P_h, "C0-", label="principal Hugoniot (generalized MG)")
        ax.plot(rho_c, P_c, "C1--", label="zero isotherm P_c(rho)")
        ax.plot(rho_h, P_lin, "C2:", label="Hugoniot, linear Us-up (c0 11.7, s 1.2)")
        ax.plot(*zip(*PAPER_STATES), "ks", mfc="none", label="paper, Table 1 (SPH, KEOS5)")
        ax.axhline(0, color="0.7", lw=0.6)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_xlabel("density, g/cm$^3$")
        ax.set_ylabel("pressure, GPa")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=8)
    axes[0].set_title("diamond: principal Hugoniot and zero isotherm")
    axes[1].set_title("the paper's states")
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tishock eos", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    f = sub.add_parser("fit", help="refit the diamond parameter set and rewrite the JSON")
    f.add_argument("--N", type=int, default=5, help="number of cold-compression terms (paper: 2, 5 or 9)")
    f.add_argument("--out", type=output_file, default=str(DATA_PATH), help="JSON to write (default: the package data file)")
    p = sub.add_parser("plot", help="plot the Hugoniot and the zero isotherm of the stored set")
    p.add_argument("out", type=output_file, help="output image, e.g. diamond_eos.png")
    sub.add_parser("table", help="print the residual table of the stored set")
    args = ap.parse_args(argv)
    if args.cmd == "fit":
        inputs = default_inputs()
        eos, report = fit_diamond(inputs, N=args.N)
        write_json(eos, report, inputs, Path(args.out))
        print(format_params(eos))
        print(format_table(report))
        print(f"wrote {args.out}")
        return 0
    eos = diamond_gmg()
    print(format_params(eos))
    print(format_table(residuals(eos)))
    if args.cmd == "plot":
        plot(args.out, eos)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

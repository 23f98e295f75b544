"""Equations of state as pure formulas: ``(P, c2) = f(rho, e, p)``.

Units: rho g/cm^3, e MJ/kg, P GPa, c2 (km/s)^2. ``p`` is the material's parameter vector (a numpy
array on the host, a Taichi vector in kernels), laid out as each function's docstring says.
``c2`` is the squared isentropic (bulk) sound speed, c2 = (dP/drho)_e + P/rho^2 (dP/de)_rho,
from the exact derivatives; it can come out <= 0 in a state the EoS cannot describe, and callers
refuse such states rather than take its square root.

Every formula here runs both on numpy values and inside Taichi kernels (see ``ops``).
"""

from __future__ import annotations


def ideal_gas(rho, e, p):
    """Ideal gas: P = (gamma - 1) rho e, c2 = gamma (gamma - 1) e.

    p = [gamma]. (Any textbook, e.g. Toro, *Riemann Solvers and Numerical Methods*, ch. 1.)
    """
    gamma = p[0]
    P = (gamma - 1.0) * rho * e
    c2 = gamma * (gamma - 1.0) * e
    return P, c2


def linear_usup(rho, e, p):
    """Mie-Grüneisen EoS on the linear Us-up Hugoniot, Gamma rho = Gamma0 rho0.

    p = [rho0, c0, s, Gamma0]. With eta = 1 - rho0/rho:
      P_H = rho0 c0^2 eta / (1 - s eta)^2,  e_H = P_H eta / (2 rho0)   (Hugoniot from rest, e0 = 0)
      P   = P_H + Gamma0 rho0 (e - e_H)
      c2  = (dP_H/deta - Gamma0 rho0 de_H/deta) rho0/rho^2 + Gamma0 rho0 P / rho^2
    with dP_H/deta = rho0 c0^2 (1 + s eta)/(1 - s eta)^3 and de_H/deta = (P_H + eta dP_H/deta)/(2 rho0).
    (Meyers, *Dynamic Behavior of Materials*, 1994, sec. 4.4; the tension branch eta < 0 uses the
    same expression, which is smooth through eta = 0.)
    """
    rho0 = p[0]
    c0 = p[1]
    s = p[2]
    g0 = p[3]
    eta = 1.0 - rho0 / rho
    den = 1.0 - s * eta
    PH = rho0 * c0 * c0 * eta / (den * den)
    eH = 0.5 * PH * eta / rho0
    dPH = rho0 * c0 * c0 * (1.0 + s * eta) / (den * den * den)
    deH = 0.5 * (PH + eta * dPH) / rho0
    P = PH + g0 * rho0 * (e - eH)
    c2 = (dPH - g0 * rho0 * deH) * rho0 / (rho * rho) + g0 * rho0 * P / (rho * rho)
    return P, c2


# ---- generalized Mie-Grüneisen (Bushman-Lomonosov-Fortov caloric form) ----------------------
#
# Parameter vector of the three functions below (19 floats):
#   p[0]        rho0c   density at P = 0, T = 0 (g/cm^3)
#   p[1..9]     a_1..a_9 cold-compression coefficients (GPa); unused ones are 0 (N = 2, 5 or 9)
#   p[10]       B0c     cold bulk modulus at rho0c (GPa) = sum_i a_i (1 + i/3)
#   p[11], p[12] m > n > 0, exponents of the rarefaction branch
#   p[13]       E_sub   cohesive (sublimation) energy (MJ/kg) = B0c / (rho0c m n)
#   p[14]       gamma0c lattice Grüneisen parameter at rho0c
#   p[15]       sigma_m density ratio of the maximum of gamma_c
#   p[16]       sigma_n width of gamma_c in ln(x)
#   p[17]       gamma_i Grüneisen parameter of the hot (ideal-plasma) limit
#   p[18]       e_a     energy of anharmonicity (MJ/kg)
from . import ops  # noqa: E402  (imported here: this section was appended)

GMG_NPARAMS = 19
GMG_NA = 9


def generalized_mg_cold(rho, p):
    """Cold (T = 0) curve of :func:`generalized_mg`: (P_c, e_c, dP_c/drho).

    With x = rho/rho0c, t = x^(1/3):
      compression, x >= 1:  e_c = (3/rho0c) sum_i (a_i/i)(t^i - 1)
                            P_c = rho^2 de_c/drho = x sum_i a_i t^i
                            dP_c/drho = (1/rho0c) sum_i a_i (1 + i/3) t^i
      rarefaction, x < 1:   e_c = B0c/(rho0c (m - n)) (x^m/m - x^n/n) + E_sub
                            P_c = B0c/(m - n) (x^(m+1) - x^(n+1))
                            dP_c/drho = B0c/(rho0c (m - n)) ((m+1) x^m - (n+1) x^n)
    e_c(rho0c) = 0 on both sides (E_sub = B0c/(rho0c m n)), P_c(rho0c) = 0 (sum a_i = 0) and the
    bulk modulus is continuous (B0c = sum a_i (1 + i/3)); its pressure derivative is not (it is
    sum a_i (1+i/3)^2 / B0c on the compression side, m + n + 2 on the rarefaction side).
    (Bushman, Lomonosov & Fortov, *Equations of State of Metals at High Energy Densities*, 1992;
    Lomonosov, Laser Part. Beams 25, 567 (2007); the seed paper, "Equation of State".)
    """
    r0c = p[0]
    x = ops.local(ops.maximum(rho / r0c, 1e-6))  # clamp: both branches are evaluated, keep the powers finite
    t = ops.local(x ** (1.0 / 3.0))
    tp = 1.0
    s_p = 0.0
    s_dp = 0.0
    s_e = 0.0
    for i in range(1, GMG_NA + 1):  # unrolled at trace time: constant indices
        tp = ops.local(tp * t)  # t^i
        s_p = ops.local(s_p + p[i] * tp)
        s_dp = ops.local(s_dp + p[i] * (1.0 + i / 3.0) * tp)
        s_e = ops.local(s_e + p[i] / i * (tp - 1.0))
    pc_c = x * s_p
    dpc_c = s_dp / r0c
    ec_c = 3.0 / r0c * s_e
    b0c = p[10]
    m = p[11]
    n = p[12]
    k = ops.local(b0c / (m - n))
    xm = ops.local(x ** m)
    xn = ops.local(x ** n)
    pc_r = k * (xm - xn) * x
    dpc_r = k * ((m + 1.0) * xm - (n + 1.0) * xn) / r0c
    ec_r = k / r0c * (xm / m - xn / n) + p[13]
    comp = x >= 1.0
    return ops.where(comp, pc_c, pc_r), ops.where(comp, ec_c, ec_r), ops.where(comp, dpc_c, dpc_r)


def generalized_mg_gamma_c(rho, p):
    """Lattice (cold) Grüneisen parameter of :func:`generalized_mg`: (gamma_c, dgamma_c/drho).

      gamma_c(x) = 2/3 + (gamma0c - 2/3) (sigma_n^2 + ln^2 sigma_m) / (sigma_n^2 + ln^2(x/sigma_m))
    so gamma_c(1) = gamma0c, it peaks at x = sigma_m and tends to 2/3 at strong compression and
    expansion (Bushman, Lomonosov & Fortov 1992; Lomonosov, Laser Part. Beams 25, 567 (2007)).
    """
    r0c = p[0]
    x = ops.maximum(rho / r0c, 1e-6)
    sm = p[15]
    sn = p[16]
    lm = ops.local(ops.log(sm))
    amp = ops.local((p[14] - 2.0 / 3.0) * (sn * sn + lm * lm))
    L = ops.local(ops.log(x / sm))
    den = ops.local(sn * sn + L * L)
    gc = 2.0 / 3.0 + amp / den
    dgc = -2.0 * amp * L / (den * den) / (x * r0c)
    return gc, dgc


def _gmg_state(rho, e, p):
    """The pieces shared by :func:`generalized_mg_gamma` and :func:`generalized_mg`: the cold
    curve, gamma_c, x^(-2/3), the thermal energy eps, its clamp, D and Gamma."""
    pc, ec, dpc = ops.local(generalized_mg_cold(rho, p))
    gc, dgc = ops.local(generalized_mg_gamma_c(rho, p))
    x = ops.maximum(rho / p[0], 1e-6)
    x23 = ops.local(1.0 / (x ** (2.0 / 3.0)))
    eps = ops.local(e - ec)
    hot = ops.local(eps > 0.0)
    D = ops.local(1.0 + x23 * ops.where(hot, eps, 0.0) / p[18])
    G = ops.local(p[17] + (gc - p[17]) / D)
    return pc, dpc, gc, dgc, x23, eps, hot, D, G


def generalized_mg_gamma(rho, e, p):
    """Gamma(rho, e) = gamma_i + (gamma_c(rho) - gamma_i) / (1 + x^(-2/3) max(e - e_c, 0) / e_a).

    (The seed paper's eq. for Gamma; Bushman, Lomonosov & Fortov 1992.) Below the zero isotherm
    (e < e_c, negative thermal energy) Gamma is held at gamma_c: the printed form would divide
    by zero at e - e_c = -e_a x^(2/3).
    """
    return _gmg_state(rho, e, p)[-1]


def generalized_mg(rho, e, p):
    """Generalized Mie-Grüneisen EoS, Bushman-Lomonosov-Fortov caloric form (the paper's diamond EoS).

    p: 19 floats, laid out as described above ``generalized_mg_cold``. With e_c, P_c the cold curve
    (:func:`generalized_mg_cold`), eps = e - e_c the thermal energy and Gamma(rho, e) of
    :func:`generalized_mg_gamma`,
      P  = P_c(rho) + Gamma(rho, e) rho eps
      c2 = (dP/drho)_e + P/rho^2 (dP/de)_rho, from the exact derivatives:
        (dP/de)_rho   = Gamma rho + rho eps dGamma/de
        (dP/drho)_e   = dP_c/drho + eps (Gamma + rho dGamma/drho) - Gamma P_c / rho
      (de_c/drho = P_c/rho^2), with D = 1 + x^(-2/3) max(eps, 0)/e_a,
        dGamma/de   = -(gamma_c - gamma_i)/D^2 x^(-2/3)/e_a                       (eps > 0, else 0)
        dGamma/drho = gamma_c'/D - (gamma_c - gamma_i)/D^2 dD/drho,
        dD/drho     = -(x^(-2/3)/e_a) (2/3 eps/rho + P_c/rho^2)                    (eps > 0, else 0).
    (Bushman, Lomonosov & Fortov 1992; Lomonosov, Laser Part. Beams 25, 567 (2007); the seed
    paper, "Equation of State". tishock.eos holds the host class, tishock.commands.eos the diamond fit.)
    """
    pc, dpc, gc, dgc, x23, eps, hot, D, G = _gmg_state(rho, e, p)
    gi = p[17]
    ea = p[18]
    P = ops.local(pc + G * rho * eps)
    dD_de = ops.where(hot, x23 / ea, 0.0)
    dD_drho = ops.where(hot, -(x23 / ea) * (2.0 / 3.0 * eps / rho + pc / (rho * rho)), 0.0)
    dG_de = -(gc - gi) / (D * D) * dD_de
    dG_drho = dgc / D - (gc - gi) / (D * D) * dD_drho
    dP_de = G * rho + rho * eps * dG_de
    dP_drho = dpc + eps * (G + rho * dG_drho) - G * pc / rho
    c2 = dP_drho + P / (rho * rho) * dP_de
    return P, c2


#: the formula of each EoS kind, by the name tishock.eos.EOS_TYPES and the scene files use
FORMULAS = {"ideal_gas": ideal_gas, "linear_usup": linear_usup, "generalized_mg": generalized_mg}

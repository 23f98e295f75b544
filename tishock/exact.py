"""Exact solutions the simulations are checked against (numpy only).

- :func:`piston_shock`: the Rankine-Hugoniot state behind a steady shock driven by a piston.
- :func:`riemann_ideal_gas`: the exact solution of the ideal-gas Riemann problem (Sod's tube).

Units as everywhere in tishock: km/s, g/cm^3, GPa, MJ/kg (any consistent set works for the
ideal gas).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def bisect(f, lo: float, hi: float, tol: float = 1e-14, max_iter: int = 200) -> float:
    """A root of f in [lo, hi] by bisection; f(lo) and f(hi) must differ in sign."""
    flo, fhi = f(lo), f(hi)
    if flo == 0:
        return lo
    if fhi == 0:
        return hi
    if np.sign(flo) == np.sign(fhi):
        raise ValueError(f"no sign change of f on [{lo}, {hi}]: f={flo}, {fhi}")
    for _ in range(max_iter):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if np.sign(fm) == np.sign(flo):
            lo, flo = mid, fm
        else:
            hi = mid
        if hi - lo <= tol * max(1.0, abs(mid)):
            break
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class ShockState:
    """State behind a steady shock moving into material at rest."""

    Us_kms: float  # shock speed (lab frame, material ahead at rest)
    u_kms: float  # particle velocity behind
    rho_gcc: float
    P_GPa: float
    e_MJkg: float


def piston_shock(eos, u_p: float, rho0: float | None = None, e0: float | None = None) -> ShockState:
    """Rankine-Hugoniot jump for a piston at speed u_p into material at rest at (rho0, e0)
    (default: the EoS reference state).

    Mass rho0 Us = rho1 (Us - u_p), momentum P1 - P0 = rho0 Us u_p, energy
    e1 - e0 = (P1 + P0)(1/rho0 - 1/rho1)/2, closed by the EoS P1 = P(rho1, e1) and solved for rho1.
    """
    if not u_p > 0:
        raise ValueError(f"u_p={u_p!r} is not allowed; a piston shock needs u_p > 0")
    rho0 = eos.rho_ref if rho0 is None else rho0
    e0 = eos.e_ref if e0 is None else e0
    P0 = float(eos.pressure(rho0, e0))

    def jump(rho1):
        P1 = P0 + rho0 * u_p * u_p * rho1 / (rho1 - rho0)
        e1 = e0 + 0.5 * (P1 + P0) * (1.0 / rho0 - 1.0 / rho1)
        return P1, e1

    def residual(rho1):
        P1, e1 = jump(rho1)
        return float(eos.pressure(rho1, e1)) - P1

    lo = rho0 * (1.0 + 1e-9)
    hi = rho0 * 1.01
    while residual(hi) < 0:  # the EoS pressure grows faster than the Rayleigh line past the root
        hi = rho0 + 2.0 * (hi - rho0)
        if hi > 100 * rho0:
            raise ValueError(f"no Hugoniot state found for u_p={u_p} km/s")
    rho1 = bisect(residual, lo, hi)
    P1, e1 = jump(rho1)
    Us = u_p * rho1 / (rho1 - rho0)
    return ShockState(Us_kms=Us, u_kms=u_p, rho_gcc=rho1, P_GPa=P1, e_MJkg=e1)


@dataclass(frozen=True)
class GasState:
    rho: float
    u: float
    p: float


def _wave_f(p, s: GasState, g: float):
    """Toro (2009) eq. 4.6-4.7: velocity change across a shock (p > p_s) or rarefaction."""
    a = np.sqrt(g * s.p / s.rho)
    if p > s.p:
        A = 2.0 / ((g + 1.0) * s.rho)
        B = (g - 1.0) / (g + 1.0) * s.p
        return (p - s.p) * np.sqrt(A / (p + B))
    return 2.0 * a / (g - 1.0) * ((p / s.p) ** ((g - 1.0) / (2.0 * g)) - 1.0)


def riemann_star(left: GasState, right: GasState, gamma: float) -> tuple[float, float]:
    """(p*, u*) of the ideal-gas Riemann problem (Toro 2009, sec. 4.3), by bisection on p."""
    def f(p):
        return _wave_f(p, left, gamma) + _wave_f(p, right, gamma) + right.u - left.u

    p_star = bisect(f, 1e-12 * min(left.p, right.p), 100.0 * max(left.p, right.p))
    u_star = 0.5 * (left.u + right.u) + 0.5 * (_wave_f(p_star, right, gamma) - _wave_f(p_star, left, gamma))
    return p_star, u_star


def riemann_ideal_gas(x, t: float, left: GasState, right: GasState, gamma: float = 1.4,
                      x0: float = 0.0):
    """Exact (rho, u, p) at positions x and time t > 0 (Toro 2009, sec. 4.5 sampling)."""
    x = np.asarray(x, dtype=np.float64)
    g = gamma
    p_s, u_s = riemann_star(left, right, g)
    xi = (x - x0) / t
    rho = np.empty_like(x)
    u = np.empty_like(x)
    p = np.empty_like(x)
    for side, s, sign in ((0, left, -1.0), (1, right, 1.0)):
        a = np.sqrt(g * s.p / s.rho)
        mask = xi < u_s if side == 0 else xi >= u_s
        xs = xi[mask]
        if p_s > s.p:  # shock
            rho_star = s.rho * ((p_s / s.p + (g - 1) / (g + 1)) / ((g - 1) / (g + 1) * p_s / s.p + 1))
            S = s.u + sign * a * np.sqrt((g + 1) / (2 * g) * p_s / s.p + (g - 1) / (2 * g))
            outside = xs * sign > S * sign
            r = np.where(outside, s.rho, rho_star)
            uu = np.where(outside, s.u, u_s)
            pp = np.where(outside, s.p, p_s)
        else:  # rarefaction
            rho_star = s.rho * (p_s / s.p) ** (1 / g)
            a_star = a * (p_s / s.p) ** ((g - 1) / (2 * g))
            head = s.u + sign * a
            tail = u_s + sign * a_star
            fan_u = 2 / (g + 1) * (-sign * a + (g - 1) / 2 * s.u + xs)
            fan_base = 2 / (g + 1) - sign * (g - 1) / ((g + 1) * a) * (s.u - xs)
            fan_base = np.maximum(fan_base, 0.0)
            fan_rho = s.rho * fan_base ** (2 / (g - 1))
            fan_p = s.p * fan_base ** (2 * g / (g - 1))
            outside = xs * sign > head * sign
            inside_star = xs * sign < tail * sign
            r = np.where(outside, s.rho, np.where(inside_star, rho_star, fan_rho))
            uu = np.where(outside, s.u, np.where(inside_star, u_s, fan_u))
            pp = np.where(outside, s.p, np.where(inside_star, p_s, fan_p))
        rho[mask], u[mask], p[mask] = r, uu, pp
    return rho, u, p


@dataclass(frozen=True)
class WaveState:
    """State behind one steady wave of a uniaxial-strain (1D) elastic-plastic structure."""

    V_kms: float  # wave speed, lab frame
    u_kms: float  # particle velocity behind
    rho_gcc: float
    P_GPa: float
    e_MJkg: float
    S_GPa: float  # axial stress deviator (S_yy; negative in compression)

    @property
    def sigma_GPa(self) -> float:
        """Axial stress sigma_yy = -P + S (tension positive)."""
        return -self.P_GPa + self.S_GPa


@dataclass(frozen=True)
class ElasticPlasticPiston:
    precursor: WaveState | None  # the elastic wave (None when overdriven)
    plastic: WaveState | None  # the plastic wave (None below the HEL)


def _rayleigh_deviator(material, V: float, rho_end: float, n: int = 4000):
    """Axial deviator S(rho) on the Rayleigh line of a steady wave of speed V from rest.

    Along a steady wave, mass and momentum give the total axial stress Sigma(rho) = rho0^2 V^2
    (1/rho0 - 1/rho) and energy e(rho) = e0 + Sigma (1/rho0 - 1/rho)/2; the deviator follows
    Hooke's law in uniaxial strain, dS = -(4/3) G(rho, e) drho/rho (hypoelastic, the code's law),
    with G constant or G = 3/2 (1 - 2 nu)/(1 + nu) rho c_b^2. Returns (rho, e, S) arrays.
    """
    eos, st = material.eos, material.strength
    rho0, e0 = eos.rho_ref, eos.e_ref
    rho = np.linspace(rho0, rho_end, n)
    Sigma = rho0**2 * V**2 * (1.0 / rho0 - 1.0 / rho)
    e = e0 + 0.5 * Sigma * (1.0 / rho0 - 1.0 / rho)
    G = st.shear_modulus(rho * eos.state(rho, e)[1])
    integrand = -4.0 / 3.0 * G / rho
    S = np.concatenate([[0.0], np.cumsum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(rho))])
    return rho, e, S


def _elastic_jump(material, V: float, Y: float):
    """The state where the Rayleigh line of speed V reaches the yield stress (3/2 |S| = Y)."""
    eos = material.eos
    rho0 = eos.rho_ref
    hi = rho0 * 1.5
    rho, e, S = _rayleigh_deviator(material, V, hi)
    k = np.flatnonzero(1.5 * np.abs(S) >= Y)
    if len(k) == 0:
        raise ValueError("the yield stress is not reached below 1.5 rho0")
    k = k[0]
    w = (Y / 1.5 - abs(S[k - 1])) / (abs(S[k]) - abs(S[k - 1]))
    rho1 = rho[k - 1] + w * (rho[k] - rho[k - 1])
    e1 = e[k - 1] + w * (e[k] - e[k - 1])
    return rho1, e1, -2.0 / 3.0 * Y


def hel_state(material) -> WaveState:
    """The elastic precursor at the Hugoniot elastic limit: the steady elastic jump from rest whose
    deviator, grown hypoelastically along its Rayleigh line, just reaches the yield stress."""
    eos, st = material.eos, material.strength
    if st is None or st.Y_GPa <= 0:
        raise ValueError(f"{material.name}: the HEL needs a strength model with Y > 0")
    rho0, Y = eos.rho_ref, st.Y_GPa
    c_l0 = float(np.sqrt((material.moduli()[0] + 4.0 / 3.0 * material.moduli()[1]) / rho0))

    def residual(V):
        rho1, e1, S1 = _elastic_jump(material, V, Y)
        Sigma_R = rho0**2 * V**2 * (1.0 / rho0 - 1.0 / rho1)
        return Sigma_R - (float(eos.pressure(rho1, e1)) - S1)

    V1 = bisect(residual, 0.9 * c_l0, 1.5 * c_l0, tol=1e-12)
    rho1, e1, S1 = _elastic_jump(material, V1, Y)
    return WaveState(V1, V1 * (1.0 - rho0 / rho1), rho1, float(eos.pressure(rho1, e1)), e1, S1)


def yielding_hel_state(material) -> WaveState | None:
    """:func:`hel_state`, or None where the material never yields: no strength, or a yield stress
    the elastic jump does not reach within the EoS range (Y of ~500 GPa and more in diamond)."""
    if not material.has_strength:
        return None
    try:
        return hel_state(material)
    except ValueError:
        return None


def elastic_plastic_piston(material, u_p: float) -> ElasticPlasticPiston:
    """Exact two-wave solution of a constant-velocity piston into an elastic-perfectly-plastic
    material at rest, in uniaxial strain, with the material's own EoS and shear modulus.

    The elastic precursor is a steady jump from rest whose deviator grows hypoelastically along
    its Rayleigh line up to the yield stress (3/2 |S| = Y); the plastic wave is a
    Rankine-Hugoniot jump from the precursor state to the piston velocity with S = -2Y/3. Both
    jumps satisfy mass, momentum and energy: rho_a (V - u_a) = rho_b (V - u_b),
    Sigma_b - Sigma_a = rho_a (V - u_a)(u_b - u_a), e_b - e_a = (Sigma_a + Sigma_b)(1/rho_a - 1/rho_b)/2,
    Sigma = -sigma_yy = P - S. Below the HEL a single elastic wave; when the plastic wave would
    outrun the precursor, a single (overdriven) plastic wave from rest.
    """
    eos, st = material.eos, material.strength
    if st is None or st.Y_GPa <= 0:
        raise ValueError(f"{material.name}: an elastic-plastic solution needs a strength model with Y > 0")
    rho0, e0 = eos.rho_ref, eos.e_ref
    Y = st.Y_GPa

    c_l0 = float(np.sqrt((material.moduli()[0] + 4.0 / 3.0 * material.moduli()[1]) / rho0))

    def elastic_residual(V):
        rho_b = rho0 * V / (V - u_p)
        rho, e, S = _rayleigh_deviator(material, V, rho_b)
        return rho0 * V * u_p - (float(eos.pressure(rho_b, e[-1])) - S[-1])

    V = bisect(elastic_residual, 0.9 * c_l0, 2.0 * c_l0, tol=1e-12)
    rho_b = rho0 * V / (V - u_p)
    rho, e, S = _rayleigh_deviator(material, V, rho_b)
    if 1.5 * abs(S[-1]) <= Y:  # below the HEL: a single elastic wave
        return ElasticPlasticPiston(WaveState(V, u_p, rho_b, float(eos.pressure(rho_b, e[-1])), e[-1], S[-1]), None)

    pre = hel_state(material)
    rho1, e1, u1, S1 = pre.rho_gcc, pre.e_MJkg, pre.u_kms, pre.S_GPa

    def plastic_jump(rho_a, e_a, u_a, Sig_a, rho_b):
        w = rho_b * (u_p - u_a) / (rho_b - rho_a)  # wave speed relative to the state ahead
        Sig_b = Sig_a + rho_a * w * (u_p - u_a)
        e_b = e_a + 0.5 * (Sig_a + Sig_b) * (1.0 / rho_a - 1.0 / rho_b)
        return w, Sig_b, e_b

    def solve_plastic(rho_a, e_a, u_a, Sig_a):
        def residual(rho_b):
            _, Sig_b, e_b = plastic_jump(rho_a, e_a, u_a, Sig_a, rho_b)
            return float(eos.pressure(rho_b, e_b)) + 2.0 / 3.0 * Y - Sig_b

        hi = rho_a * 1.01
        while residual(hi) < 0:
            hi = rho_a + 2.0 * (hi - rho_a)
        rho_b = bisect(residual, rho_a * (1 + 1e-10), hi)
        w, Sig_b, e_b = plastic_jump(rho_a, e_a, u_a, Sig_a, rho_b)
        return WaveState(u_a + w, u_p, rho_b, Sig_b - 2.0 / 3.0 * Y, e_b, -2.0 / 3.0 * Y)

    plastic = solve_plastic(rho1, e1, u1, pre.P_GPa - S1)
    if plastic.V_kms >= pre.V_kms:  # overdriven: one plastic shock from rest
        return ElasticPlasticPiston(None, solve_plastic(rho0, e0, 0.0, 0.0))
    return ElasticPlasticPiston(pre, plastic)


def hugoniot_at_density(eos, rho: float, rho0: float | None = None, e0: float | None = None):
    """Rankine-Hugoniot state from (rho0, e0) at rest, at a given density rho > rho0.

    Solves P = P_eos(rho, e0 + (P + P0)(1/rho0 - 1/rho)/2) for P by bisection. Returns an
    :class:`ShockState` (u = sqrt((P - P0)(1/rho0 - 1/rho)), Us = u rho/(rho - rho0)).
    """
    rho0 = eos.rho_ref if rho0 is None else rho0
    e0 = eos.e_ref if e0 is None else e0
    if not rho > rho0:
        raise ValueError(f"rho={rho!r} is not allowed; a compressive Hugoniot state needs rho > rho0={rho0!r}")
    P0 = float(eos.pressure(rho0, e0))
    dv = 1.0 / rho0 - 1.0 / rho

    def f(P):
        return float(eos.pressure(rho, e0 + 0.5 * (P + P0) * dv)) - P

    lo, hi = P0, P0 + 10.0
    if f(lo) < 0:
        raise ValueError(f"no compressive Hugoniot state at rho={rho}")
    while f(hi) > 0:
        hi = P0 + 2.0 * (hi - P0)
        if hi > 1e7:
            raise ValueError(f"no Hugoniot state at rho={rho} (the Rayleigh line never meets the EoS)")
    P = bisect(f, lo, hi, tol=1e-15)
    u = math.sqrt(max(P - P0, 0.0) * dv)
    Us = u * rho / (rho - rho0)
    return ShockState(Us_kms=Us, u_kms=u, rho_gcc=rho, P_GPa=P, e_MJkg=e0 + 0.5 * (P + P0) * dv)


def isentrope(eos, rho0: float, e0: float, rhos) -> np.ndarray:
    """e along the isentrope de/drho = P/rho^2 through (rho0, e0), at the densities rhos (RK4)."""
    rhos = np.asarray(rhos, dtype=np.float64)
    out = np.empty_like(rhos)
    for k, r1 in enumerate(rhos):
        nstep = max(8, int(abs(r1 - rho0) / (1e-3 * rho0)) + 1)
        h = (r1 - rho0) / nstep
        r, e = rho0, e0
        g = lambda rr, ee: float(eos.pressure(rr, ee)) / (rr * rr)  # noqa: E731
        for _ in range(nstep):
            k1 = g(r, e)
            k2 = g(r + h / 2, e + h / 2 * k1)
            k3 = g(r + h / 2, e + h / 2 * k2)
            k4 = g(r + h, e + h * k3)
            e += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            r += h
        out[k] = e
    return out


def elastic_release_tension(material, u_kms: float, n_steps: int = 4000) -> float:
    """The axial tension (GPa) behind an elastic release simple wave that stops material moving at
    u_kms away from the wave (uniaxial strain, from rest at the reference state): a bar whose
    halves move apart at +-u holds this tension between the two release fronts.

    Along the wave, with strain eps = ln(rho0/rho) (tension positive) and the Riemann invariant
    du = c_l deps: dS = 4/3 G deps (Hooke's law of the kernels' deviator), de = sigma deps/rho,
    sigma = -P(rho, e) + S, c_l^2 = c_b^2 + 4G/(3 rho); integrated by RK2 in eps until
    int c_l deps = u (Courant & Friedrichs, Supersonic Flow and Shock Waves (1948), sec. 30).
    """
    eos = material.eos
    rho0 = eos.rho_ref

    def rates(eps, e, S):
        rho = rho0 * math.exp(-eps)
        P, c2 = (float(v) for v in eos.state(rho, e))
        G = float(material.strength.shear_modulus(rho * c2)) if material.has_strength else 0.0
        sigma = -P + S
        return math.sqrt(c2 + 4.0 * G / (3.0 * rho)), sigma / rho, 4.0 / 3.0 * G, sigma

    # the strain at which the invariant reaches u: c_l at rest gives the first guess of the step
    c0 = rates(0.0, eos.e_ref, 0.0)[0]
    d_eps = u_kms / c0 / n_steps
    eps, e, S, u = 0.0, eos.e_ref, 0.0, 0.0
    while True:
        c1, de1, dS1, _ = rates(eps, e, S)
        c2_, de2, dS2, _ = rates(eps + d_eps, e + d_eps * de1, S + d_eps * dS1)
        du = 0.5 * d_eps * (c1 + c2_)
        if u + du >= u_kms:  # the last partial step, linear in the invariant
            w = (u_kms - u) / du
            e += w * 0.5 * d_eps * (de1 + de2)
            S += w * 0.5 * d_eps * (dS1 + dS2)
            return rates(eps + w * d_eps, e, S)[3]
        eps += d_eps
        e += 0.5 * d_eps * (de1 + de2)
        S += 0.5 * d_eps * (dS1 + dS2)
        u += du

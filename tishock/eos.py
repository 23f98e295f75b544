"""Equations of state on the host: each a frozen set of parameters whose kernel formula (in
:mod:`tishock.kernels.eos`) gives (P, c^2); the same formula runs on numpy arrays here.

The kinds: ``ideal_gas``, ``linear_usup`` (Mie-Grüneisen on a linear Us-up Hugoniot) and
``generalized_mg`` (Bushman-Lomonosov-Fortov caloric form, the paper's diamond EoS).
:data:`EOS_TYPES` is the one registry of the kinds: the host class of each, by the name the
kernels' :data:`tishock.kernels.eos.FORMULAS` and the scene and material files use.

Units: rho g/cm^3, velocities km/s, P and moduli GPa, e MJ/kg.

Functional form (see the docstrings of tishock.kernels.eos.generalized_mg*):
  cold compression e_c = (3/rho0c) sum_{i<=N} (a_i/i)(x^(i/3) - 1), x = rho/rho0c, P_c = rho^2 de_c/drho;
  rarefaction e_c = B0c/(rho0c (m-n)) (x^m/m - x^n/n) + E_sub;
  Gamma(rho, e) = gamma_i + (gamma_c(rho) - gamma_i)/(1 + x^(-2/3) max(e - e_c, 0)/e_a),
  gamma_c(x) = 2/3 + (gamma0c - 2/3)(sigma_n^2 + ln^2 sigma_m)/(sigma_n^2 + ln^2(x/sigma_m));
  P = P_c + Gamma rho (e - e_c).
The cold curve and Gamma(rho, e) are the paper's (eqs. eos-e-ges, eos-gamma-ges). gamma_c(x) is the
interpolation of the lattice Grüneisen parameter used in the Bushman-Lomonosov-Fortov EoS (Bushman,
Lomonosov & Fortov, "Equations of state of metals at high energy densities", 1992; Lomonosov,
Laser Part. Beams 25, 567 (2007)): it equals gamma0c at rho0c, peaks at x = sigma_m and returns to
the 2/3 of the Thomas-Fermi / free-electron limit at strong compression. It was taken from those
references as recalled; their full text was not at hand here, so it is documented as the form
chosen, not as a verified quotation. The clamp max(e - e_c, 0) is ours: below the zero isotherm the
printed Gamma has a pole at e - e_c = -e_a x^(2/3); there Gamma = gamma_c(rho).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from tishock import exact
from tishock.checks import check_number, check_positive
from tishock.kernels import eos as eos_formulas

#: tolerance of the generalized MG cold curve's continuity conditions, checked on construction (relative)
_CONT_TOL = 1e-9


class EoS:
    """Base of the equations of state: a kind (the kernel formula) and a parameter vector."""

    kind: str = ""
    formula = None  # one of tishock.kernels.eos

    def params(self) -> tuple[float, ...]:
        raise NotImplementedError

    @property
    def rho_ref(self) -> float:
        """The density at which the material is at rest with P = 0 (its initial density)."""
        raise NotImplementedError

    #: the slope s of the Hugoniot's Us = c0 + s u_p that the two-shock impedance takes
    #: (SolverOptions.shock_impedance); None: the EoS has none
    shock_slope = None

    @property
    def e_ref(self) -> float:
        """The specific energy (MJ/kg) of the reference state, P(rho_ref, e_ref) = 0."""
        return 0.0

    def state(self, rho, e):
        """(P_GPa, c2) for numpy arrays or floats, through the same formula the kernels use."""
        rho = np.asarray(rho, dtype=np.float64)
        e = np.asarray(e, dtype=np.float64)
        return type(self).formula(rho, e, np.asarray(self.params(), dtype=np.float64))

    def pressure(self, rho, e):
        return self.state(rho, e)[0]

    def sound_speed(self, rho, e):
        """Bulk sound speed (km/s); an error where c2 <= 0 (a state the EoS cannot describe)."""
        c2 = np.asarray(self.state(rho, e)[1])
        if np.any(~(c2 > 0)):
            bad = np.flatnonzero(~(np.atleast_1d(c2) > 0))[0]
            raise ValueError(f"{self.kind}: the sound speed is not real at rho={np.ravel(rho)[bad] if np.ndim(rho) else rho}, "
                             f"e={np.ravel(e)[bad] if np.ndim(e) else e} (c^2={np.ravel(c2)[bad]})")
        return np.sqrt(c2)


@dataclass(frozen=True)
class IdealGas(EoS):
    """Ideal gas P = (gamma - 1) rho e. rho0 is only the default initial density."""

    gamma: float = 1.4
    rho0: float = 1.0
    kind = "ideal_gas"
    formula = staticmethod(eos_formulas.ideal_gas)

    @property
    def shock_slope(self) -> float:
        """(gamma + 1)/2: the strong shock's Us - u0 = (gamma + 1)/2 u_p into a cold gas."""
        return 0.5 * (self.gamma + 1.0)

    def __post_init__(self):
        check_number("IdealGas", "gamma", self.gamma, lambda v: v > 1, "a finite number > 1")
        check_positive("IdealGas", "rho0", self.rho0)

    def params(self):
        return (float(self.gamma),)

    @property
    def rho_ref(self):
        return self.rho0


@dataclass(frozen=True)
class LinearUsUp(EoS):
    """Mie-Grüneisen on the linear Us = c0 + s up Hugoniot (see tishock.kernels.eos.linear_usup)."""

    rho0: float
    c0_kms: float
    s: float
    gamma0: float
    kind = "linear_usup"
    formula = staticmethod(eos_formulas.linear_usup)

    def __post_init__(self):
        check_positive("LinearUsUp", "rho0", self.rho0)
        check_positive("LinearUsUp", "c0_kms", self.c0_kms)
        check_number("LinearUsUp", "s", self.s, lambda v: v >= 0, "a finite number >= 0")
        check_number("LinearUsUp", "gamma0", self.gamma0, lambda v: v >= 0, "a finite number >= 0")

    def params(self):
        return (float(self.rho0), float(self.c0_kms), float(self.s), float(self.gamma0))

    @property
    def rho_ref(self):
        return self.rho0

    @property
    def shock_slope(self) -> float:
        return float(self.s)


def secant_root(f, x0: float, x1: float, lo: float, hi: float, tol: float = 1e-15, max_iter: int = 60) -> float:
    """A root of a smooth f by the secant method from (x0, x1); bisection on [lo, hi] if that fails."""
    f0, f1 = f(x0), f(x1)
    for _ in range(max_iter):
        if f1 == 0.0:
            return x1
        if f1 == f0:
            break
        x2 = x1 - f1 * (x1 - x0) / (f1 - f0)
        if not (lo <= x2 <= hi):
            break
        x0, f0, x1 = x1, f1, x2
        f1 = f(x1)
        if abs(x1 - x0) <= tol * max(1.0, abs(x1)):
            return x1
    return exact.bisect(f, lo, hi, tol=tol)


def _close(a: float, b: float, tol: float = _CONT_TOL) -> bool:
    return abs(a - b) <= tol * max(abs(a), abs(b), 1e-300)


@dataclass(frozen=True)
class GeneralizedMG(EoS):
    """Generalized Mie-Grüneisen EoS of Bushman-Lomonosov-Fortov form (tishock.kernels.eos.generalized_mg).

    rho0: the ambient (room-temperature, P = 0) density, the reference of a scene; rho0c: the
    T = 0, P = 0 density (>= rho0). a: the N cold-compression coefficients a_1..a_N in GPa
    (the paper: N = 2, 5 or 9; 2 <= N <= 9 is accepted). b0c (GPa), m > n > 0 and e_sub (MJ/kg):
    the rarefaction branch. gamma0c, sigma_m, sigma_n: the lattice Grüneisen parameter gamma_c(rho).
    gamma_i: its hot-plasma limit, e_a (MJ/kg): the energy of anharmonicity.

    The cold curve must be continuous at rho0c: sum a_i = 0 (P_c = 0), b0c = sum a_i (1 + i/3)
    (bulk modulus) and e_sub = b0c/(rho0c m n) (energy); a set that breaks one is refused, with
    the value it needs.
    """

    rho0: float
    rho0c: float
    a: tuple
    b0c: float
    m: float
    n: float
    e_sub: float
    gamma0c: float
    sigma_m: float
    sigma_n: float
    e_a: float
    gamma_i: float = 2.0 / 3.0
    kind = "generalized_mg"
    formula = staticmethod(eos_formulas.generalized_mg)

    def __post_init__(self):
        own = "GeneralizedMG"
        check_positive(own, "rho0", self.rho0)
        check_positive(own, "rho0c", self.rho0c)
        if self.rho0 > self.rho0c:
            raise ValueError(f"{own}: rho0={self.rho0!r} is not allowed; the ambient density must not exceed "
                             f"the T = 0 density rho0c={self.rho0c!r} (thermal expansion is >= 0)")
        if not isinstance(self.a, (tuple, list)) or not (2 <= len(self.a) <= eos_formulas.GMG_NA):
            raise ValueError(f"{own}: a={self.a!r} is not allowed; give 2 to {eos_formulas.GMG_NA} "
                             "coefficients a_1..a_N in GPa (the paper uses N = 2, 5 or 9)")
        a = tuple(check_number(own, f"a[{i}]", v) for i, v in enumerate(self.a))
        object.__setattr__(self, "a", a)
        scale = sum(abs(v) for v in a)
        if not scale > 0 or abs(sum(a)) > _CONT_TOL * scale:
            raise ValueError(f"{own}: a={a!r} is not allowed; P_c(rho0c) = 0 needs sum(a) = 0, got {sum(a)!r}")
        check_positive(own, "b0c", self.b0c)
        b_need = sum(v * (1.0 + (i + 1) / 3.0) for i, v in enumerate(a))
        if not _close(self.b0c, b_need):
            raise ValueError(f"{own}: b0c={self.b0c!r} is not allowed; continuity of the bulk modulus at rho0c "
                             f"needs b0c = sum a_i (1 + i/3) = {b_need!r}")
        check_positive(own, "n", self.n)
        if not check_number(own, "m", self.m) > self.n:
            raise ValueError(f"{own}: m={self.m!r} is not allowed; the rarefaction branch needs m > n (n={self.n!r})")
        check_positive(own, "e_sub", self.e_sub)
        e_need = self.b0c / (self.rho0c * self.m * self.n)
        if not _close(self.e_sub, e_need):
            raise ValueError(f"{own}: e_sub={self.e_sub!r} is not allowed; continuity of e_c at rho0c needs "
                             f"e_sub = b0c/(rho0c m n) = {e_need!r} (or change m, n)")
        check_positive(own, "gamma0c", self.gamma0c)
        check_positive(own, "sigma_m", self.sigma_m)
        check_positive(own, "sigma_n", self.sigma_n)
        if not check_number(own, "gamma_i", self.gamma_i) >= 0:
            raise ValueError(f"{own}: gamma_i={self.gamma_i!r} is not allowed; it must be >= 0")
        check_positive(own, "e_a", self.e_a)

    # ---- the kernel parameter vector ----

    def params(self):
        a9 = list(self.a) + [0.0] * (eos_formulas.GMG_NA - len(self.a))
        return (float(self.rho0c), *map(float, a9), float(self.b0c), float(self.m), float(self.n),
                float(self.e_sub), float(self.gamma0c), float(self.sigma_m), float(self.sigma_n),
                float(self.gamma_i), float(self.e_a))

    def _p(self):
        return np.asarray(self.params(), dtype=np.float64)

    @property
    def N(self) -> int:
        return len(self.a)

    @property
    def rho_ref(self):
        return self.rho0

    @cached_property
    def e_ref(self) -> float:
        """Specific energy of the ambient state: P(rho0, e_ref) = 0 (MJ/kg, e = 0 is the cold state at rho0c)."""
        ec0 = float(self.cold(self.rho0)[1])

        def f(e):
            return float(self.pressure(self.rho0, e))

        lo, hi = ec0 - 1.0, ec0 + 1.0
        while f(lo) > 0:
            lo -= 2.0 * (hi - lo)
        while f(hi) < 0:
            hi += 2.0 * (hi - lo)
            if hi > ec0 + 1e4:
                raise ValueError(f"{self.kind}: no energy gives P(rho0={self.rho0}, e) = 0")
        return secant_root(f, ec0, ec0 + 0.01, lo, hi)

    # ---- host-side views of the same formulas ----

    def cold(self, rho):
        """(P_c GPa, e_c MJ/kg, dP_c/drho) on the zero isotherm."""
        return eos_formulas.generalized_mg_cold(np.asarray(rho, dtype=np.float64), self._p())

    def gamma(self, rho, e):
        """Grüneisen parameter Gamma(rho, e)."""
        return eos_formulas.generalized_mg_gamma(np.asarray(rho, dtype=np.float64),
                                                 np.asarray(e, dtype=np.float64), self._p())

    @property
    def bprime_compression(self) -> float:
        """dB_c/dP_c of the cold curve at rho0c, compression side: sum a_i (1+i/3)^2 / B0c."""
        return sum(v * (1.0 + (i + 1) / 3.0) ** 2 for i, v in enumerate(self.a)) / self.b0c

    @property
    def bprime_rarefaction(self) -> float:
        """dB_c/dP_c of the cold curve at rho0c, rarefaction side: m + n + 2."""
        return self.m + self.n + 2.0

    @property
    def spinodal_x(self) -> float:
        """rho/rho0c where the cold curve has its most negative pressure (dP_c/drho = 0)."""
        return ((self.n + 1.0) / (self.m + 1.0)) ** (1.0 / (self.m - self.n))

    def sound_speed(self, rho, e):
        """Bulk sound speed (km/s); a ValueError naming the state where c^2 <= 0 (or not a number).

        Such states exist: on the stretched side the cold curve has a pressure minimum (the
        spinodal, rho = spinodal_x rho0c) beyond which (dP/drho) < 0 at low thermal energy, and
        far below the zero isotherm (e << e_c) c^2 can also fall to 0. The EoS cannot describe
        them; a solver that gets there has to fracture, cap or stop, not take a square root.
        """
        rho_a = np.asarray(rho, dtype=np.float64)
        e_a = np.asarray(e, dtype=np.float64)
        if np.any(~(rho_a > 0)):
            raise ValueError(f"{self.kind}: rho must be > 0, got {np.ravel(rho_a)[np.flatnonzero(~(np.ravel(rho_a) > 0))[0]]!r}")
        c2 = np.asarray(self.state(rho_a, e_a)[1])
        bad = ~(c2 > 0)
        if np.any(bad):
            rb, eb, cb = np.broadcast_arrays(rho_a, e_a, c2)
            k = np.flatnonzero(np.ravel(bad))[0]
            r_, e_, c_ = float(np.ravel(rb)[k]), float(np.ravel(eb)[k]), float(np.ravel(cb)[k])
            ec = float(self.cold(r_)[1])
            rs = self.spinodal_x * self.rho0c
            why = []
            if r_ < self.rho0c:
                why.append(f"stretched (the cold curve has its spinodal, dP_c/drho = 0, at rho = {rs:.4g} g/cm^3; "
                           "below it the material is mechanically unstable unless hot enough)")
            if e_ < ec:
                why.append(f"below the zero isotherm (negative thermal energy e - e_c = {e_ - ec:.4g} MJ/kg)")
            if not why:
                why.append("outside the range this EoS describes")
            raise ValueError(f"{self.kind}: the sound speed is not real at rho={r_!r} g/cm^3, e={e_!r} MJ/kg "
                             f"(c^2={c_!r} (km/s)^2): the state is {' and '.join(why)}; "
                             "this EoS cannot describe it")
        return np.sqrt(c2)

    def bulk_modulus(self, rho=None, e=None):
        """Isentropic bulk modulus rho c^2 (GPa), default at the ambient reference state."""
        rho = self.rho0 if rho is None else rho
        e = self.e_ref if e is None else e
        return np.asarray(rho) * np.asarray(self.state(rho, e)[1])

    def to_dict(self) -> dict:
        return {"rho0": self.rho0, "rho0c": self.rho0c, "a": list(self.a), "b0c": self.b0c, "m": self.m,
                "n": self.n, "e_sub": self.e_sub, "gamma0c": self.gamma0c, "sigma_m": self.sigma_m,
                "sigma_n": self.sigma_n, "gamma_i": self.gamma_i, "e_a": self.e_a}


#: the one registry of EoS kinds: name -> host class (the kernels' formulas go by the same names)
EOS_TYPES = {cls.kind: cls for cls in (LinearUsUp, IdealGas, GeneralizedMG)}

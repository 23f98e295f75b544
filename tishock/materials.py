"""Material parameter sets: an equation of state, an optional strength model, and their sources.

Units: rho g/cm^3, velocities km/s, moduli and stresses GPa, energies MJ/kg.

A user defines a material in Python::

    from tishock.materials import Material, LinearUsUp, Strength
    tin = Material("tin", LinearUsUp(rho0=7.287, c0_kms=2.608, s=1.486, gamma0=2.1),
                   Strength(Y_GPa=0.2, G_GPa=16.8))

or takes a built-in one with :func:`get`.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
from dataclasses import dataclass, replace

import numpy as np

from tishock.kernels import eos as eos_formulas
from tishock.kernels import strength as strength_formulas


def _check(owner: str, name: str, value, ok, allowed: str) -> None:
    """Refuse a value that is not a finite number or fails ok(value), saying what is allowed."""
    finite = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
    if not (finite and ok(value)):
        raise ValueError(f"{owner}: {name}={value!r} is not allowed; it must be {allowed}")


def _positive(owner: str, name: str, value) -> None:
    _check(owner, name, value, lambda v: v > 0, "a finite number > 0")


def check_keys(where: str, keys, allowed) -> None:
    """Refuse a key that is not in ``allowed``, suggesting the nearest allowed one."""
    for key in keys:
        if key not in allowed:
            near = difflib.get_close_matches(key, list(allowed), n=1)
            hint = f"did you mean {near[0]!r}?" if near else f"allowed: {', '.join(sorted(allowed))}"
            raise ValueError(f"{where}: unknown key {key!r}; {hint}")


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

    def __post_init__(self):
        _check("IdealGas", "gamma", self.gamma, lambda v: v > 1, "a finite number > 1")
        _positive("IdealGas", "rho0", self.rho0)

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
        _positive("LinearUsUp", "rho0", self.rho0)
        _positive("LinearUsUp", "c0_kms", self.c0_kms)
        _positive("LinearUsUp", "s", self.s)
        _check("LinearUsUp", "gamma0", self.gamma0, lambda v: v >= 0, "a finite number >= 0")

    def params(self):
        return (float(self.rho0), float(self.c0_kms), float(self.s), float(self.gamma0))

    @property
    def rho_ref(self):
        return self.rho0


@dataclass(frozen=True)
class Strength:
    """Elastic-perfectly-plastic strength: Hooke's law (Jaumann rate) and von Mises yield at Y.

    Give the shear modulus either as a constant ``G_GPa`` or through a constant Poisson ratio
    ``poisson``, with G = 3/2 (1 - 2 poisson)/(1 + poisson) B(rho, e) and B = rho c_b^2 taken at
    the local state (the paper's choice, which reproduces its Table 1 precursor).
    """

    Y_GPa: float
    G_GPa: float | None = None
    poisson: float | None = None

    def __post_init__(self):
        _check("Strength", "Y_GPa", self.Y_GPa, lambda v: v >= 0, "a finite number >= 0")
        if (self.G_GPa is None) == (self.poisson is None):
            raise ValueError("Strength: give exactly one of G_GPa (constant shear modulus) or "
                             f"poisson (constant Poisson ratio); got G_GPa={self.G_GPa!r}, poisson={self.poisson!r}")
        if self.G_GPa is not None:
            _positive("Strength", "G_GPa", self.G_GPa)
        if self.poisson is not None:
            _check("Strength", "poisson", self.poisson, lambda v: -1.0 < v < 0.5, "a number in (-1, 0.5)")

    @property
    def constant_poisson(self) -> bool:
        return self.poisson is not None

    def params(self) -> tuple[float, float, float, float]:
        """(G_GPa or 0, poisson or 0, 1 if constant Poisson else 0, Y_GPa): the kernels' layout."""
        return (float(self.G_GPa or 0.0), float(self.poisson or 0.0),
                1.0 if self.constant_poisson else 0.0, float(self.Y_GPa))

    def shear_modulus(self, B_GPa):
        """G (GPa) for a bulk modulus B (GPa), by the kernels' own formula."""
        G, eta, flag, _ = self.params()
        return strength_formulas.shear_modulus(np.asarray(B_GPa, dtype=np.float64), G, eta, flag)


@dataclass(frozen=True)
class Material:
    """A named material: EoS, strength (None: a fluid), and the sources of its numbers."""

    name: str
    eos: EoS
    strength: Strength | None = None
    source: str = ""
    #: pressure floor (GPa): None lets the EoS go into tension; 0 makes a fluid that cavitates
    #: instead of pulling (the hot released ablator, whose linear Us-up tension branch is not
    #: physical)
    P_min_GPa: float | None = None

    def __post_init__(self):
        if self.P_min_GPa is not None:
            _check(f"Material {self.name}", "P_min_GPa", self.P_min_GPa, lambda v: True, "a finite number")

    @property
    def rho0(self) -> float:
        return self.eos.rho_ref

    def cavitation(self) -> tuple[float, float]:
        """(pressure floor GPa, squared-sound-speed floor): (-1e30, 0) without a floor. With one,
        the released material can expand to a near-vacuum where its EoS has no real sound speed
        (the linear Us-up form far in tension); there c is floored at 10 % of its reference value,
        which keeps the contact solver defined and leaves the dense material alone."""
        if self.P_min_GPa is None:
            return (-1e30, 0.0)
        c2_ref = float(self.eos.state(self.rho0, self.eos.e_ref)[1])
        return (float(self.P_min_GPa), 0.01 * c2_ref)

    @property
    def has_strength(self) -> bool:
        """True when the deviator is computed: a strength model with Y > 0."""
        return self.strength is not None and self.strength.Y_GPa > 0

    def with_strength(self, strength: Strength | None) -> "Material":
        return replace(self, strength=strength)

    def moduli(self, rho=None, e=None):
        """(B, G) in GPa at (rho, e), default the reference state."""
        rho = self.rho0 if rho is None else rho
        e = self.eos.e_ref if e is None else e
        c2 = self.eos.state(rho, e)[1]
        B = np.asarray(rho) * c2
        G = self.strength.shear_modulus(B) if self.strength is not None else 0.0 * B
        return B, G


# ---- built-in parameter sets -------------------------------------------------------------

#: Diamond, linear Us-up stand-in for the paper's (unpublished) generalized Mie-Grüneisen EoS:
#: rho0 3.51 (paper), c0 = sqrt(B/rho0) with B = 481 GPa (paper), s = 1.2 and Gamma0 = 0.9
#: (PHYSICS.md section 3; Grüneisen of diamond 0.85 +- 0.15).
DIAMOND_LINEAR = LinearUsUp(rho0=3.51, c0_kms=math.sqrt(481.0 / 3.51), s=1.2, gamma0=0.9)

#: The paper's diamond strength: Y = 70 GPa and Poisson ratio 0.15 (G = 439 GPa at rest).
DIAMOND_STRENGTH = Strength(Y_GPa=70.0, poisson=0.15)

_BUILTIN = {
    "diamond": Material(
        "diamond", DIAMOND_LINEAR, DIAMOND_STRENGTH,
        source="rho0, B = 481 GPa, Y = 70 GPa, Poisson 0.15: Makarov et al. (the paper), Table 1 caption; "
               "s = 1.2, Gamma0 = 0.9: PHYSICS.md section 3"),
    "polystyrene": Material(
        "polystyrene", LinearUsUp(rho0=1.044, c0_kms=2.746, s=1.319, gamma0=1.18), None,
        source="Marsh, LASL Shock Hugoniot Data (1980); Kinslow, High-Velocity Impact Phenomena"),
    "copper": Material(
        "copper", LinearUsUp(rho0=8.93, c0_kms=3.94, s=1.489, gamma0=2.02), Strength(Y_GPa=0.12, G_GPa=47.7),
        source="Steinberg, Cochran & Guinan, J. Appl. Phys. 51, 1498 (1980), OFHC copper: "
               "rho0, c0, s, Gamma0, G0, Y0"),
    "aluminium": Material(
        "aluminium", LinearUsUp(rho0=2.703, c0_kms=5.24, s=1.40, gamma0=1.97), Strength(Y_GPa=0.29, G_GPa=27.6),
        source="Steinberg, Cochran & Guinan, J. Appl. Phys. 51, 1498 (1980), 6061-T6 aluminium: "
               "rho0, c0, s, Gamma0, G0, Y0"),
    "ideal_gas": Material("ideal_gas", IdealGas(gamma=1.4, rho0=1.0), None, source="gamma = 1.4 (Sod 1978)"),
}


#: built-in materials made on first use (their parameter sets live in their own modules)
_LAZY = {
    "diamond_gmg": lambda: __import__("tishock.diamond_eos", fromlist=["diamond_material"]).diamond_material(
        "generalized_mg"),
}


def names() -> list[str]:
    return sorted(list(_BUILTIN) + list(_LAZY))


def get(name: str, field: str = "material") -> Material:
    """A built-in material by name; an error naming ``field``, the name and the allowed ones otherwise.

    "diamond" uses the linear Us-up EoS, "diamond_gmg" the fitted generalized Mie-Grüneisen one
    (tishock.diamond_eos); both carry the paper's strength.
    """
    if not (isinstance(name, str) and name in names()):
        raise ValueError(f"{field}={name!r} is not known; choose one of {', '.join(names())}")
    if name in _LAZY:
        _BUILTIN[name] = _LAZY.pop(name)()
    return _BUILTIN[name]


_EOS_TYPES = {"linear_usup": LinearUsUp, "ideal_gas": IdealGas}


def from_dict(d: dict, where: str = "material") -> Material:
    """A material from a plain mapping (a scene file's [scene.material] table)::

        name = "tin"
        [scene.material.eos]      # kind and the EoS's own fields
        kind = "linear_usup"; rho0 = 7.287; c0_kms = 2.608; s = 1.486; gamma0 = 2.1
        [scene.material.strength] # Y_GPa and one of G_GPa / poisson (omit for a fluid)
        Y_GPa = 0.2; G_GPa = 16.8

    "base" = a built-in name starts from that material and replaces only what is given.
    Errors name the key, the value and what is allowed.
    """
    d = _table(where, d)
    check_keys(where, d, ("name", "base", "eos", "strength", "source", "P_min_GPa"))
    base = get(d["base"], f"{where}.base") if "base" in d else None
    eos = base.eos if base is not None else None
    if "eos" in d:
        spec = _table(f"{where}.eos", d["eos"])
        kind = spec.pop("kind", None) or (eos.kind if eos is not None else None)
        if kind == "generalized_mg":
            raise ValueError(f"{where}.eos: kind='generalized_mg' takes its fitted set: use base = 'diamond_gmg'")
        if not (isinstance(kind, str) and kind in _EOS_TYPES):
            raise ValueError(f"{where}.eos: kind={kind!r} is not allowed; choose one of {', '.join(_EOS_TYPES)}")
        cls = _EOS_TYPES[kind]
        check_keys(f"{where}.eos", spec, [f.name for f in dataclasses.fields(cls)])
        eos = _build(f"{where}.eos", cls, spec, eos if isinstance(eos, cls) else None)
    if eos is None:
        raise ValueError(f"{where}: give an [eos] table or a base material")
    strength = base.strength if base is not None else None
    if "strength" in d:
        spec = _table(f"{where}.strength", d["strength"])
        check_keys(f"{where}.strength", spec, ("Y_GPa", "G_GPa", "poisson"))
        strength = _build(f"{where}.strength", Strength, spec)
    name = d.get("name", base.name if base is not None else "custom")
    return _build(where, Material, dict(name=name, eos=eos, strength=strength, source=d.get("source", "scene file"),
                                        P_min_GPa=d.get("P_min_GPa")))


def _table(where: str, value) -> dict:
    """A copy of a mapping from a material table; an error naming ``where`` if it is not one."""
    if not isinstance(value, dict):
        raise ValueError(f"{where}={value!r} is not allowed; it must be a table of keys and values")
    return dict(value)


def _build(where: str, cls, spec: dict, start=None):
    """cls(**spec), or ``start`` with the fields in spec replaced; errors name ``where``, the table
    the values came from."""
    required = [f.name for f in dataclasses.fields(cls) if f.default is dataclasses.MISSING]
    missing = [k for k in required if k not in spec]
    if start is None and missing:
        raise ValueError(f"{where}: missing key(s) {missing}; {cls.__name__} needs {', '.join(required)}")
    try:
        return cls(**spec) if start is None else replace(start, **spec)
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None

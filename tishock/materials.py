"""Material parameter sets: an equation of state, an optional strength model, and their sources.

Units: rho g/cm^3, velocities km/s, moduli and stresses GPa, energies MJ/kg.

A user defines a material in Python::

    from tishock.materials import Material, Strength
    from tishock.eos import LinearUsUp
    tin = Material("tin", LinearUsUp(rho0=7.287, c0_kms=2.608, s=1.486, gamma0=2.1),
                   Strength(Y_GPa=0.2, G_GPa=16.8))

or takes a built-in one with :func:`get`.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from tishock.checks import check_keys, check_number, check_positive, is_number, read_toml
from tishock.eos import EOS_TYPES, EoS, GeneralizedMG, IdealGas, LinearUsUp
from tishock.kernels import strength as strength_formulas

#: the fitted generalized Mie-Grüneisen set of diamond (written by ``tishock eos fit``)
GMG_DATA_PATH = Path(__file__).resolve().parent / "data" / "diamond_gmg.json"


@dataclass(frozen=True)
class Strength:
    """Elastic-plastic strength: Hooke's law (Jaumann rate) and von Mises yield at
    Y = min(Y0 + H eps_p, Y_max), eps_p the equivalent plastic strain each particle carries
    (linear work hardening; H = 0, the default, is perfect plasticity at Y0).

    Give the shear modulus either as a constant ``G_GPa`` or through a constant Poisson ratio
    ``poisson``, with G = 3/2 (1 - 2 poisson)/(1 + poisson) B(rho, e) and B = rho c_b^2 taken at
    the local state (the paper's choice, which reproduces its Table 1 precursor).
    """

    Y_GPa: float
    G_GPa: float | None = None
    poisson: float | None = None
    H_GPa: float = 0.0  # the hardening modulus dY/d eps_p
    Y_max_GPa: float | None = None  # the hardened yield strength's limit (None: none)

    def __post_init__(self):
        check_number("Strength", "Y_GPa", self.Y_GPa, lambda v: v >= 0, "a finite number >= 0")
        if (self.G_GPa is None) == (self.poisson is None):
            raise ValueError("Strength: give exactly one of G_GPa (constant shear modulus) or "
                             f"poisson (constant Poisson ratio); got G_GPa={self.G_GPa!r}, poisson={self.poisson!r}")
        if self.G_GPa is not None:
            check_positive("Strength", "G_GPa", self.G_GPa)
        if self.poisson is not None:
            check_number("Strength", "poisson", self.poisson, lambda v: -1.0 < v < 0.5, "a number in (-1, 0.5)")
        check_number("Strength", "H_GPa", self.H_GPa, lambda v: v >= 0, "a finite number >= 0")
        if self.Y_max_GPa is not None:
            check_number("Strength", "Y_max_GPa", self.Y_max_GPa, lambda v: v >= self.Y_GPa,
                         f"a number >= Y_GPa = {self.Y_GPa!r}")

    @property
    def constant_poisson(self) -> bool:
        return self.poisson is not None

    #: the kernels' strength row: (G, poisson, constant-Poisson flag, Y0, H, Y_max)
    N_PARAMS = 6

    def params(self) -> tuple[float, ...]:
        """(G_GPa or 0, poisson or 0, 1 if constant Poisson else 0, Y_GPa, H_GPa, Y_max_GPa or
        1e30): the kernels' layout."""
        return (float(self.G_GPa or 0.0), float(self.poisson or 0.0),
                1.0 if self.constant_poisson else 0.0, float(self.Y_GPa), float(self.H_GPa),
                1e30 if self.Y_max_GPa is None else float(self.Y_max_GPa))

    def yield_strength(self, eps_p):
        """Y (GPa) at the equivalent plastic strain eps_p, by the kernels' own formula."""
        return strength_formulas.hardened_yield(np.asarray(eps_p, dtype=np.float64), *self.params()[3:])

    def shear_modulus(self, B_GPa):
        """G (GPa) for a bulk modulus B (GPa), by the kernels' own formula."""
        G, eta, flag = self.params()[:3]
        return strength_formulas.shear_modulus(np.asarray(B_GPa, dtype=np.float64), G, eta, flag)


#: the spall criteria of :attr:`Material.spall_criterion`
SPALL_CRITERIA = ("principal", "principal_tensile_mean")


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
    #: spall strength (GPa): where the largest principal tension exceeds it a particle fails (no
    #: tension, no deviator; tishock.kernels.tension); None: the material never fails
    spall_GPa: float | None = None
    #: where it fails (one of SPALL_CRITERIA): "principal", wherever the largest principal stress
    #: exceeds spall_GPa; "principal_tensile_mean", only where the mean stress is tensile too
    #: (P < 0), so that released material still under compression, whose principal stress
    #: exceeds spall_GPa only through its deviator (reverse yielding), does not fail
    spall_criterion: str = "principal"
    #: the fitted range of the EoS: the particle velocity (km/s) up to which its Us-up fit holds
    up_max_kms: float | None = None
    #: a pressure (GPa) above which the parameters stop holding (a phase transition, melting,
    #: decomposition), and why
    P_max_GPa: float | None = None
    P_max_note: str = ""
    #: a window's correction: the velocity a VISAR or PDV reads through the shocked window over the
    #: true one, u_apparent = window_factor u (a refractive index linear in density, n = a + b rho,
    #: gives the constant a: PHYSICS.md section 11); None: not a window material
    window_factor: float | None = None
    #: the source of each number: (field, source) pairs (the library's, docs/materials.md)
    sources: tuple = ()

    def __post_init__(self):
        if self.P_min_GPa is not None:
            check_number(f"Material {self.name}", "P_min_GPa", self.P_min_GPa)
        if self.spall_GPa is not None and not (is_number(self.spall_GPa) and 0 < self.spall_GPa < 1e6):
            raise ValueError(f"Material {self.name}: spall_GPa={self.spall_GPa!r} is not allowed; it must be a "
                             "number > 0 (GPa), or unset for a material that never fails")
        if self.spall_criterion not in SPALL_CRITERIA:
            raise ValueError(f"Material {self.name}: spall_criterion={self.spall_criterion!r} is not allowed; "
                             f"choose one of {', '.join(SPALL_CRITERIA)}")

    @property
    def rho0(self) -> float:
        return self.eos.rho_ref

    def _c2_floor(self) -> float:
        """A tenth of the reference sound speed, squared: where a material that no longer pulls
        (a cavitating fluid, a failed particle) expands so far that its EoS has no real sound speed
        (the linear Us-up form far in tension), c is floored here, which keeps the contact solver
        defined and leaves the dense material alone."""
        return 0.01 * float(self.eos.state(self.rho0, self.eos.e_ref)[1])

    def cavitation(self) -> tuple[float, float]:
        """(pressure floor GPa, squared-sound-speed floor): (-1e30, 0) without a floor; with one,
        P_min_GPa and :meth:`_c2_floor`."""
        if self.P_min_GPa is None:
            return (-1e30, 0.0)
        return (float(self.P_min_GPa), self._c2_floor())

    def tension_limits(self) -> tuple[float, float, float, float, float]:
        """(pressure floor GPa, squared-sound-speed floor, spall strength GPa, 1 where it fails only
        under a tensile mean stress else 0, a failed particle's squared-sound-speed floor):
        :meth:`cavitation`, the spall strength (1e30 where the material never fails), its
        criterion, and :meth:`_c2_floor` where it can fail (-1e30 where it cannot): a particle
        whose EoS's c_b^2 falls below it has passed the spinodal and fails too, and a failed one
        bears no tension and expands as a cavitating fluid does (tishock.kernels.sph); the
        kernels' layout."""
        fails = self.spall_GPa is not None
        return (*self.cavitation(), float(self.spall_GPa) if fails else 1e30,
                1.0 if self.spall_criterion == "principal_tensile_mean" else 0.0,
                self._c2_floor() if fails else -1e30)

    @property
    def has_strength(self) -> bool:
        """True when the deviator is computed: a strength model with Y > 0."""
        return self.strength is not None and self.strength.Y_GPa > 0

    def with_strength(self, strength: Strength | None) -> "Material":
        return replace(self, strength=strength)

    def with_spall(self, spall_GPa: float | None) -> "Material":
        return replace(self, spall_GPa=spall_GPa)

    def limits(self) -> list[tuple[float, str]]:
        """The pressures (GPa) past which a run leaves this material's parameters, each with why:
        the end of the Us-up fit's data (the Hugoniot pressure rho0 (c0 + s up) up at up_max_kms)
        and P_max_GPa (a transition, melting or decomposition)."""
        out = []
        if self.up_max_kms is not None and isinstance(self.eos, LinearUsUp):
            e = self.eos
            P_fit = e.rho0 * (e.c0_kms + e.s * self.up_max_kms) * self.up_max_kms
            out.append((P_fit, f"the end of its Us-up fit's data (up = {self.up_max_kms:g} km/s, "
                                f"P = {P_fit:.3g} GPa on the Hugoniot)"))
        if self.P_max_GPa is not None:
            out.append((float(self.P_max_GPa), self.P_max_note or f"P_max_GPa = {self.P_max_GPa:g}"))
        return out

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

#: Diamond's spall strength (GPa): 16.5 GPa, measured under laser loading of CVD diamond
#: (Abrosimov et al., Quantum Electron. 44, 530 (2014))
DIAMOND_SPALL_GPA = 16.5
DIAMOND_SPALL_SOURCE = "spall strength 16.5 GPa: Abrosimov et al., Quantum Electron. 44, 530 (2014)"

_BUILTIN = {
    "diamond": Material(
        "diamond", DIAMOND_LINEAR, DIAMOND_STRENGTH, spall_GPa=DIAMOND_SPALL_GPA,
        source="rho0, B = 481 GPa, Y = 70 GPa, Poisson 0.15: Makarov et al. (the paper), Table 1 caption; "
               f"s = 1.2, Gamma0 = 0.9: PHYSICS.md section 3; {DIAMOND_SPALL_SOURCE}",
        sources=(("rho0", "Makarov et al. (the seed paper)"),
                 ("c0_kms", "sqrt(B/rho0), B = 481 GPa: the seed paper"),
                 ("s", "stand-in for the paper's unpublished EoS: PHYSICS.md section 3"),
                 ("gamma0", "PHYSICS.md section 3 (diamond's Grueneisen 0.85 +- 0.15)"),
                 ("poisson", "the seed paper"), ("Y_GPa", "the seed paper"),
                 ("spall_GPa", "Abrosimov et al., Quantum Electron. 44, 530 (2014)"))),
    "ideal_gas": Material("ideal_gas", IdealGas(gamma=1.4, rho0=1.0), None, source="gamma = 1.4 (Sod 1978)"),
}

#: the library of materials with a source for every number (tishock/data/materials.toml)
LIBRARY_PATH = Path(__file__).resolve().parent / "data" / "materials.toml"

#: a material file's keys: the numbers (each with its physical range) and the text fields
NUMBER_RANGES = {
    "rho0": (0.0, 25.0), "c0_kms": (0.0, 20.0), "s": (0.0, 4.0), "gamma0": (0.0, 4.0),
    "up_max_kms": (0.0, 30.0), "G_GPa": (0.0, 2000.0), "poisson": (-1.0, 0.5), "Y_GPa": (0.0, 200.0),
    "Y_max_GPa": (0.0, 200.0), "H_GPa": (0.0, 1000.0), "spall_GPa": (0.0, 100.0), "P_max_GPa": (0.0, 1e4),
    "window_factor": (1.0, 3.0), "P_min_GPa": (-100.0, 0.0),
}
REQUIRED_KEYS = ("rho0", "c0_kms", "s", "gamma0", "up_max_kms", "Y_GPa")
TEXT_KEYS = ("name", "P_max_note", "source", "sources")


def material_from_entry(d: dict, where: str) -> Material:
    """A material from a library entry or a user's material file (the keys of NUMBER_RANGES, a
    name, and optional P_max_note, source, and [sources] per number); errors name ``where``,
    the key, its value and what is allowed, and a missing key."""
    check_keys(where, d, list(NUMBER_RANGES) + list(TEXT_KEYS))
    missing = [k for k in REQUIRED_KEYS if k not in d]
    if missing:
        raise ValueError(f"{where}: missing key(s) {missing}; a material needs {', '.join(REQUIRED_KEYS)}")
    for key, (lo, hi) in NUMBER_RANGES.items():
        if key in d:
            ok = {"s": lambda v: lo <= v <= hi, "gamma0": lambda v: lo <= v <= hi,
                  "Y_GPa": lambda v: lo <= v <= hi, "poisson": lambda v: lo < v < hi}.get(key, lambda v: lo < v <= hi)
            check_number(where, key, d[key], ok, f"a number in {'[' if key in ('s', 'gamma0', 'Y_GPa') else '('}"
                                                 f"{lo:g}, {hi:g}{')' if key == 'poisson' else ']'}")
    if d["Y_GPa"] > 0 and ("G_GPa" in d) == ("poisson" in d):
        raise ValueError(f"{where}: a material with Y_GPa > 0 needs exactly one of G_GPa or poisson")
    if "Y_max_GPa" in d and d["Y_max_GPa"] < d["Y_GPa"]:
        raise ValueError(f"{where}: Y_max_GPa={d['Y_max_GPa']!r} is not allowed; it must be >= Y_GPa={d['Y_GPa']!r}")
    sources = d.get("sources", {})
    if not isinstance(sources, dict):
        raise ValueError(f"{where}.sources={sources!r} is not allowed; it must be a table of key = \"source\"")
    check_keys(f"{where}.sources", sources, list(NUMBER_RANGES))
    eos = LinearUsUp(rho0=float(d["rho0"]), c0_kms=float(d["c0_kms"]), s=float(d["s"]), gamma0=float(d["gamma0"]))
    strength = None
    if d["Y_GPa"] > 0:
        strength = Strength(Y_GPa=float(d["Y_GPa"]), G_GPa=d.get("G_GPa"), poisson=d.get("poisson"),
                            H_GPa=float(d.get("H_GPa", 0.0)), Y_max_GPa=d.get("Y_max_GPa"))
    name = d.get("name", where)
    summary = d.get("source") or "; ".join(f"{k}: {v}" for k, v in sources.items()) or "user material"
    return Material(name, eos, strength, source=summary, spall_GPa=d.get("spall_GPa"), P_min_GPa=d.get("P_min_GPa"),
                    up_max_kms=float(d["up_max_kms"]), P_max_GPa=d.get("P_max_GPa"),
                    P_max_note=d.get("P_max_note", ""), window_factor=d.get("window_factor"),
                    sources=tuple((k, str(v)) for k, v in sources.items()))


def load_file(path) -> Material:
    """A user's material from a TOML file with a library entry's keys at its top level."""
    return material_from_entry(read_toml(path, "material file"), str(path))


def _library() -> dict[str, Material]:
    """The library's materials by key (read once)."""
    global _LIBRARY
    if _LIBRARY is None:
        import tomllib

        with open(LIBRARY_PATH, "rb") as fh:
            data = tomllib.load(fh)
        _LIBRARY = {key: material_from_entry(entry, f"{LIBRARY_PATH.name}: [{key}]") for key, entry in data.items()}
    return _LIBRARY


_LIBRARY = None


def load_gmg(path=GMG_DATA_PATH) -> GeneralizedMG:
    """A fitted generalized Mie-Grüneisen parameter set from its JSON file (default: diamond's,
    tishock/data/diamond_gmg.json, written by ``tishock eos fit``)."""
    pars = json.loads(Path(path).read_text(encoding="utf-8"))["parameters"]
    return GeneralizedMG(**dict(pars, a=tuple(pars["a"])))


#: the EoS kinds diamond has a parameter set for (a diamond scene's ``eos``) -> its built-in material
DIAMOND_EOS = {"linear_usup": "diamond", "generalized_mg": "diamond_gmg"}


def diamond_material(eos: str = "generalized_mg", strength=DIAMOND_STRENGTH) -> Material:
    """Diamond with the paper's strength and the EoS a scene picks (one of DIAMOND_EOS)."""
    if eos == "generalized_mg":
        e = load_gmg()
        src = ("generalized Mie-Grüneisen fitted by `tishock eos fit` (tishock/data/diamond_gmg.json); "
               "Y = 70 GPa, Poisson 0.15: the seed paper")
    elif eos == "linear_usup":
        e = DIAMOND_LINEAR
        src = "linear Us-up stand-in (tishock.materials.DIAMOND_LINEAR); Y = 70 GPa, Poisson 0.15: the seed paper"
    else:
        raise ValueError(f"eos={eos!r} is not allowed; choose one of {', '.join(DIAMOND_EOS)}")
    return Material("diamond", e, strength, source=f"{src}; {DIAMOND_SPALL_SOURCE}", spall_GPa=DIAMOND_SPALL_GPA)


#: built-in materials made on first use (the fitted set is read from its file)
_LAZY = {"diamond_gmg": lambda: diamond_material("generalized_mg")}


def names() -> list[str]:
    return sorted(list(_BUILTIN) + list(_LAZY) + list(_library()))


def get(name: str, field: str = "material") -> Material:
    """A built-in material by name; an error naming ``field``, the name and the allowed ones otherwise.

    "diamond" uses the linear Us-up EoS, "diamond_gmg" the fitted generalized Mie-Grüneisen one
    (:func:`load_gmg`); both carry the paper's strength.
    """
    if not (isinstance(name, str) and name in names()):
        raise ValueError(f"{field}={name!r} is not known; choose one of {', '.join(names())}")
    if name in _LAZY:
        _BUILTIN[name] = _LAZY.pop(name)()
    return _BUILTIN[name] if name in _BUILTIN else _library()[name]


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
    check_keys(where, d, ("name", "base", "eos", "strength", "source", "P_min_GPa", "spall_GPa", "spall_criterion"))
    base = get(d["base"], f"{where}.base") if "base" in d else None
    eos = base.eos if base is not None else None
    if "eos" in d:
        spec = _table(f"{where}.eos", d["eos"])
        kind = spec.pop("kind", None) or (eos.kind if eos is not None else None)
        if not (isinstance(kind, str) and kind in EOS_TYPES):
            raise ValueError(f"{where}.eos: kind={kind!r} is not allowed; choose one of {', '.join(EOS_TYPES)}")
        cls = EOS_TYPES[kind]
        check_keys(f"{where}.eos", spec, [f.name for f in dataclasses.fields(cls)])
        eos = _build(f"{where}.eos", cls, spec, eos if isinstance(eos, cls) else None)
    if eos is None:
        raise ValueError(f"{where}: give an [eos] table or a base material")
    strength = base.strength if base is not None else None
    if "strength" in d:
        spec = _table(f"{where}.strength", d["strength"])
        check_keys(f"{where}.strength", spec, ("Y_GPa", "G_GPa", "poisson", "H_GPa", "Y_max_GPa"))
        strength = _build(f"{where}.strength", Strength, spec)
    name = d.get("name", base.name if base is not None else "custom")
    spall = d.get("spall_GPa", base.spall_GPa if base is not None else None)
    criterion = d.get("spall_criterion", base.spall_criterion if base is not None else "principal")
    return _build(where, Material, dict(name=name, eos=eos, strength=strength, source=d.get("source", "scene file"),
                                        P_min_GPa=d.get("P_min_GPa"), spall_GPa=spall, spall_criterion=criterion))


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


#: the library table's columns: (heading, Material -> value, the sources key)
_TABLE_COLUMNS = (
    ("rho0 g/cm^3", lambda m: m.eos.rho0, "rho0"), ("c0 km/s", lambda m: m.eos.c0_kms, "c0_kms"),
    ("s", lambda m: m.eos.s, "s"), ("Gamma0", lambda m: m.eos.gamma0, "gamma0"),
    ("up max km/s", lambda m: m.up_max_kms, "up_max_kms"),
    ("G GPa", lambda m: m.strength.G_GPa if m.strength else None, "G_GPa"),
    ("poisson", lambda m: m.strength.poisson if m.strength else None, "poisson"),
    ("Y GPa", lambda m: m.strength.Y_GPa if m.strength else 0.0, "Y_GPa"),
    ("spall GPa", lambda m: m.spall_GPa, "spall_GPa"), ("P max GPa", lambda m: m.P_max_GPa, "P_max_GPa"),
    ("window factor", lambda m: m.window_factor, "window_factor"),
)


def library_names() -> list[str]:
    """The materials with a source for every number: the library's and diamond."""
    return sorted(["diamond"] + list(_library()))


def library_table() -> str:
    """The library as a Markdown table (docs/materials.md): a row per material, the numbers with
    a mark where the source is a typical value not yet checked against a primary source (*)."""
    head = "| material | " + " | ".join(c[0] for c in _TABLE_COLUMNS) + " |"
    rows = [head, "|" + "---|" * (len(_TABLE_COLUMNS) + 1)]
    for key in library_names():
        m = get(key)
        src = dict(m.sources)
        cells = []
        for _, value, field in _TABLE_COLUMNS:
            v = value(m)
            mark = "*" if "not checked against a primary source" in src.get(field, "") else ""
            cells.append("-" if v is None else f"{v:g}{mark}")
        rows.append(f"| {key} | " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n"


def library_sources() -> str:
    """Every number's source, material by material (docs/materials.md), as Markdown."""
    out = []
    for key in library_names():
        m = get(key)
        out.append(f"**{key}**" + (f" (limit: {m.P_max_note})" if m.P_max_note else ""))
        out += [f"- {field}: {text}" for field, text in m.sources]
        out.append("")
    return "\n".join(out)

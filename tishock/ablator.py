"""Ablator response model: the laser-driven piston velocity v_P(x, t) (numpy only, no Taichi).

The paper (section "The ablator response model", PHYSICS.md section 4) drives the diamond with the
ablator-diamond interface velocity v_P(t) computed by 1D radiation hydrodynamics (MULTI) for a set
of peak intensities I, interpolates it to v_P(t, I), and maps it across the laser spot with
v_P(x, t) = v_P(t, I(x)). This module holds those steps:

- :class:`ProfileTable` -- the profiles v_P(t) for a set of intensities (read and written by
  :func:`tishock.io.load_profiles` and :func:`tishock.io.save_profiles`, CSV or NPZ).
- :func:`interface_velocity_kms` -- v_P(t, I), methods ``"plain"`` and ``"arrival"``.
- :func:`spot_intensity`, :func:`piston_velocity_map` -- I(x) and v_P(x, t).
- :func:`lindl_pressure_GPa` -- the ablation pressure scaling law.
- :func:`ring_metrics` -- how the two interpolation methods load the spot's edge (pictures of all
  of it: :mod:`tishock.render`, ``tishock ablator plot TABLE OUT_DIR``).

Units: t in ns from the start of the laser pulse, v in km/s, x in um, intensity in W/cm^2.
(km/s x ns = um, so the time integral of v_P is the interface displacement in um.)

Interpolation between intensities
---------------------------------
Weight, both methods: linear in log I between the two neighbouring table intensities,
w = ln(I / I_k) / ln(I_k+1 / I_k). Reasons: the ablator's drive follows power laws of I (the
ablation pressure goes as I^(2/3), the Lindl law below), and a power law is scale-free in I,
so the weight should depend only on the ratio I / I_k; and the paper's table is geometric at its
low end (0.1 to 1 x 1e12 is a decade), where a weight linear in I would give I = 0.5e12 a 56 %
share of the 0.1e12 profile, whose shock only arrives after the pulse.

- ``"plain"``: v = (1 - w) v_k(t) + w v_k+1(t) at fixed t. Between intensities it lies pointwise
  between the neighbours, but a shock arriving at different times in the two neighbours appears as
  two half-height steps.
- ``"arrival"``: each profile's arrival time t_a is the first time v reaches ``fraction`` (default
  5 %) of the profile's own maximum, linearly interpolated between samples. Then
  t_a(I) = (1 - w) t_a,k + w t_a,k+1 and
  v = (1 - w) v_k(t - t_a(I) + t_a,k) + w v_k+1(t - t_a(I) + t_a,k+1): both neighbours are shifted
  so that their arrivals coincide at t_a(I), and the shock arrives once, moving continuously with
  I. The result lies within the envelope of the shifted neighbours. Only the arrival is aligned:
  later features (the release after the pulse) are blended as in the plain method.

Both return the table's profiles exactly (bit for bit) at the table's intensities and samples.
Outside its own time grid a profile holds its end values (``np.interp``).

Below the lowest table intensity I_min (the spot's tails): v = (I / I_min) v_min(t), linear in I
down to v = 0 at I = 0, with the lowest profile's timing (both methods). This is part of the model,
not an extrapolation. Above the highest intensity I_max the query is refused unless
``extrapolate=True``; then v = sqrt(P_L(I) / P_L(I_max)) v_max(t) = (I / I_max)^(1/3) v_max(t):
the top profile's shape and timing held, its amplitude scaled as a strong shock's particle
velocity scales with the drive pressure (u ~ sqrt(P / rho0 s) when Us ~ s u), P from the Lindl
law. The arrival at higher I would be earlier; that is not extrapolated.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

METHODS = ("plain", "arrival")
ARRIVAL_FRACTION = 0.05
#: tishock's own ablator profiles (made by ``tishock ablator generate``)
SHIPPED_TABLE = Path(__file__).resolve().parent / "data" / "ablator_profiles.csv"
SLAB_HALF_WIDTH_UM = 315.0  # the paper's 2D slab is 630 um along x


def num_text(x) -> str:
    """A number for a message: the shortest text that reads back to the same float."""
    x = float(x)
    return repr(x) if x == 0 or 1e-4 <= abs(x) < 1e9 else np.format_float_scientific(x, unique=True, trim="-")


# ----------------------------------------------------------------------------------- validation


def _array_location(k: int, j: int | None) -> str:
    return f"profile index {k}" if j is None else f"profile index {k}, sample {j}"


def validate_profiles(source: str, I_W_cm2, t_ns, v_kms, where=_array_location) -> None:
    """Raise ValueError on the first rule broken; ``where(k, j)`` names profile k / its sample j."""
    n = len(I_W_cm2)
    if n < 2:
        raise ValueError(f"{source}: field intensity_W_cm2: {n} profile(s) "
                         f"({', '.join(num_text(i) for i in I_W_cm2)}); at least two intensities are needed")
    if len(t_ns) != n or len(v_kms) != n:
        raise ValueError(f"{source}: fields intensity_W_cm2/t_ns/v_kms: {n} intensities, "
                         f"{len(t_ns)} t_ns profiles, {len(v_kms)} v_kms profiles; "
                         "one profile per intensity is needed")
    for k, I in enumerate(I_W_cm2):
        if not (np.isfinite(I) and I > 0):
            raise ValueError(f"{source}: field intensity_W_cm2 at {where(k, None)}: value {num_text(I)}; "
                             "intensities must be finite and > 0 W/cm^2")
    first_at = {}
    for k, I in enumerate(I_W_cm2):
        if float(I) in first_at:
            raise ValueError(f"{source}: field intensity_W_cm2: value {num_text(I)} appears twice "
                             f"({where(first_at[float(I)], None)} and {where(k, None)}); "
                             "intensities must be distinct")
        first_at[float(I)] = k
    for k, (I, t, v) in enumerate(zip(I_W_cm2, t_ns, v_kms)):
        _validate_profile(source, num_text(I), np.asarray(t), np.asarray(v), lambda j: where(k, j))


def _validate_profile(source: str, I_text: str, t, v, where) -> None:
    label = f"{source}: profile intensity_W_cm2={I_text} ({where(None)})"
    if t.ndim != 1 or v.ndim != 1 or len(t) != len(v):
        raise ValueError(f"{label}: fields t_ns/v_kms have shapes {t.shape} and {v.shape}; "
                         "they must be 1-D and the same length")
    if len(t) < 2:
        raise ValueError(f"{label}: field t_ns has {len(t)} sample(s); at least 2 are needed")
    for name, a in (("t_ns", t), ("v_kms", v)):
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise ValueError(f"{label}: field {name} at {where(bad[0])}: value {num_text(a[bad[0]])}; "
                             "every value must be finite")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        j = bad[0] + 1
        raise ValueError(f"{label}: field t_ns at {where(j)}: t_ns={num_text(t[j])} after "
                         f"t_ns={num_text(t[j - 1])}; t_ns must be strictly increasing in each profile")


def _rows(values) -> tuple:
    """The profiles of a 2-D array or a list of 1-D arrays; a 1-D array is a single profile."""
    try:
        a = np.asarray(values, dtype=float)
    except ValueError:  # ragged: one array per profile
        return tuple(np.asarray(row, dtype=float) for row in values)
    return (a,) if a.ndim == 1 else tuple(a)


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ProfileTable:
    """Interface-velocity profiles v_P(t) (km/s vs ns) for a set of peak intensities (W/cm^2).

    ``t_ns`` is one grid shared by all profiles (1-D) or one grid per profile (2-D array or a list
    of 1-D arrays); ``v_kms`` one array per profile. Validated on construction, then stored sorted
    by intensity as read-only arrays. ``metadata``: free text lines (the generator's inputs);
    ``source``: where the table came from, used in error messages.
    """

    I_W_cm2: np.ndarray
    t_ns: tuple
    v_kms: tuple
    metadata: tuple = ()
    source: str = "<arrays>"

    def __post_init__(self):
        I = np.atleast_1d(np.asarray(self.I_W_cm2, dtype=float))
        t, v = _rows(self.t_ns), _rows(self.v_kms)
        if len(t) == 1 and len(v) > 1:  # one grid shared by all profiles
            t = t * len(v)
        validate_profiles(self.source, I, t, v)
        order = np.argsort(I)
        object.__setattr__(self, "I_W_cm2", _frozen(I[order]))
        object.__setattr__(self, "t_ns", tuple(_frozen(t[k]) for k in order))
        object.__setattr__(self, "v_kms", tuple(_frozen(v[k]) for k in order))
        object.__setattr__(self, "metadata", tuple(str(line) for line in self.metadata))

    @property
    def I_range_W_cm2(self) -> tuple[float, float]:
        return float(self.I_W_cm2[0]), float(self.I_W_cm2[-1])

    @property
    def t_span_ns(self) -> tuple[float, float]:
        """From the earliest first sample to the latest last sample of the profiles."""
        return min(float(t[0]) for t in self.t_ns), max(float(t[-1]) for t in self.t_ns)

    def shared_grid(self) -> bool:
        return all(np.array_equal(t, self.t_ns[0]) for t in self.t_ns)


# ----------------------------------------------------------------------------------------- CSV


# ----------------------------------------------------------------------------------------- NPZ


# ------------------------------------------------------------------------------- interpolation


def arrival_time_ns(t_ns, v_kms, fraction: float = ARRIVAL_FRACTION) -> float:
    """First time v reaches ``fraction`` of max(v), linear between the samples around it."""
    t, v = np.asarray(t_ns, dtype=float), np.asarray(v_kms, dtype=float)
    if not 0 < fraction < 1:
        raise ValueError(f"fraction={fraction!r}; the arrival threshold must be in (0, 1) of max(v)")
    if not v.max() > 0:
        raise ValueError(f"max(v_kms)={num_text(v.max())}: a profile without positive velocity has no "
                         "arrival; use method='plain'")
    threshold = fraction * v.max()
    j = int(np.argmax(v >= threshold))
    if j == 0:
        return float(t[0])
    return float(t[j - 1] + (threshold - v[j - 1]) * (t[j] - t[j - 1]) / (v[j] - v[j - 1]))


def arrival_times_ns(table: ProfileTable, fraction: float = ARRIVAL_FRACTION) -> np.ndarray:
    """t_a of each table profile (ns), in the table's (increasing intensity) order."""
    try:
        return np.array([arrival_time_ns(t, v, fraction) for t, v in zip(table.t_ns, table.v_kms)])
    except ValueError as err:
        raise ValueError(f"{table.source}: {err}") from None


def _check_query(table: ProfileTable, t, I, method: str, extrapolate: bool) -> None:
    if method not in METHODS:
        raise ValueError(f"method={method!r}; allowed: {', '.join(METHODS)}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"t_ns={num_text(t[~np.isfinite(t)][0])}; times must be finite")
    if not np.all(I >= 0):  # also catches NaN
        raise ValueError(f"I_W_cm2={num_text(I[~(I >= 0)][0])}; intensities must be finite and >= 0")
    lo, hi = table.I_range_W_cm2
    if not extrapolate and np.any(I > hi):
        raise ValueError(f"I_W_cm2={num_text(I.max())} is above the table's range [{num_text(lo)}, {num_text(hi)}] "
                         f"W/cm^2 ({table.source}); pass extrapolate=True to scale the top profile "
                         "by sqrt(P_Lindl(I) / P_Lindl(I_max))")


def _blend(table: ProfileTable, I, method: str, fraction: float):
    """Coefficients c (n, N) and time shifts s (n, N) with v(t, I) = sum_k c_k v_k(t - s_k)."""
    I_tab, n = table.I_W_cm2, len(table.I_W_cm2)
    c, s = np.zeros((n, I.size)), np.zeros((n, I.size))
    below, above = I < I_tab[0], I > I_tab[-1]
    inside = np.flatnonzero(~below & ~above)
    k = np.clip(np.searchsorted(I_tab, I[inside], side="right") - 1, 0, n - 2)
    w = np.log(I[inside] / I_tab[k]) / np.log(I_tab[k + 1] / I_tab[k])
    c[k, inside], c[k + 1, inside] = 1.0 - w, w
    if method == "arrival":
        t_a = arrival_times_ns(table, fraction)
        t_a_I = (1.0 - w) * t_a[k] + w * t_a[k + 1]
        s[k, inside], s[k + 1, inside] = t_a_I - t_a[k], t_a_I - t_a[k + 1]
    c[0, below] = I[below] / I_tab[0]
    c[-1, above] = np.sqrt(lindl_pressure_GPa(I[above]) / lindl_pressure_GPa(I_tab[-1]))
    return c, s


def interface_velocity_kms(table: ProfileTable, t_ns, I_W_cm2, method: str = "arrival",
                           extrapolate: bool = False, fraction: float = ARRIVAL_FRACTION) -> np.ndarray:
    """v_P(t, I) in km/s, broadcast over ``t_ns`` and ``I_W_cm2`` (rules in the module docstring).

    ``method``: ``"plain"`` (linear in log I at fixed t) or ``"arrival"`` (arrival-aligned, the
    default); ``fraction``: the arrival threshold of the arrival method (of each profile's max).
    Intensities below the table go linearly to v = 0 at I = 0; above it need ``extrapolate=True``.
    """
    t, I = np.broadcast_arrays(np.asarray(t_ns, dtype=float), np.asarray(I_W_cm2, dtype=float))
    _check_query(table, t, I, method, extrapolate)
    c, s = _blend(table, I.ravel(), method, fraction)
    t_flat, v = t.ravel(), np.zeros(t.size)
    for k, (t_k, v_k) in enumerate(zip(table.t_ns, table.v_kms)):
        used = c[k] != 0
        v[used] += c[k, used] * np.interp(t_flat[used] - s[k, used], t_k, v_k)
    return v.reshape(t.shape)


# ------------------------------------------------------------------------------ spot and drive


def spot_intensity(x_um, I0, R0_um: float = 125.0, x_centre_um: float = 0.0, order: float = 3.0):
    """Super-Gaussian spot I(x) = I0 exp(-((x - x_c)^2 / (2 R0^2))^order), I0 in W/cm^2.

    PHYSICS.md section 4 (the paper's eq. intensity-profile prints the minus sign inside the cube,
    the same function). R0 = 125 um and order 3 are the paper's values (order 1: a Gaussian of
    standard deviation R0); the FWHM is 2 R0 sqrt(2) (ln 2)^(1/(2 order)), 333 um for the paper's.
    """
    r2 = (np.asarray(x_um, dtype=float) - x_centre_um) ** 2 / (2.0 * R0_um ** 2)
    return I0 * np.exp(-r2 ** order)


def piston_velocity_map(table: ProfileTable, x_um, t_ns, I0, method: str = "arrival",
                        R0_um: float = 125.0, x_centre_um: float = 0.0,
                        extrapolate: bool = False) -> np.ndarray:
    """v_P(x, t) = v_P(t, I(x)) in km/s, shape (len(x_um), len(t_ns)); I(x) from :func:`spot_intensity`."""
    I = spot_intensity(np.ravel(x_um), I0, R0_um, x_centre_um)
    return interface_velocity_kms(table, np.ravel(t_ns)[None, :], I[:, None], method, extrapolate)


def lindl_pressure_GPa(I_W_cm2, wavelength_um: float = 0.51, A_over_2Z: float = 0.93):
    """Ablation pressure P = 8.6 (I / 1e14)^(2/3) lambda^(-2/3) (A / 2Z)^(1/3) Mbar, returned in GPa.

    J. D. Lindl, Phys. Plasmas 2, 3933 (1995); I in W/cm^2, lambda in um; A/2Z = 0.93 for CH.
    1 Mbar = 100 GPa. At 6e12 W/cm^2 and 0.51 um: 201.5 GPa (~2 Mbar).
    """
    I = np.asarray(I_W_cm2, dtype=float)
    return 100.0 * 8.6 * (I / 1e14) ** (2.0 / 3.0) * wavelength_um ** (-2.0 / 3.0) * A_over_2Z ** (1.0 / 3.0)


# ------------------------------------------------------------------------------ ring diagnostic


def default_t_ns(table: ProfileTable) -> np.ndarray:
    return np.linspace(*table.t_span_ns, 1201)


def default_x_um() -> np.ndarray:
    return np.linspace(-SLAB_HALF_WIDTH_UM, SLAB_HALF_WIDTH_UM, 631)


def _displacement_um(v_kms, t_ns) -> np.ndarray:
    """Trapezoidal integral of v over the last axis: km/s x ns = um."""
    return np.sum(0.5 * (v_kms[..., 1:] + v_kms[..., :-1]) * np.diff(t_ns), axis=-1)


def _fronts_ns(t_ns, v_kms) -> tuple[np.ndarray, np.ndarray]:
    """Per row of v: the arrival (5 % of its max) and the 10-90 % rise time; NaN where v <= 0."""
    loaded = [row.max() > 0 for row in v_kms]
    arrival = [arrival_time_ns(t_ns, row) if ok else np.nan for row, ok in zip(v_kms, loaded)]
    rise = [arrival_time_ns(t_ns, row, 0.9) - arrival_time_ns(t_ns, row, 0.1) if ok else np.nan
            for row, ok in zip(v_kms, loaded)]
    return np.array(arrival), np.array(rise)


def ring_metrics(table: ProfileTable, I0, method: str, x_um=None, t_ns=None,
                 R0_um: float = 125.0) -> dict:
    """How much load comes late at the spot's periphery, and how sharp the arrival is, for one method.

    t_release_ns: the end of the load on the axis (last time v(0, t) >= 5 % of its max).
    late_um(x): displacement int_{t >= t_release} v dt (um; times Z of the sample it is the
    impulse per area delivered after the centre has released). The ring is the x >= 0 maximum of
    late_um: its position and intensity, its late displacement vs the centre's late and total
    displacements. arrival_ns(x), rise_ns(x): the 5 % arrival and the 10-90 % rise time of v(t) at
    each x; max_rise_ns and where it is (a shock split in two blurred steps rises slowly).
    """
    x = default_x_um() if x_um is None else np.asarray(x_um, dtype=float)
    t = default_t_ns(table) if t_ns is None else np.asarray(t_ns, dtype=float)
    v = piston_velocity_map(table, x, t, I0, method, R0_um)
    centre = int(np.argmin(np.abs(x)))
    end = np.flatnonzero(v[centre] >= ARRIVAL_FRACTION * v[centre].max())[-1]
    late_um = _displacement_um(v[:, end:], t[end:])
    total_centre_um = float(_displacement_um(v[centre], t))
    arrival_ns, rise_ns = _fronts_ns(t, v)
    half = np.flatnonzero(x >= 0)
    ring = half[int(np.argmax(late_um[half]))]
    slow = half[int(np.nanargmax(rise_ns[half]))]
    return {"method": method, "t_release_ns": float(t[end]),
            "x_ring_um": float(x[ring]), "I_ring_W_cm2": float(spot_intensity(x[ring], I0, R0_um)),
            "late_ring_um": float(late_um[ring]), "late_centre_um": float(late_um[centre]),
            "total_centre_um": total_centre_um, "ring_over_centre_total": float(late_um[ring]) / total_centre_um,
            "max_rise_ns": float(rise_ns[slow]), "x_max_rise_um": float(x[slow]),
            "I_max_rise_W_cm2": float(spot_intensity(x[slow], I0, R0_um)),
            "late_um": late_um, "arrival_ns": arrival_ns, "rise_ns": rise_ns}


# -------------------------------------------------------------------------------------- pictures

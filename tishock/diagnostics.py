"""Diagnostics on the particle data: profiles along the shock axis, fronts, speeds, plateau states.

All functions take plain numpy arrays (as :meth:`Simulation.fields` returns them), so they work
the same on a live run, a frame read back from disk, or a test's synthetic data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class Profile:
    """Free particles sorted along the shock axis (y_um); quantities at the same positions."""

    y_um: np.ndarray
    u_kms: np.ndarray  # velocity along the axis
    rho_gcc: np.ndarray
    P_GPa: np.ndarray
    e_MJkg: np.ndarray
    sigma_yy_GPa: np.ndarray  # normal stress along the axis (tension positive): -P + S_yy


def axis_profile(fields: dict, x_window_um: tuple[float, float] | None = None,
                 material: int | None = None) -> Profile:
    """The profile along the shock axis (x in 1D, y in 2D) of the free (non-piston) particles,
    those of one material (an index) if given.

    In 2D, x_window_um keeps only particles with x in that window (e.g. around the spot axis);
    all particles otherwise.
    """
    x = fields["x"]
    dim = x.shape[1]
    axis = dim - 1
    keep = fields["drive"] < 0
    if material is not None:
        keep &= fields["mat"] == material
    if dim == 2 and x_window_um is not None:
        keep &= (x[:, 0] >= x_window_um[0]) & (x[:, 0] <= x_window_um[1])
    y = x[keep, axis]
    order = np.argsort(y, kind="stable")
    S_axis = np.zeros(len(fields["rho"]))
    if "S" in fields:
        S_axis = fields["S"][:, axis]  # S_xx in 1D; S_yy (component 1) in 2D
    sig = -fields["P"] + S_axis

    def pick(a):
        return a[keep][order]

    return Profile(y_um=y[order], u_kms=pick(fields["U"][:, axis]), rho_gcc=pick(fields["rho"]),
                   P_GPa=pick(fields["P"]), e_MJkg=pick(fields["e"]), sigma_yy_GPa=pick(sig))


def front_position(y_um: np.ndarray, q: np.ndarray, level: float) -> float | None:
    """The farthest position where q still reaches `level`, interpolated linearly to the crossing.

    Scans from the far end (the undisturbed material) toward the piston: the front of a wave
    moving toward +y into q ~ 0. None when q never reaches the level.
    """
    above = np.flatnonzero(q >= level)
    if len(above) == 0:
        return None
    k = above[-1]
    if k + 1 >= len(y_um):
        return float(y_um[k])
    q0, q1 = q[k], q[k + 1]
    w = (q0 - level) / (q0 - q1) if q0 != q1 else 0.0
    return float(y_um[k] + w * (y_um[k + 1] - y_um[k]))


def fit_speed(t_ns, y_um) -> tuple[float, float]:
    """Least-squares slope (km/s) of front position against time, and its standard error.

    The slope, not y/t: a smeared front carries a start-up offset (PHYSICS.md section 2).
    """
    t = np.asarray(t_ns, dtype=np.float64)
    y = np.asarray(y_um, dtype=np.float64)
    if len(t) < 2:
        raise ValueError("fit_speed needs at least two (t, y) samples")
    A = np.stack([t, np.ones_like(t)], axis=1)
    coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
    if len(t) > 2:
        resid = y - A @ coef
        s2 = resid @ resid / (len(t) - 2)
        err = float(np.sqrt(s2 / np.sum((t - t.mean()) ** 2)))
    else:
        err = float("nan")
    return float(coef[0]), err


def precursor_speed_kms(t_ns, y_el_um, rear_face_um: float | None, D_um: float) -> float | None:
    """The elastic precursor's speed: fit_speed over the samples where it exists, before it first
    comes within 10 D of the rear free surface (rear_face_um; None: no rear face). After it has
    met the face, what the front rule finds is the moving face or the reflected wave, no longer
    the precursor. None with fewer than three such samples."""
    t, y = np.asarray(t_ns, dtype=np.float64), np.asarray(y_el_um, dtype=np.float64)
    travelling = np.isfinite(y)
    if rear_face_um is not None:
        reached = np.flatnonzero(travelling & (y >= rear_face_um - 10.0 * D_um))
        if len(reached):
            travelling[reached[0]:] = False
    return fit_speed(t[travelling], y[travelling])[0] if np.count_nonzero(travelling) >= 3 else None


def window_mean(y_um: np.ndarray, q: np.ndarray, lo_um: float, hi_um: float) -> float:
    """Mean of q over the particles with lo <= y <= hi (a plateau state)."""
    m = (y_um >= lo_um) & (y_um <= hi_um)
    if not np.any(m):
        raise ValueError(f"no particle in the window [{lo_um}, {hi_um}] um")
    return float(np.mean(q[m]))


@dataclass
class WaveState:
    """A front and the state behind it (units in the names)."""

    y_um: float
    u_kms: float
    rho_gcc: float
    P_GPa: float
    sigma_yy_GPa: float
    #: the precursor: the length of the plateau its state is read over (wave_structure); nan for
    #: a plastic wave
    plateau_um: float = math.nan

    def as_dict(self) -> dict:
        return {"y_um": self.y_um, "u_kms": self.u_kms, "rho_gcc": self.rho_gcc, "P_GPa": self.P_GPa,
                "sigma_yy_GPa": self.sigma_yy_GPa,
                "plateau_um": None if math.isnan(self.plateau_um) else self.plateau_um}


def _state_at(prof: Profile, mask) -> tuple[float, float, float, float]:
    return (float(np.median(prof.u_kms[mask])), float(np.median(prof.rho_gcc[mask])),
            float(np.median(prof.P_GPa[mask])), float(np.median(prof.sigma_yy_GPa[mask])))


#: behind a precursor with no plastic wave left, material denser than the HEL state by more than
#: this fraction is the overtaken plastic wave's remnant, not the precursor plateau (the plateau is
#: flat to 1e-4; the remnant of the 1D column at 12 ns is 1-2 % denser)
REMNANT_RHO_FRACTION = 5e-3
#: the precursor plateau, where no plastic wave bounds it: the material behind the elastic front
#: whose velocity stays within this fraction of the front's top (a release that has reached the
#: precursor is not its state)
PLATEAU_TOLERANCE = 0.02


def precursor_plateau(y_um: np.ndarray, u_kms: np.ndarray, lo_um: float, y_front_um: float,
                      D_um: float) -> tuple[float, float]:
    """(start, end) in um of the plateau behind an elastic front at y_front_um, no farther back
    than lo_um. Its end is the front's top: walking back from the front, the first point beyond
    which the velocity rises by no more than PLATEAU_TOLERANCE within the next 5 D (the front's
    rise has ended; a 5-point running median keeps one point of noise from being taken for it).
    The plateau reaches back from there over the contiguous points whose velocity lies within
    PLATEAU_TOLERANCE of the top's. Where a release has reached the precursor, it is short: the
    front's top alone."""
    idx = np.flatnonzero((y_um >= lo_um) & (y_um <= y_front_um))
    if len(idx) < 3:
        return lo_um, y_front_um
    y, u = y_um[idx], _running_median(u_kms[idx], 5)
    top = len(idx) - 1
    while top > 0:
        back = (y >= y[top] - 5 * D_um) & (y < y[top])
        if np.max(u[back], initial=-np.inf) <= (1.0 + PLATEAU_TOLERANCE) * u[top]:
            break
        top -= 1
    start = top
    while start > 0 and abs(u[start - 1] - u[top]) <= PLATEAU_TOLERANCE * abs(u[top]):
        start -= 1
    return float(y[start]), float(y[top])


def _running_median(v: np.ndarray, width: int) -> np.ndarray:
    """The median of each point's window of ``width`` points (odd), the ends padded with the
    end values."""
    half = width // 2
    padded = np.concatenate([np.full(half, v[0]), v, np.full(half, v[-1])])
    return np.median(np.lib.stride_tricks.sliding_window_view(padded, width), axis=1)


def wave_structure(prof: Profile, u_hel_kms: float, D_um: float, min_split_um: float | None = None,
                   min_plastic_kms: float | None = None,
                   rho_hel_gcc: float | None = None) -> tuple[WaveState | None, WaveState | None]:
    """(elastic, plastic) fronts of a profile along the shock axis; None where a wave does not exist.

    u_hel_kms is the particle velocity of the elastic precursor (the HEL state of the material,
    e.g. from tishock.exact.elastic_plastic_piston; 0 without strength).
    - Elastic front: where u crosses u_el/2 (scanning from the undisturbed side), u_el the smaller
      of u_hel and the largest u of the profile (a wave below the HEL is elastic throughout;
      u_hel = inf for a material that never yields).
    - Plastic front: its foot is the farthest point behind the precursor where u exceeds
      u_hel + min_plastic_kms (default 0.1 u_hel + 0.05 km/s); its peak u2 is the largest u within
      30 D (at least 5 um) behind the foot; the front is where u crosses (u_hel + u2)/2 between
      peak and foot. Looking only near the foot keeps a faster region far behind (a drive still
      pushing at the piston) from being taken for the plastic wave.
    A plastic wave is denser than the precursor and than the HEL state rho_hel_gcc when given
    (what moves faster but is not, e.g. the rear free surface after the precursor reflected there,
    is not one). Two waves exist when the precursor
    plateau is at least min_split_um long (default 5 D); a single
    wave that has not split is reported as the plastic one (as the paper's Table 1 does at 3 ns).
    States: the median over the middle of the precursor plateau (from the plastic front to the
    elastic one, or where no plastic wave is left, the material behind the front, back to the last
    point compressed past the HEL, whose velocity stays at the front's top: :func:`precursor_plateau`);
    the plastic state around the velocity peak (3 D either side). The precursor's ``plateau_um``
    says how long the plateau is: shorter than min_split_um, there is none (a release has
    reached the front) and its state is the front's top, not a plateau state.
    """
    min_split = 5 * D_um if min_split_um is None else min_split_um
    delta = 0.1 * u_hel_kms + 0.05 if min_plastic_kms is None else min_plastic_kms
    y, u = prof.y_um, prof.u_kms
    u_el = min(u_hel_kms, float(np.max(u)))  # the elastic wave's amplitude: the HEL, or less below it
    if not np.any(u > max(0.02, 0.05 * u_el)):
        return None, None
    y_e = front_position(y, u, 0.5 * u_el) if u_hel_kms > 0 else None
    plastic = None
    limit = np.inf  # candidates that are not denser than the HEL state are skipped, and the search
    for _ in range(4):  # goes on behind them (a free surface the precursor reflected from, say)
        foot_idx = np.flatnonzero((u >= u_hel_kms + delta) & (y < limit))
        if len(foot_idx) == 0:
            break
        k_foot = foot_idx[-1]
        window = np.flatnonzero((y >= y[k_foot] - max(30 * D_um, 5.0)) & (y <= y[k_foot]))
        k_peak = window[np.argmax(u[window])]
        level = 0.5 * (u_hel_kms + u[k_peak])
        seg = np.arange(k_peak, k_foot + 2)
        y_p = front_position(y[seg[seg < len(y)]], u[seg[seg < len(y)]], level)
        near = np.abs(y - y[k_peak]) <= 3 * D_um
        candidate = WaveState(y_p, *_state_at(prof, near))
        if rho_hel_gcc is None or candidate.rho_gcc > rho_hel_gcc:
            plastic = candidate
            break
        limit = y[window[0]]
    if plastic is not None and (y_e is None or y_e - plastic.y_um < min_split):
        return None, plastic  # one wave: not (yet) split, or no strength
    if y_e is None:
        return None, None
    if plastic is not None:
        lo = plastic.y_um
    else:  # the plateau ends where the material behind it is compressed past the HEL state (the
        # remnant of a plastic wave the release has overtaken: faster, or denser by more than
        # REMNANT_RHO_FRACTION), else where the wave begins
        past = u >= u_hel_kms + delta
        if rho_hel_gcc is not None:
            past |= prof.rho_gcc > rho_hel_gcc * (1.0 + REMNANT_RHO_FRACTION)
        above = np.flatnonzero(past & (y < y_e))
        lo = float(y[above[-1]]) if len(above) else float(y[np.flatnonzero(u > 0.5 * u_el)[0]])
    hi = y_e
    if plastic is None:
        lo, hi = precursor_plateau(y, u, lo, y_e, D_um)
    gap = hi - lo
    mid = (y >= lo + 0.3 * gap) & (y <= lo + 0.7 * gap)
    if not np.any(mid) or (plastic is None and gap < min_split):  # no plateau: the front's top
        mid = (y >= lo) & (y <= hi)
    elastic = WaveState(y_e, *_state_at(prof, mid), plateau_um=gap)
    if plastic is not None and plastic.rho_gcc <= elastic.rho_gcc:
        plastic = None  # faster but not denser than the precursor: a free-surface reflection, not a plastic wave
    return elastic, plastic


def local_speeds(t_ns, y_um, half_window_ns: float = 0.5) -> np.ndarray:
    """Front speed at each sample: the slope of a least-squares line through the samples within
    +-half_window_ns (NaN where fewer than 3 samples of the front exist there)."""
    t = np.asarray(t_ns, dtype=np.float64)
    y = np.asarray(y_um, dtype=np.float64)
    out = np.full(len(t), np.nan)
    for k in range(len(t)):
        m = (np.abs(t - t[k]) <= half_window_ns + 1e-12) & np.isfinite(y)
        if np.isfinite(y[k]) and np.count_nonzero(m) >= 3:
            out[k] = fit_speed(t[m], y[m])[0]
    return out


#: the elastic step's rise has ended where its rate has fallen to this fraction of the rate at
#: the arrival (:func:`_step_top`)
ELASTIC_KNEE_RATE = 0.1
#: the rise rate is a centred difference over this many samples either side
RATE_HALF_WINDOW = 3


def _step_top(t: np.ndarray, u: np.ndarray, k_el: int, k_stop: int) -> tuple[int, bool]:
    """The sample where the elastic step's rise ends, the step's level: from the arrival k_el on,
    the first sample where the rise rate du/dt (a centred difference over +-RATE_HALF_WINDOW
    samples) has fallen to ELASTIC_KNEE_RATE of its rate at the arrival (the knee), then on while
    the rate still falls and stays above zero (a smeared jump's tail closing on its plateau). So a
    step that reaches a plateau reads the plateau (however it goes on: a later ramp, a decay, a
    pullback), a smeared step that goes on rising more slowly reads its knee, and one that rounds
    off into its top reads the top. At the latest k_stop. Also whether the knee was found before
    k_stop (else the rise never slowed: no plateau before what comes next)."""
    n = len(u)
    k = np.arange(n)
    lo, hi = np.maximum(k - RATE_HALF_WINDOW, 0), np.minimum(k + RATE_HALF_WINDOW, n - 1)
    rate = (u[hi] - u[lo]) / (t[hi] - t[lo])
    top = k_el
    while top < k_stop and rate[top] > ELASTIC_KNEE_RATE * rate[k_el]:
        top += 1
    knee = top < k_stop
    while top < k_stop and 0.0 < rate[top + 1] < rate[top]:
        top += 1
    return top, knee


#: a free-surface history whose face never moved faster than this (km/s) has nothing to read yet
#: (the smeared foot of a wave still inside the sample)
FREE_SURFACE_MIN_KMS = 0.05


def free_surface_summary(t_ns, u_fs_kms, material, u_hel_kms: float, V_elastic_kms: float | None = None,
                         failed: bool = False) -> dict:
    """What a free-surface velocity history u_fs(t) says (the VISAR reading of a shock experiment).

    - The elastic step (a material with strength): arrival where u_fs first reaches half the step
      2 u_HEL (twice the precursor's particle velocity: the free surface doubles it); its level
      u_fs,el where its rise ends (:func:`_step_top`), before the plastic arrival (a lone
      precursor: before the pullback); the HEL from it as an experiment reads it, sigma_HEL =
      rho0 V_el u_fs,el / 2 with the elastic wave's measured speed V_el (the momentum jump of a
      steady elastic wave, u = u_fs/2), and by the acoustic relation with c_l at rest
      (``sigma_HEL_acoustic_GPa``), which for diamond's HEL reads 9 % low: its elastic wave runs
      at 19.1 km/s, c_l at rest is 17.4.
    - The plastic arrival: where u_fs first exceeds the step by 0.1 of it + 0.1 km/s (without
      strength, where it first reaches half its maximum).
    - The pullback after the peak and the spall strength it implies (:func:`pullback`, with c_b
      and c_l at rest).
    None where the history does not show it. Each reading only where its rule's preconditions
    hold, else None with the reason in words: ``note`` where the face has not moved yet (below
    FREE_SURFACE_MIN_KMS: the smeared foot of a wave still inside the sample), ``hel_note`` where
    the elastic step has no plateau before the plastic wave arrives (its rise never slows to
    ELASTIC_KNEE_RATE of its rate: the level would read the two waves' merger, not the HEL),
    ``spall_note`` where nothing failed
    (``failed``: some material of the run failed in tension): the pullback then reads the tension
    the sample held (``tension_held_GPa``), not a spall strength.
    """
    t = np.asarray(t_ns, dtype=np.float64)
    u = np.asarray(u_fs_kms, dtype=np.float64)
    out = {"elastic_arrival_ns": None, "u_fs_elastic_kms": None, "sigma_HEL_GPa": None, "sigma_HEL_acoustic_GPa": None,
           "plastic_arrival_ns": None, "u_fs_max_kms": None, "note": None, "hel_note": None, "spall_note": None,
           "tension_held_GPa": None}
    out.update(dict.fromkeys(pullback([], [], 1.0, 1.0, 1.0)))
    if len(u) < 3 or not np.max(u) > FREE_SURFACE_MIN_KMS:
        reach = f" by t = {t[-1]:.3g} ns" if len(t) else ""
        out["note"] = (f"nothing to read yet: the rear face has not moved faster than {FREE_SURFACE_MIN_KMS} km/s"
                       f"{reach} (the waves have not reached it)")
        return out
    out["u_fs_max_kms"] = float(np.max(u))
    B, G = (float(v) for v in material.moduli())
    c_b, c_l = float(np.sqrt(B / material.rho0)), float(np.sqrt((B + 4.0 * G / 3.0) / material.rho0))
    out.update(pullback(t, u, material.rho0, c_b, c_l))
    if out["spall_strength_GPa"] is not None and not failed:
        out["tension_held_GPa"], out["spall_strength_GPa"] = out["spall_strength_GPa"], None
        out["spall_strength_elastic_GPa"] = None
        out["spall_note"] = ("nothing failed in this run: the pullback reads the tension the sample held "
                             "(tension_held_GPa), not a spall strength")
    step = 2.0 * u_hel_kms
    if 0.0 < step < np.inf:
        hit = np.flatnonzero(u >= 0.5 * min(step, float(np.max(u))))
        k_el = int(hit[0])
        out["elastic_arrival_ns"] = float(t[k_el])
        over = np.flatnonzero((u >= step * 1.1 + 0.1) & (np.arange(len(u)) > k_el))
        if len(over):
            k_stop = int(over[0])
        else:  # a lone precursor: at the latest at the pullback
            k_stop = len(u) - 1 if out["pullback_ns"] is None else max(int(np.searchsorted(t, out["pullback_ns"])), k_el)
        k_top, knee = _step_top(t, u, k_el, k_stop)
        u_el = float(u[k_top])
        out["u_fs_elastic_kms"] = u_el
        if len(over) and not knee:
            out["hel_note"] = (f"no elastic plateau: the elastic step's rise never slows to {ELASTIC_KNEE_RATE:g} of its "
                               f"rate before the plastic wave arrives, {t[k_stop] - t[k_el]:.2g} ns after it; its level "
                               "would read the two waves' merger, not the HEL")
        else:
            out.update(sigma_HEL_acoustic_GPa=0.5 * material.rho0 * c_l * u_el,
                       sigma_HEL_GPa=None if V_elastic_kms is None else 0.5 * material.rho0 * V_elastic_kms * u_el)
        if len(over):
            out["plastic_arrival_ns"] = float(t[over[0]])
        return out
    out["plastic_arrival_ns"] = float(t[np.flatnonzero(u >= 0.5 * float(np.max(u)))[0]])
    return out


#: the pullback's minimum is the lowest u_fs before the free surface speeds up again by this
#: fraction of the drop from the peak (the spall signal), and by at least PULLBACK_MIN_RISE_KMS
PULLBACK_RISE_FRACTION = 0.25
PULLBACK_MIN_RISE_KMS = 0.02


def _rises(u_now: float, u_min: float, u_top: float) -> bool:
    """The pullback threshold: u has risen from its minimum by PULLBACK_RISE_FRACTION of the drop
    from the peak, and by at least PULLBACK_MIN_RISE_KMS."""
    return u_now - u_min > max(PULLBACK_RISE_FRACTION * (u_top - u_min), PULLBACK_MIN_RISE_KMS)


def _rise_after(u: np.ndarray, k0: int, u_top: float) -> tuple[int, int] | None:
    """(index of the running minimum, index where u first rises above it by the pullback threshold)
    scanning u from k0 on; None if it never does."""
    k_min = k0
    for k in range(k0, len(u)):
        if u[k] < u[k_min]:
            k_min = k
        if _rises(u[k], u[k_min], u_top):
            return k_min, k
    return None


def _pullbacks(u: np.ndarray) -> list[tuple[int, int, int]]:
    """Every (peak, minimum, rise) of u in turn: from each rise on, the running peak, the lowest
    u after it, and where u first rises above that by the pullback threshold of the drop
    (:func:`_rises`); the next one is looked for from that rise on."""
    events, k0 = [], 0
    while k0 < len(u):
        k_top = k_min = k0
        for k in range(k0, len(u)):
            if u[k] > u[k_top]:
                k_top = k_min = k
            elif u[k] < u[k_min]:
                k_min = k
            if _rises(u[k], u[k_min], u[k_top]):
                events.append((k_top, k_min, k))
                k0 = k
                break
        else:
            break
    return events


def _slope(t: np.ndarray, u: np.ndarray) -> float | None:
    return float(np.polyfit(t, u, 1)[0]) if len(t) >= 2 else None


def pullback(t_ns, u_fs_kms, rho0: float, c_b_kms: float, c_l_kms: float) -> dict:
    """The spall signal of a free-surface velocity history (Kanel, Razorenov & Fortov, Shock-Wave
    Phenomena and the Properties of Condensed Matter (2004), sec. 6.2).

    After the peak u_max the face slows down as the release behind the pulse arrives, until the
    compression sent back by the spall plane speeds it up again: the pullback minimum u_min is the
    lowest u_fs before it rises by PULLBACK_RISE_FRACTION of the drop. Of the history's (peak,
    minimum, rise) events (:func:`_pullbacks`) it is the one with the largest drop: not a ripple
    on the elastic step or the plastic ramp before it, nor the scab's ringing after it, whose peak
    can stand higher (second order in 1D), nor a later rise above it with no pullback after it
    (in 2D the scab driven by the waves from the spot's edge). Then Delta u_fs = u_max - u_min and

        sigma_sp = 1/2 rho0 c_b (Delta u_fs + delta),  delta = h (1/c_b - 1/c_l) u1 u2 / (u1 + u2)

    with u1, u2 the face's deceleration before the minimum and acceleration after it (km/s/ns)
    and h the scab thickness, c_l (t2 - t1)/2 from the scab's ringing (t1, t2 the first two
    minima); where the history shows one minimum only, delta (and h) are None and sigma_sp is
    given without it. The acoustic reading with
    the longitudinal speed, 1/2 rho0 c_l Delta u_fs, is the one for a sample that stayed elastic
    (``spall_strength_elastic_GPa``). Every value None where the history shows no pullback.
    """
    t = np.asarray(t_ns, dtype=np.float64)
    u = np.asarray(u_fs_kms, dtype=np.float64)
    out = dict.fromkeys(("pullback_ns", "u_fs_pullback_kms", "delta_u_fs_kms", "decel_kms_ns", "accel_kms_ns",
                         "scab_um", "delta_kms", "spall_strength_GPa", "spall_strength_elastic_GPa"))
    events = _pullbacks(u) if len(u) >= 5 else []
    if not events:
        return out
    k_max, k_min, k_rise = max(events, key=lambda ev: u[ev[0]] - u[ev[1]])
    du = float(u[k_max] - u[k_min])
    fall = np.arange(k_max, k_min + 1)
    fall = fall[(u[fall] <= u[k_max] - 0.2 * du) & (u[fall] >= u[k_min] + 0.2 * du)]
    u1, u2 = _slope(t[fall], u[fall]), _slope(t[k_min:k_rise + 1], u[k_min:k_rise + 1])
    out.update(pullback_ns=float(t[k_min]), u_fs_pullback_kms=float(u[k_min]), delta_u_fs_kms=du,
               decel_kms_ns=None if u1 is None else -u1, accel_kms_ns=u2,
               spall_strength_elastic_GPa=0.5 * rho0 * c_l_kms * du)
    # the scab's ringing: the next minimum, a period 2 h / c_l after the first
    second = _next_minimum(u, k_min, k_rise)
    delta = None
    if second is not None and u1 is not None and u2 is not None and -u1 > 0 and u2 > 0:
        h_um = 0.5 * c_l_kms * float(t[second] - t[k_min])
        delta = h_um * (1.0 / c_b_kms - 1.0 / c_l_kms) * (-u1) * u2 / (-u1 + u2)
        out.update(scab_um=h_um, delta_kms=delta)
    out["spall_strength_GPa"] = 0.5 * rho0 * c_b_kms * (du + (delta or 0.0))
    return out


def _next_minimum(u: np.ndarray, k_min: int, k_rise: int) -> int | None:
    """The minimum of the next pullback-like dip after the rise at k_rise (the ringing's next
    trough): past the following maximum, where u falls back by the pullback threshold."""
    k_top = k_rise
    for k in range(k_rise, len(u)):
        if u[k] > u[k_top]:
            k_top = k
        if u[k_top] - u[k] > max(PULLBACK_RISE_FRACTION * (u[k_top] - u[k_min]), PULLBACK_MIN_RISE_KMS):
            nxt = _rise_after(u, k, float(u[k_top]))
            return None if nxt is None else nxt[0]
    return None


def interfaces_summary(names, table: np.ndarray, window_factors=None, u_match_kms=None) -> list[dict]:
    """Per interface of a layered target: its peak velocity (km/s), when it first moves (the
    first step above 1 % of that peak: the shock's arrival) and its velocity at the end (None
    where it never moved); where the layer after it is a window (its material's window_factor,
    one per interface or None), also the peak velocity a VISAR reads through it,
    u_apparent = window_factor u; and the hydrodynamic impedance match's velocity where the
    target has one (``u_match_kms``, one per interface or None)."""
    out = []
    factors = window_factors or [None] * len(names)
    matches = u_match_kms or [None] * len(names)
    for k, name in enumerate(names):
        t, u = table[:, 0], table[:, k + 1]
        peak = float(np.max(np.abs(u))) if len(u) else 0.0
        moved = np.flatnonzero(np.abs(u) > 0.01 * peak) if peak > 0 else []
        out.append({"interface": name, "u_peak_kms": peak if peak > 0 else None,
                    "arrival_ns": float(t[moved[0]]) if len(moved) else None,
                    "u_end_kms": float(u[-1]) if len(u) else None, "u_match_kms": matches[k]})
        if factors[k] is not None:
            out[-1]["window_factor"] = float(factors[k])
            out[-1]["u_apparent_peak_kms"] = float(factors[k]) * peak if peak > 0 else None
    return out

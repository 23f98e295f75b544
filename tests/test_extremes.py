"""Issue 9: stability at the extremes of the diamond scenes (docs/extremes.md has the numbers).

Each test runs one regime and asserts numbers: no NaN, the wave structure expected there, and the
energy books closed, |dE - W_piston| / W_piston under a bound stated next to the test (the bounds
are about 3x what was measured). The 1D runs use D = 0.5 um, the coarsest spacing that still
resolves the 200 um column (measured below, ``test_coarsest_spacing_that_resolves_the_column``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from conftest import use_runtime
from helpers import MIDPOINT_BOOKS, books_error, lowest_released_e_MJkg
from tishock import ablator
from tishock import diagnostics as dg
from tishock import exact, io
from tishock import materials as M
from tishock.run import hel_velocity_kms, run_scene
from tishock.scenarios import diamond
from tishock.simulation import SolverOptions

#: the coarsest particle spacing (um) that resolves the 1D column (see the test of that name)
D_RESOLVED_UM = 0.5

#: the 1D column at 6e12 W/cm^2, D = 0.1 um (twice the paper's), cfl 0.3, the scene's defaults
#: otherwise, to 8 ns (6123 steps, about half a minute on 2 cores): the fine reference the coarse
#: runs are compared with (its summary.json, measured with this release's code)
FINE_6E12 = {
    "plastic_u_5ns_kms": 3.420, "plastic_u_8ns_kms": 2.055,
    "precursor_u_8ns_kms": 1.289, "precursor_rho_8ns_gcc": 3.764,
    "plastic_y_5ns_um": 59.58, "plastic_y_8ns_um": 108.82,
}

DIAMOND = M.get("diamond")
HEL = exact.hel_state(DIAMOND)  # u 1.289 km/s, V 19.12 km/s, rho 3.764, P 39.8 GPa
RHO0 = DIAMOND.rho0
QUIET = dict(render=False, log=lambda *a: None)


# ---------------------------------------------------------------------------------- helpers


def assert_all_finite(fields: dict) -> None:
    for name, values in fields.items():
        if values.dtype.kind == "f":
            assert np.all(np.isfinite(values)), f"{name} has values that are not finite"


def free_fields(sim) -> dict:
    """The sample particles' fields (the piston layer left out)."""
    f = sim.fields()
    keep = f["drive"] < 0
    return {k: v[keep] for k, v in f.items()}


def von_mises_ratio_1d(fields: dict, Y_GPa: float) -> float:
    """Largest sigma_e / Y of a 1D sample (uniaxial strain: sigma_e = 3/2 |S_xx|); 1 = yielding."""
    return float(np.max(1.5 * np.abs(np.reshape(fields["S"], (len(fields["rho"]), -1))[:, 0])) / Y_GPa)


def waves_at(summary: dict) -> dict[float, dict]:
    return {w["t_ns"]: w for w in summary["waves"]}


def overdrive_threshold_kms(material=DIAMOND) -> float:
    """The piston velocity above which the plastic wave outruns the precursor (one wave)."""
    lo, hi = 2.0, 10.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if exact.elastic_plastic_piston(material, mid).precursor is None else (mid, hi)
    return 0.5 * (lo + hi)


def peak_drive_kms(intensity_W_cm2: float, t_end_ns: float) -> float:
    """The largest piston velocity of the scene's drive v_P(t, I) up to t_end_ns."""
    t = np.arange(0.0, t_end_ns + 1e-9, 0.01)
    table = diamond.DiamondScene().profile_table()
    return float(np.max(ablator.interface_velocity_kms(table, t, np.full_like(t, intensity_W_cm2),
                                                       extrapolate=intensity_W_cm2 > table.I_range_W_cm2[1])))


@dataclass
class ColumnRun:
    """A 1D column run through run_scene, with what the tests read from it."""

    summary: dict
    energy_error: float
    fields: dict  # the sample's fields at the end
    fronts: dict
    out: object
    n_steps: int
    rho_range_gcc: tuple  # (min, max) of the sample's density at the end


def run_column(out, **scene) -> ColumnRun:
    """run_scene on a 1D diamond column (D_RESOLVED_UM unless given); the energy books around it."""
    use_runtime("f64")
    scene.setdefault("D_um", D_RESOLVED_UM)
    sim = diamond.setup(diamond.DiamondScene(dim=1, **scene))
    start = sim.energy_books()
    summary = run_scene(sim, out, overwrite=True, **QUIET)
    f = free_fields(sim)
    return ColumnRun(summary, books_error(sim, start), f, io.read_fronts(out / "fronts.csv"), out, sim.steps,
                     (float(f["rho"].min()), float(f["rho"].max())))


@pytest.fixture(scope="module")
def columns(tmp_path_factory):
    """Runs of the 1D column shared by the tests of this module, made on first use."""
    cache: dict = {}

    def get(**scene) -> ColumnRun:
        key = tuple(sorted(scene.items()))
        if key not in cache:
            cache[key] = run_column(tmp_path_factory.mktemp("column"), **scene)
        return cache[key]

    return get


COLUMN_6E12 = dict(intensity_W_cm2=6e12, t_end_ns=8.0, output_times_ns=(3.0, 5.0, 8.0))


# ------------------------------------------------------------------ the lowest intensity: 1e11


LOWEST = dict(intensity_W_cm2=1e11, t_end_ns=10.0, output_times_ns=(6.0, 8.0, 10.0),
              gauges_um=(10.0, 25.0, 40.0, 55.0, 70.0), lagrangian_gauges_um=(10.0, 25.0, 40.0))


def gauge_arrivals(gauges: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(y, arrival time, peak u) of each fixed gauge: the time u first reaches half its peak."""
    ys, ts, peaks = [], [], []
    for y, g in sorted(gauges.items()):
        u = np.nan_to_num(g["u_kms"])
        k = np.flatnonzero(u >= 0.5 * u.max())[0]
        w = (0.5 * u.max() - u[k - 1]) / (u[k] - u[k - 1])
        ys.append(y)
        ts.append(g["t_ns"][k - 1] + w * (g["t_ns"][k] - g["t_ns"][k - 1]))
        peaks.append(u.max())
    return np.array(ys), np.array(ts), np.array(peaks)


def test_lowest_intensity_is_one_elastic_wave(columns):
    """1e11 W/cm^2 (the table's lowest; the drive peaks at 0.42 km/s, a third of the HEL's 1.29):
    one elastic wave. No plastic front is reported at any time; no particle yields (sigma_e < Y
    on every gauge; measured 0.28); the wave runs at the exact elastic speed of its amplitude
    (gauge arrivals, within 2 %; measured 18.12 against 17.94 km/s) and the stress behind it is
    the elastic jump rho0 V u (within 3 %; measured 24.1 against 24.4 GPa); energy books at
    round-off (helpers.MIDPOINT_BOOKS; measured 6e-16)."""
    run = columns(**LOWEST)
    assert_all_finite(run.fields)
    assert all(w["plastic"] is None for w in run.summary["waves"])
    assert np.all(np.isnan(run.fronts["y_plastic_um"]))
    fixed = io.read_gauges(run.out / "gauges.csv", "fixed")
    ys, ts, peaks = gauge_arrivals(fixed)
    V, _ = dg.fit_speed(ts, ys)
    u_peak = float(np.max(peaks))
    ex = exact.elastic_plastic_piston(DIAMOND, u_peak)
    assert ex.plastic is None and u_peak < 0.5 * HEL.u_kms
    lag = io.read_gauges(run.out / "gauges.csv", "lagrangian")
    sigma_peak = max(-np.nanmin(g["sigma_yy_GPa"]) for g in lag.values())
    S_peak = max(np.nanmax(np.abs(g["sigma_yy_GPa"] + g["P_GPa"])) for g in lag.values())
    print(f"1e11: V {V:.3f} km/s (exact {ex.precursor.V_kms:.3f}), u_peak {u_peak:.3f}, sigma_peak {sigma_peak:.2f} "
          f"(rho0 V u {RHO0 * V * u_peak:.2f}), sigma_e/Y {1.5 * S_peak / 70.0:.3f}, energy {run.energy_error:.2e}, "
          f"rho {run.rho_range_gcc}")
    assert V == pytest.approx(ex.precursor.V_kms, rel=0.02)
    assert sigma_peak == pytest.approx(RHO0 * V * u_peak, rel=0.03)
    assert 1.5 * S_peak < 70.0
    assert RHO0 <= run.rho_range_gcc[1] <= ex.precursor.rho_gcc * 1.01
    assert run.energy_error < MIDPOINT_BOOKS


def test_lowest_intensity_summary_reports_the_elastic_front(columns):
    """The summary of the 1e11 run should name the elastic wave it has (front and speed)."""
    run = columns(**LOWEST)
    for t in (8.0, 10.0):
        el = waves_at(run.summary)[t]["elastic"]
        assert el is not None, f"no elastic front reported at {t} ns"
        assert el["V_kms"] == pytest.approx(exact.elastic_plastic_piston(DIAMOND, 0.4).precursor.V_kms, rel=0.03)
    assert run.summary["speeds"]["elastic_kms"] is not None


# ---------------------------------------------------- the highest intensity and beyond: overdriven


OVERDRIVEN = {
    9e12: dict(intensity_W_cm2=9e12, t_end_ns=8.0, output_times_ns=(2.5, 3.0, 4.0, 8.0)),
    3e13: dict(intensity_W_cm2=3e13, extrapolate=True, t_end_ns=8.0, output_times_ns=(2.5, 3.0, 4.0, 8.0)),
}


def overdriven_until_ns(fronts: dict) -> float:
    """The last sample at which the plastic front (local speed over +-0.5 ns) runs at least as fast
    as the HEL precursor (19.12 km/s); the plastic front's first sample if it never does."""
    t, yp = fronts["t_ns"], fronts["y_plastic_um"]
    V = dg.local_speeds(t, yp)
    fast = np.flatnonzero(np.isfinite(V) & (V >= HEL.V_kms))
    return float(t[fast[-1]]) if len(fast) else float(t[np.flatnonzero(np.isfinite(yp))[0]])


def front_gap_um(fronts: dict) -> np.ndarray:
    """Distance from the plastic to the elastic front at each sample (0 where only one is reported)."""
    ye, yp = fronts["y_elastic_um"], fronts["y_plastic_um"]
    return np.where(np.isfinite(ye) & np.isfinite(yp), ye - yp, np.where(np.isfinite(yp), 0.0, np.nan))


@pytest.mark.parametrize("intensity", sorted(OVERDRIVEN), ids=lambda I: f"{I:.0e}")
def test_highest_intensity_and_beyond_is_overdriven(columns, intensity):
    """9e12 W/cm^2 (the table's highest; the drive peaks at 7.4 km/s) and 3e13 (log-I
    extrapolation, 11.0 km/s): the piston exceeds the overdrive threshold (5.37 km/s, where the exact
    plastic wave reaches the precursor's 19.12 km/s). At 2.5 ns the plastic wave is beyond the
    threshold and outruns the HEL precursor, at the exact single-shock speed for its particle
    velocity (within 3 %); while it does, no precursor runs ahead of it (whatever elastic front is
    reported stays within 10 D, the shock's foot); once the drive has decayed the precursor
    emerges, and at 8 ns it carries the HEL state (u within 3 %, rho within 1 %). Density between
    0.8 rho0 (the first particle at the piston face, heated by the drive's spike, expands to 0.88
    rho0 at 3e13) and the exact single-shock density at the peak piston velocity; energy books
    at round-off (helpers.MIDPOINT_BOOKS; measured 1.7e-15 and 1.8e-16)."""
    run = columns(**OVERDRIVEN[intensity])
    assert_all_finite(run.fields)
    u_od = overdrive_threshold_kms()
    w = waves_at(run.summary)
    pl = w[2.5]["plastic"]
    shock = exact.elastic_plastic_piston(DIAMOND, pl["u_kms"])
    t_od = overdriven_until_ns(run.fronts)
    t = run.fronts["t_ns"]
    gap = front_gap_um(run.fronts)
    late = w[8.0]
    v_peak = peak_drive_kms(intensity, OVERDRIVEN[intensity]["t_end_ns"])
    rho_peak = exact.elastic_plastic_piston(DIAMOND, v_peak).plastic.rho_gcc
    print(f"{intensity:.0e}: v_peak {v_peak:.2f}; 2.5 ns u {pl['u_kms']:.3f} V {pl['V_kms']:.3f} (exact "
          f"{shock.plastic.V_kms:.3f}); overdriven until {t_od:.1f} ns, largest gap then "
          f"{np.nanmax(gap[t <= t_od]):.2f} um; 8 ns precursor u {late['elastic']['u_kms']:.3f} rho "
          f"{late['elastic']['rho_gcc']:.4f}, gap {gap[-1]:.1f} um; energy {run.energy_error:.2e}; "
          f"rho {run.rho_range_gcc} (bound {rho_peak:.3f})")
    assert v_peak > u_od
    assert pl["u_kms"] > u_od and shock.precursor is None
    assert pl["V_kms"] > HEL.V_kms
    assert pl["V_kms"] == pytest.approx(shock.plastic.V_kms, rel=0.03)
    assert t_od >= 2.5
    assert np.nanmax(gap[t <= t_od]) < 10 * D_RESOLVED_UM
    assert late["elastic"] is not None and late["plastic"] is not None and gap[-1] > 10 * D_RESOLVED_UM
    assert late["elastic"]["u_kms"] == pytest.approx(HEL.u_kms, rel=0.03)
    assert late["elastic"]["rho_gcc"] == pytest.approx(HEL.rho_gcc, rel=0.01)
    assert 0.8 * RHO0 < run.rho_range_gcc[0] and run.rho_range_gcc[1] < rho_peak
    assert run.energy_error < MIDPOINT_BOOKS


def test_precursor_emerges_later_the_harder_the_drive(columns):
    """The overdriven phase (plastic front at least as fast as the HEL precursor) ends later the
    harder the drive: 6e12 (barely, if at all) < 9e12 < 3e13; a stronger shock takes longer to
    decay below the precursor speed."""
    t = {I: overdriven_until_ns(columns(**OVERDRIVEN[I]).fronts) for I in OVERDRIVEN}
    t[6e12] = overdriven_until_ns(columns(**COLUMN_6E12).fronts)
    print("overdriven until (ns):", t)
    assert t[6e12] < t[9e12] < t[3e13] < 8.0


# ------------------------------------------------------------------------ Y = 0 and a very large Y


def test_no_strength_is_one_hydrodynamic_shock(columns):
    """Y = 0 at 6e12 W/cm^2: one shock, no precursor. wave_structure reports it as the plastic
    wave with no elastic front at every sample; ahead of it u only decays (the shock's foot, down
    by ~0.6 per particle) and is below 0.02 km/s from 6 um (12 D) past the front; it runs at the
    Hugoniot speed Us(u) of the linear Us-up EoS for the particle velocity behind it (within 3 %;
    measured +0.05, +1.6, +1.8 % at 3, 5, 8 ns); energy books at round-off (helpers.MIDPOINT_BOOKS;
    measured 1.8e-16)."""
    run = columns(**COLUMN_6E12, Y_GPa=0.0)
    assert_all_finite(run.fields)
    assert np.all(np.isnan(run.fronts["y_elastic_um"]))
    assert np.count_nonzero(np.isfinite(run.fronts["y_plastic_um"])) > 50
    eos = DIAMOND.eos
    for w in run.summary["waves"]:
        assert w["elastic"] is None and w["plastic"] is not None, w
        pl = w["plastic"]
        Us = exact.piston_shock(eos, pl["u_kms"]).Us_kms
        print(f"Y = 0, {w['t_ns']} ns: u {pl['u_kms']:.3f} V {pl['V_kms']:.3f} Us(u) {Us:.3f}")
        assert pl["V_kms"] == pytest.approx(Us, rel=0.03)
    front = waves_at(run.summary)[8.0]["plastic"]["y_um"]
    y, u = run.fields["x"][:, 0], run.fields["U"][:, 0]
    order = np.argsort(y)
    y, u = y[order], u[order]
    ahead = y > front
    assert np.all(np.diff(u[ahead]) <= 1e-9), "u rises again ahead of the shock"  # its foot only decays
    assert np.max(np.abs(u[y > front + 6.0])) < 0.02  # 12 D past the front: at rest (a precursor: 1.29)
    print(f"Y = 0: energy {run.energy_error:.2e}, rho {run.rho_range_gcc}")
    assert run.energy_error < MIDPOINT_BOOKS


BIG_Y = dict(intensity_W_cm2=6e12, Y_GPa=1e4, t_end_ns=5.0, D_um=D_RESOLVED_UM, trim=False)


def elastic_front(prof: dg.Profile) -> tuple[float, float, float]:
    """(front position, u and sigma_yy at the peak) of a single wave: the peak is the largest u,
    the front where u falls to half of it ahead of the peak."""
    k = int(np.argmax(prof.u_kms))
    seg = slice(k, len(prof.y_um))
    y = dg.front_position(prof.y_um[seg], prof.u_kms[seg], 0.5 * prof.u_kms[k])
    return y, float(prof.u_kms[k]), float(prof.sigma_yy_GPa[k])


def test_very_large_strength_is_one_elastic_wave():
    """Y = 1e4 GPa at 6e12 W/cm^2: the material never yields (sigma_e / Y < 0.05), so the drive
    (peak 5.9 km/s) makes one elastic shock and no plastic wave: from its peak to its foot u only
    falls (no precursor plateau); between 3 and 5 ns it runs at the exact elastic shock speed for
    its peak u (within 3 %) and carries the elastic jump sigma = rho0 V u (within 3 %); energy
    books at round-off (helpers.MIDPOINT_BOOKS; measured 7.5e-16). (Run directly, to sample the front every 0.25 ns; that such a
    material also runs as a scene, through run_scene, whose trimming has no HEL to go by and keeps
    the whole sample, is the next test, test_very_large_strength_runs_as_a_scene.)"""
    use_runtime("f64")
    sim = diamond.setup(diamond.DiamondScene(dim=1, **BIG_Y))
    mat = sim.materials[0]
    start = sim.energy_books()
    ts, ys, us, sigmas = [], [], [], []
    for t in np.arange(3.0, 5.0 + 1e-9, 0.25):
        sim.run(float(t))
        prof = dg.axis_profile(sim.fields())
        y, u, s = elastic_front(prof)
        ts.append(sim.t_ns), ys.append(y), us.append(u), sigmas.append(s)
        k = int(np.argmax(prof.u_kms))
        ahead = prof.u_kms[k:]
        assert np.all(np.diff(ahead) <= 1e-3), f"a second rise ahead of the peak at {t} ns"
    f = free_fields(sim)
    assert_all_finite(f)
    V, _ = dg.fit_speed(ts, ys)
    u_mid = float(np.mean(us))
    ex = exact.elastic_plastic_piston(mat, u_mid)
    ratio = von_mises_ratio_1d(f, 1e4)
    err = books_error(sim, start)
    print(f"Y = 1e4: V {V:.3f} (exact {ex.precursor.V_kms:.3f} at u {u_mid:.3f}); sigma {np.mean(sigmas):.1f} "
          f"(rho0 V u {-RHO0 * V * u_mid:.1f}); sigma_e/Y {ratio:.3f}; energy {err:.2e}")
    assert ex.plastic is None
    assert V == pytest.approx(ex.precursor.V_kms, rel=0.03)
    assert -np.mean(sigmas) == pytest.approx(RHO0 * V * u_mid, rel=0.03)
    assert ratio < 0.05
    assert err < MIDPOINT_BOOKS


def test_very_large_strength_runs_as_a_scene(tmp_path):
    """A scene with Y = 1e4 GPa should run (one elastic front reported, no plastic one)."""
    use_runtime("f64")
    sim = diamond.setup(dim=1, D_um=1.0, Y_GPa=1e4, t_end_ns=4.0, output_times_ns=(3.0, 4.0))
    summary = run_scene(sim, tmp_path / "run", **QUIET)
    for w in summary["waves"]:
        assert w["plastic"] is None and w["elastic"] is not None


# ------------------------------------------------------- the rear free surface and the tension


@dataclass
class FreeSurfaceRun:
    """A short column run to past the arrival of its waves at the rear free surface."""

    t_ns: np.ndarray  # every step
    u_rear_kms: np.ndarray  # the last particle (the free surface)
    samples: list  # every 0.1 ns: dict of t, max tension, rho range, spacing range, e min, sigma_e/Y
    incoming: list  # (t, plastic wave state) from wave_structure until the rear moves
    energy_error: float
    length_um: float


def spacing_ratio(prof: dg.Profile, masses: np.ndarray) -> np.ndarray:
    """Gap between neighbours over their mean own spacing m/rho: 1 on a smooth field whatever the
    compression; particles pairing up (the tensile instability) show as values far from 1."""
    D = masses / prof.rho_gcc
    return np.diff(prof.y_um) / (0.5 * (D[1:] + D[:-1]))


def run_free_surface(sample_ns: float = 0.1, **scene) -> FreeSurfaceRun:
    """Run a 1D scene (trim off: the rear must stay where it is), recording the velocity of the
    rear particle at every step and, every sample_ns, the tension and compression of the back half
    of the column, its density, neighbour spacing, energy, yield and largest u, and the plastic
    wave's state until the first wave reaches the rear."""
    use_runtime("f64")
    scene = dict(dict(D_um=D_RESOLVED_UM, trim=False, output_times_ns=()), **scene)
    sim = diamond.setup(diamond.DiamondScene(dim=1, **scene))
    L = sim.scene.axis_length_um
    f = sim.fields()
    free = np.flatnonzero(f["drive"] < 0)
    rear = free[np.argmax(f["x"][free, 0])]
    mass = float(f["mass"][free[0]])
    mat = sim.materials[0]
    Y = mat.strength.Y_GPa
    start = sim.energy_books()
    steps: list = []

    def record(s):
        U = s.state.download(["U"])["U"]
        steps.append((s.t_ns, U[rear, 0]))

    samples, incoming = [], []
    for t in np.arange(sample_ns, sim.scene.t_end_ns + 1e-9, sample_ns):
        sim.run(float(t), callback=record)
        ff = free_fields(sim)
        assert_all_finite(ff)
        prof = dg.axis_profile(sim.fields())
        back = prof.y_um > 0.5 * L
        ratio = spacing_ratio(prof, np.full(len(prof.y_um), mass))
        samples.append(dict(t=sim.t_ns, tension=float(np.max(prof.sigma_yy_GPa[back])),
                            compression=float(-np.min(prof.sigma_yy_GPa[back])),
                            rho=(float(prof.rho_gcc.min()), float(prof.rho_gcc.max())),
                            spacing=(float(ratio[back[1:]].min()), float(ratio[back[1:]].max())),
                            e_min=float(prof.e_MJkg.min()), yield_ratio=von_mises_ratio_1d(ff, Y),
                            u_max=float(prof.u_kms.max()), u_rear=float(prof.u_kms[-1])))
        el, pl = dg.wave_structure(prof, hel_velocity_kms(mat), sim.scene.D_um, rho_hel_gcc=HEL.rho_gcc)
        if pl is not None and prof.u_kms[-1] < 0.01:  # the rear has not moved yet
            incoming.append((sim.t_ns, pl))
    h = np.array(steps)
    return FreeSurfaceRun(h[:, 0], h[:, 1], samples, incoming, books_error(sim, start), L)


def test_free_surface_doubles_the_elastic_wave_and_holds_the_tension():
    """1e11 W/cm^2 into a 40 um column (the elastic wave, 0.37 km/s near the rear, arrives there at
    7.0 ns; stopped at 9.5 ns, before the reflection reaches the piston, which would pull on it):
    the free surface moves at twice the incoming particle velocity (within 3 %; measured 1.95 x).
    Behind it the reflected release meets the decaying tail of the pulse and puts the column in
    tension, which stays below the incoming compression (elastic superposition; measured 7.6 of
    23.5 GPa) and never yields (sigma_e / Y 0.30); density above 0.98 rho0; neighbour spacing
    within 5 % of the particles' own (no pairing; measured 0.999 .. 1.023); e >= 0 to the
    integrator's slack (measured -3.3e-6 MJ/kg, helpers.lowest_released_e_MJkg); energy books at
    round-off (helpers.MIDPOINT_BOOKS; measured 0)."""
    run = run_free_surface(intensity_W_cm2=1e11, length_um=40.0, t_end_ns=9.5)
    arrived = np.flatnonzero(run.u_rear_kms > 0.01)[0]
    # the incoming amplitude: the largest u in the column at the last sample before the rear moves
    u_in = [s["u_max"] for s in run.samples if s["u_rear"] < 0.01][-1]
    u_fs = float(np.max(run.u_rear_kms))
    tension = max(s["tension"] for s in run.samples)
    compression = max(s["compression"] for s in run.samples)
    rho_min = min(s["rho"][0] for s in run.samples)
    spacing = (min(s["spacing"][0] for s in run.samples), max(s["spacing"][1] for s in run.samples))
    print(f"free surface, 1e11: arrives {run.t_ns[arrived]:.2f} ns, u_in {u_in:.3f}, u_fs {u_fs:.3f} "
          f"(ratio {u_fs / u_in:.3f}); tension {tension:.2f} GPa, compression {compression:.2f}; "
          f"rho min {rho_min:.4f}; spacing {spacing}; e min {min(s['e_min'] for s in run.samples):.2e}; yield ratio "
          f"{max(s['yield_ratio'] for s in run.samples):.3f}; energy {run.energy_error:.2e}")
    assert u_fs == pytest.approx(2.0 * u_in, rel=0.03)
    assert 0.2 * compression < tension < compression
    assert max(s["yield_ratio"] for s in run.samples) < 1.0
    assert rho_min > 0.98 * RHO0
    assert 0.95 < spacing[0] and spacing[1] < 1.05
    assert min(s["e_min"] for s in run.samples) >= lowest_released_e_MJkg(u_fs)
    assert run.energy_error < MIDPOINT_BOOKS


def two_step_plateau(t: np.ndarray, u: np.ndarray, u_first: float) -> float:
    """The free-surface velocity between two rises: u where it grows slowest over the first three
    quarters of the time from when it exceeds u_first to its maximum (the slope vanishes at the
    maximum itself)."""
    a, b = np.flatnonzero(u > u_first)[0], int(np.argmax(u))
    window = np.flatnonzero((t >= t[a]) & (t <= t[a] + 0.75 * (t[b] - t[a])))
    rate = np.gradient(u[window], t[window])
    return float(u[window[int(np.argmin(rate))]])


def test_free_surface_after_the_two_wave_structure():
    """6e12 W/cm^2 into a 150 um column (the precursor arrives at the rear at 9.0 ns, the plastic
    wave ~1 ns later): the free surface first moves at twice the HEL particle velocity (2 x 1.289
    km/s, within 3 %: the doubling of the elastic precursor), then the plastic wave lifts it
    further (3.13 km/s), but not to twice the plastic particle velocity last seen before the rear
    moved (1.86 km/s at 8.5 ns: the wave decays on its way). Behind the surface the column goes
    into tension (14 GPa), bounded by the incoming compression of the back half; density within
    [0.9 rho0, 1.01 x the densest plastic state seen]; neighbour spacing within 10 % of the
    particles' own; e >= 0; energy books at round-off (helpers.MIDPOINT_BOOKS;
    measured 3.3e-15)."""
    run = run_free_surface(intensity_W_cm2=6e12, length_um=150.0, t_end_ns=11.5)
    t, u = run.t_ns, run.u_rear_kms
    arrived = t[np.flatnonzero(u > 0.05)[0]]
    plastic_t, plastic = run.incoming[-1]
    u_plateau = two_step_plateau(t, u, HEL.u_kms)
    u_fs = float(np.max(u))
    tension = max(s["tension"] for s in run.samples)
    compression = max(s["compression"] for s in run.samples)
    rho = (min(s["rho"][0] for s in run.samples), max(s["rho"][1] for s in run.samples))
    spacing = (min(s["spacing"][0] for s in run.samples), max(s["spacing"][1] for s in run.samples))
    print(f"free surface, 6e12: arrives {arrived:.2f} ns; plateau {u_plateau:.3f} (2 u_HEL {2 * HEL.u_kms:.3f}); "
          f"last plastic u {plastic.u_kms:.3f} at {plastic_t:.1f} ns (y {plastic.y_um:.1f}); u_fs max {u_fs:.3f} "
          f"(/2u {u_fs / (2 * plastic.u_kms):.3f}); tension {tension:.2f}, compression {compression:.1f}; rho {rho}; "
          f"spacing {spacing}; e min {min(s['e_min'] for s in run.samples):.2e}; energy {run.energy_error:.2e}")
    assert u_plateau == pytest.approx(2.0 * HEL.u_kms, rel=0.03)
    assert 1.05 * u_plateau < u_fs < 2.0 * plastic.u_kms
    assert 0.0 < tension < compression
    assert 0.9 * RHO0 < rho[0] and rho[1] < 1.01 * max(p.rho_gcc for _, p in run.incoming)
    assert 0.9 < spacing[0] and spacing[1] < 1.1
    assert min(s["e_min"] for s in run.samples) >= 0.0
    assert run.energy_error < MIDPOINT_BOOKS


# ------------------------------------------------------------ the coarsest D and the CFL limit


#: what "resolves the column" means: both waves at 5 and 8 ns and, against the D = 0.1 um run,
#: the precursor state within 1.5 % (u) and 0.5 % (rho) at 8 ns, the plastic particle velocity
#: within 10 % at 5 ns (where the unloading behind the front is steep) and 5 % at 8 ns, the
#: plastic front within 2 um
RESOLVED = {"precursor_u_8ns_kms": 0.015, "precursor_rho_8ns_gcc": 0.005, "plastic_u_5ns_kms": 0.10,
            "plastic_u_8ns_kms": 0.05}


def column_deviations(run: ColumnRun) -> dict:
    """Relative deviations of a 6e12 column run from FINE_6E12 (front positions in um)."""
    w = waves_at(run.summary)
    w5, w8 = w[5.0], w[8.0]
    if None in (w5["elastic"], w5["plastic"], w8["elastic"], w8["plastic"]):
        return {"two_waves": False}
    got = {"plastic_u_5ns_kms": w5["plastic"]["u_kms"], "plastic_u_8ns_kms": w8["plastic"]["u_kms"],
           "precursor_u_8ns_kms": w8["elastic"]["u_kms"], "precursor_rho_8ns_gcc": w8["elastic"]["rho_gcc"]}
    out = {k: got[k] / FINE_6E12[k] - 1 for k in got}
    out["plastic_y_5ns_um"] = w5["plastic"]["y_um"] - FINE_6E12["plastic_y_5ns_um"]
    out["plastic_y_8ns_um"] = w8["plastic"]["y_um"] - FINE_6E12["plastic_y_8ns_um"]
    out["two_waves"] = True
    return out


def resolves(dev: dict) -> bool:
    return (dev["two_waves"] and all(abs(dev[k]) <= tol for k, tol in RESOLVED.items())
            and abs(dev["plastic_y_5ns_um"]) <= 2.0 and abs(dev["plastic_y_8ns_um"]) <= 2.0)


def test_coarsest_spacing_that_resolves_the_column(columns):
    """D = 0.5 um resolves the 200 um column at 6e12 W/cm^2 (RESOLVED against the D = 0.1 um run)
    and D = 1 um, the next coarser of D = 0.25, 0.5, 1, 2, 4 um, does not (its plastic particle
    velocity at 5 ns is 11.8 % low and its plastic front 2.6 um ahead at 8 ns: the front and the
    unloading behind it span too few particles; at 0.5 um: -5.8 % and 1.5 um); the deviation
    shrinks as D does. Energy books at round-off at D = 0.5 (helpers.MIDPOINT_BOOKS; measured 4e-16)."""
    fine = columns(**COLUMN_6E12, D_um=D_RESOLVED_UM)
    coarse = columns(**COLUMN_6E12, D_um=2 * D_RESOLVED_UM)
    dev_fine, dev_coarse = column_deviations(fine), column_deviations(coarse)
    print(f"D = {D_RESOLVED_UM}: {dev_fine}\nD = {2 * D_RESOLVED_UM}: {dev_coarse}\n"
          f"energy {fine.energy_error:.2e}, {coarse.energy_error:.2e}")
    assert_all_finite(fine.fields)
    assert resolves(dev_fine), dev_fine
    assert not resolves(dev_coarse), f"D = {2 * D_RESOLVED_UM} um resolves too: update D_RESOLVED_UM and the docs"
    assert abs(dev_fine["plastic_u_5ns_kms"]) < abs(dev_coarse["plastic_u_5ns_kms"])
    assert fine.energy_error < MIDPOINT_BOOKS


def test_cfl_at_its_accepted_maximum(columns):
    """Heun at its cfl = SolverOptions.CFL_MAX["heun"] (0.6) against 0.3 on the resolved column
    (6e12, D = 0.5 um, 8 ns): bounded, the same waves (states within 0.5 %, fronts within 0.2 um)
    in half the steps; energy books under 3e-3 (measured 8e-4 against 9e-5 at 0.3: the
    time-integration error)."""
    base = columns(**COLUMN_6E12, integrator="heun")
    cfl_max = SolverOptions.CFL_MAX["heun"]
    fast = columns(**COLUMN_6E12, integrator="heun", cfl=cfl_max)
    assert_all_finite(fast.fields)
    print(f"cfl {cfl_max}: {fast.n_steps} steps (0.3: {base.n_steps}); energy {fast.energy_error:.2e} "
          f"(0.3: {base.energy_error:.2e})")
    for wb, wf in zip(base.summary["waves"], fast.summary["waves"]):
        for kind in ("elastic", "plastic"):
            a, b = wb[kind], wf[kind]
            assert (a is None) == (b is None), (wb["t_ns"], kind)
            if a is None:
                continue
            print(f"  {wb['t_ns']} ns {kind}: u {a['u_kms']:.4f} / {b['u_kms']:.4f}, rho {a['rho_gcc']:.4f} / "
                  f"{b['rho_gcc']:.4f}, y {a['y_um']:.2f} / {b['y_um']:.2f}")
            for q in ("u_kms", "rho_gcc", "P_GPa"):
                assert b[q] == pytest.approx(a[q], rel=0.005), (wb["t_ns"], kind, q)
            assert abs(b["y_um"] - a["y_um"]) < 0.2
    assert fast.n_steps < 0.55 * base.n_steps
    assert fast.energy_error < 3e-3

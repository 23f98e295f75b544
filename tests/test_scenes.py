"""Issue 6: the paper's diamond scenes at reduced resolution on the CPU: the wave sequence and
speeds, the run folder and its summary; the 1D column against the paper's Table 1 (plastic and
elastic states, the vanishing of the plastic front) and `tishock report` on its run folder."""

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from tishock.commands import cli
from tishock import diagnostics as dg
from tishock.run import axis_profile, hel_velocity_kms, run_scene
from tishock.scenarios import diamond

from conftest import use_runtime
from helpers import paper_table1


def test_scene_options_are_validated_before_any_particle():
    with pytest.raises(ValueError, match="D_um"):
        diamond.DiamondScene(D_um=-1.0)
    with pytest.raises(ValueError, match="poisson"):
        diamond.DiamondScene(poisson=0.6)
    with pytest.raises(ValueError, match="eos"):
        diamond.DiamondScene(eos="sesame")
    with pytest.raises(ValueError, match="output_times_ns"):
        diamond.DiamondScene(t_end_ns=4.0, output_times_ns=(3.0, 5.0))
    with pytest.raises(ValueError, match="extrapolate"):
        diamond.setup(intensity_W_cm2=2e13, D_um=1.0)


#: the paper's 1D column at 6e12 W/cm^2, Y = 70 GPa, D = 0.2 um (4x the paper's; ~25 s on 2 cores),
#: to 12 ns: one run for the tests of the column below (D = 0.1 um takes ~4x as long)
COLUMN = dict(dim=1, D_um=0.2, t_end_ns=12.0, output_times_ns=(3.0, 5.0, 8.0, 10.0, 12.0))


@dataclass
class ColumnRun:
    out: Path  # the run folder
    summary: dict
    particles: int


@pytest.fixture(scope="module")
def column(tmp_path_factory) -> ColumnRun:
    use_runtime("f64")
    sim = diamond.setup(**COLUMN)
    out = tmp_path_factory.mktemp("column") / "run"
    summary = run_scene(sim, out, render=False, log=lambda *a: None)
    return ColumnRun(out, summary, sim.n)


def test_1d_column_sequence_and_speeds(column):
    """1D, Y = 70 GPa, 6e12: one wave at 3 ns (the precursor at most 2 um ahead of the plastic
    front: the experiment images that as one front), two at 5 ns; elastic 19 +- 0.5 km/s; plastic
    in [14.7, 17.7] km/s between 5 and 10 ns and slowing. D = 0.2 um (4x the paper's): a front is
    ~4 particles (0.8 um) wide, below the 2-3 um the precursor leads by at 5 ns."""
    summary, out = column.summary, column.out
    waves = {w["t_ns"]: w for w in summary["waves"]}
    w3, w5 = waves[3.0], waves[5.0]
    assert w3["plastic"] is not None
    assert w3["elastic"] is None or w3["elastic"]["y_um"] - w3["plastic"]["y_um"] < 2.0
    assert w5["elastic"] is not None and w5["plastic"] is not None
    assert w5["elastic"]["y_um"] - w5["plastic"]["y_um"] > 2.5
    assert summary["speeds"]["elastic_kms"] == pytest.approx(19.0, abs=0.5)
    V = dict((t, v) for t, v in summary["speeds"]["plastic_kms"])
    assert all(14.7 <= V[t] <= 17.7 for t in (5.0, 8.0, 10.0)), V
    assert V[5.0] > V[8.0] > V[10.0]
    pre = waves[8.0]["elastic"]
    assert pre["u_kms"] == pytest.approx(1.29, abs=0.05) and pre["rho_gcc"] == pytest.approx(3.76, abs=0.02)
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["waves"][0]["t_ns"] == 3.0
    for name in ("manifest.json", "scene.toml", "fronts.csv", "frames.pvd", "frames/frame_0003.vtu"):
        assert (out / name).exists(), name
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["particle_steps_per_s"] > 0 and manifest["particles"] == column.particles
    # gauges: the fixed one at 100 um is at rest until the precursor arrives (~2 + 100/19 ns),
    # then carries at least the precursor's velocity; the Lagrangian one agrees before it moves
    with open(out / "gauges.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if float(r["y0_um"]) == 100.0]
    fixed = {round(float(r["t_ns"]), 3): float(r["u_kms"]) for r in rows if r["kind"] == "fixed"}
    lag = {round(float(r["t_ns"]), 3): float(r["u_kms"]) for r in rows if r["kind"] == "lagrangian"}
    assert len(fixed) == len(lag) == round(COLUMN["t_end_ns"] / 0.1)  # every 0.1 ns
    assert abs(fixed[6.0]) < 1e-3 and abs(lag[6.0]) < 1e-3
    assert fixed[10.0] > 1.2 and lag[10.0] > 1.2


#: the plastic particle velocity against Table 1: the README's "within 1-5 %" (Table 1 comes from
#: the paper's SPH driven by MULTI profiles that are not published; this run's drive is the built-in
#: ablator model, so this is the model's agreement, not a convergence error). Measured at D = 0.2 um:
#: -2.2, -2.0, -3.4, +2.6 % at 3, 5, 8, 10 ns (D = 0.1 um: -1.5, 0.0, -3.0, +2.4 %)
TABLE1_U_RTOL = 0.05
#: the plastic wave speed against Table 1: the experiment's +-0.5 km/s, the accuracy speeds are
#: judged at (PHYSICS.md section 6); measured at D = 0.2 um: at most 0.24 km/s (8 ns)
TABLE1_V_KMS = 0.5


def test_1d_column_plastic_wave_against_table1(column):
    """The plastic wave at 3, 5, 8, 10 ns against the paper's Table 1: u within TABLE1_U_RTOL, V
    within TABLE1_V_KMS, and rho and P within what u's tolerance carries through the jump
    conditions at Table 1's own numbers: the mass jump rho2 (V2 - u2) = rho1 (V2 - u1) moves rho2
    by u2 / (V2 - u2) times the relative change of u2 (1.9, 1.2, 0.75, 0.57 %), the momentum jump
    P2 - P1 = rho1 (V2 - u1)(u2 - u1) moves P2 by (1 - P1/P2) u2 / (u2 - u1) times it (5.0, 6.1,
    6.7, 7.3 %; no precursor at 3 ns). Measured at D = 0.2 um: rho -1.3, -0.9, -0.5, +0.4 %; P +1.2,
    -0.4, -3.3, +5.5 % (D = 0.1 um: P +2.2, +2.2, -2.9, +5.1 %). The built-in drive was calibrated
    on this column's 10 ns state and its vanishing time (tishock/commands/ablator.py): the 10 ns
    row is not an independent check of the physics, the others are."""
    paper = paper_table1()
    waves = {w["t_ns"]: w for w in column.summary["waves"]}
    for t in (3.0, 5.0, 8.0, 10.0):
        ours, want = waves[t]["plastic"], paper[t]["plastic"]
        pre = paper[t]["elastic"] or {"u_kms": 0.0, "P_GPa": 0.0}
        u2, V2, P2 = want["u_kms"], want["V_kms"], want["P_GPa"]
        tol_rho = TABLE1_U_RTOL * u2 / (V2 - u2)
        tol_P = TABLE1_U_RTOL * (1.0 - pre["P_GPa"] / P2) * u2 / (u2 - pre["u_kms"])
        print(f"{t} ns: u {ours['u_kms']:.3f} / {u2}, V {ours['V_kms']:.2f} / {V2}, rho {ours['rho_gcc']:.4f} / "
              f"{want['rho_gcc']} (tol {tol_rho:.2%}), P {ours['P_GPa']:.1f} / {P2} (tol {tol_P:.2%})")
        assert ours["u_kms"] == pytest.approx(u2, rel=TABLE1_U_RTOL), t
        assert ours["V_kms"] == pytest.approx(V2, abs=TABLE1_V_KMS), t
        assert ours["rho_gcc"] == pytest.approx(want["rho_gcc"], rel=tol_rho), t
        assert ours["P_GPa"] == pytest.approx(P2, rel=tol_P), t


def test_1d_column_precursor_against_table1(column):
    """The elastic precursor at 8, 10 and 12 ns is Table 1's (u 1.3, V 19, rho 3.76, P 40) to half a
    unit of the digit Table 1 prints (measured at D = 0.2 um: 1.289, 19.12, 3.7636, 39.83). At 5 ns
    it has not settled at this D (rho 3.7654). At 12 ns no plastic wave is left, and behind the
    plateau lies its remnant, 1-2 % denser (u 1.35, rho 3.83, P 51 were reported as the precursor
    before the plateau was cut there). The drive was calibrated on the 10 ns state (not an
    independent check there; tishock/commands/ablator.py)."""
    paper = paper_table1()
    half_digit = {"u_kms": 0.05, "V_kms": 0.5, "rho_gcc": 0.005, "P_GPa": 0.5}
    waves = {w["t_ns"]: w for w in column.summary["waves"]}
    for t in (8.0, 10.0, 12.0):
        ours, want = waves[t]["elastic"], paper[t]["elastic"]
        for q, tol in half_digit.items():
            assert ours[q] == pytest.approx(want[q], abs=tol), (t, q)


def test_1d_column_plastic_front_vanishes_between_10_and_12_ns(column):
    """The release overtakes the plastic front between 10 and 12 ns (the experiment at 6 TW/cm^2,
    PHYSICS.md section 6; Table 1 has the wave at 10 ns, not at 12), here at 11.75 ns, within 0.25 ns
    of the D = 0.1 um run's 11.65 ns (the coarser front is caught later: +0.1 ns at D = 0.2, +0.2 at
    0.25, measured; the front is sampled every 0.1 ns). fronts.csv agrees: a plastic front at every
    sample from its first until the vanishing time, none after, and the precursor still there. The
    built-in drive was calibrated on this vanishing time (tishock/commands/ablator.py), so the
    agreement with the experiment is not an independent check."""
    t_v = column.summary["plastic_vanishes_ns"]
    assert t_v is not None and 10.0 < t_v < 12.0
    assert t_v == pytest.approx(11.65, abs=0.25)
    waves = {w["t_ns"]: w for w in column.summary["waves"]}
    assert waves[10.0]["plastic"] is not None and waves[12.0]["plastic"] is None
    with open(column.out / "fronts.csv") as fh:
        rows = [(float(r["t_ns"]), r["y_elastic_um"], r["y_plastic_um"]) for r in csv.DictReader(fh)]
    seen = [t for t, _, yp in rows if yp != ""]
    assert seen[-1] < t_v < seen[-1] + 0.1 + 1e-9
    assert all(yp != "" for t, _, yp in rows if seen[0] <= t <= seen[-1])
    assert all(yp == "" and ye != "" for t, ye, yp in rows if t > t_v)


def report_rows(text: str) -> dict:
    """The wave table of a report.txt: (t_ns, wave, quantity) -> (run, paper, diff %), None for '-'."""
    out = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 6 and parts[1] in ("elastic", "plastic"):
            run, paper, diff = (None if v == "-" else float(v.rstrip("%")) for v in parts[3:])
            out[(float(parts[0]), parts[1], parts[2])] = (run, paper, diff)
    return out


def test_report_of_the_column_run(column, capsys):
    """`tishock report RUN_DIR` on the column's run folder: report.txt (also printed) holds every
    wave state of the summary next to Table 1 (read here from its CSV) and their difference, to the
    digits it prints; the measured speeds and the vanishing time; and renders/speeds.png."""
    assert cli.main(["report", str(column.out)]) == 0
    text = (column.out / "report.txt").read_text()
    assert capsys.readouterr().out == text
    s = column.summary
    assert text.startswith(f"tishock run: {s['scene']}, I0 = 6e+12 W/cm^2, D = 0.2 um, Y = 70.0 GPa")
    rows = report_rows(text)
    paper = paper_table1()
    assert len(rows) == len(COLUMN["output_times_ns"]) * 2 * 4
    for w in s["waves"]:
        t = w["t_ns"]
        for wave in ("elastic", "plastic"):
            for q in ("u_kms", "V_kms", "rho_gcc", "P_GPa"):
                run, pap, diff = rows[(t, wave, q)]
                a = None if w[wave] is None else w[wave][q]
                b = None if paper[t][wave] is None else paper[t][wave][q]
                assert (run is None, pap is None) == (a is None, b is None), (t, wave, q)
                if a is not None:
                    assert run == pytest.approx(a, abs=5e-4)  # printed with 3 decimals
                if b is not None:
                    assert pap == pytest.approx(b, abs=5e-4)
                if a is None or b is None:
                    assert diff is None
                else:
                    assert diff == pytest.approx(100 * (a / b - 1), abs=0.05 + 1e-9)  # printed to 0.1 %
    assert rows[(3.0, "elastic", "u_kms")][1] is None and rows[(12.0, "plastic", "u_kms")][:2] == (None, None)
    assert f"run: {round(s['speeds']['elastic_kms'], 2)}" in text
    assert f"plastic front vanishes: run {s['plastic_vanishes_ns']:.4g} ns;" in text  # not 11.649999999999999
    for t, v in s["speeds"]["plastic_kms"]:
        assert f"{t:g} ns: {v:.2f}" in text
    png = column.out / "renders" / "speeds.png"
    assert png.stat().st_size > 10_000
    img = imread(png)[..., :3]
    assert img.std() > 0.05  # not a blank picture


def test_report_refuses_a_folder_without_summary(tmp_path, capsys):
    assert cli.main(["report", str(tmp_path)]) == 2
    assert f"{tmp_path / 'summary.json'} does not exist" in capsys.readouterr().err
    assert not (tmp_path / "report.txt").exists()


def test_2d_slab_spot_axis_matches_1d(f64):
    """2D slab (630 um wide, periodic; 115 um deep, D = 1.5 um) to 6 ns: on the spot axis the
    same two-wave structure as the 1D column at the same D; the elastic front runs at 19 +- 1 km/s.
    At this D a front spans ~6 um, so positions agree to 2 D and states to 3 %."""
    D, t_end = 1.5, 6.0
    sim2 = diamond.setup(dim=2, D_um=D, depth_um=115.0, t_end_ns=t_end)
    sim1 = diamond.setup(dim=1, D_um=D, length_um=200.0, t_end_ns=t_end)
    u_hel = hel_velocity_kms(sim1.materials[0])
    ts, ye = [], []
    for t in np.arange(4.0, t_end + 1e-9, 0.5):
        sim2.run(t)
        el, pl = dg.wave_structure(axis_profile(sim2), u_hel, D)
        ts.append(sim2.t_ns)
        ye.append(el.y_um if el else np.nan)
    sim1.run(t_end)
    el1, pl1 = dg.wave_structure(axis_profile(sim1), u_hel, D)
    el2, pl2 = dg.wave_structure(axis_profile(sim2), u_hel, D)
    assert el1 is not None and pl1 is not None and el2 is not None and pl2 is not None
    assert abs(el2.y_um - el1.y_um) < 2 * D and abs(pl2.y_um - pl1.y_um) < 2 * D
    assert el2.u_kms == pytest.approx(el1.u_kms, rel=0.03)
    assert pl2.P_GPa == pytest.approx(pl1.P_GPa, rel=0.03)
    assert dg.fit_speed(ts, ye)[0] == pytest.approx(19.0, abs=1.0)


def test_scene_file_with_a_user_material_round_trips(f64, tmp_path):
    """A scene file may define its own material (EoS coefficients, G or Poisson ratio, Y); the
    run folder's scene.toml reads back to the same scene; unknown keys get the nearest name."""
    from tishock.io import scene_toml

    text = """
[scene]
dim = 1
D_um = 0.5
t_end_ns = 3.0
[scene.material]
name = "tin"
source = "Steinberg (1996)"
[scene.material.eos]
kind = "linear_usup"
rho0 = 7.287
c0_kms = 2.608
s = 1.486
gamma0 = 2.1
[scene.material.strength]
Y_GPa = 0.2
G_GPa = 16.8
"""
    path = tmp_path / "tin.toml"
    path.write_text(text)
    scene = diamond.DiamondScene.from_toml(path)
    mat = scene.build_material()
    assert mat.name == "tin" and mat.rho0 == 7.287 and mat.strength.G_GPa == 16.8
    again = tmp_path / "again.toml"
    again.write_text(scene_toml(scene))
    assert diamond.DiamondScene.from_toml(again) == scene
    sim = diamond.setup(scene)
    summary = run_scene(sim, tmp_path / "tin_run", render=False, log=lambda *a: None)
    assert summary["material"] == "tin" and summary["Y_GPa"] == 0.2
    assert sim.fields()["rho"].max() > 7.3  # the drive has compressed the tin
    (tmp_path / "typo.toml").write_text("[scene]\nintensty_W_cm2 = 6e12\n")
    with pytest.raises(ValueError, match="did you mean 'intensity_W_cm2'"):
        diamond.DiamondScene.from_toml(tmp_path / "typo.toml")
    bad = dict(scene.material, strength={"Y_GPa": 0.2, "G_GPa": 16.8, "poisson": 0.3})
    with pytest.raises(ValueError, match="exactly one of G_GPa"):
        diamond.DiamondScene(dim=1, D_um=0.5, material=bad)

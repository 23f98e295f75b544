"""Issue 6: the paper's diamond scenes at reduced resolution on the CPU: the wave sequence and
speeds, the run folder and its summary."""

import json

import numpy as np
import pytest

from tishock import diagnostics as dg
from tishock.run import axis_profile, hel_velocity_kms, run_scene
from tishock.scenarios import diamond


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


def test_1d_column_sequence_and_speeds(f64, tmp_path):
    """1D, Y = 70 GPa, 6e12: one wave at 3 ns (the precursor at most 2 um ahead of the plastic
    front: the experiment images that as one front), two at 5 ns; elastic 19 +- 0.5 km/s; plastic
    in [14.7, 17.7] km/s between 5 and 10 ns and slowing. D = 0.2 um (4x the paper's): a front is
    ~4 particles (0.8 um) wide, below the 2-3 um the precursor leads by at 5 ns."""
    sim = diamond.setup(dim=1, D_um=0.2, t_end_ns=10.0, output_times_ns=(3.0, 5.0, 8.0, 10.0))
    summary = run_scene(sim, tmp_path / "run", render=False)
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
    on_disk = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert on_disk["waves"][0]["t_ns"] == 3.0
    for name in ("manifest.json", "scene.toml", "fronts.csv", "frames.pvd", "frames/frame_0003.vtu"):
        assert (tmp_path / "run" / name).exists(), name
    manifest = json.loads((tmp_path / "run" / "manifest.json").read_text())
    assert manifest["particle_steps_per_s"] > 0 and manifest["particles"] == sim.n
    # gauges: the fixed one at 100 um is at rest until the precursor arrives (~2 + 100/19 ns),
    # then carries at least the precursor's velocity; the Lagrangian one agrees before it moves
    import csv

    with open(tmp_path / "run" / "gauges.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if float(r["y0_um"]) == 100.0]
    fixed = {round(float(r["t_ns"]), 3): float(r["u_kms"]) for r in rows if r["kind"] == "fixed"}
    lag = {round(float(r["t_ns"]), 3): float(r["u_kms"]) for r in rows if r["kind"] == "lagrangian"}
    assert len(fixed) == len(lag) == 100
    assert abs(fixed[6.0]) < 1e-3 and abs(lag[6.0]) < 1e-3
    assert fixed[10.0] > 1.2 and lag[10.0] > 1.2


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
    from tishock.run import scene_toml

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

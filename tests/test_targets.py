"""Layered targets (scenarios/target.py) against their exact answers (PHYSICS.md section 11):
the symmetric impact, the impedance match at an interface, the free surface, a flyer that
separates; the scene's refusals; the run folder of a target."""

import json
import math

import numpy as np
import pytest

from tishock import diagnostics as dg
from tishock import exact
from tishock.scenarios import target

AL = "aluminium"


def hydro_target(layers, **kw):
    return target.setup(target.TargetScene(layers=layers, strength=False, **kw))


def plateau(sim, material: int, lo_um: float, hi_um: float) -> dict:
    """Mean u, P, rho of one layer's particles between lo and hi along the axis (1D)."""
    p = dg.axis_profile(sim.fields(), material=material)
    return {q: dg.window_mean(p.y_um, getattr(p, q), lo_um, hi_um) for q in ("u_kms", "P_GPa", "rho_gcc")}


@pytest.mark.parametrize("geometry", ["1d", "planar"])
def test_symmetric_impact_gives_half_the_flyer_speed_and_the_hugoniot_state(f64, geometry):
    """Aluminium at 1 km/s onto aluminium at rest: u = v/2, P = rho0 (c0 + s v/2) v/2, and both
    shocks at Us = c0 + s v/2 relative to the material ahead, within 1 % (hydrodynamic). 2D: a
    planar target 40 um wide (its half about the axis), read on the axis before the release from
    its free edges (~7 um by 1 ns) arrives there."""
    v, D = 1.0, 0.1 if geometry == "1d" else 0.25
    width = None if geometry == "1d" else 40.0
    sim = hydro_target([dict(name="flyer", material=AL, thickness_um=10, velocity_kms=v),
                        dict(name="target", material=AL, thickness_um=20, interface="open")],
                       drive="impact", D_um=D, t_end_ns=2.0, geometry=geometry, width_um=width)
    ex = exact.piston_shock(sim.materials[0].eos, v / 2)
    t = 1.0
    sim.run(t)
    y_fwd = 10 + (ex.Us_kms) * t  # into the target at rest
    y_back = 10 - (ex.Us_kms - v) * t  # into the flyer (moving at v): lab speed v - Us
    f = sim.fields()
    if geometry == "planar":
        near_axis = f["x"][:, 0] < 2.0
        f = {k: a[near_axis] for k, a in f.items()}
    p = dg.axis_profile(f)
    front = dg.front_position(p.y_um, p.u_kms, 0.75 * v)  # the flyer's shock (u from v to v/2)
    ahead = dg.front_position(p.y_um, p.u_kms, 0.25 * v)  # the target's (from 0 to v/2)
    mid = (p.y_um > y_back + 2) & (p.y_um < y_fwd - 2)
    assert np.mean(p.u_kms[mid]) == pytest.approx(v / 2, rel=0.01)
    assert np.mean(p.P_GPa[mid]) == pytest.approx(ex.P_GPa, rel=0.01)
    assert np.mean(p.rho_gcc[mid]) == pytest.approx(ex.rho_gcc, rel=0.01)
    assert (ahead - 10) / t == pytest.approx(ex.Us_kms, rel=0.01)
    assert front == pytest.approx(y_back, abs=4 * D)


@pytest.mark.parametrize("B, reflected", [("copper", "shock"), ("lif", "release"), ("polystyrene", "release")])
def test_a_shock_in_aluminium_crossing_into_another_material_gives_the_impedance_match(f64, B, reflected):
    """A 1.5 km/s piston shock in aluminium reaches B: the transmitted state on B's Hugoniot
    and the reflected one on aluminium's reshock Hugoniot (copper, stiffer) or release isentrope
    (LiF, slightly softer; polystyrene, much softer), both sides of the contact within 1 %, and
    the transmitted shock where its speed puts it (within 2 D)."""
    up, D = 1.5, 0.1
    sim = hydro_target([dict(name="A", material=AL, thickness_um=20), dict(name="B", material=B, thickness_um=40)],
                       drive="velocity", drive_values=(up,), D_um=D, t_end_ns=6.0)
    inc = exact.piston_shock(sim.materials[0].eos, up)
    st = exact.impedance_match(sim.materials[0].eos, inc, sim.materials[1].eos)
    assert st.reflected == reflected
    t_cross = 20 / inc.Us_kms
    t = t_cross + 12 / st.Us_B_kms
    sim.run(t)
    y_contact = 20 + st.u_kms * (t - t_cross)
    y_shock = 20 + st.Us_B_kms * (t - t_cross)
    in_B = plateau(sim, 1, y_contact + 2, y_shock - 2)
    in_A = plateau(sim, 0, y_contact - 2.5, y_contact - 0.5)
    for side in (in_A, in_B):
        assert side["u_kms"] == pytest.approx(st.u_kms, rel=0.01)
        assert side["P_GPa"] == pytest.approx(st.P_GPa, rel=0.01)
    assert in_A["rho_gcc"] == pytest.approx(st.rho_A_gcc, rel=0.01)
    assert in_B["rho_gcc"] == pytest.approx(st.rho_B_gcc, rel=0.01)
    p = dg.axis_profile(sim.fields(), material=1)
    assert dg.front_position(p.y_um, p.u_kms, 0.5 * st.u_kms) == pytest.approx(y_shock, abs=2 * D)


def test_the_particles_at_a_stiff_layer_behind_a_soft_one_sit_at_the_impedance_match(f64):
    """A 3 km/s piston into 10 um of polystyrene on diamond (hydrodynamic, 1D, D = 0.5): once the
    transmitted shock has run 8 um into the diamond (2.0 ns), the four particles on either side
    of the interface are at the impedance-match pressure (53.0 GPa) within 8 %
    (measured: within 4.7 %), and the four of polystyrene's mean velocity is its velocity within
    1 %. With the pair-average velocity across the interface, the first diamond particle sat at
    121 GPa and the last polystyrene one at 26 GPa (kernels/sph.py, "Continuity and work")."""
    D, t = 0.5, 2.0
    sim = hydro_target([dict(name="ablator", material="polystyrene", thickness_um=10),
                        dict(name="sample", material="diamond", thickness_um=30)],
                       drive="velocity", drive_values=(3.0,), D_um=D, t_end_ns=t)
    eos_a, eos_b = sim.materials[0].eos, sim.materials[1].eos
    st = exact.impedance_match(eos_a, exact.piston_shock(eos_a, 3.0), eos_b)
    sim.run(t)
    f = sim.fields()
    order = np.flatnonzero(f["drive"] < 0)[np.argsort(f["x"][f["drive"] < 0, 0])]
    k = np.flatnonzero(f["mat"][order] == 1)[0]  # the first diamond particle
    before, behind = order[k - 4:k], order[k:k + 4]
    assert np.all(f["mat"][before] == 0) and np.all(f["mat"][behind] == 1)
    near = np.concatenate([before, behind])
    assert np.all(np.abs(f["P"][near] / st.P_GPa - 1) < 0.08), np.round(f["P"][near], 1)
    assert np.mean(f["U"][before, 0]) == pytest.approx(st.u_kms, rel=0.01)


def _axis_interface_velocities(material: str, thickness_um: float, strength: bool, width_um: float,
                               sample_um: float, times_ns) -> dict:
    """{geometry: the first layer's mean axial velocity within 1.5 um of the sample's face at each
    time} for a 3 km/s piston into the layer on diamond at D = 1, in 1D and in a planar target
    of width_um pushed across its whole width (read on the axis, x < 3 um)."""
    out = {}
    for geometry in ("1d", "planar"):
        sim = target.setup(target.TargetScene(
            layers=[dict(name="ablator", material=material, thickness_um=thickness_um),
                    dict(name="sample", material="diamond", thickness_um=sample_um)],
            geometry=geometry, width_um=width_um if geometry == "planar" else None, drive="velocity",
            drive_values=(3.0,), D_um=1.0, t_end_ns=max(times_ns), strength=strength))
        out[geometry] = []
        for t in times_ns:
            sim.run(t)
            f = sim.fields()
            ax = f["x"].shape[1] - 1
            on_axis = f["x"][:, 0] < 3.0 if ax == 1 else np.ones(len(f["mat"]), bool)
            face = f["x"][(f["mat"] == 1) & on_axis, ax].min()
            near = (f["mat"] == 0) & (f["drive"] < 0) & on_axis & (f["x"][:, ax] > face - 1.5)
            out[geometry].append(float(np.mean(f["U"][near, ax])))
    return out


@pytest.mark.parametrize("material, thickness_um, strength, sample_um, plateau_ns, run_to_ns", [
    ("aluminium", 15.0, True, 20.0, (2.4, 2.8), 3.0),
    ("polystyrene", 15.0, False, 30.0, (3.0,), 4.0)])
def test_a_planar_target_pushed_across_its_whole_width_runs_through_its_torn_corner(
        f64, material, thickness_um, strength, sample_um, plateau_ns, run_to_ns):
    """A 3 km/s piston across the whole 60 um width of a layer on diamond (D = 1): at the
    piston's edge the layer is torn and released sideways. The run goes on (it stopped before:
    aluminium at 1.42 ns, a failed particle expanded to 0.65 rho0 where its EoS has no real
    sound speed; polystyrene at 3.27 ns, a diamond particle at the interface with its internal
    energy below zero), and on the axis the interface moves as in 1D on its first plateau,
    within 1.5 % (measured: -0.01 to +0.2 %; aluminium at its arrival, 2.0 ns, +1.4 %).
    Polystyrene runs on into its second step (the reverberation between the piston and the
    diamond), where the 1D and 2D steps arrive at different times."""
    u = _axis_interface_velocities(material, thickness_um, strength, 60.0, sample_um, (*plateau_ns, run_to_ns))
    for t, u1, u2 in zip(plateau_ns, u["1d"], u["planar"]):
        assert u2 == pytest.approx(u1, rel=0.015), (t, u1, u2)
    assert np.isfinite(u["planar"][-1])


def test_a_shock_at_a_free_face_releases_to_the_isentropes_free_surface_velocity(f64):
    """A 0.5 km/s piston shock in aluminium reaches its free rear face: the face moves at u_fs
    from the release isentrope (about 2 u_p for a weak shock) within 1 %: the mean velocity of
    the particles within 1 um of the face, once the release has run 3 um back into the plate."""
    up, D, L = 0.5, 0.1, 15.0
    sim = hydro_target([dict(name="plate", material=AL, thickness_um=L)], drive="velocity", drive_values=(up,),
                       D_um=D, t_end_ns=5.0)
    inc = exact.piston_shock(sim.materials[0].eos, up)
    u_fs = exact.impedance_match(sim.materials[0].eos, inc, None).u_kms
    assert u_fs == pytest.approx(2 * up, rel=0.01) and u_fs != 2 * up
    t = L / inc.Us_kms + 0.6  # the release has run ~3 um back into the plate
    sim.run(t)
    f = sim.fields()
    face = (f["drive"] < 0) & (f["x"][:, 0] > L + u_fs * (t - L / inc.Us_kms) - 1.0)
    assert np.mean(f["U"][face, 0]) == pytest.approx(u_fs, rel=0.01)


def _flyer_history(interface: str, D: float):
    v, d = 0.2, 5.0
    sim = hydro_target([dict(name="flyer", material=AL, thickness_um=d, velocity_kms=v),
                        dict(name="target", material="copper", thickness_um=20, interface=interface)],
                       drive="impact", D_um=D, t_end_ns=3.0)
    rows = []
    while sim.t_ns < 2.6:
        sim.run(sim.t_ns + 0.02)
        f = sim.fields()
        fl, tg = f["mat"] == 0, f["mat"] == 1
        rows.append((sim.t_ns, f["x"][tg, 0].min() - f["x"][fl, 0].max(),
                     np.average(f["U"][fl, 0], weights=f["mass"][fl])))
    return sim, np.array(rows), v, d


def test_a_flyer_leaves_the_target_when_the_release_from_its_back_reaches_an_open_interface(f64):
    """0.2 km/s aluminium onto copper. The flyer's shock reaches its free back at d/Us (Lagrangian),
    the release comes back at the shocked state's Lagrangian sound speed c1 and reaches the
    interface at t_head = d/Us + d/c1; from there the contact would pull (copper is stiffer), so an
    open interface lets the flyer go (its momentum stops changing, the gap grows) and a bonded one
    holds it (the gap stays one spacing). Measured at D = 0.1 um: the momentum stops changing
    0.074 ns after t_head (the release, smeared over ~5 D, lowers the contact's pressure early):
    held to 0.2 ns. The flyer leaves at -0.073 km/s; the contact held at P* until t_head would
    give -0.0795, the fully released flyer -0.0839 (the exact answer lies between: the release
    fan and its reflection open the contact inside the fan): held to 12 % of the first."""
    D = 0.1
    sim, rows, v, d = _flyer_history("open", D)
    A, B = sim.materials[0].eos, sim.materials[1].eos
    s = exact.impact_state(A, v, B)
    c1 = float(A.sound_speed(s.flyer.rho_gcc, s.flyer.e_MJkg)) * s.flyer.rho_gcc / A.rho0
    t_head = d / s.flyer.Us_kms + d / c1
    u_end = rows[-1, 2]
    still = rows[np.abs(rows[:, 2] - u_end) > 0.002 * abs(u_end), 0]
    t_left = still[-1]
    assert t_left == pytest.approx(t_head, abs=0.2)
    assert rows[-1, 1] > D + 0.1 * abs(u_end) * (rows[-1, 0] - t_left)  # the gap grows
    u_contact = v - s.P_GPa * t_head / (A.rho0 * d)  # its momentum after the contact at P* until t_head
    assert s.u_flyer_released_kms < u_contact < 0
    assert u_end == pytest.approx(u_contact, rel=0.12)
    _, bonded, _, _ = _flyer_history("bonded", D)
    assert np.max(bonded[:, 1]) < 1.02 * D  # held: the gap stays the lattice's spacing


@pytest.mark.parametrize("change, message", [
    (dict(layers=[]), "layers=[] is not allowed; it must be 1 to 16 layers"),
    (dict(layers=[dict(material="unobtainium", thickness_um=10)]), "layers[0].material='unobtainium' is not known"),
    (dict(layers=[dict(material=AL, thickness_um=1.0)]), "layers[0] (aluminium).thickness_um=1.0 is not allowed"),
    (dict(layers=[dict(material=AL, thickness_um=10, interface="glued")]), "interface='glued' is not allowed"),
    (dict(layers=[dict(material=AL, thickness_um=10, colour="red")]), "unknown key 'colour'"),
    (dict(drive="impact"), "nonzero for at least one layer"),
    (dict(drive="pressure", rear="wall"), "rear='wall' is not allowed"),
    (dict(geometry="rz"), "width_um=None is not allowed"),
    (dict(sample="window"), "sample='window' is not allowed"),
    (dict(drive_values=(1.0, 2.0)), "drive_values=[1.0, 2.0] is not allowed"),
])
def test_a_bad_target_is_refused_by_name_before_any_particle_exists(change, message):
    base = dict(layers=[dict(material=AL, thickness_um=10)], D_um=1.0, drive_values=(1.0,))
    with pytest.raises(ValueError) as err:
        target.TargetScene(**{**base, **change})
    assert message in str(err.value)


def test_a_layer_passing_its_materials_limit_is_warned_about_by_name(f64, tmp_path, tishock):
    """Iron driven at 0.5 km/s (21 GPa) passes its 13 GPa alpha-epsilon transition and the end of
    its alpha-phase fit: the run says so, naming the layer, the pressure reached and each limit,
    and summary.json keeps both; the aluminium behind it stays inside its fit and is not named. The run folder holds the layers,
    the interface history (interfaces.csv) and a scene.toml that sets the same target up again."""
    code, out, err = _run_1d_piston_target(tishock, tmp_path, 0.5, 0.5, "", [("sample", "iron", 10.0),
                                                                         ("backing", "aluminium", 10.0)])
    assert code == 0, err
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    warned = summary["warnings"]
    assert len(warned) == 2 and all("sample (iron) reached P = " in w for w in warned)  # not the backing
    assert any("alpha-epsilon" in w for w in warned) and any("the end of its Us-up fit's data" in w for w in warned)
    assert "warning: " in out and "alpha-epsilon" in out
    assert [lay["name"] for lay in summary["layers"]] == ["sample", "backing"]
    assert summary["layers"][0]["sample"] and summary["material"] == "iron"
    face = summary["interfaces"][0]
    assert face["interface"] == "sample/backing" and face["arrival_ns"] is not None
    header = (tmp_path / "run" / "interfaces.csv").read_text().splitlines()[0]
    assert header == "t_ns,u_sample/backing_kms"
    again = target.TargetScene.from_toml(tmp_path / "run" / "scene.toml")
    assert again == target.TargetScene.from_toml(tmp_path / "target.toml")
    # resumed from its last checkpoint, the run keeps its histories and warns no second time
    code, _, err = tishock("run", "resume", tmp_path / "run", "--no-render")
    assert code == 0, err
    resumed = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert resumed["warnings"] == summary["warnings"] and resumed["interfaces"] == summary["interfaces"]


def test_the_example_targets_are_valid_scenes():
    """Every shipped target scene file (scenarios/scenes/target_*.toml) sets up as a TargetScene
    (the suite runs them at reduced resolution in test_short_runs)."""
    from pathlib import Path

    import tishock.scenarios as sc

    files = sorted(Path(sc.__file__).parent.joinpath("scenes").glob("target_*.toml"))
    assert len(files) >= 3
    for path in files:
        scene = target.TargetScene.from_toml(path)
        assert scene.layers and math.isfinite(scene.t_end_ns)


def _run_example(tishock, tmp_path, name: str, *options) -> dict:
    from pathlib import Path

    import tishock.scenarios as sc

    path = Path(sc.__file__).parent / "scenes" / f"target_{name}.toml"
    out = tmp_path / name
    code, _, err = tishock("run", "target", path, "--out", out, "--no-render", *options)
    assert code == 0, err
    return json.loads((out / "summary.json").read_text())


def test_the_gas_gun_example_gives_the_window_interface_the_impedance_match(f64, tmp_path, tishock):
    """The aluminium flyer at 1.2 km/s onto the aluminium sample (u = 0.6 km/s) with its LiF
    window, at D = 1 um: the sample/window interface (what a VISAR through the window follows)
    reaches the hydrodynamic impedance match of aluminium at 0.6 km/s against LiF, 0.612 km/s,
    within 1.5 % (aluminium's 0.29 GPa strength shifts it; measured +0.49 %, the peak of the
    arrival: +0.04 % with the pair average across the interfaces), before the release from
    the flyer's back arrives, and the velocity a VISAR reads through the LiF is LiF's window factor
    times it; the books of the impact close to round-off, and so does the sum of the per-layer
    books at every sample time (layers.csv), while the flyer hands its energy on. `tishock report` shows the interface
    against the match and says that the rear face has nothing to read yet."""
    from tishock import materials

    summary = _run_example(tishock, tmp_path, "gasgun_al_lif", "--D-um", "1", "--t-end-ns", "18")
    al, lif = materials.get("aluminium").eos, materials.get("lif").eos
    u_match = exact.impedance_match(al, exact.piston_shock(al, 0.6), lif).u_kms
    window = {f["interface"]: f for f in summary["interfaces"]}["sample/window"]
    assert window["u_peak_kms"] == pytest.approx(u_match, rel=0.015)
    assert window["u_apparent_peak_kms"] == pytest.approx(1.2669 * window["u_peak_kms"], rel=1e-12)
    assert "window_factor" not in {f["interface"]: f for f in summary["interfaces"]}["flyer/sample"]
    assert abs(summary["books"]["energy_error_rel"]) < 1e-12
    assert [lay["name"] for lay in summary["layers"] if lay["sample"]] == ["sample"]
    assert window["u_match_kms"] == pytest.approx(u_match, rel=1e-6)  # the summary's own chain of matches
    # the per-layer books at every sample time (layers.csv): their sum keeps the impact's energy
    # (to the file's 12 digits), the flyer hands its kinetic energy on, and the last row is the
    # summary's end
    books = np.genfromtxt(tmp_path / "gasgun_al_lif" / "layers.csv", delimiter=",", names=True)
    total = sum(books[f"{q}_{n}"] for n in ("flyer", "sample", "window") for q in ("kinetic", "internal"))
    layers = {lay["name"]: lay for lay in summary["layers"]}
    assert len(books) == round(18 / 0.05)
    assert np.max(np.abs(total - total[0])) < 1e-10 * total[0]
    assert books["kinetic_flyer"][-1] < 0.05 * books["kinetic_flyer"][0]
    assert books["kinetic_window"][-1] > 0 and books["u_mean_kms_window"][0] == 0
    assert books["kinetic_sample"][-1] == pytest.approx(layers["sample"]["kinetic_end"], rel=1e-8)
    assert books["P_max_GPa_window"][-1] == pytest.approx(layers["window"]["P_max_end_GPa"], rel=1e-8)
    code, out, _ = tishock("report", tmp_path / "gasgun_al_lif")
    assert code == 0 and f"peak {window['u_peak_kms']:.4g} km/s (match {u_match:.4g} km/s)" in out
    assert "Rear free surface (free_surface.csv):\n  nothing to read yet: the rear face has not moved" in out


def test_the_laser_example_warns_that_its_ablator_passes_its_limits(f64, tmp_path, tishock):
    """The laser at 1e12 W/cm^2 pushes the polystyrene with ~37 GPa, past its ~25 GPa
    decomposition and its fit's data: the run names the ablator layer for both. Its books close
    at the level of the Heun integrator the laser drive runs with (measured 5.1e-5 at D = 4 um
    to 5 ns; the bound 1e-4; a midpoint pressure drive closes to round-off)."""
    summary = _run_example(tishock, tmp_path, "ps_al_lif", "--D-um", "4", "--t-end-ns", "5")
    assert summary["warnings"] and all(w.split(": ", 1)[1].startswith("ablator (polystyrene)")
                                       for w in summary["warnings"])
    assert abs(summary["books"]["energy_error_rel"]) < 1e-4
    assert {f["interface"] for f in summary["interfaces"]} == {"ablator/sample", "sample/window"}


def test_the_copper_disc_onto_a_wall_in_rz_rebounds(f64, tmp_path, tishock):
    """The copper disc at 0.5 km/s onto the rigid wall (rz, D = 2.5 um, 6 ns): it stops, its
    releases come in and it moves back off the wall (mean velocity < 0 at the end). The rz energy
    books are not round-off (tishock.kernels.sph, docs/rz.md): measured -1.4 % of the impact's
    kinetic energy here (planar and 1D: 2e-16), held to 3 %."""
    summary = _run_example(tishock, tmp_path, "cu_flyer_wall_rz", "--D-um", "2.5", "--t-end-ns", "6")
    disc = summary["layers"][0]
    assert disc["u_mean_end_kms"] < 0
    assert abs(summary["books"]["energy_error_rel"]) < 0.03


def test_a_symmetric_impact_with_strength_gives_the_two_wave_states(f64):
    """Diamond (the paper's strength, Y = 70 GPa) at 6 km/s onto diamond: the target sees a
    3 km/s piston (u = v/2 by symmetry), so its elastic precursor and plastic wave carry the exact
    two-wave states (tishock.exact.elastic_plastic_piston) within 1 % (u, P), read in the target
    between its fronts and behind the plastic one, 3 ns after the impact at D = 0.1 um."""
    v, D, t = 6.0, 0.1, 3.0
    sim = target.setup(target.TargetScene(
        layers=[dict(name="flyer", material="diamond", thickness_um=30, velocity_kms=v),
                dict(name="target", material="diamond", thickness_um=70, interface="open")],
        drive="impact", D_um=D, t_end_ns=t))
    ex = exact.elastic_plastic_piston(sim.materials[1], v / 2)
    sim.run(t)
    p = dg.axis_profile(sim.fields(), material=1)
    y_el = dg.front_position(p.y_um, p.u_kms, 0.5 * ex.precursor.u_kms)
    y_pl = dg.front_position(p.y_um, p.u_kms, 0.5 * (ex.precursor.u_kms + v / 2))
    y_contact = 30 + 0.5 * v * t
    assert (y_el - 30) / t == pytest.approx(ex.precursor.V_kms, rel=0.02)
    assert (y_pl - 30) / t == pytest.approx(ex.plastic.V_kms, rel=0.02)
    gap = y_el - y_pl
    for lo, hi, wave in ((y_pl + 0.3 * gap, y_pl + 0.7 * gap, ex.precursor),
                         (y_contact + 0.3 * (y_pl - y_contact), y_contact + 0.7 * (y_pl - y_contact), ex.plastic)):
        assert dg.window_mean(p.y_um, p.u_kms, lo, hi) == pytest.approx(wave.u_kms, rel=0.01)
        assert dg.window_mean(p.y_um, p.P_GPa, lo, hi) == pytest.approx(wave.P_GPa, rel=0.01)


def _laser_target(geometry: str, D: float, **kw) -> target.TargetScene:
    """The paper's ablator on hydrodynamic diamond as a laser target: 25 um polystyrene on 150 um
    of diamond at 6e12 W/cm^2 (2D: out to 300 um from the spot axis, the paper's slab: planar
    600 um wide, rz a radius of 300 um)."""
    wide = {"1d": {}, "planar": dict(width_um=600.0), "rz": dict(width_um=300.0)}[geometry]
    return target.TargetScene(layers=[dict(name="ablator", material="polystyrene", thickness_um=25.0),
                                      dict(name="sample", material="diamond", thickness_um=150.0)],
                              geometry=geometry, drive="laser", laser=dict(intensity_W_cm2=6e12), D_um=D,
                              **{"strength": False, **wide, **kw})


def test_the_laser_drive_reproduces_the_shipped_ablator_profile(f64):
    """The laser drive is the ablator model that made the shipped v_P tables: on the paper's
    ablator (1D, D = 0.1 um everywhere; the table was made with 0.1 um in the ablator, 0.2 um in
    the diamond) the ablator-diamond interface follows the table's 6e12 W/cm^2 profile: the
    arrival within 0.01 ns and the velocity within 1.5 % of the peak from 1.9 to 8 ns (measured:
    0.0005 ns and 0.43 %; at D = 0.2 the peak is 3 % high). Not an independent check of the drive, which was calibrated on the 1D
    column's 10 ns state and vanishing time: it checks that a target's laser drive is that
    calibrated drive, with the solver options it was made with (LASER_OPTIONS)."""
    from tishock import ablator, io
    from tishock.scenarios.ablator import interface_pair, pair_velocity_kms

    sim = target.setup(_laser_target("1d", 0.1, t_end_ns=8.0))
    assert (sim.options.continuity, sim.options.integrator) == ("contact", "heun")
    pair = interface_pair(sim)
    t, v = [], []
    for k in range(1, 401):
        sim.run(0.02 * k)
        t.append(sim.t_ns)
        v.append(pair_velocity_kms(sim, pair))
    t, v = np.array(t), np.array(v)
    ref = ablator.interface_velocity_kms(io.load_profiles(ablator.SHIPPED_TABLE), t, 6e12)
    assert abs(ablator.arrival_time_ns(t, v) - ablator.arrival_time_ns(t, ref)) < 0.01
    late = t >= 1.9
    assert np.max(np.abs(v[late] - ref[late])) < 0.015 * np.max(ref)


@pytest.mark.parametrize("geometry", ["planar", "rz"])
def test_the_laser_drive_pushes_each_column_with_its_spots_ablation_pressure(f64, geometry):
    """Across the spot every piston column pushes with P(t, I(r)) of its own distance r from the
    axis (the super-Gaussian spot, tishock.ablator.spot_intensity, and the calibrated ablation
    pressure, scenarios.ablator.AblationPressure), and moves with the ablator's face particle of
    its own column (its probe); the ablator cavitates and has no strength."""
    from tishock.ablator import lindl_pressure_GPa
    from tishock.scenarios.ablator import AblationPressure

    scene = _laser_target(geometry, 5.0, t_end_ns=1.0, strength=True)
    sim = target.setup(scene)
    D, drive = 5.0, sim.drive
    r = (np.arange(60) + 0.5) * D  # the 60 columns of the 300 um half slab (planar) or radius (rz)
    t = drive.t0_ns + drive.dt_ns * np.arange(drive.values.shape[1])
    I = 6e12 * np.exp(-(r ** 2 / (2 * 125.0 ** 2)) ** 3)
    expected = np.stack([AblationPressure().pressure_GPa(t, i) for i in I])
    assert drive.mode == "pressure" and drive.values.shape[0] == 60
    assert np.allclose(drive.values, expected, rtol=1e-12, atol=0)
    assert drive.values[0].max() == pytest.approx(0.6 * lindl_pressure_GPa(6e12), rel=1e-6)
    f = sim.fields()
    probes = np.asarray(drive.probe)
    assert np.allclose(f["x"][probes, 0], r) and np.all(f["mat"][probes] == 0) and np.all(f["drive"][probes] < 0)
    assert np.allclose(f["x"][probes, 1], 0.5 * D)  # the ablator's face row
    piston = f["drive"] >= 0
    assert np.array_equal(f["drive"][piston], np.rint(f["x"][piston, 0] / D - 0.5).astype(int))
    ablator_material = sim.materials[0]
    assert ablator_material.P_min_GPa == 0.0 and not ablator_material.has_strength
    assert sim.materials[1].has_strength  # the sample keeps its own


@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "the pressure drive delivers more impulse than its pressure: int P dt x area is what a face "
    "pushed at P(t) receives, and the piston's books read 1.27 / 1.24 of it in 1D (D = 1 / 0.5) and "
    "1.15 / 1.13 in a planar slab, at 20 GPa ramped over 1 ns into polystyrene (100 GPa: up to "
    "1.44): the wall pairs' traction -P summed over a compressed face against the rigid piston "
    "lattice is not P per area (docs/targets.md, 'Not yet')"))
@pytest.mark.parametrize("geometry", ["1d", "planar"])
def test_a_pressure_drive_delivers_the_impulse_of_its_pressure(f64, geometry):
    """A pressure drive P(t) (0 to 20 GPa over 1 ns, then held) on 30 um of polystyrene (D = 0.5,
    hydrodynamic; planar: 100 um wide, its half about the axis), under the options the laser and
    ablator scenes push with ("contact", Heun): by 2 ns the piston has given the layer
    int P dt x area within 1 % (the books' piston impulse). Under the defaults
    ("average", midpoint) the error is smaller (1.095 in 1D, 0.990 planar)."""
    P0, ramp, t = 20.0, 1.0, 2.0
    sim = hydro_target([dict(name="a", material="polystyrene", thickness_um=30)], drive="pressure",
                       drive_t_ns=(0.0, ramp), drive_values=(0.0, P0), D_um=0.5, t_end_ns=t,
                       geometry=geometry, width_um=100.0 if geometry == "planar" else None,
                       **target.LASER_OPTIONS)
    sim.run(t)
    books = sim.energy_books()
    area = 50.0 if geometry == "planar" else 1.0  # um (the half width) x unit depth; 1D: per unit area
    assert books["piston_impulse"][-1] == pytest.approx(P0 * (t - 0.5 * ramp) * area, rel=0.01)


@pytest.mark.parametrize("geometry", ["1d", "planar"])
def test_a_pressure_drives_books_hold_the_layers_momentum(f64, geometry):
    """The same drive as above, at D = 1: whatever impulse the piston gives, the books hold it.
    The layer's momentum along the axis equals the booked piston impulse to round-off (measured
    9e-15 in 1D). Across the axis the half slab's symmetry plane takes momentum, so only the
    axis component is compared."""
    sim = hydro_target([dict(name="a", material="polystyrene", thickness_um=30)], drive="pressure",
                       drive_t_ns=(0.0, 1.0), drive_values=(0.0, 20.0), D_um=1.0, t_end_ns=2.0,
                       geometry=geometry, width_um=100.0 if geometry == "planar" else None, **target.LASER_OPTIONS)
    sim.run(2.0)
    books = sim.energy_books()
    assert books["piston_impulse"][-1] > 0
    assert books["momentum"][-1] == pytest.approx(books["piston_impulse"][-1], rel=1e-9)


@pytest.mark.parametrize("change, message", [
    (dict(drive="laser"), "laser=None is not allowed; it must be a [scene.laser] table with drive 'laser'"),
    (dict(laser=dict(intensity_W_cm2=1e12)), "with drive 'laser', and only then"),
    (dict(drive="laser", laser=dict(R0_um=100.0)), "laser: the laser drive needs intensity_W_cm2"),
    (dict(drive="laser", laser=dict(intensity_W_cm2=-1.0)), "laser.intensity_W_cm2=-1.0 is not allowed"),
    (dict(drive="laser", laser=dict(intensity_W_cm2=1e12, spot="round")), "unknown key 'spot'"),
    (dict(drive="laser", laser=dict(intensity_W_cm2=1e12, pressure=dict(calibration=0.0))),
     "laser.pressure: AblationPressure.calibration=0.0 is not allowed"),
    (dict(drive="laser", laser=dict(intensity_W_cm2=1e12, pressure=dict(gain=2.0))), "unknown key 'gain'"),
    (dict(drive="laser", laser=dict(intensity_W_cm2=1e12), rear="wall"), "rear='wall' is not allowed"),
])
def test_a_bad_laser_drive_is_refused_by_name(change, message):
    base = dict(layers=[dict(material="polystyrene", thickness_um=25), dict(material=AL, thickness_um=10)], D_um=1.0)
    with pytest.raises(ValueError) as err:
        target.TargetScene(**{**base, **change})
    assert message in str(err.value)


def test_the_wave_table_drops_fronts_that_have_left_the_sample_layer(f64, tmp_path, tishock):
    """A 1 km/s piston shock (hydrodynamic, Us = 6.7 km/s) crosses a 10 um aluminium sample into
    a LiF window by 1.5 ns: at 1 ns the wave table has the shock inside the sample at the
    Hugoniot state; at 3 ns it has no front in the sample (it would otherwise read one at the
    interface, across the two materials), and the report says that there is none."""
    code, _, err = _run_1d_piston_target(tishock, tmp_path, 1.0, 0.25, 'output_times_ns = [1.0, 3.0]\nsample = "sample"\n',
                                         [("sample", "aluminium", 10.0), ("window", "lif", 40.0)])
    assert code == 0, err
    waves = {w["t_ns"]: w for w in json.loads((tmp_path / "run" / "summary.json").read_text())["waves"]}
    shock = waves[1.0]["plastic"]
    assert shock is not None and 0.0 < shock["y_um"] < 10.0 and shock["u_kms"] == pytest.approx(1.0, rel=0.01)
    assert waves[3.0]["plastic"] is None and waves[3.0]["elastic"] is None
    code, out, _ = tishock("report", tmp_path / "run")
    assert code == 0 and "t =   3.0 ns: no front in the sample: the waves have left it" in out


def _run_1d_piston_target(tishock, tmp_path, v_kms: float, D_um: float, extra: str, layers):
    """`tishock run target` on a 1D hydrodynamic target of (name, material, thickness_um) layers
    driven by a v_kms piston to 3 ns, written into tmp_path/run: (exit code, stdout, stderr)."""
    scene = tmp_path / "target.toml"
    scene.write_text(f'[scene]\ngeometry = "1d"\ndrive = "velocity"\ndrive_values = [{v_kms}]\nD_um = {D_um}\n'
                     f't_end_ns = 3.0\nstrength = false\n{extra}'
                     + "".join(f'[[scene.layers]]\nname = "{name}"\nmaterial = "{mat}"\nthickness_um = {d}\n'
                               for name, mat, d in layers))
    return tishock("run", "target", scene, "--out", tmp_path / "run", "--no-render")

"""The axisymmetric (r, z) geometry (tishock.kernels.sph, PHYSICS.md section 10) against exact
answers: a uniform stress at rest, homologous radial expansion (below and past yield), Noh's
implosion (cylindrical and spherical), Sedov's spherical blast, the 1D diamond two-wave states in
a wide rz slab, and the checks that refuse what rz cannot take."""

import math

import numpy as np
import pytest

from helpers import run_two_wave
from tishock import diagnostics as dg
from tishock import exact, io
from tishock import materials as M
from tishock.eos import IdealGas
from tishock.materials import Material, Strength
from tishock.particles import ParticleSet
from tishock.scenarios import piston
from tishock.simulation import PistonDrive, Simulation, SolverOptions

ALUMINIUM = M.get("aluminium").with_spall(None)  # the expansion pulls: past its spall strength it would fail


def rz_lattice(nr: int, nz: int, D: float, rho: float, e: float = 0.0, z0: float = 0.0) -> ParticleSet:
    """Rings on the square lattice r = (i + 1/2) D, z = z0 + (k + 1/2) D."""
    return ParticleSet.lattice(2, [0.0, z0], [nr, nz], D, rho, e).as_rings()


def test_a_uniform_stress_stays_at_rest_axis_rows_included(f64):
    """sigma_rr = sigma_tt (the only uniform stress in equilibrium in rz: (sigma_rr - sigma_tt)/r
    and sigma_rz/r must vanish), with a deviator S_zz = -2 S_rr: no particle away from the free
    z faces accelerates, the two rows at the axis and the rows at the outer wall included."""
    mat = ALUMINIUM.with_strength(Strength(Y_GPa=10.0, G_GPa=27.6))
    D, nr, nz = 1.0, 12, 30
    rho = 1.01 * mat.rho0
    sim = Simulation(rz_lattice(nr, nz, D, rho), [mat], options=SolverOptions(skip_at_rest=False),
                     geometry="rz", mirror_x_um=(0.0, nr * D))
    s = 0.5  # GPa
    sim.state.upload({"S": np.tile([s, -2.0 * s, 0.0], (sim.n, 1))})
    sim._evaluate(0.0)
    f = sim.state.download(["x", "dU", "de", "theta_dot", "P"])
    sig_scale = float(np.max(f["P"])) + 3 * s
    interior = np.abs(f["x"][:, 1] - 0.5 * nz * D) < 0.5 * nz * D - 3 * 2.4 * D  # three supports from the faces
    assert np.sum(interior & (f["x"][:, 0] < 2 * D)) >= 2 * 15  # the two axis rows are among them
    a_scale = sig_scale / (rho * D)
    assert np.max(np.abs(f["dU"][interior])) < 1e-12 * a_scale
    assert np.max(np.abs(f["de"][interior])) == 0.0 and np.max(np.abs(f["theta_dot"][interior])) == 0.0


def _homologous_expansion(mat: Material, a_per_ns: float, t_end_ns: float, D: float = 1.0, nr: int = 16, nz: int = 12):
    """Every ring moving at U_r = a r0 (held: the velocities and their rates are reset after each
    step), r = r0 (1 + a t): the fields at t_end."""
    p = rz_lattice(nr, nz, D, mat.rho0, mat.eos.e_ref)
    U = np.stack([a_per_ns * p.x[:, 0], np.zeros(p.n)], axis=1)
    p.U = U
    sim = Simulation(p, [mat], options=SolverOptions(skip_at_rest=False), geometry="rz")
    U_held = sim.state.download(["U"])["U"]
    held = {"U": U_held, "dU": np.zeros_like(U_held)}  # (the midpoint rule's predictor reads the last dU)
    sim.state.upload(held)
    while sim.t_ns < t_end_ns * (1 - 1e-12):
        sim.step(dt_max_ns=min(0.02, t_end_ns - sim.t_ns))
        sim.state.upload(held)
    return sim.fields(), U_held


@pytest.mark.parametrize("where", ["elastic", "plastic"])
def test_homologous_radial_expansion(f64, where):
    """rho = rho0/(1 + a t)^2 everywhere (axis rows and free faces included: the B-corrected
    velocity gradient is exact for a linear field); below yield with a constant G,
    S_rr = S_tt = (2/3) G ln(1 + a t), S_zz = -(4/3) G ln(1 + a t), S_rz = 0; past yield the von
    Mises invariant with S_tt in it, sqrt(3/2 (S_rr^2 + S_zz^2 + S_tt^2 + 2 S_rz^2)), is Y."""
    Y = 1e4 if where == "elastic" else 0.29
    G = 27.6
    mat = ALUMINIUM.with_strength(Strength(Y_GPa=Y, G_GPa=G))
    a, t_end = 0.02, 2.0
    f, U = _homologous_expansion(mat, a, t_end)
    growth = 1.0 + a * t_end
    assert np.allclose(f["rho"], mat.rho0 / growth ** 2, rtol=1e-7)  # measured 1.0e-9 (the midpoint rule's time error)
    assert np.allclose(f["x"][:, 0], U[:, 0] / a * growth, rtol=1e-12)
    S = f["S"]
    S_tt = -(S[:, 0] + S[:, 1])
    if where == "elastic":
        strain = math.log(growth)
        assert np.allclose(S[:, 0], 2 / 3 * G * strain, rtol=1e-6)  # measured 1.3e-8 for each component
        assert np.allclose(S_tt, 2 / 3 * G * strain, rtol=1e-6)
        assert np.allclose(S[:, 1], -4 / 3 * G * strain, rtol=1e-6)
        assert np.max(np.abs(S[:, 2])) < 1e-9 * G * strain
    else:
        sigma_e = np.sqrt(1.5 * (S[:, 0] ** 2 + S[:, 1] ** 2 + S_tt ** 2 + 2 * S[:, 2] ** 2))
        assert np.allclose(sigma_e, Y, rtol=1e-9)
        assert np.allclose(S[:, 0], S_tt, rtol=1e-9)  # the flow keeps S_rr = S_tt


def test_diamond_two_waves_in_an_rz_slab_equal_the_1d_states(f64):
    """The 1D diamond two-wave case (3 km/s piston along z) in an rz slab of 16 columns out to a
    frictionless rigid wall (uniaxial strain at every r, the 1D answer): the exact elastic and
    plastic states and speeds within the 2D lattice's 1 % (tests/test_strength.py; measured: u1
    +0.54, P1 +0.45, V1 +0.29, rho2 -0.11, P2 -0.60, V2 +0.54 %, the planar slab's own numbers), the
    same fronts at every r (the rows at the axis included) and no radial motion beyond round-off."""
    u_p, D = 3.0, 0.2
    mat = M.get("diamond")
    ex = exact.elastic_plastic_piston(mat, u_p)
    sim = piston.setup(mat, u_p_kms=u_p, length_um=70.0, D_um=D, dim=2, strength="material", geometry="rz")
    run = run_two_wave(sim, u_p, ex.precursor.u_kms, 3.0, n_samples=6)
    for got, want in [(run.precursor["u_kms"], ex.precursor.u_kms), (run.precursor["P_GPa"], ex.precursor.P_GPa),
                      (run.V_elastic_kms, ex.precursor.V_kms), (run.plastic["rho_gcc"], ex.plastic.rho_gcc),
                      (run.plastic["P_GPa"], ex.plastic.P_GPa), (run.V_plastic_kms, ex.plastic.V_kms)]:
        assert got == pytest.approx(want, rel=0.01)
    f = sim.fields()
    fronts = []
    for r0 in np.arange(0.0, 16 * D, 2 * D):
        col = dg.axis_profile(f, (r0, r0 + 2 * D - 1e-9))
        fronts.append(dg.front_position(col.y_um, col.u_kms, 0.5 * (ex.precursor.u_kms + u_p)))
    assert np.ptp(fronts) < 1e-6 * D  # measured 0
    assert np.max(np.abs(f["U"][f["drive"] < 0, 0])) < 1e-10 * u_p  # measured 1.4e-14 km/s: round-off


NOH_GAMMA = 5.0 / 3.0


def _noh(shape: str, D: float, t_end: float = 0.6):
    """Noh's implosion (gamma 5/3, rho0 1, u0 = 1 towards the axis or the centre, P0 1e-4 for a
    finite first time step) in the half plane r in [0, 1], z in [-1, 1], with the two-shock
    impedance (the acoustic one lets the cold gas stream through the shock): "planar" (x towards
    the plane x = 0, a planar run), "cylindrical" (r towards the axis) or "spherical" (the disc
    r^2 + z^2 < 1, towards the centre). Returns the fields at t_end and the exact post-shock
    (rho, P) = (4^k, 4^k/3), k = 1, 2, 3."""
    gas = Material("noh", IdealGas(gamma=NOH_GAMMA, rho0=1.0), None)
    e0 = 1e-4 / (NOH_GAMMA - 1.0)
    n = int(round(1.0 / D))
    p = ParticleSet.lattice(2, [0.0, -1.0], [n, 2 * n], D, 1.0, e0)
    if shape == "spherical":
        keep = np.hypot(p.x[:, 0], p.x[:, 1]) < 1.0
        p = ParticleSet(2, p.x[keep], p.U[keep], p.rho[keep], p.e[keep], p.mass[keep], p.mat[keep], p.drive[keep])
        p.U = -p.x / np.hypot(p.x[:, 0], p.x[:, 1])[:, None]
    else:
        p.U[:, 0] = -1.0
    options = SolverOptions(skip_at_rest=False, shock_impedance=True)
    if shape == "planar":
        sim = Simulation(p, [gas], options=options, mirror_x_um=(0.0, math.inf))
    else:
        sim = Simulation(p.as_rings(), [gas], options=options, geometry="rz")
    while sim.t_ns < t_end * (1 - 1e-12):
        sim.step(dt_max_ns=min(0.1 * D, t_end - sim.t_ns))  # the cold gas's CFL step is no limit on its motion
    k = {"planar": 1, "cylindrical": 2, "spherical": 3}[shape]
    return sim.fields(), (4.0 ** k, 4.0 ** k / 3.0)


@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="the post-shock plateau overshoots at D = 0.04 (t = 0.6, r in [0.05, 0.15]): rho / P +21 / +22 % "
                          "planar, +15 / +8 % cylindrical, +72 / +80 % spherical (docs/rz.md)")
@pytest.mark.parametrize("shape", ["planar", "cylindrical", "spherical"])
def test_noh_plateau(f64, shape):
    """Noh's plateau behind the shock (at r = t/3 = 0.2) within 5 % of 4^k and 4^k/3, away from the
    axis's wall heating (0.05 < r < 0.15) and, cylindrical, from the z ends' release (|z| < 0.3)."""
    f, (rho_exact, P_exact) = _noh(shape, 0.04)
    x = f["x"]
    R = np.hypot(x[:, 0], x[:, 1]) if shape == "spherical" else x[:, 0]
    window = (R > 0.05) & (R < 0.15) & (np.abs(x[:, 1]) < 0.3 if shape != "spherical" else True)
    assert np.median(f["rho"][window]) == pytest.approx(rho_exact, rel=0.05)
    assert np.median(f["P"][window]) == pytest.approx(P_exact, rel=0.05)


def test_noh_fronts_and_the_converging_flow_ahead_of_the_shock(f64):
    """What the rz scheme does get right in Noh's cylindrical implosion at D = 0.04: the gas ahead
    of the shock compresses as rho = 1 + t/r (the hoop term alone: measured +-1 % at r = 0.3-0.4,
    t = 0.6) and the shock stands at r = t/3 = 0.2 within 1.5 D."""
    f, (rho_exact, _) = _noh("cylindrical", 0.04)
    x = f["x"]
    mid = np.abs(x[:, 1]) < 0.3
    ahead = mid & (x[:, 0] > 0.3) & (x[:, 0] < 0.4)
    assert np.allclose(f["rho"][ahead], 1.0 + 0.6 / x[ahead, 0], rtol=0.02)
    shocked = mid & (f["rho"] > 0.5 * (rho_exact + 1.0 + 0.6 / 0.2))
    assert np.max(x[shocked, 0]) == pytest.approx(0.2, abs=1.5 * 0.04)


def test_rz_refuses_what_it_cannot_take(f64):
    """rz needs 2D, particles off the axis, the axis as the first plane and no periodic x; each
    refusal names the field and the value."""
    mat = M.get("diamond")
    p = rz_lattice(4, 4, 1.0, mat.rho0)
    with pytest.raises(ValueError, match="periodic_x_um"):
        Simulation(p, [mat], geometry="rz", periodic_x_um=4.0)
    with pytest.raises(ValueError, match=r"mirror_x_um=\(1.0, 4.0\) must start at the axis"):
        Simulation(p, [mat], geometry="rz", mirror_x_um=(1.0, 4.0))
    with pytest.raises(ValueError, match="geometry='cylinder' is not allowed"):
        Simulation(p, [mat], geometry="cylinder")
    flat = ParticleSet.lattice(2, [-1.0, 0.0], [4, 4], 1.0, mat.rho0)
    with pytest.raises(ValueError, match="off the axis"):
        Simulation(flat, [mat], geometry="rz")
    with pytest.raises(ValueError, match="only allowed in 2D"):
        Simulation(ParticleSet.lattice(1, [0.0], [8], 1.0, mat.rho0), [mat], geometry="rz")
    from tishock.scenarios.diamond import DiamondScene
    with pytest.raises(ValueError, match="geometry='rz' is not allowed"):
        DiamondScene(dim=1, geometry="rz")
    with pytest.raises(ValueError, match="geometry='rz' is not allowed"):
        DiamondScene(dim=2, geometry="rz", half_slab=False)
    gmg = M.get("diamond_gmg")
    with pytest.raises(ValueError, match="shock_impedance=True needs each material's Hugoniot slope"):
        Simulation(ParticleSet.lattice(1, [0.0], [8], 0.1, gmg.rho0), [gmg], options=SolverOptions(shock_impedance=True))


def test_the_round_spot_run_and_its_report(tmp_path, tishock):
    """`tishock run diamond-2d --geometry rz` at D = 4 against the planar run at the same D: the
    same axis states until the spot edge's release reaches the axis (3 and 5 ns, within 0.5 %;
    measured equal to the printed digits), then the round spot's release, converging on the
    axis, ends the plastic front sooner (measured at D = 4 / 2: 10.55 ns against 11.65 / 11.55);
    summary.json, manifest.json, the VTU frames and the report name the geometry, the frames hold
    both halves and the renders exist (mirrored about the axis)."""
    import json

    summaries = {}
    for geometry in ("rz", "planar"):
        out = tmp_path / geometry
        extra = [] if geometry == "rz" else ["--no-render"]
        code, _, err = tishock("run", "diamond-2d", "--D-um", "4", "--geometry", geometry, "--out", out, *extra)
        assert code == 0, err
        summaries[geometry] = json.loads((out / "summary.json").read_text())
        assert summaries[geometry]["geometry"] == geometry
        assert json.loads((out / "manifest.json").read_text())["geometry"] == geometry
        frame = out / "frames" / "frame_0000.vtu"
        assert io.frame_geometry(frame) == geometry  # the VTU frames say it too
        x = io.read_frame(frame, images=True)[0][:, 0]  # and hold the whole cross-section, about
        plane = io.mirror_plane_x_um(out)  # the axis (rz) or the spot's centre (the half slab)
        assert plane == (0.0 if geometry == "rz" else pytest.approx(315.0, abs=4.0))
        assert x.min() == pytest.approx(2 * plane - x.max()) and x.min() < plane < x.max()
    code, out, _ = tishock("report", tmp_path / "rz")
    assert code == 0 and "rz (round spot)" in out
    assert (tmp_path / "rz" / "renders" / "theta_dot_per_ns_0004.png").exists()
    rz, planar = (summaries[g]["waves"] for g in ("rz", "planar"))
    for a, b in zip(rz[:2], planar[:2]):
        for q in ("u_kms", "rho_gcc", "P_GPa"):
            assert a["plastic"][q] == pytest.approx(b["plastic"][q], rel=0.005)
    assert summaries["rz"]["plastic_vanishes_ns"] < summaries["planar"]["plastic_vanishes_ns"]


SEDOV_GAMMA, SEDOV_E0 = 1.4, 0.851072  # the blast energy that puts the spherical shock at r = 1 at t = 1


def _sedov(D: float, t_end: float):
    """Sedov's spherical blast in rz: gamma 1.4, rho 1, a cold gas (e = 1e-6), E0 = 0.851072
    deposited in the rings within 2 D of the centre, in r in [0, 1.2], z in [-1.2, 1.2], with the
    two-shock impedance. Returns the fields at t_end and the energy books (start, end)."""
    gas = Material("sedov", IdealGas(gamma=SEDOV_GAMMA, rho0=1.0), None)
    n = int(round(1.2 / D))
    p = ParticleSet.lattice(2, [0.0, -1.2], [n, 2 * n], D, 1.0, 1e-6).as_rings()
    hot = np.hypot(p.x[:, 0], p.x[:, 1]) < 2.01 * D
    p.e[hot] = SEDOV_E0 / np.sum(p.mass[hot])
    sim = Simulation(p, [gas], options=SolverOptions(skip_at_rest=False, shock_impedance=True), geometry="rz")
    start = sim.energy_books()["energy"]
    while sim.t_ns < t_end * (1 - 1e-12):
        sim.step(dt_max_ns=t_end - sim.t_ns)
    return sim.fields(), start, sim.energy_books()["energy"]


@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="D = 0.05, t = 0.5: the shell's density peak stands at r = 0.61 against 0.758 (-20 %) and "
                          "reaches 3.6 of 6; the area-weighted form loses 27 % of the blast's energy (the planar line "
                          "blast conserves it and is 25 % short too: the hot core keeps its energy; docs/rz.md)")
def test_sedov_blast_in_rz(f64):
    """Sedov's blast: the shock at R = 1.033 (E0 t^2/rho)^(1/5) (0.758 at t = 0.5) within 2 %, read
    as the radius of the shell's density peak (the median density in shells of 0.02), the peak at
    least 60 % of the strong shock's 6 at this resolution, the energy conserved within 1 %."""
    f, E_start, E_end = _sedov(0.05, 0.5)
    R = np.hypot(f["x"][:, 0], f["x"][:, 1])
    edges = np.arange(0.0, 1.2, 0.02)
    k = np.digitize(R, edges)
    med = np.array([np.median(f["rho"][k == i]) if np.any(k == i) else 0.0 for i in range(1, len(edges))])
    i = int(np.argmax(med))
    R_exact = 1.033 * (SEDOV_E0 * 0.5 ** 2) ** 0.2
    assert 0.5 * (edges[i] + edges[i + 1]) == pytest.approx(R_exact, rel=0.02)
    assert med[i] > 0.6 * (SEDOV_GAMMA + 1) / (SEDOV_GAMMA - 1)
    assert E_end == pytest.approx(E_start, rel=0.01)


@pytest.mark.parametrize("mode", ["velocity", "pressure"])
def test_a_lateral_drive_is_the_shock_axis_drive_turned(f64, mode):
    """PistonDrive.lateral pushes along x: a planar block of aluminium with strength driven along
    x (its columns rows of one y) against the same block turned by 90 degrees and driven along y,
    by a velocity (1 km/s) or a pressure (10 GPa) drive, stick face, free sides: after 40 steps
    every particle's state is the turned one's to round-off (the pair sums run in another order;
    measured: x, U and S within 5e-15, P within 4e-13 of itself; the test allows 1e-9)."""
    mat = ALUMINIUM.with_strength(Strength(Y_GPa=0.3, G_GPa=27.6))
    D, n_along, n_across, rows = 1.0, 24, 10, 3
    runs = {}
    for lateral in (False, True):
        sample = ParticleSet.lattice(2, [0.0, 0.0], [n_across, n_along], D, mat.rho0, mat.eos.e_ref)
        wall = ParticleSet.lattice(2, [0.0, -rows * D], [n_across, rows], D, mat.rho0, mat.eos.e_ref, drive="column")
        parts = ParticleSet.concat(wall, sample)
        probe = tuple(wall.n + np.flatnonzero(np.isclose(sample.x[:, 1], 0.5 * D)))
        if lateral:  # (x, y) -> (y, x): the same block, pushed along x
            parts.x = parts.x[:, ::-1].copy()
        value = 1.0 if mode == "velocity" else 10.0
        drive = PistonDrive(values=np.full((n_across, 2), value), mode=mode, probe=probe, lateral=lateral)
        sim = Simulation(parts, [mat], drive, SolverOptions(skip_at_rest=False))
        for _ in range(40):
            sim.step()
        f = sim.fields()
        runs[lateral] = {k: np.asarray(v) for k, v in f.items()}
    a, b = runs[False], runs[True]
    # the turned run's particle nearest each particle (the stored orders differ)
    match = np.argmin(np.hypot(*(b["x"][None, :, ::-1] - a["x"][:, None, :]).transpose(2, 0, 1)), axis=1)
    assert len(set(match)) == len(match)
    b = {k: v[match] for k, v in b.items()}
    assert np.allclose(b["x"][:, ::-1], a["x"], rtol=0, atol=1e-9 * D)
    assert np.allclose(b["U"][:, ::-1], a["U"], rtol=0, atol=1e-9 * value)
    assert np.max(np.abs(a["U"][:, 1])) > 0.1  # the wave has run into the block
    for key in ("rho", "P", "e"):
        assert np.allclose(b[key], a[key], rtol=1e-9, atol=1e-12), key
    assert np.allclose(b["S"][:, [1, 0, 2]], a["S"], rtol=0, atol=1e-9 * float(np.max(np.abs(a["S"]))))


def _lame(D: float, ramp_ns: float = 100.0, a: float = 10.0, b: float = 30.0, length: float = 100.0,
          p_GPa: float = 0.2):
    """Lame's thick-walled cylinder in rz: an elastic aluminium tube (bore a, outer radius b, open
    ends, length 100 um), its bore pushed by a lateral pressure drive (three rows of piston rings
    inside it, each row of one z a column) ramped as (1 - cos(pi t / T)) / 2 to p over T = 100 ns
    (~4 periods of the tube's breathing mode, ~30 wall transits): the free particles' r, z,
    sigma_rr, sigma_tt at T in the middle third of the length (the ends' release away)."""
    mat = ALUMINIUM.with_strength(Strength(Y_GPa=1e4, G_GPa=27.6))
    rows, nr, nz = 3, int(round((b - a) / D)), int(round(length / D))
    sample = ParticleSet.lattice(2, [a, 0.0], [nr, nz], D, mat.rho0, mat.eos.e_ref)
    bore = ParticleSet.lattice(2, [a - rows * D, 0.0], [rows, nz], D, mat.rho0, mat.eos.e_ref)
    bore.drive = np.round((bore.x[:, 1] - 0.5 * D) / D).astype(np.int64)  # a column per z row
    probe = tuple(bore.n + np.flatnonzero(np.isclose(sample.x[:, 0], a + 0.5 * D)))  # z-major: row k's face
    t = ramp_ns / 50 * np.arange(52)
    P = p_GPa * np.where(t < ramp_ns, 0.5 * (1 - np.cos(np.pi * t / ramp_ns)), 1.0)
    drive = PistonDrive(values=np.tile(P, (nz, 1)), dt_ns=ramp_ns / 50, mode="pressure", probe=probe, lateral=True)
    sim = Simulation(ParticleSet.concat(bore, sample).as_rings(), [mat], drive, SolverOptions(skip_at_rest=False),
                     geometry="rz")
    sim.run(ramp_ns)
    f = sim.fields()
    keep = (f["drive"] < 0) & (np.abs(f["x"][:, 1] - 0.5 * length) < length / 6)
    S, P = f["S"][keep], f["P"][keep]
    return f["x"][keep, 0], -P + S[:, 0], -P - S[:, 0] - S[:, 1]


@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="at D = 1 um sigma_tt reads 11-14 % above Lame's (5-8 % at D = 0.5): the bore's "
                          "traction pushes the face rings at their own radius, a bore at a + D/2; against that bore "
                          "they lie within 1.9 / 2.3 %; the tube also creeps after the ramp (docs/rz.md)")
def test_lames_thick_walled_cylinder(f64):
    """Lame (Timoshenko & Goodier, Theory of Elasticity, section 33): under a bore pressure p, with
    A = p a^2 / (b^2 - a^2), sigma_rr = A (1 - b^2 / r^2) and sigma_tt = A (1 + b^2 / r^2) across
    the wall (open ends or plane strain alike: only sigma_zz differs); within 2 % of p, two
    particle sizes from each face, at D = 1 um (20 rings across the wall)."""
    a, b, p = 10.0, 30.0, 0.2
    r, s_rr, s_tt = _lame(1.0, a=a, b=b, p_GPa=p)
    inside = (r > a + 2.0) & (r < b - 2.0)
    A = p * a * a / (b * b - a * a)
    assert np.max(np.abs(s_rr[inside] - A * (1 - b * b / r[inside] ** 2))) < 0.02 * p
    assert np.max(np.abs(s_tt[inside] - A * (1 + b * b / r[inside] ** 2))) < 0.02 * p

"""Issue 9: every scene, material, profile-table and command-line input is checked before any
particle is built, with an error that names the field as the user wrote it, the value and what is
allowed, and a non-zero exit from the CLI. docs/validation.md lists each case with its message.

No Taichi kernel runs here: the command-line cases start no Taichi runtime (runtime.init is
replaced by a no-op), except the one end-to-end subprocess case."""

import math
import subprocess
import sys

import numpy as np
import pytest

from helpers import HANG_S
from tishock import ablator, io, materials, runtime
from tishock.commands import cli
from tishock.scenarios import diamond
from tishock.scenarios.diamond import DiamondScene
from tishock.simulation import SolverOptions

CFL_MAX = SolverOptions.CFL_MAX[DiamondScene.integrator]  # the default integrator's


def refused(call, *args, **kwargs) -> str:
    """The message of the ValueError that call(*args, **kwargs) must raise."""
    with pytest.raises(ValueError) as err:
        call(*args, **kwargs)
    return str(err.value)


def assert_has(message: str, parts) -> None:
    for part in parts:
        assert part in message, f"{part!r} not in {message!r}"


# ------------------------------------------------------------------------------- scene (Python)

SCENE_CASES = [
    pytest.param(dict(D_um=0.0), ["D_um=0.0", "> 0"], id="D_um=0"),
    pytest.param(dict(D_um=-1.0), ["D_um=-1.0", "> 0"], id="D_um=-1"),
    pytest.param(dict(D_um=20.0), ["D_um=20.0", "at most 1/20 of the sample (10 um)"], id="D_um=20 (1D)"),
    pytest.param(dict(dim=2, D_um=15.0), ["D_um=15.0", "at most 1/20 of the sample (12 um)"], id="D_um=15 (2D)"),
    pytest.param(dict(D_um=math.nan), ["D_um=nan", "> 0"], id="D_um=nan"),
    pytest.param(dict(dim=3), ["dim=3", "1 or 2"], id="dim=3"),
    pytest.param(dict(intensity_W_cm2=0.0), ["intensity_W_cm2=0.0", "a finite number > 0"], id="intensity_W_cm2=0"),
    pytest.param(dict(t_end_ns=-1.0), ["t_end_ns=-1.0", "a finite number > 0"], id="t_end_ns=-1"),
    pytest.param(dict(dim=2, width_um=math.inf), ["width_um=inf", "a finite number > 0"], id="width_um=inf"),
    pytest.param(dict(length_um=0.0), ["length_um=0.0", "a finite number > 0"], id="length_um=0"),
    pytest.param(dict(Y_GPa=-1.0), ["Y_GPa=-1.0", ">= 0"], id="Y_GPa=-1"),
    pytest.param(dict(Y_GPa=math.nan), ["Y_GPa=nan", "a finite number >= 0"], id="Y_GPa=nan"),
    pytest.param(dict(poisson=0.5), ["poisson=0.5", "in (-1, 0.5)"], id="poisson=0.5"),
    pytest.param(dict(poisson=-1.0), ["poisson=-1.0", "in (-1, 0.5)"], id="poisson=-1"),
    pytest.param(dict(poisson=0.6), ["poisson=0.6", "in (-1, 0.5)"], id="poisson=0.6"),
    pytest.param(dict(G_GPa=0.0), ["G_GPa=0.0", "> 0"], id="G_GPa=0"),
    pytest.param(dict(G_GPa=-400.0), ["G_GPa=-400.0", "> 0"], id="G_GPa=-400"),
    pytest.param(dict(eos="sesame"), ["eos='sesame'", "linear_usup, generalized_mg"], id="eos=sesame"),
    pytest.param(dict(interpolation="cubic"), ["interpolation='cubic'", "plain, arrival"], id="interpolation=cubic"),
    pytest.param(dict(cfl=0.0), ["cfl=0.0", f"(0, {CFL_MAX}]"], id="cfl=0"),
    pytest.param(dict(cfl=-0.1), ["cfl=-0.1", f"(0, {CFL_MAX}]"], id="cfl=-0.1"),
    pytest.param(dict(cfl=1.01 * CFL_MAX), [f"cfl={1.01 * CFL_MAX!r}", f"(0, {CFL_MAX}]"], id="cfl=1.01 CFL_MAX"),
    pytest.param(dict(cfl=0.5), ["cfl=0.5", "integrator='midpoint'", f"(0, {CFL_MAX}]"], id="cfl=0.5 (midpoint)"),
    pytest.param(dict(integrator="euler"), ["integrator='euler'", "'heun' or 'midpoint'"], id="integrator=euler"),
    pytest.param(dict(h_factor=3.0), ["h_factor=3.0", "[0.8, 2.5]"], id="h_factor=3"),
    pytest.param(dict(continuity="upwind"), ["continuity='upwind'", "'average' or 'contact'"], id="continuity=upwind"),
    pytest.param(dict(t_end_ns=4.0, output_times_ns=(3.0, 5.0)),
                 ["output_times_ns=[5.0]", "t_end_ns=4.0", "<= the end time"], id="output_times_ns past t_end"),
    pytest.param(dict(output_times_ns=(3.05,)), ["output_times_ns=[3.05]", "multiples of the 0.1 ns"],
                 id="output_times_ns off the grid"),
    pytest.param(dict(output_times_ns=(-1.0, 3.0)), ["output_times_ns=[-1.0]", "> 0 and finite"],
                 id="output_times_ns=-1"),
    pytest.param(dict(gauges_um=(25.0, 250.0)), ["gauges_um=(25.0, 250.0)", "outside the sample [0, 200] um"],
                 id="gauges_um outside"),
    pytest.param(dict(n_piston_rows=2), ["n_piston_rows=2", ">= 3"], id="n_piston_rows=2"),
    pytest.param(dict(spall=True, spall_criterion="mean"),
                 ["spall_criterion='mean'", "one of principal, principal_tensile_mean"], id="spall_criterion=mean"),
    pytest.param(dict(D_um="0.1"), ["D_um='0.1'", "a number"], id="D_um='0.1' (a string)"),
    pytest.param(dict(dim=1.0), ["dim=1.0", "a whole number"], id="dim=1.0"),
    pytest.param(dict(trim="yes"), ["trim='yes'", "true or false"], id="trim='yes'"),
]


@pytest.mark.parametrize("options, parts", SCENE_CASES)
def test_scene_refuses(options, parts):
    assert_has(refused(DiamondScene, **options), parts)


@pytest.mark.parametrize("options", [
    pytest.param(dict(D_um=10.0), id="D_um=10 (1/20 of the 200 um column)"),
    pytest.param(dict(dim=2, D_um=12.0), id="D_um=12 (2D, 1/20 of the 240 um depth)"),
    pytest.param(dict(Y_GPa=0.0, poisson=0.499), id="Y_GPa=0, poisson=0.499"),
    pytest.param(dict(poisson=-0.999), id="poisson=-0.999"),
    pytest.param(dict(cfl=CFL_MAX), id="cfl=CFL_MAX"),
    pytest.param(dict(cfl=SolverOptions.CFL_MAX["heun"], integrator="heun"), id="cfl=CFL_MAX of heun"),
])
def test_scene_limits_are_accepted(options):
    """The edges of every allowed range are allowed, and the scene holds them as given."""
    scene = DiamondScene(**options)
    for name, value in options.items():
        assert getattr(scene, name) == value, name


def test_default_output_times_past_the_end_are_dropped():
    """A short end time drops the default output times past it (it does not refuse them); the
    ones left are the defaults up to the end time."""
    assert DiamondScene(t_end_ns=4.0).output_times_ns == (3.0,)
    assert DiamondScene(t_end_ns=10.0).output_times_ns == (3.0, 5.0, 8.0, 10.0)


# ------------------------------------------------------------------------------ scene (TOML file)

SCENE_FILE_CASES = [
    pytest.param("intensty_W_cm2 = 6e12", ["[scene]: unknown key 'intensty_W_cm2'", "did you mean 'intensity_W_cm2'?"],
                 id="intensty_W_cm2 (a typo)"),
    pytest.param("Y_Gpa = 70.0", ["unknown key 'Y_Gpa'", "did you mean 'Y_GPa'?"], id="Y_Gpa (a typo)"),
    pytest.param("D_um = 0.5\ncfl = 0.9", ["cfl=0.9", f"(0, {CFL_MAX}]"], id="cfl=0.9"),
    pytest.param('D_um = "0.1"', ["D_um='0.1'", "a number"], id="D_um='0.1' (a string)"),
    pytest.param("output_times_ns = 3.0", ["output_times_ns=3.0", "a list of numbers"], id="output_times_ns=3.0"),
    pytest.param("output_times_ns = [3.0, 13.0]", ["output_times_ns=[13.0]", "t_end_ns=12.0", "<= the end time"],
                 id="output_times_ns=[3, 13]"),
    pytest.param('material = "tin"', ["material='tin'", "a table"], id="material='tin'"),
    pytest.param('D_um = 0.5\n[scene.material]\nbase = "steel"',
                 ["scene.material.base='steel' is not known", "aluminium, copper, diamond"], id="material.base=steel"),
    pytest.param('D_um = 0.5\n[scene.material]\nbase = "copper"\nstrenght = {Y_GPa = 0.1}',
                 ["scene.material: unknown key 'strenght'", "did you mean 'strength'?"], id="material.strenght"),
    pytest.param('D_um = 0.5\n[scene.material]\nbase = "copper"\n[scene.material.eos]\nrho = 8.9',
                 ["scene.material.eos: unknown key 'rho'", "did you mean 'rho0'?"], id="material.eos.rho"),
    pytest.param('D_um = 0.5\n[scene.material]\nbase = "copper"\n[scene.material.eos]\nrho0 = -8.9',
                 ["scene.material.eos", "rho0=-8.9", "a finite number > 0"], id="material.eos.rho0=-8.9"),
    pytest.param('D_um = 0.5\n[scene.material]\nbase = "copper"\n[scene.material.eos]\nc0_kms = 0.0',
                 ["scene.material.eos", "c0_kms=0.0", "a finite number > 0"], id="material.eos.c0_kms=0"),
    pytest.param('D_um = 0.5\n[scene.material]\nbase = "copper"\n[scene.material.eos]\nkind = "sesame"',
                 ["scene.material.eos: kind='sesame'", "linear_usup, ideal_gas"], id="material.eos.kind=sesame"),
    pytest.param('D_um = 0.5\n[scene.material]\n[scene.material.eos]\nkind = "linear_usup"\nrho0 = 7.3',
                 ["scene.material.eos: missing key(s) ['c0_kms', 's', 'gamma0']"], id="material.eos incomplete"),
    pytest.param('D_um = 0.5\n[scene.material]\n[scene.material.eos]\nkind = "ideal_gas"\ngamma = 1.0',
                 ["scene.material.eos", "gamma=1.0", "> 1"], id="material.eos.gamma=1"),
    pytest.param('D_um = 0.5\n[scene.material]\nbase = "copper"\n[scene.material.strength]\nY_GPa = 0.1\nG_GPa = 0.0',
                 ["scene.material.strength", "G_GPa=0.0", "> 0"], id="material.strength.G_GPa=0"),
    pytest.param('D_um = 0.5\n[scene.material]\nbase = "copper"\n[scene.material.strength]\nY_GPa = 0.1\npoisson = 0.5',
                 ["scene.material.strength", "poisson=0.5", "(-1, 0.5)"], id="material.strength.poisson=0.5"),
    pytest.param('D_um = 0.5\n[scene.material]\nbase = "copper"\n[scene.material.strength]\nY_GPa = -0.1\nG_GPa = 47.7',
                 ["scene.material.strength", "Y_GPa=-0.1", ">= 0"], id="material.strength.Y_GPa=-0.1"),
    pytest.param("dim = 1\n[run]\nthreads = 2", ["a scene file holds one [scene] table", "['run', 'scene']"],
                 id="[run] table"),
    pytest.param("D_um =", ["not a valid TOML file"], id="TOML syntax"),
]


@pytest.mark.parametrize("body, parts", SCENE_FILE_CASES)
def test_scene_file_refuses(tmp_path, body, parts):
    path = tmp_path / "scene.toml"
    path.write_text(f"[scene]\n{body}\n")
    message = refused(DiamondScene.from_toml, path)
    assert message.startswith(f"{path}: ")
    assert_has(message, parts)


def test_missing_scene_file(tmp_path):
    message = refused(DiamondScene.from_toml, tmp_path / "none.toml")
    assert_has(message, [str(tmp_path / "none.toml"), "cannot be read", "No such file"])


# ------------------------------------------------------------------------ materials (Python API)

MATERIAL_CASES = [
    pytest.param(lambda: materials.LinearUsUp(rho0=0.0, c0_kms=5.0, s=1.4, gamma0=2.0),
                 ["LinearUsUp: rho0=0.0", "> 0"], id="LinearUsUp rho0=0"),
    pytest.param(lambda: materials.LinearUsUp(rho0=2.7, c0_kms=-5.0, s=1.4, gamma0=2.0),
                 ["LinearUsUp: c0_kms=-5.0", "> 0"], id="LinearUsUp c0_kms=-5"),
    pytest.param(lambda: materials.LinearUsUp(rho0=2.7, c0_kms=5.0, s=1.4, gamma0=-1.0),
                 ["LinearUsUp: gamma0=-1.0", ">= 0"], id="LinearUsUp gamma0=-1"),
    pytest.param(lambda: materials.IdealGas(gamma=1.4, rho0=-1.0), ["IdealGas: rho0=-1.0", "> 0"],
                 id="IdealGas rho0=-1"),
    pytest.param(lambda: materials.Strength(Y_GPa=-1.0, poisson=0.2), ["Strength: Y_GPa=-1.0", ">= 0"],
                 id="Strength Y_GPa=-1"),
    pytest.param(lambda: materials.Strength(Y_GPa=1.0, G_GPa=0.0), ["Strength: G_GPa=0.0", "> 0"],
                 id="Strength G_GPa=0"),
    pytest.param(lambda: materials.Strength(Y_GPa=1.0, poisson=-1.0), ["Strength: poisson=-1.0", "(-1, 0.5)"],
                 id="Strength poisson=-1"),
    pytest.param(lambda: materials.Strength(Y_GPa=1.0), ["exactly one of G_GPa", "poisson"],
                 id="Strength without G_GPa or poisson"),
    pytest.param(lambda: materials.get("steel"), ["material='steel' is not known", "copper, diamond"],
                 id="get('steel')"),
]


@pytest.mark.parametrize("make, parts", MATERIAL_CASES)
def test_material_refuses(make, parts):
    assert_has(refused(make), parts)


# ------------------------------------------------------------------------------- profile tables

CSV_HEAD = "intensity_W_cm2,t_ns,v_kms\n"
CSV_GOOD = CSV_HEAD + "1e12,0.0,0.0\n1e12,1.0,2.0\n2e12,0.0,0.0\n2e12,1.0,3.0\n"

PROFILE_CASES = [
    pytest.param("bad.csv", CSV_GOOD.replace("2e12,1.0,3.0", "2e12,0.0,3.0"),
                 ["field t_ns at CSV line 5", "t_ns=0.0 after t_ns=0.0", "strictly increasing"], id="t not increasing"),
    pytest.param("bad.csv", CSV_GOOD.replace("1e12,1.0,2.0", "1e12,nan,2.0"),
                 ["field t_ns at CSV line 3", "value nan", "finite"], id="t_ns=nan"),
    pytest.param("bad.csv", CSV_GOOD.replace("2e12,1.0,3.0", "2e12,1.0,nan"),
                 ["field v_kms at CSV line 5", "value nan", "finite"], id="v_kms=nan"),
    pytest.param("bad.csv", CSV_HEAD + "1e12,0.0,0.0\n1e12,1.0,2.0\n",
                 ["field intensity_W_cm2", "1 profile(s) (1e+12)", "at least two intensities"], id="one intensity"),
    pytest.param("bad.csv", CSV_GOOD.replace("1e12", "0.0"),
                 ["field intensity_W_cm2 at CSV line 2", "value 0.0", "finite and > 0"], id="intensity 0"),
    pytest.param("bad.csv", CSV_GOOD.replace("1e12", "-1e12"),
                 ["field intensity_W_cm2 at CSV line 2", "value -1e+12", "finite and > 0"], id="intensity -1e12"),
    pytest.param("bad.csv", CSV_GOOD + "1e12,2.0,1.0\n",
                 ["field intensity_W_cm2 at CSV line 6", "value 1e+12 appears twice", "distinct"], id="intensity twice"),
    pytest.param("bad.csv", CSV_GOOD.replace("2e12,1.0,3.0\n", ""),
                 ["profile intensity_W_cm2=2e+12", "field t_ns has 1 sample(s)", "at least 2"], id="one sample"),
    pytest.param("bad.csv", CSV_GOOD.replace("intensity_W_cm2,t_ns,v_kms", "intensity_W_cm2,t_ns"),
                 ["CSV line 1", "header 'intensity_W_cm2,t_ns'", "must be intensity_W_cm2,t_ns,v_kms"],
                 id="column missing (header)"),
    pytest.param("bad.csv", CSV_GOOD.replace("2e12,1.0,3.0", "2e12,1.0"),
                 ["CSV line 5", "2 field(s)", "needs 3"], id="column missing (row)"),
    pytest.param("bad.csv", CSV_GOOD.replace("2e12,1.0,3.0", "2e12,1.0,fast"),
                 ["CSV line 5", "field v_kms", "'fast' is not a number"], id="v_kms=fast"),
    pytest.param("bad.csv", "", ["no header line", "intensity_W_cm2,t_ns,v_kms"], id="empty CSV"),
    pytest.param("bad.csv", CSV_HEAD, ["0 profile(s)", "at least two intensities"], id="header only"),
    pytest.param("bad.npz", "", ["not an NPZ archive", "numpy.savez"], id="empty NPZ"),
    pytest.param("bad.txt", CSV_GOOD, ["unknown suffix '.txt'", ".csv, .npz"], id="suffix .txt"),
]


@pytest.mark.parametrize("name, text, parts", PROFILE_CASES)
def test_profile_file_refuses(tmp_path, name, text, parts):
    path = tmp_path / name
    path.write_text(text)
    message = refused(io.load_profiles, path)
    assert message.startswith(str(path))
    assert_has(message, parts)


def test_profile_npz_refuses(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, intensity_W_cm2=[1e12, 2e12], t_ns=[0.0, 1.0])
    assert_has(refused(io.load_profiles, path), [str(path), "field(s) ['v_kms'] missing"])
    np.savez(path, intensity_W_cm2=[1e12, 2e12], t_ns=[0.0, 2.0, 1.0], v_kms=[[0, 1, 2], [0, 2, 2]])
    assert_has(refused(io.load_profiles, path), ["field t_ns at row 0, column 2", "t_ns=1.0 after t_ns=2.0"])


def test_missing_profile_file(tmp_path):
    path = tmp_path / "none.csv"
    assert_has(refused(io.load_profiles, path), [str(path), "no such file", ".csv, .npz"])


# ----------------------------------------------------------------- intensity against the table

@pytest.fixture(scope="module")
def table():
    return DiamondScene().profile_table()


@pytest.mark.parametrize("factor, side", [(0.5, "below"), (2.0, "above")])
def test_intensity_outside_the_table_needs_extrapolate(table, factor, side):
    lo, hi = table.I_range_W_cm2
    I = factor * (lo if side == "below" else hi)
    message = refused(DiamondScene(intensity_W_cm2=I).check_intensity, table)
    assert_has(message, [f"intensity_W_cm2={I:g} is {side}", f"[{lo:g}, {hi:g}] W/cm^2", table.source,
                         "extrapolate=True"])
    DiamondScene(intensity_W_cm2=I, extrapolate=True).check_intensity(table)


def test_intensity_at_the_table_ends_is_accepted(table):
    """The table's own end intensities pass the check without extrapolate (it returns, no error),
    and the drive there is the table's own profile, not an extrapolation (a node of the
    interpolation: weights 0 and 1, round-off only)."""
    for I in table.I_range_W_cm2:
        scene = DiamondScene(intensity_W_cm2=I)
        assert scene.check_intensity(table) is None
        k = int(np.flatnonzero(table.I_W_cm2 == I)[0])
        v = ablator.interface_velocity_kms(table, table.t_ns[k], I, scene.interpolation)
        np.testing.assert_allclose(v, table.v_kms[k], rtol=1e-12, atol=1e-12)


def test_below_the_table_the_drive_is_the_linear_scaling(table):
    """What extrapolate=True gives below the table: tishock.ablator's linear scaling in I (also
    the spot's tails), so the refusal guards the peak intensity only."""
    lo = table.I_range_W_cm2[0]
    t = np.linspace(0.0, 12.0, 121)
    np.testing.assert_allclose(ablator.interface_velocity_kms(table, t, 0.5 * lo),
                               0.5 * ablator.interface_velocity_kms(table, t, lo))


# --------------------------------------------------------------------- no particle is ever built

@pytest.fixture
def no_particles(monkeypatch):
    """Make building particles or a Simulation in the diamond scene fail loudly."""
    def built(*args, **kwargs):
        raise AssertionError("a particle or a Simulation was built")

    monkeypatch.setattr(diamond, "Simulation", built)
    monkeypatch.setattr(diamond.ParticleSet, "lattice", built)


def test_setup_refuses_a_bad_drive_before_any_particle(tmp_path, no_particles, table):
    hi = table.I_range_W_cm2[1]
    assert "is above the profile table" in refused(diamond.setup, DiamondScene(intensity_W_cm2=2 * hi, D_um=1.0))
    assert "is below the profile table" in refused(diamond.setup, DiamondScene(intensity_W_cm2=1e9, D_um=1.0))
    bad = tmp_path / "bad.csv"
    bad.write_text(CSV_HEAD + "1e12,0.0,0.0\n1e12,1.0,2.0\n")
    assert "at least two intensities" in refused(diamond.setup, DiamondScene(profiles=str(bad), D_um=1.0))
    assert "poisson=0.7" in refused(diamond.setup, poisson=0.7)


# ------------------------------------------------------------------------------- command line


@pytest.fixture
def tishock(monkeypatch, capsys):
    """tishock.commands.cli.main in-process, Taichi not started: argv -> (exit code, stderr)."""
    monkeypatch.setattr(runtime, "init", lambda *args, **kwargs: None)

    def run(*argv):
        try:
            code = cli.main([str(a) for a in argv])
        except SystemExit as exit_:  # argparse
            code = exit_.code
        return code, capsys.readouterr().err

    return run


ARGPARSE_CASES = [
    pytest.param(["run", "diamond-1d", "--Y-GPa", "-1"], ["argument --Y-GPa: -1 is not allowed", "a number >= 0"],
                 id="--Y-GPa -1"),
    pytest.param(["run", "diamond-1d", "--D-um", "0"], ["argument --D-um: 0 is not allowed", "a number > 0"],
                 id="--D-um 0"),
    pytest.param(["run", "diamond-1d", "--D-um", "abc"], ["argument --D-um: 'abc' is not a number"], id="--D-um abc"),
    pytest.param(["run", "diamond-1d", "--intensity", "nan"], ["argument --intensity: nan is not allowed"],
                 id="--intensity nan"),
    pytest.param(["run", "diamond-2d", "--t-end-ns", "inf"], ["argument --t-end-ns: inf is not allowed"],
                 id="--t-end-ns inf"),
    pytest.param(["run", "diamond-2d", "--width-um", "-630"], ["argument --width-um: -630 is not allowed"],
                 id="--width-um -630"),
    pytest.param(["run", "diamond-1d", "--eos", "sesame"], ["argument --eos: invalid choice: 'sesame'", "linear_usup"],
                 id="--eos sesame"),
    pytest.param(["run", "diamond-1d", "--interpolation", "cubic"], ["argument --interpolation: invalid choice"],
                 id="--interpolation cubic"),
    pytest.param(["run", "diamond-3d"], ["argument scene: invalid choice: 'diamond-3d'", "diamond-1d"],
                 id="run diamond-3d"),
    pytest.param(["launch"], ["argument command: invalid choice: 'launch'"], id="tishock launch"),
    pytest.param(["run", "piston", "--material", "steel"], ["argument --material: 'steel' is not known", "copper"],
                 id="piston --material steel"),
    pytest.param(["run", "piston", "--u-p-kms", "-4"], ["argument --u-p-kms: -4 is not allowed", "> 0"],
                 id="piston --u-p-kms -4"),
    pytest.param(["run", "sod", "--threads", "0"], ["argument --threads: 0 is not allowed", "a whole number >= 1"],
                 id="--threads 0"),
    pytest.param(["run", "sod", "--arch", "tpu"], ["argument --arch: invalid choice: 'tpu'"], id="--arch tpu"),
]


@pytest.mark.parametrize("argv, parts", ARGPARSE_CASES)
def test_cli_refuses_an_option(tishock, argv, parts):
    code, err = tishock(*argv)
    assert code == 2
    assert_has(err, parts)


def _bad_csv(tmp_path):
    path = tmp_path / "one.csv"
    path.write_text(CSV_HEAD + "1e12,0.0,0.0\n1e12,1.0,2.0\n")
    return path


def _scene(tmp_path, body):
    path = tmp_path / "scene.toml"
    path.write_text(f"[scene]\n{body}\n")
    return path


SCENE_CLI_CASES = [
    pytest.param(lambda tmp: ["diamond-1d", "--D-um", "20"],
                 ["tishock: error: --D-um=20.0 is not allowed", "at most 1/20 of the sample (10 um)"], id="--D-um 20"),
    pytest.param(lambda tmp: ["diamond-2d", "--depth-um", "4"],
                 ["--D-um=0.25 is not allowed", "at most 1/20 of the sample (0.2 um)"], id="2D --depth-um 4"),
    pytest.param(lambda tmp: ["diamond-1d", "--intensity", "2e13"],
                 ["--intensity=2e+13 is above the profile table's range", "pass --extrapolate"], id="--intensity 2e13"),
    pytest.param(lambda tmp: ["diamond-1d", "--intensity", "5e10"],
                 ["--intensity=5e+10 is below the profile table's range", "pass --extrapolate"], id="--intensity 5e10"),
    pytest.param(lambda tmp: ["scene", _scene(tmp, "output_times_ns = [3.0, 5.0]"), "--t-end-ns", "4"],
                 ["output_times_ns=[5.0] lie past t_end_ns=4.0"], id="scene FILE --t-end-ns 4"),
    pytest.param(lambda tmp: ["diamond-1d", "--profiles", _bad_csv(tmp)],
                 ["one.csv: field intensity_W_cm2: 1 profile(s)", "at least two"], id="--profiles with one intensity"),
    pytest.param(lambda tmp: ["diamond-1d", "--profiles", tmp / "none.csv"],
                 ["none.csv: no such file"], id="--profiles missing file"),
    pytest.param(lambda tmp: ["scene", _scene(tmp, "intensty_W_cm2 = 6e12")],
                 ["scene.toml: [scene]: unknown key 'intensty_W_cm2'", "did you mean 'intensity_W_cm2'?"],
                 id="scene FILE with a typo"),
    pytest.param(lambda tmp: ["scene", tmp / "none.toml"], ["none.toml: the scene file cannot be read"],
                 id="scene missing FILE"),
    pytest.param(lambda tmp: ["scene", "scenarios/scenes/diamond_2d_6TW.toml", "--D-um", "50"],
                 ["--D-um=50.0 is not allowed", "(12 um)"], id="scene FILE --D-um 50"),
]


@pytest.mark.parametrize("args, parts", SCENE_CLI_CASES)
def test_cli_refuses_a_scene_before_its_folder(tishock, tmp_path, args, parts):
    out = tmp_path / "run"
    code, err = tishock("run", *args(tmp_path), "--out", out)
    assert code == 2
    assert_has(err, parts)
    assert not out.exists()


def test_cli_refuses_an_existing_run_folder_and_keeps_it(tishock, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    code, err = tishock("run", "diamond-1d", "--out", out)
    assert code == 2
    assert_has(err, [f"--out='{out}' already holds files", "pass --overwrite"])
    assert [p.name for p in out.iterdir()] == ["summary.json"] and (out / "summary.json").read_text() == "{}"


@pytest.mark.parametrize("argv", [["run", "resume", "{out}"], ["run", "diamond-1d", "--resume", "{out}"]],
                         ids=["run resume DIR", "--resume DIR"])
def test_cli_resume_needs_a_checkpoint(tishock, tmp_path, argv):
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    code, err = tishock(*[a.format(out=out) for a in argv])
    assert code == 2
    assert_has(err, [f"resume: {out}/checkpoints/latest.npz does not exist", "nothing to resume"])
    assert [p.name for p in out.iterdir()] == ["summary.json"]


def test_cli_end_to_end_exit_code(tmp_path):
    """The installed command, Taichi started for real: a bad scene file exits 2 with one line."""
    scene = tmp_path / "bad.toml"
    scene.write_text("[scene]\nD_um = 0.5\npoisson = 0.5\n")
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "tishock.commands.cli", "run", "scene", str(scene), "--out", str(out),
                           "--arch", "cpu"], capture_output=True, text=True, timeout=HANG_S)
    assert done.returncode == 2
    assert f"tishock: error: {scene}: poisson=0.5 is not allowed; it must be in (-1, 0.5)" in done.stderr
    assert "Traceback" not in done.stderr and not out.exists()

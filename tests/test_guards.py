"""Issue 9: the loop guard stops a run that goes bad, naming step, time, particle and quantity,
and keeps what was written; a run killed (SIGKILL) in the middle of writing a checkpoint or a
frame keeps its previous files and resumes from its last good checkpoint; the energy books of a
whole diamond run close."""

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from conftest import use_runtime
from helpers import HANG_S, MIDPOINT_BOOKS
from tishock import io
from tishock.io import scene_toml
from tishock.run import CHECKPOINT, SceneRun, prepare_run_dir, resume_scene, run_scene
from tishock.scenarios import diamond
from tishock.simulation import DT_FLOOR_FRACTION, SimulationError

SCENE = dict(dim=1, D_um=0.5, t_end_ns=4.0, output_times_ns=(2.0, 3.0, 4.0))


def _scene_run(tmp_path, name="run"):
    sim = diamond.setup(**SCENE)
    out = prepare_run_dir(tmp_path / name, overwrite=False)
    io.atomic_write_bytes(out / "scene.toml", scene_toml(sim.scene.options).encode())
    return sim, SceneRun(sim, out, log=lambda *a: None)


def _poison_after(sim, t_ns, quantity, value, particle):
    """Make sim.step set `quantity` of `particle` to `value` once t passes t_ns."""
    step = sim.step

    def poisoned(*a, **k):
        if sim.t_ns > t_ns:
            getattr(sim.state, quantity)[particle] = value
        return step(*a, **k)

    sim.step = poisoned


@pytest.fixture(scope="module")
def unpoisoned_summary(tmp_path_factory):
    """The summary of the scene run without interference (made once for the guard tests)."""
    use_runtime("f64")
    return _scene_run(tmp_path_factory.mktemp("guards"), "ref")[1].run(render=False)


@pytest.mark.parametrize("quantity, value, words", [
    ("e", float("nan"), "internal energy e = nan"),
    ("e", -5.0, "internal energy e = -5"),
    ("rho", -1.0, "density rho = -1"),
])
def test_guard_names_step_time_particle_quantity_and_keeps_the_checkpoint(unpoisoned_summary, f64, tmp_path, quantity,
                                                                           value, words):
    sim, job = _scene_run(tmp_path)
    k = sim.n_drive + 40  # a sample particle behind the shock
    _poison_after(sim, 1.45, quantity, value, k)
    with pytest.raises(SimulationError) as err:
        job.run(render=False)
    msg = str(err.value)
    assert "step " in msg and "t = 1.4" in msg and f"particle {k}" in msg and words in msg, msg
    assert "last good checkpoint (t = 1.000 ns)" in msg
    with np.load(job.out / CHECKPOINT) as ck:
        assert float(ck["sim_t_ns"]) == pytest.approx(1.0)
    assert not (job.out / "summary.json").exists()
    # what the run measured until it stopped is written (the fronts every 0.1 ns up to the stop)
    assert "what was measured until then is in fronts.csv, gauges.csv" in msg
    fronts = io.read_fronts(job.out / "fronts.csv")
    assert 1.35 < fronts["t_ns"][-1] <= 1.45 + 1e-9 and len(fronts["t_ns"]) > 10
    # the stop was caused from outside: resumed, the run finishes and matches an unpoisoned run
    resumed = resume_scene(job.out, diamond.setup_file, render=False, log=lambda *a: None)
    assert resumed == unpoisoned_summary


def test_guard_stops_a_collapsing_time_step(f64):
    sim = diamond.setup(**SCENE)
    sim.run(0.5)
    sim.state.e[sim.n_drive + 5] = 1e12  # a particle with an absurd sound speed
    with pytest.raises(SimulationError, match=rf"time step collapsed .* below {DT_FLOOR_FRACTION:g} of the first"):
        sim.step()


def test_guard_reports_a_grid_that_cannot_hold_the_particles(f64):
    sim = diamond.setup(**SCENE)
    sim.state.x[sim.n - 1] = [1e9]  # a particle thrown out of the column
    with pytest.raises(SimulationError, match=r"step 0, t = 0 ns: neighbour grid overflow"):
        sim.step()


KILLER = textwrap.dedent("""
    import os, signal, sys
    from contextlib import contextmanager
    from tishock import io
    from tishock.commands import cli
    target, nth = sys.argv[1], int(sys.argv[2])
    real = io.atomic_path
    seen = []

    @contextmanager
    def dying(path):
        with real(path) as tmp:
            yield tmp
            if str(path).endswith(target):
                seen.append(path)
                if len(seen) == nth:  # half written, then killed before the rename
                    size = os.path.getsize(tmp)
                    with open(tmp, "r+b") as fh:
                        fh.truncate(size // 2)
                    os.kill(os.getpid(), signal.SIGKILL)

    io.atomic_path = dying
    sys.exit(cli.main(sys.argv[3:]))
""")


def _cli_args(out):
    return ["run", "diamond-1d", "--D-um", "0.5", "--t-end-ns", "4", "--arch", "cpu", "--no-render", "--out", str(out)]


@pytest.mark.parametrize("target, nth, t_last_good", [("latest.npz", 2, 1.0), (".vtu", 1, 2.0)])
def test_kill_9_while_writing_keeps_the_previous_files_and_resumes(tmp_path, target, nth, t_last_good):
    """SIGKILL in the middle of writing the 2nd checkpoint (t = 2 ns) or the 1st frame (t = 3 ns):
    the checkpoint before it is intact and the run resumes from it to the uninterrupted result."""
    run = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-c", KILLER, target, str(nth), *_cli_args(run)], capture_output=True,
                          text=True, timeout=HANG_S)
    assert proc.returncode == -9, proc.stderr
    with np.load(run / CHECKPOINT) as ck:  # loads: not the half-written file
        assert float(ck["sim_t_ns"]) == pytest.approx(t_last_good)
    assert io.read_pvd(run) == []  # no frame was finished (output times 3 ns on)
    assert [p.name for p in run.rglob("*.vtu")] == []
    subprocess.run([sys.executable, "-m", "tishock.commands.cli", "run", "resume", str(run), "--arch", "cpu", "--no-render"],
                   check=True, capture_output=True, timeout=HANG_S)
    assert not list(run.rglob("*.tmp")), "stale temporary files left behind after the resume"
    ref = tmp_path / "ref"
    subprocess.run([sys.executable, "-m", "tishock.commands.cli", *_cli_args(ref)], check=True, capture_output=True, timeout=HANG_S)
    assert json.loads((run / "summary.json").read_text()) == json.loads((ref / "summary.json").read_text())
    assert [t for t, _ in io.read_pvd(run)] == [t for t, _ in io.read_pvd(ref)] == [3.0, 4.0]  # output, end state


def test_energy_and_momentum_books_of_a_diamond_run(f64, tmp_path):
    """The piston's work equals the change of kinetic + internal energy over a whole 1D diamond run
    (6e12 W/cm^2, strength on, to 12 ns); the summary reports the drift."""
    sim = diamond.setup(dim=1, D_um=0.5, t_end_ns=12.0)
    books = run_scene(sim, tmp_path / "books", render=False, log=lambda *a: None)["books"]
    print(f"books: energy {books['energy_error_rel']:.2e}, momentum {books['momentum_error_rel']:.2e}")
    assert books["piston_work"] > 0
    assert abs(books["energy_error_rel"]) < MIDPOINT_BOOKS  # measured 2.3e-15
    assert abs(books["momentum_error_rel"]) < 1e-9

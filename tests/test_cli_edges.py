"""The command line's edges: resume refuses scene options and keeps the run's own settings,
--json is checked before the run, each outcome has its exit code, concurrent starts share the
kernel cache cleanly."""

import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import use_runtime
from helpers import HANG_S
from tishock import runtime
from tishock.commands import cli
from tishock.run import CHECKPOINT
from tishock.simulation import SimulationError

RUN_1D = ["run", "diamond-1d", "--D-um", "1.0", "--no-render"]



@pytest.fixture(scope="module")
def stopped_run(tmp_path_factory):
    """A 1D run to 2.5 ns with checkpoints every 0.5 ns, as a folder to resume."""
    use_runtime("f64")
    out = tmp_path_factory.mktemp("stopped") / "run"
    assert cli.main([*RUN_1D, "--t-end-ns", "2.5", "--checkpoint-every-ns", "0.5", "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("extra, named", [
    (["--D-um", "0.5"], ["--D-um"]),
    (["--inten", "7e12", "--Y-GPa=50"], ["--intensity", "--Y-GPa"]),  # an abbreviation, an option=value
    (["--out", "elsewhere", "--overwrite", "--preset", "quick"], ["--out", "--overwrite", "--preset"]),
    (["--checkpoint-every-ns", "0.1"], ["--checkpoint-every-ns"]),
], ids=["D", "intensity+Y", "out+overwrite+preset", "checkpoint interval"])
def test_resume_refuses_scene_options_naming_each(tishock, stopped_run, extra, named):
    before = {p: p.stat().st_mtime_ns for p in stopped_run.rglob("*")}
    code, _, err = tishock("run", "diamond-1d", "--resume", stopped_run, *extra)
    assert code == cli.EXIT_BAD_INPUT
    assert "--resume goes on with the run as its scene.toml says" in err
    for option in named:
        assert option in err
    assert {p: p.stat().st_mtime_ns for p in stopped_run.rglob("*")} == before  # nothing touched


def test_resume_keeps_the_checkpoint_interval_it_was_started_with(stopped_run):
    with np.load(stopped_run / CHECKPOINT) as ck:
        assert float(ck["checkpoint_every_ns"]) == 0.5
        assert str(ck["sim_precision"]) == "f64"
    from tishock.run import SceneRun
    from tishock.scenarios.diamond import DiamondScene, setup

    job = SceneRun(setup(DiamondScene.from_toml(stopped_run / "scene.toml")), stopped_run)
    assert job.checkpoint_every_ns == 1.0  # the default, until the checkpoint is read
    job.load_checkpoint()
    assert job.checkpoint_every_ns == 0.5


def test_resume_with_the_allowed_options_goes_on(tishock, stopped_run):
    code, stdout, err = tishock("run", "diamond-1d", "--resume", stopped_run, "--no-render", "--threads", "1")
    assert code == 0, err
    assert "resuming" in stdout


@pytest.mark.parametrize("where, message", [
    ("missing/x.json", "the folder '{tmp}/missing' does not exist"),
    (".", "is a folder; give a file name"),
])
def test_json_path_is_checked_before_the_run(tishock, tmp_path, monkeypatch, where, message):
    ran = []
    monkeypatch.setattr(cli, "run_piston", lambda args: ran.append(1))
    code, _, err = tishock("run", "piston", "--json", tmp_path / where)
    assert code == cli.EXIT_BAD_INPUT and not ran
    assert message.format(tmp=tmp_path) in err


def test_json_result_is_written(tishock, tmp_path):
    out = tmp_path / "piston.json"
    code, _, err = tishock("run", "piston", "--t-end-ns", "0.2", "--D-um", "0.2", "--hydro", "--json", out)
    assert code == 0, err
    result = json.loads(out.read_text())
    assert result["scene"] == "piston" and result["rankine_hugoniot_speed_kms"] > 0


@pytest.mark.parametrize("error, code", [
    (SimulationError("step 7, t = 1 ns: particle 3: density rho = -1 g/cm^3 is not positive"), cli.EXIT_RUN_WENT_BAD),
    (ValueError("D_um=0 is not allowed"), cli.EXIT_BAD_INPUT),
    (RuntimeError("arch='gpu' was asked for but Taichi found neither CUDA nor Vulkan"), cli.EXIT_FAILED),
], ids=["loop guard", "bad input", "other failure"])
def test_each_outcome_has_its_exit_code(tishock, monkeypatch, error, code):
    def fail(args):
        raise error

    monkeypatch.setattr(cli, "run_piston", fail)
    got, _, err = tishock("run", "piston")
    assert got == code
    assert str(error) in err


PISTON = [sys.executable, "-m", "tishock.commands.cli", "run", "piston", "--t-end-ns", "0.05", "--D-um", "0.5",
          "--arch", "cpu", "--threads", "1"]


def test_concurrent_starts_share_the_kernel_cache_cleanly(tmp_path):
    """Processes started at once on an empty cache, then one after a process died holding
    Taichi's cache lock: none warns about the lock, and the kernels are cached."""
    env = dict(os.environ, **{runtime.CACHE_DIR_ENV: str(tmp_path / "cache")})
    procs = [subprocess.Popen(PISTON, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(3)]
    results = [p.communicate(timeout=HANG_S) for p in procs]
    for p, (out, err) in zip(procs, results):
        assert p.returncode == 0, err
        assert "Lock" not in err and "front speed" in out
    cached = list((tmp_path / "cache").glob("*.tic"))
    assert cached, "no kernel was cached"
    stale = tmp_path / "cache" / runtime.TAICHI_CACHE_LOCK  # what a process killed inside Taichi's lock leaves
    stale.write_text("")
    an_hour_ago = time.time() - 3600  # (a lock younger than runtime.STALE_LOCK_S may be a live process's)
    os.utime(stale, (an_hour_ago, an_hour_ago))
    done = subprocess.run(PISTON, env=env, capture_output=True, text=True, timeout=HANG_S)
    assert done.returncode == 0, done.stderr
    assert "Lock" not in done.stderr and not stale.exists()

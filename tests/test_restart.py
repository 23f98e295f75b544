"""Issue 7: checkpoints and restart (bit for bit on the CPU), and a run killed with SIGTERM."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from helpers import HANG_S
from tishock import io
from tishock.scenarios import piston
from tishock.simulation import SolverOptions

from conftest import use_runtime


def scene(integrator: str = "midpoint", reconstruction: str = "first"):
    return piston.setup("diamond", u_p_kms=3.0, length_um=10.0, D_um=0.1, dim=2, width_um=1.6,
                        options=SolverOptions(integrator=integrator, reconstruction=reconstruction))


@pytest.mark.parametrize("integrator, reconstruction", [("midpoint", "first"), ("heun", "first"),
                                                        ("midpoint", "second")])
@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_restart_is_bit_for_bit(precision, integrator, reconstruction):
    """N steps equal N/2 steps, checkpoint, a fresh simulation restored from it, N/2 more (the
    midpoint integrator's checkpoint carries the last rates, its next predictor's; the
    second-order gradients are computed anew at every evaluation)."""
    use_runtime(precision)
    a = scene(integrator, reconstruction)
    for _ in range(40):
        a.step()
    fa, ta = a.fields(), (a.t_ns, a.steps, a.piston_work)
    a.close()  # (each simulation closed before the next is built: they all find their kernels cached)
    b = scene(integrator, reconstruction)
    for _ in range(20):
        b.step()
    checkpoint = b.checkpoint()
    b.close()
    c = scene(integrator, reconstruction)
    c.restore(checkpoint)
    for _ in range(20):
        c.step()
    fc = c.fields()
    for k in ("x", "U", "rho", "e", "S", "P"):
        assert np.array_equal(fa[k], fc[k]), k
    assert ta == (c.t_ns, c.steps, c.piston_work)
    use_runtime("f64")


def test_a_restored_run_keeps_its_energy_floor():
    """The loop guard's energy floor scales with the fastest motion: a simulation restored from
    a checkpoint has the floor of the motion it restored, not that of a state at rest (which
    stopped a resumed run whose released material sat a little below e = 0)."""
    use_runtime("f64")
    b = scene()
    for _ in range(20):
        b.step()
    c = scene()
    c.restore(b.checkpoint())
    # b measured it at its last rates evaluation (the half step), c at the step's end: the fastest
    # motion of the two states differs by 0.4 % here
    assert c.solver.energy_floor_MJkg() == pytest.approx(b.solver.energy_floor_MJkg(), rel=0.02)
    assert c.solver.energy_floor_MJkg() < -1e-4


def _cli(*args):
    return [sys.executable, "-m", "tishock.commands.cli", "run", *args, "--arch", "cpu", "--no-render"]


def test_sigterm_leaves_a_valid_checkpoint_and_the_run_resumes(tmp_path):
    """A run killed with SIGTERM writes its checkpoint, keeps valid frames, and resumed gives the
    same summary as an uninterrupted run."""
    opts = ["--D-um", "0.5", "--t-end-ns", "12"]
    ref = tmp_path / "ref"
    subprocess.run(_cli("diamond-1d", *opts, "--out", str(ref)), check=True, capture_output=True)
    run = tmp_path / "run"
    proc = subprocess.Popen(_cli("diamond-1d", *opts, "--out", str(run)), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    ck = run / "checkpoints" / "latest.npz"
    deadline = time.monotonic() + HANG_S
    while not ck.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert ck.exists(), "no checkpoint was written"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=HANG_S)
    assert proc.returncode == 130, err
    assert "resume with" in err
    with np.load(ck) as data:
        t_stop = float(data["sim_t_ns"])
    assert 0 < t_stop < 12.0
    assert not (run / "summary.json").exists()
    for t, path in io.read_pvd(run):
        points, fields = io.read_frame(path)
        assert len(points) > 0 and np.all(np.isfinite(fields["rho_gcc"]))
    assert not [p for p in run.rglob("*.tmp")]
    subprocess.run([sys.executable, "-m", "tishock.commands.cli", "run", "resume", str(run), "--arch", "cpu", "--no-render"],
                   check=True, capture_output=True)
    got = json.loads((run / "summary.json").read_text())
    want = json.loads((ref / "summary.json").read_text())
    assert got == want
    assert len(io.read_pvd(run)) == len(io.read_pvd(ref))


_THREADS_SCRIPT = """
import sys, numpy as np
from tishock import runtime
runtime.init(arch="cpu", precision="f64", threads=int(sys.argv[1]))
from tishock.scenarios import diamond
sim = diamond.setup(diamond.DiamondScene(dim=2, D_um=1.0, width_um=60.0, depth_um=40.0, t_end_ns=3.0, spall=True))
sim.run(3.0)
np.savez(sys.argv[2], steps=sim.steps, **sim.fields())
"""


def test_results_do_not_depend_on_the_thread_count(tmp_path):
    """The same 2D half slab (mirror planes, strength, artificial stress, spall) to 3 ns on one
    and on two CPU threads: every field bit for bit the same (every sum is a gather in a fixed
    order; the only atomics are max/min, which do not depend on the order)."""
    out = {}
    for threads in (1, 2):
        out[threads] = tmp_path / f"threads_{threads}.npz"
        subprocess.run([sys.executable, "-c", _THREADS_SCRIPT, str(threads), str(out[threads])], check=True,
                       capture_output=True)
    one, two = np.load(out[1]), np.load(out[2])
    assert int(one["steps"]) > 50
    for k in one.files:
        assert np.array_equal(one[k], two[k]), k

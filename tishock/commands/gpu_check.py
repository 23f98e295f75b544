"""GPU check (one command): ``tishock gpu-check``.

On a CUDA machine with tishock installed it (1) runs the bench on the GPU (f32 and f64 at
N = 2.4e6 and a smaller N), (2) runs a short 2D diamond slab on the GPU and, in a second process,
on the CPU in f64, and (3) compares them: the elastic and plastic front positions on the spot axis
within one particle size, the precursor and plastic states within 1 %. It prints
particle-steps per second and exits non-zero when a comparison fails. ``--arch cpu`` runs the
same script on the CPU (a smoke test of the script itself).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

SCENE = dict(dim=2, D_um=2.0, depth_um=120.0, t_end_ns=6.0)
TOLERANCE_STATE = 0.01


def short_run(arch: str, precision: str) -> dict:
    """The comparison run in its own process (one Taichi runtime per process); its output folder
    is removed afterwards (only the summary is compared)."""
    with tempfile.TemporaryDirectory(prefix="tishock_gpu_check_") as tmp:
        out = Path(tmp)
        code = ("import json,sys; from tishock import runtime; from tishock.scenarios import diamond; "
                "from tishock.run import run_scene; "
                f"runtime.init({arch!r}, {precision!r}); sim = diamond.setup(**{SCENE!r}); "
                f"s = run_scene(sim, {str(out / 'run')!r}, render=False, log=lambda *a: None); "
                "s['particle_steps_per_s'] = sim.n * sim.steps / sim.wall_s; print(json.dumps(s))")
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def compare(gpu: dict, cpu: dict, D_um: float) -> list[str]:
    """Differences beyond the tolerances, as messages (empty: agreement)."""
    bad = []
    for wg, wc in zip(gpu["waves"], cpu["waves"]):
        for wave in ("elastic", "plastic"):
            a, b = wg[wave], wc[wave]
            if (a is None) != (b is None):
                bad.append(f"t = {wg['t_ns']} ns: {wave} front exists on one arch only")
                continue
            if a is None:
                continue
            if abs(a["y_um"] - b["y_um"]) > D_um:
                bad.append(f"t = {wg['t_ns']} ns: {wave} front at {a['y_um']:.2f} vs {b['y_um']:.2f} um")
            for q in ("u_kms", "rho_gcc", "P_GPa"):
                if abs(a[q] / b[q] - 1) > TOLERANCE_STATE:
                    bad.append(f"t = {wg['t_ns']} ns: {wave} {q} {a[q]:.4g} vs {b[q]:.4g}")
    return bad


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="tishock gpu-check", description=__doc__.splitlines()[0])
    p.add_argument("--arch", choices=["gpu", "cpu"], default="gpu")
    p.add_argument("--n", type=int, action="append", help="bench sizes (default 2.4e6 and 3e5)")
    args = p.parse_args(argv)
    from tishock.commands import bench

    sizes = args.n or [300_000, 2_419_200]
    rows = bench.run(sizes, ["f32", "f64"], [None], args.arch)
    gpu = short_run(args.arch, "f32")
    cpu = short_run("cpu", "f64")
    bad = compare(gpu, cpu, SCENE["D_um"])
    print(json.dumps({"bench": rows, "short_run_particle_steps_per_s": {args.arch + "_f32": gpu["particle_steps_per_s"],
                                                                        "cpu_f64": cpu["particle_steps_per_s"]},
                      "disagreements": bad}, indent=1))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

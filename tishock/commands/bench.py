"""``tishock bench``: speed and memory of the full 2D physics step (strength and EoS on).

For each particle count, precision and CPU thread count: a 2D periodic diamond slab driven by a
3 km/s piston (the whole step: grid, EoS, contact fluxes, Jaumann rate, yield, integrator), the
compile time (setup and first step) reported apart, then the median wall time of timed steps.
Reports particle-steps per second, device bytes per particle, and the exponent of the cost
against N (a least-squares slope of log time per step against log N; 1 is linear).

``--tension on`` (the default) steps with the tension treatment (the artificial stress of the
diamond scenes and the spall check, tishock.kernels.tension); ``--tension off`` without them.
``--integrator`` picks the time integrator (default the scenes'; both: ``--integrator midpoint
--integrator heun``). A step advances the whole state by one time step (Heun evaluates the rates
twice in it, midpoint once). ``--reconstruction`` picks the contact states' order (default the
scenes'; second order adds a gradient gather to each rates evaluation). The variants of one
particle count are measured one after the other, so that a comparison between them sees the same
machine load.
"""

from __future__ import annotations

import argparse
import itertools
import json
import statistics
import sys
import time

import numpy as np
from tishock.commands.paths import output_file

DEFAULT_N = (10_000, 30_000, 100_000, 300_000)
WIDTH_CELLS = 200  # slab width in particles (periodic along x)


TENSION = ("on", "off")
INTEGRATORS = ("midpoint", "heun")
RECONSTRUCTIONS = ("first", "second")
GEOMETRIES = ("planar", "rz")


def bench_case(n: int, precision: str, threads: int | None, arch: str = "cpu", steps: int = 8,
               tension: str = "on", integrator: str | None = None, reconstruction: str | None = None,
               geometry: str = "planar") -> dict:
    """One measurement: returns a row with n, precision, threads, arch, tension, integrator,
    reconstruction, geometry, particle_steps_per_s, ... (rz: the same slab as rings about the
    axis out to a frictionless wall, where the planar slab is periodic)."""
    import dataclasses

    from tishock import runtime
    from tishock.scenarios import diamond, piston

    rt = runtime.init(arch, precision, threads)
    D = 1.0
    rows = max(int(round(n / WIDTH_CELLS)) - 10, 20)
    t0 = time.perf_counter()
    on = tension == "on"
    scene = diamond.DiamondScene(spall=on, artificial_stress=diamond.SOLVER.artificial_stress if on else 0.0)
    chosen = {k: v for k, v in (("integrator", integrator), ("reconstruction", reconstruction)) if v is not None}
    scene = dataclasses.replace(scene, **chosen)
    # every particle does the whole step (the wave has just entered the slab): nothing skipped
    options = dataclasses.replace(scene.solver_options(), skip_at_rest=False)
    sim = piston.setup(scene.build_material(), u_p_kms=3.0, length_um=rows * D, D_um=D, dim=2, width_um=WIDTH_CELLS * D,
                       options=options, geometry=geometry)
    sim.step()
    compile_s = time.perf_counter() - t0
    sim.step()
    times = []
    for _ in range(steps):
        t = time.perf_counter()
        sim.step()
        times.append(time.perf_counter() - t)
    per_step = statistics.median(times)
    # device bytes per live particle: the state's and the grid's fields as allocated (capacity
    # classes: tishock.kernels.pool), over the particles they hold
    grid_bytes = 4 * (2 * sim.grid.particle_capacity + 3 * sim.grid.capacity)
    row = {"n": sim.n, "precision": precision, "threads": rt.threads, "arch": rt.arch, "tension": tension,
           "integrator": scene.integrator, "reconstruction": scene.reconstruction, "geometry": geometry,
           "particle_steps_per_s": sim.n / per_step, "step_s_median": per_step,
           "step_s_min": min(times), "compile_s": compile_s,
           "bytes_per_particle": (sim.state.bytes_per_particle() * sim.state.capacity + grid_bytes) / sim.n}
    sim.close()
    return row


def cost_exponent(rows: list[dict]) -> float | None:
    """Slope of log(step time) against log(N) over rows of one precision and thread count."""
    if len(rows) < 2:
        return None
    n = np.log([r["n"] for r in rows])
    t = np.log([r["step_s_median"] for r in rows])
    return float(np.polyfit(n, t, 1)[0])


def run(sizes, precisions, threads_list, arch: str, tensions=("on",), integrators=(None,),
        reconstructions=(None,), geometries=("planar",)) -> list[dict]:
    """Every variant (tension x integrator x reconstruction x geometry) at every size, precision
    and thread count, the variants alternated at each size; the cost exponent of each variant
    over the sizes."""
    rows = []
    for precision in precisions:
        for threads in threads_list:
            groups: dict = {}
            for n in sizes:
                for tension, integrator, reconstruction, geometry in itertools.product(tensions, integrators,
                                                                                       reconstructions, geometries):
                    row = bench_case(n, precision, threads, arch, tension=tension, integrator=integrator,
                                     reconstruction=reconstruction, geometry=geometry)
                    groups.setdefault((tension, row["integrator"], row["reconstruction"], geometry), []).append(row)
                    print(f"  n={row['n']:>9,d} {precision} threads={row['threads']} {row['arch']} tension "
                          f"{tension} {row['integrator']} {row['reconstruction']} order {geometry}: "
                          f"{row['particle_steps_per_s']:.3g} particle-steps/s, "
                          f"{row['step_s_median'] * 1e3:.1f} ms/step, compile {row['compile_s']:.1f} s, "
                          f"{row['bytes_per_particle']:.0f} B/particle", flush=True)
            for group in groups.values():
                k = cost_exponent(group)
                for row in group:
                    row["cost_exponent"] = k
                rows += group
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="tishock bench", description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, action="append", help="particle count (repeatable); default 1e4 .. 3e5")
    p.add_argument("--precision", action="append", choices=["f64", "f32"], help="default: both")
    p.add_argument("--threads", type=int, action="append", help="CPU threads (repeatable); default 1 and 2")
    p.add_argument("--arch", choices=["cpu", "gpu", "auto"], default="cpu")
    p.add_argument("--tension", action="append", choices=list(TENSION),
                   help="the scenes' artificial stress and the spall check, or neither (repeatable; default on)")
    p.add_argument("--integrator", action="append", choices=list(INTEGRATORS),
                   help="time integrator (repeatable; default the scenes')")
    p.add_argument("--reconstruction", action="append", choices=list(RECONSTRUCTIONS),
                   help="contact states' order (repeatable; default the scenes')")
    p.add_argument("--geometry", action="append", choices=list(GEOMETRIES),
                   help="the slab planar (periodic) or as rings about an axis (rz) (repeatable; default planar)")
    p.add_argument("--json", metavar="FILE", type=output_file, help="write the rows as a JSON list")
    args = p.parse_args(argv)
    sizes = args.n or list(DEFAULT_N)
    threads = args.threads or ([1, 2] if args.arch == "cpu" else [None])
    rows = run(sizes, args.precision or ["f64", "f32"], threads, args.arch, args.tension or ["on"],
               args.integrator or [None], args.reconstruction or [None], args.geometry or ["planar"])
    print(f"{'n':>9} {'prec':>4} {'thr':>3} {'arch':>6} {'tension':>7} {'integ':>8} {'order':>6} {'geom':>6} "
          f"{'Mpart-steps/s':>13} "
          f"{'ms/step':>8} "
          f"{'compile s':>9} {'B/part':>6} {'exponent':>8}")
    for r in rows:
        k = "-" if r["cost_exponent"] is None else f"{r['cost_exponent']:.2f}"
        print(f"{r['n']:>9} {r['precision']:>4} {r['threads']:>3} {r['arch']:>6} {r['tension']:>7} {r['integrator']:>8} "
              f"{r['reconstruction']:>6} {r['geometry']:>6} "
              f"{r['particle_steps_per_s'] / 1e6:>13.3f} "
              f"{r['step_s_median'] * 1e3:>8.1f} {r['compile_s']:>9.1f} {r['bytes_per_particle']:>6.0f} {k:>8}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())

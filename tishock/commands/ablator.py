"""``tishock ablator``: tishock's own ablator profiles (the 1D ablator scene run at the paper's
intensities), their features, and pictures of any profile table.

The paper's MULTI profiles v_P(t, I) are not published. This module makes a stand-in table by
running :mod:`tishock.scenarios.ablator` (25 um polystyrene on diamond, contact-Riemann SPH,
driven at the free face by a calibrated Lindl ablation pressure) and recording the
ablator-diamond interface velocity, and measures the features the paper states for it.

Commands::

    tishock ablator generate [OUT.csv]           # rewrite the shipped table (default)
    tishock ablator features                     # the paper's features at 6e12 and 1e13
    tishock ablator plot TABLE OUT_DIR [--I0 6e12] [--method arrival]   # profiles, spot map, ring

The shipped table ``tishock/data/ablator_profiles.csv`` is the output of ``generate`` with the
defaults below; its comment lines record every input.

Calibration (the two knobs of :class:`tishock.scenarios.ablator.AblationPressure`): the pressure
is 0.6 x Lindl at its peak and falls linearly by 50 % over the 5 ns pulse. The factor sets the
arrival (~2 ns at 6e12 W/cm^2) and the jump (above 5 km/s); the decline sets the hold and the
release, and with them the plastic wave after 5 ns: with a flat pressure (decline 0, factor 0.5)
the 6e12 profile meets the stated features too, but holds ~2.2 km/s to 6.3 ns, and the plastic
wave of the 1D column carries u = 1.82 km/s at 10 ns and never vanishes (Table 1: 1.6, gone by
12 ns); with the decline it carries 1.65 km/s at 10 ns and vanishes at 11.9 ns (1D, D = 0.25 um).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tishock import __version__
from tishock import render
from tishock.ablator import METHODS, SHIPPED_TABLE, ProfileTable, arrival_time_ns
from tishock.io import load_profiles, save_profiles
from tishock.commands.paths import output_file, output_folder

#: the intensities of the paper's MULTI runs (W/cm^2)
PAPER_INTENSITIES_W_CM2 = (1e11, 1e12, 2e12, 3e12, 4e12, 5e12, 6e12, 7e12, 8e12, 9e12)


def _default_pressure():
    from tishock.scenarios.ablator import AblationPressure

    return AblationPressure()  # its defaults are the calibration of the module docstring


@dataclass(frozen=True)
class GeneratorInputs:
    """Everything the table depends on: the ablation pressure model, the run's geometry and
    resolution, and the sampling of the interface velocity."""

    pressure: object = field(default_factory=_default_pressure)  # scenarios.ablator.AblationPressure
    t_end_ns: float = 12.0
    sample_ns: float = 0.02
    ablator_um: float = 25.0
    diamond_um: float = 150.0
    D_ablator_um: float = 0.1
    D_diamond_um: float = 0.2

    def flat(self) -> dict:
        """The inputs as one flat name -> value mapping (the table's metadata lines)."""
        out = dict(self.pressure.as_dict())
        out.update({k: v for k, v in vars(self).items() if k != "pressure"})
        return out


def interface_history(I_W_cm2: float, inputs: GeneratorInputs = GeneratorInputs(), progress=None):
    """(t_ns, v_kms): the ablator-diamond interface velocity of one 1D ablator run."""
    from tishock.scenarios import ablator as scene

    sim = scene.setup(I_W_cm2, inputs.pressure, ablator_um=inputs.ablator_um, diamond_um=inputs.diamond_um,
                      D_ablator_um=inputs.D_ablator_um, D_diamond_um=inputs.D_diamond_um,
                      t_end_ns=inputs.t_end_ns)
    pair = scene.interface_pair(sim)
    t = np.arange(0.0, inputs.t_end_ns + 0.5 * inputs.sample_ns, inputs.sample_ns)
    v = np.zeros_like(t)
    for k, tk in enumerate(t[1:], start=1):
        sim.run(tk)
        v[k] = scene.pair_velocity_kms(sim, pair)
        if progress is not None:
            progress(I_W_cm2, tk)
    sim.close()
    return t, v


def generate(intensities=PAPER_INTENSITIES_W_CM2, inputs: GeneratorInputs = GeneratorInputs(),
             progress=None) -> ProfileTable:
    """The profile table from one ablator run per intensity, its inputs in the metadata."""
    rows_t, rows_v = [], []
    for I in intensities:
        t, v = interface_history(I, inputs, progress)
        rows_t.append(t)
        rows_v.append(v)
    meta = [f"tishock {__version__} ablator_model generate: 1D contact-Riemann SPH, polystyrene on diamond "
            "(linear Us-up, hydrodynamic), pressure drive P(t) = calibration x Lindl(I) x shape(t)"]
    meta += [f"{k} = {v}" for k, v in inputs.flat().items()]
    return ProfileTable(np.asarray(intensities, dtype=np.float64), np.array(rows_t), np.array(rows_v),
                        metadata=tuple(meta), source="tishock ablator generate")


@dataclass(frozen=True)
class Features:
    """What the paper says of an interface-velocity profile (PHYSICS.md section 4)."""

    arrival_ns: float  # first time v reaches 5 % of its maximum
    peak_kms: float
    peak_ns: float
    unloaded_ns: float  # first time after the peak that v is below the mean of peak and plateau
    plateau_kms: float  # median v from 1 ns after the peak to the end of the pulse
    hold_end_ns: float  # last time v is within 25 % of the plateau
    v_at_7ns_kms: float
    v_at_9ns_kms: float


def features(t_ns, v_kms, pulse_ns: float = 5.0) -> Features:
    t, v = np.asarray(t_ns), np.asarray(v_kms)
    k_peak = int(np.argmax(v))
    plateau_mask = (t >= t[k_peak] + 1.0) & (t <= pulse_ns)
    plateau = float(np.median(v[plateau_mask])) if np.any(plateau_mask) else float("nan")
    after = np.flatnonzero((t > t[k_peak]) & (v < 0.5 * (v[k_peak] + plateau)))
    within = np.flatnonzero((t > t[k_peak]) & (np.abs(v - plateau) <= 0.25 * plateau))
    return Features(arrival_ns=arrival_time_ns(t, v), peak_kms=float(v[k_peak]), peak_ns=float(t[k_peak]),
                    unloaded_ns=float(t[after[0]]) if len(after) else float("nan"), plateau_kms=plateau,
                    hold_end_ns=float(t[within[-1]]) if len(within) else float("nan"),
                    v_at_7ns_kms=float(np.interp(7.0, t, v)), v_at_9ns_kms=float(np.interp(9.0, t, v)))


def _progress(I, t):
    if abs(t - round(t)) < 1e-9:
        print(f"  I = {I:.3g} W/cm^2: t = {t:.0f} ns", flush=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="tishock ablator", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    gen = sub.add_parser("generate", help="run the ablator scene at the paper's intensities, write the table")
    gen.add_argument("out", nargs="?", type=output_file, default=str(SHIPPED_TABLE))
    sub.add_parser("features", help="measure the paper's stated features at 6e12 and 1e13 W/cm^2")
    plot = sub.add_parser("plot", help="write profiles.png, spot_map.png, ring_comparison.png of a table")
    plot.add_argument("table", help="profile table, .csv or .npz")
    plot.add_argument("out_dir", type=output_folder)
    plot.add_argument("--I0", type=float, default=6e12, help="peak intensity, W/cm^2 (default 6e12)")
    plot.add_argument("--method", choices=METHODS, default="arrival")
    args = parser.parse_args(argv)
    if args.command == "plot":
        return _plot(args)
    from tishock import runtime

    runtime.init("cpu", "f64")
    if args.command == "generate":
        save_profiles(generate(progress=_progress), args.out)
        print(f"wrote {args.out}")
    else:
        for I in (6e12, 1e13):
            t, v = interface_history(I)
            print(f"I = {I:.3g} W/cm^2: {features(t, v)}  v(2.7 ns) = {np.interp(2.7, t, v):.3f} km/s")
    return 0


def _plot(args) -> int:
    table = load_profiles(args.table)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    render.plot_drive_profiles(table, out / "profiles.png", args.method)
    render.plot_spot_map(table, args.I0, out / "spot_map.png", args.method)
    for m in render.plot_ring_comparison(table, args.I0, out / "ring_comparison.png").values():
        print(render.format_ring_metrics(m))
    return 0


if __name__ == "__main__":
    sys.exit(main())

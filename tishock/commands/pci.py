"""``tishock pci RUN_DIR``: synthetic X-ray phase-contrast images of a 2D run's frames, as the
experiment's detector recorded them (tishock.pci, docs/pci.md).

Writes into RUN_DIR/pci/: ``pci_<t>ns.png`` (16-bit greyscale, the flat field at 16384 counts,
square pixels of --dx-um, the pixel size in the file), ``lineout_<t>ns.csv`` (y_um, relative
intensity and the light's displacement along the spot axis band), ``beside_<t>ns.png`` (the
frame's strain-rate map beside its synthetic image, one y axis), ``lineouts.png`` and
``fronts.json`` (the fronts the rule finds in each image, the particle data's fronts at that
time and their offsets). Bad input is refused (exit 2) before anything is computed or written.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from tishock import io, pci
from tishock.commands.paths import output_folder, run_folder

#: the Henke tables' span (keV)
E_RANGE_KEV = (0.03, 30.0)


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text} is not allowed; give a number > 0")
    return value


def _nonnegative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and 0 <= value < 0.1):
        raise argparse.ArgumentTypeError(f"{text} is not allowed; give a relative FWHM in [0, 0.1)")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tishock pci", description=__doc__.splitlines()[0])
    p.add_argument("run_dir", type=run_folder, help="a finished 2D run folder (frames.pvd, scene.toml)")
    p.add_argument("--t-ns", type=float, nargs="+", default=None, help="frame times (default: every frame)")
    p.add_argument("--distance-mm", type=_positive, default=pci.DISTANCE_MM, help="sample to detector (default 110)")
    p.add_argument("--energy-keV", type=_positive, default=pci.E_KEV, help="photon energy (default 7)")
    p.add_argument("--geometry", choices=pci.GEOMETRIES, default=pci.Optics.geometry,
                   help="axisymmetric: the x-y field as the r-y field of the round spot (default, the "
                        "experiment); plane: uniform along the beam over the thickness")
    p.add_argument("--window", type=float, nargs=4, metavar=("X0", "X1", "Y0", "Y1"), default=None,
                   help="imaged region, um (default: the spot axis +-50 um, the sample's depth)")
    p.add_argument("--band-um", type=_positive, default=10.0, help="width of the lineout band about the axis")
    p.add_argument("--out", type=output_folder, default=None,
                   help="folder of the images, lineouts and fronts.json (default RUN_DIR/pci)")
    p.add_argument("--thickness-um", type=_positive, default=pci.THICKNESS_UM, help="sample along the beam")
    p.add_argument("--material", default="C", help="chemical formula for delta, beta (default C)")
    p.add_argument("--bandwidth", type=_nonnegative, default=0.0, help="relative FWHM of the spectrum (default 0)")
    p.add_argument("--beam-fwhm-um", type=_positive, default=pci.BEAM_FWHM_UM)
    p.add_argument("--front-rule", choices=pci.FRONT_RULES, default="pattern",
                   help="fronts by their Fresnel pattern and the light's displacement (default), or 'ramp': "
                        "the forward model of finite-width fronts too, where rays cross (docs/pci.md; slower)")
    p.add_argument("--detector-fwhm-um", type=_positive, default=pci.DETECTOR_FWHM_UM)
    p.add_argument("--dy-um", type=_positive, default=0.05, help="grid spacing along y (default 0.05)")
    p.add_argument("--dx-um", type=_positive, default=0.25,
                   help="grid spacing along x and the PNG's pixel (default 0.25, a multiple of --dy-um)")
    return p


def _frames(run: Path, times) -> list[tuple[float, Path]]:
    """The frames asked for (all when times is None); ValueError naming --t-ns otherwise."""
    if not run.is_dir():
        raise ValueError(f"RUN_DIR={str(run)!r} is not a folder; give a finished run folder")
    frames = io.read_pvd(run)
    if not frames or not (run / "scene.toml").is_file():
        raise ValueError(f"RUN_DIR={str(run)!r} holds no frames.pvd or scene.toml; give a finished run folder")
    if times is None:
        return frames
    have = [t for t, _ in frames]
    out = []
    for t in times:
        match = [f for f in frames if abs(f[0] - t) <= 1e-6 * max(1.0, abs(t))]
        if not match:
            raise ValueError(f"--t-ns={t:g} is not allowed: the run has frames at {', '.join(f'{v:g}' for v in have)} ns")
        out.append(match[0])
    return out


def _check_optics(args) -> pci.Optics:
    if not E_RANGE_KEV[0] <= args.energy_keV <= E_RANGE_KEV[1]:
        raise ValueError(f"--energy-keV={args.energy_keV:g} is not allowed; the Henke tables span "
                         f"{E_RANGE_KEV[0]}-{E_RANGE_KEV[1]:g} keV")
    m = args.dx_um / args.dy_um
    if abs(m - round(m)) > 1e-6 or round(m) < 1:
        raise ValueError(f"--dx-um={args.dx_um:g} is not allowed; it must be a whole multiple of --dy-um={args.dy_um:g}")
    try:
        pci.optical_constants(args.material, args.energy_keV)
    except Exception as err:  # a formula periodictable cannot parse
        raise ValueError(f"--material={args.material!r} is not allowed ({err}); give a chemical formula such as C") from None
    return pci.Optics(E_keV=args.energy_keV, z_mm=args.distance_mm, geometry=args.geometry,
                      thickness_um=args.thickness_um, material=args.material, beam_fwhm_um=args.beam_fwhm_um,
                      detector_fwhm_um=args.detector_fwhm_um, bandwidth=args.bandwidth, dy_um=args.dy_um,
                      dx_um=args.dx_um)


def _sample(run: Path, frame: Path) -> pci.Sample:
    from tishock.scenarios import diamond

    scene = diamond.DiamondScene(**io.read_scene_table(run / "scene.toml"))
    if scene.dim != 2:
        raise ValueError(f"RUN_DIR={str(run)!r} is a {scene.dim}D run; the images need a 2D frame")
    plane = io.mirror_plane_x_um(run)
    points, data = io.read_frame(frame)
    axis = plane if plane is not None else 0.5 * (points[:, 0].min() + points[:, 0].max())
    return pci.sample_from_frame(points, data, scene.D_um, scene.build_material().rho0, scene.h_factor,
                                 axis, plane is not None, rings=scene.geometry == "rz")


def _window(args, sample: pci.Sample, optics: pci.Optics, t_ns: float) -> tuple[float, ...]:
    """The window asked for (default: axis +-50 um, the interior's depth), inside the interior and
    at least 4 sqrt(lambda z) along y (the rule's reference) and --band-um along x."""
    x0, x1, y0, y1 = sample.interior_um()
    if args.window is None:
        w = (max(x0, sample.axis_x_um - 50.0), min(x1, sample.axis_x_um + 50.0), y0, y1)
    else:
        w = tuple(args.window)
    fresnel = math.sqrt(pci.wavelength_nm(optics.E_keV) * 1e-3 * optics.z_mm * 1e3)
    inside = x0 <= w[0] < w[1] <= x1 and y0 <= w[2] < w[3] <= y1
    if not inside or w[3] - w[2] < 4.0 * fresnel or w[1] - w[0] < args.band_um:
        raise ValueError(f"--window={' '.join(f'{v:g}' for v in w)} is not allowed at t = {t_ns:g} ns: it must lie in "
                         f"the sample's interior x {x0:.1f}..{x1:.1f}, y {y0:.1f}..{y1:.1f} um, span at least "
                         f"4 sqrt(lambda z) = {4 * fresnel:.1f} um along y and --band-um={args.band_um:g} along x "
                         f"(the propagation pads it by lambda z / (2 d) itself)")
    return w


def _particle_fronts(run: Path, t_ns: float) -> dict:
    path = run / "fronts.csv"
    if not path.is_file():
        return {"elastic": None, "plastic": None}
    fr = io.read_fronts(path)
    k = np.flatnonzero(np.abs(fr["t_ns"] - t_ns) <= 1e-6 * max(1.0, t_ns))
    pick = (lambda c: float(fr[c][k[0]]) if len(k) and np.isfinite(fr[c][k[0]]) else None)
    return {"elastic": pick("y_elastic_um"), "plastic": pick("y_plastic_um")}


def write_lineout_csv(path: Path, y, I, E) -> None:
    """y_um, relative intensity and the light's displacement of a lineout, as CSV (atomically)."""
    text = "y_um,relative_intensity,displacement_um\n" + "".join(f"{a:.4f},{b:.6g},{c:.6g}\n" for a, b, c in zip(y, I, E))
    io.atomic_write_bytes(path, text.encode())


def plot_lineouts(path: Path, rows) -> None:
    """One panel per (title, y, I, fronts found, particle fronts {elastic, plastic} or None)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 2.2 * len(rows)), constrained_layout=True)
    FigureCanvasAgg(fig)
    for k, (title, y, I, found, particles) in enumerate(rows):
        ax = fig.add_subplot(len(rows), 1, k + 1)
        ax.plot(y, I, lw=0.8, color="k")
        for f in found:
            ax.axvline(f["y_um"], color="tab:orange", lw=0.8)
        for name, colour in (("elastic", "tab:red"), ("plastic", "tab:blue")):
            if particles[name] is not None:
                ax.axvline(particles[name], color=colour, ls="--", lw=0.8)
        ax.set_title(title, fontsize=9)
        ax.set_ylabel("I / flat field")
    ax.set_xlabel("y, um")
    with io.atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)


def strain_rate_window(frame: Path, window, plane_x_um: float | None, D_um: float):
    """The frame's strain rate theta_dot (1/ns) over the window (x0, x1, y0, y1) um, binned to
    pixels of one D: float64 (ny, nx), row 0 at y0; NaN where no particle falls. A half slab
    (``plane_x_um``: its symmetry plane, the spot axis) is drawn with its mirror image, so a window
    across the axis is filled."""
    from tishock import render

    points, data = io.read_frame(frame)
    x, y, v = render.frame_map_data(points, data, "theta_dot_per_ns", frame)
    if plane_x_um is not None:
        x, y, v = render.mirrored(x, y, v, plane_x_um, "theta_dot_per_ns")
    return render.bin_to_image(x, y, v, window, D_um)


def plot_beside(path: Path, strain_rate, image: pci.Image, window, particles: dict, title: str) -> None:
    """The strain-rate map (left) beside the synthetic detector image of the same frame and window
    (right), on one y axis, with the particle data's fronts dashed on both."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from tishock import render

    x0, x1, y0, y1 = window
    fig = Figure(figsize=(8, 6), constrained_layout=True)
    FigureCanvasAgg(fig)
    left = fig.add_subplot(1, 2, 1)
    right = fig.add_subplot(1, 2, 2, sharey=left)
    lo, hi = render.default_clim([strain_rate])
    m = left.imshow(strain_rate, origin="lower", extent=(x0, x1, y0, y1), cmap="RdBu_r", vmin=lo, vmax=hi)
    fig.colorbar(m, ax=left, orientation="horizontal", shrink=0.8, label="theta_dot, 1/ns (compression < 0)")
    g_lo, g_hi = np.percentile(image.relative, [0.5, 99.5])
    g = right.imshow(image.relative, origin="lower", extent=(image.x_um[0], image.x_um[-1], image.y_um[0],
                                                              image.y_um[-1]), cmap="gray", vmin=g_lo, vmax=g_hi)
    fig.colorbar(g, ax=right, orientation="horizontal", shrink=0.8, label="I / flat field")
    for ax, name in ((left, "strain rate"), (right, "synthetic X-ray image")):
        for wave, colour in (("elastic", "tab:red"), ("plastic", "tab:blue")):
            if particles[wave] is not None:
                ax.axhline(particles[wave], color=colour, ls="--", lw=0.8)
        ax.set_xlabel("x, um")
        ax.set_title(name, fontsize=9)
    left.set_ylabel("y, um (from the driven face)")
    fig.suptitle(title, fontsize=10)
    with io.atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    run = Path(args.run_dir)
    try:  # every check before any image is computed or any file written
        frames = _frames(run, args.t_ns)
        optics = _check_optics(args)
        if io.run_geometry(run) == "rz" and optics.geometry != "axisymmetric":
            raise ValueError(f"--geometry={optics.geometry} is not allowed on RUN_DIR={str(run)!r}: it is an rz run "
                             "(the round spot), whose r-z field is projected as it is (--geometry axisymmetric)")
        jobs = []
        for t_ns, frame in frames:
            sample = _sample(run, frame)
            jobs.append((t_ns, frame, sample, _window(args, sample, optics, t_ns)))
    except ValueError as err:
        print(f"tishock pci: error: {err}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out is not None else run / "pci"
    fresnel = math.sqrt(pci.wavelength_nm(optics.E_keV) * 1e-3 * optics.z_mm * 1e3)
    delta, beta = pci.optical_constants(optics.material, optics.E_keV)
    report, rows = [], []
    plane = io.mirror_plane_x_um(run)
    for t_ns, frame, sample, window in jobs:
        try:
            image = pci.synthetic_image(sample, window, optics)
        except ValueError as err:  # a void in the sample
            print(f"tishock pci: error: t = {t_ns:g} ns: {err} (--window)", file=sys.stderr)
            return 2
        I = pci.lineout(image.relative, image.x_um, sample.axis_x_um, args.band_um)
        found = pci.find_fronts(image.y_um, I, fresnel, detector_fwhm_um=optics.detector_fwhm_um, rule=args.front_rule,
                                beta_over_delta=beta / delta)
        crossing = pci.ray_crossing_number(image.y_um, pci.lineout(image.phase_rad, image.x_um, sample.axis_x_um,
                                                                   args.band_um), fresnel ** 2)
        if crossing > 1.0:
            print(f"tishock pci: warning: t = {t_ns:g} ns: rays cross (ray-crossing number {crossing:.1f} > 1; "
                  f"{optics.geometry} geometry): fronts found by the displacement rule may be off by several um "
                  "(those found by their fringes are not) "
                  + ("" if args.front_rule == "ramp" else "; --front-rule ramp fits the fronts' forward model ")
                  + "(docs/pci.md, the front rule's limits)", file=sys.stderr)
        particles = _particle_fronts(run, t_ns)
        name = f"pci_{t_ns:g}ns"
        pci.write_detector_png(out / f"{name}.png", pci.square_pixels(image.relative, optics.dx_um, optics.dy_um),
                               optics.dx_um)
        write_lineout_csv(out / f"lineout_{t_ns:g}ns.csv", image.y_um, I, pci.displacement_um(image.y_um, I, 4.0 * fresnel))
        entry = {"t_ns": t_ns, "image": f"{name}.png", "pixel_um": optics.dx_um, "window_um": window,
                 "x0_um": float(image.x_um[0]), "y0_um": float(image.y_um[0]), "fronts_image": found,
                 "transmission_at_rest": image.transmission_at_rest, "ray_crossing_number": crossing}
        for k, wave in enumerate(("elastic", "plastic")):
            y_img = found[k]["y_um"] if k < len(found) else None
            y_par = particles[wave]
            entry[wave] = {"y_image_um": y_img, "y_particles_um": y_par,
                           "offset_um": None if y_img is None or y_par is None else y_img - y_par}
        report.append(entry)
        rows.append((f"t = {t_ns:g} ns (orange: image fronts; dashed: particle data)", image.y_um, I, found, particles))
        plot_beside(out / f"beside_{t_ns:g}ns.png", strain_rate_window(frame, window, plane, sample.D0_um),
                    image, window, particles, f"t = {t_ns:g} ns (dashed: the particle data's elastic and plastic fronts)")
        print(f"t = {t_ns:g} ns: fronts in the image at " + (", ".join(f"{f['y_um']:.2f}" for f in found) or "none")
              + f" um; particle data: elastic {particles['elastic']}, plastic {particles['plastic']}")
    io.write_json_atomic(out / "fronts.json", {
        "optics": {**optics.__dict__, "delta_per_rho_cm3_g": delta, "beta_per_rho_cm3_g": beta,
                   "mu_per_rho_cm2_g": pci.mu_per_rho_cm2_g(beta, optics.E_keV), "sqrt_lambda_z_um": fresnel,
                   "band_um": args.band_um, "counts_per_unit": pci.COUNTS_PER_UNIT},
        "rule": pci.front_rule_text(args.front_rule),
        "times": report})
    plot_lineouts(out / "lineouts.png", rows)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``tishock pci-image IMAGE``: lineouts and fronts of a measured phase-contrast image, by the
same code as the synthetic ones (tishock.pci, docs/pci.md).

    tishock pci-image SHOT.tif --flat FLAT.tif [--dark DARK.tif] [--pixel-um 0.25]
                      [--axis-x-um X] [--band-um 10] [--y0-um 0] [--distance-mm 110]
                      [--energy-keV 7] [--out DIR]

IMAGE, FLAT and DARK are greyscale PNG or TIFF files of one size (8- or 16-bit, or float), the
shock running up the picture (toward +y). The image is flat-field corrected, (IMAGE - DARK) /
(FLAT - DARK): the flat field is the beam with no sample, the dark frame no beam (default: none).
``--flat`` may be left out only for an image that is already relative to its flat field (as
``tishock pci`` writes them: pass ``--counts-per-unit 16384``). The pixel size at the sample is
``--pixel-um``, or the file's resolution. The lineout is the mean over a band of ``--band-um``
about x = ``--axis-x-um`` (default the image's middle column); y counts from ``--y0-um`` at the
bottom row's centre.

Writes into --out (default IMAGE's folder / <IMAGE stem>_pci): ``lineout.csv`` (y_um, relative
intensity, the light's displacement), ``lineout.png`` and ``fronts.json`` (the fronts the rule
finds, the inputs and optics). Sharp fronts (narrower than ~0.3 um, as the measured ones are)
are found by their Fresnel pattern at the edge; wider ones by the light's displacement, with
that rule's offset measured on synthetic images (docs/pci.md). Bad input is refused (exit 2)
before anything is written.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from tishock import io, pci
from tishock.commands.pci import E_RANGE_KEV, _positive, plot_lineouts, write_lineout_csv
from tishock.commands.paths import output_folder


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tishock pci-image", description=__doc__.splitlines()[0])
    p.add_argument("image", help="the shot: a greyscale PNG or TIFF")
    p.add_argument("--flat", default=None, help="the flat field (beam, no sample), same size")
    p.add_argument("--dark", default=None, help="the dark frame (no beam), same size (default: none)")
    p.add_argument("--counts-per-unit", type=_positive, default=None,
                   help="without --flat: the counts of the flat field in an image already relative to it")
    p.add_argument("--pixel-um", type=_positive, default=None, help="pixel size at the sample (default: the file's)")
    p.add_argument("--axis-x-um", type=float, default=None, help="x of the lineout band's centre (default: the middle)")
    p.add_argument("--band-um", type=_positive, default=10.0, help="width of the lineout band (default 10)")
    p.add_argument("--y0-um", type=float, default=0.0, help="y of the bottom row's centre (default 0)")
    p.add_argument("--distance-mm", type=_positive, default=pci.DISTANCE_MM, help="sample to detector (default 110)")
    p.add_argument("--energy-keV", type=_positive, default=pci.E_KEV, help="photon energy (default 7)")
    p.add_argument("--front-rule", choices=pci.FRONT_RULES, default="pattern",
                   help="fronts by their Fresnel pattern and the light's displacement (default), or 'ramp': "
                        "the forward model of finite-width fronts too, where rays cross (docs/pci.md; slower)")
    p.add_argument("--detector-fwhm-um", type=_positive, default=pci.DETECTOR_FWHM_UM,
                   help="the detector's resolution (FWHM, default 0.4), for the sharp-front model")
    p.add_argument("--out", type=output_folder, default=None, help="output folder (default: next to IMAGE, <stem>_pci)")
    return p


def _read(path: str, pixel_um, what: str) -> tuple[np.ndarray, float]:
    if not Path(path).is_file():
        raise ValueError(f"{what}={path!r} is not a file")
    try:
        return pci.read_detector_image(path, pixel_um)
    except OSError as err:  # not an image Pillow can read
        raise ValueError(f"{what}={path!r} is not a readable PNG or TIFF ({err})") from None


def relative_image(args) -> tuple[np.ndarray, float]:
    """The flat-field-corrected image and its pixel size, after every check of the inputs."""
    image, pixel = _read(args.image, args.pixel_um, "IMAGE")
    if args.flat is None:
        if args.counts_per_unit is None:
            raise ValueError("give --flat FLAT (the beam with no sample), or --counts-per-unit for an image already "
                             "relative to its flat field")
        return image / args.counts_per_unit, pixel
    if args.counts_per_unit is not None:
        raise ValueError("--counts-per-unit is for an image without --flat; give one or the other")
    flat, _ = _read(args.flat, pixel, "--flat")
    dark = None if args.dark is None else _read(args.dark, pixel, "--dark")[0]
    return pci.flat_field_corrected(image, flat, dark, names=("IMAGE", "--flat", "--dark")), pixel


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:  # every check before any file is written
        if not E_RANGE_KEV[0] <= args.energy_keV <= E_RANGE_KEV[1]:
            raise ValueError(f"--energy-keV={args.energy_keV:g} is not allowed; it must lie in "
                             f"{E_RANGE_KEV[0]}-{E_RANGE_KEV[1]:g} keV")
        if args.dark is not None and args.flat is None:
            raise ValueError("--dark needs --flat (the dark frame is taken off the image and the flat field)")
        relative, pixel = relative_image(args)
        x = pixel * np.arange(relative.shape[1])
        y = args.y0_um + pixel * np.arange(relative.shape[0])
        centre = float(0.5 * (x[0] + x[-1])) if args.axis_x_um is None else args.axis_x_um
        I = pci.lineout(relative, x, centre, args.band_um)
    except ValueError as err:
        print(f"tishock pci-image: error: {err}", file=sys.stderr)
        return 2
    fresnel = math.sqrt(pci.wavelength_nm(args.energy_keV) * 1e-3 * args.distance_mm * 1e3)
    delta, beta = pci.optical_constants("C", args.energy_keV)  # the ramp rule's absorption: diamond's
    found = pci.find_fronts(y, I, fresnel, detector_fwhm_um=args.detector_fwhm_um, rule=args.front_rule,
                            beta_over_delta=beta / delta)
    out = Path(args.out) if args.out else Path(args.image).with_name(Path(args.image).stem + "_pci")
    write_lineout_csv(out / "lineout.csv", y, I, pci.displacement_um(y, I, 4.0 * fresnel))
    plot_lineouts(out / "lineout.png", [(f"{Path(args.image).name} (orange: fronts found)", y, I, found,
                                         {"elastic": None, "plastic": None})])
    io.write_json_atomic(out / "fronts.json", {
        "image": str(args.image), "flat": args.flat, "dark": args.dark, "counts_per_unit": args.counts_per_unit,
        "pixel_um": pixel, "axis_x_um": centre, "band_um": args.band_um, "y0_um": args.y0_um,
        "distance_mm": args.distance_mm, "energy_keV": args.energy_keV, "sqrt_lambda_z_um": fresnel,
        "detector_fwhm_um": args.detector_fwhm_um,
        "rule": pci.front_rule_text(args.front_rule),
        "fronts": found})
    print("fronts at " + (", ".join(f"{f['y_um']:.2f}" for f in found) or "none") + f" um; wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

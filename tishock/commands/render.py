"""``tishock render RUN_DIR [--field F] [--clim LO HI] [--crop X0 X1 Y0 Y1] [--pixel-um P]``:
render every frame of a finished run folder again into RUN_DIR/renders/ (tishock.render)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tishock.render import render_run
from tishock.commands.paths import run_folder


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tishock render",
                                description="Render the frames of a finished run folder to RUN_DIR/renders/.")
    p.add_argument("run_dir", metavar="RUN_DIR", type=run_folder)
    p.add_argument("--field", default="theta_dot_per_ns", help="point field to map (default theta_dot_per_ns)")
    p.add_argument("--clim", nargs=2, type=float, metavar=("LO", "HI"), help="colour range (default from the data)")
    p.add_argument("--crop", nargs=4, type=float, metavar=("X0", "X1", "Y0", "Y1"), help="window in um")
    p.add_argument("--pixel-um", type=float, help="pixel size in um (default: two particle spacings)")
    p.add_argument("--cmap", default="RdBu_r", help="matplotlib colour map name (default RdBu_r)")
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        written = render_run(args.run_dir, field=args.field, clim=args.clim, crop=args.crop,
                             pixel_um=args.pixel_um, cmap=args.cmap)
    except (ValueError, FileNotFoundError) as err:
        parser.error(str(err))
    print(f"wrote {len(written)} renders to {Path(args.run_dir) / 'renders'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

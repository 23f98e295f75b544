"""``tishock report RUN_DIR``: a finished run against the paper's Table 1 and the measured wave
speeds, as text (RUN_DIR/report.txt, also printed) and a plot (RUN_DIR/renders/speeds.png)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tishock import io, render
from tishock.report import format_report


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="tishock report", description=__doc__.splitlines()[0])
    p.add_argument("run_dir")
    args = p.parse_args(argv)
    run = Path(args.run_dir)
    try:
        summary = io.read_json(run / "summary.json")
    except ValueError as err:
        print(f"tishock report: error: {err} (is this a finished run folder?)", file=sys.stderr)
        return 2
    text = format_report(summary)
    io.atomic_write_bytes(run / "report.txt", text.encode())
    render.plot_speeds(summary, run / "renders" / "speeds.png")
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())

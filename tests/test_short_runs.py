"""Runs of any end time: before the drive reaches the sample, between two front samples, before
the first output time, in 1D and 2D; each writes its whole folder and says what happened."""

import json

import numpy as np
import pytest

from helpers import MIDPOINT_BOOKS
from tishock import io

#: the ablator's shock reaches the diamond at 1.73 ns at 6e12 W/cm^2 (the built-in profile table)
DRIVE_STARTS_NS = 1.73

SCENES = {1: ["diamond-1d", "--D-um", "1.0"],
          2: ["diamond-2d", "--D-um", "4.0", "--width-um", "200", "--depth-um", "100"]}



@pytest.mark.parametrize("dim, t_end_ns", [(1, 0.05), (1, 0.25), (1, 1.0), (1, 2.45), (2, 0.3), (2, 2.45)],
                         ids=lambda v: str(v))
def test_a_run_of_any_end_time_writes_its_folder(tishock, tmp_path, dim, t_end_ns):
    out = tmp_path / "run"
    code, stdout, stderr = tishock("run", *SCENES[dim], "--t-end-ns", t_end_ns, "--out", out)
    assert code == 0, stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["t_end_ns"] == pytest.approx(t_end_ns, abs=1e-9)  # the run ends on its end time
    fronts = io.read_fronts(out / "fronts.csv")
    t, y_el, y_pl = fronts["t_ns"], fronts["y_elastic_um"], fronts["y_plastic_um"]
    assert t[-1] == pytest.approx(t_end_ns, abs=1e-6) and np.all(np.diff(t) > 0)
    frames = io.read_pvd(out)
    assert len(frames) == 1 and frames[0][0] == pytest.approx(t_end_ns, abs=1e-9)  # the last state, as a frame
    assert summary["waves"] == []  # no output time (3 ns) inside the run
    assert (out / "renders" / "fronts.png").exists() and (out / "renders" / "profiles.png").exists()
    if dim == 2:
        assert (out / "renders" / "theta_dot_per_ns_0000.png").exists()
    entered = bool(np.any(np.isfinite(y_el)) or np.any(np.isfinite(y_pl)))
    assert entered == (t_end_ns > DRIVE_STARTS_NS)
    if entered:
        assert summary["note"] is None
        print(f"dim {dim}, t_end {t_end_ns}: energy books {summary['books']['energy_error_rel']:.2e}")
        assert abs(summary["books"]["energy_error_rel"]) < MIDPOINT_BOOKS  # measured 1.6e-16 (1D), 5.8e-16 (2D)
    else:
        assert summary["note"] == (f"no wave has entered the sample yet by t = {t_end_ns:g} ns (the drive starts "
                                   f"to move the sample's face at {DRIVE_STARTS_NS:g} ns)")
        assert "no wave has entered the sample yet" in stdout
        # the drive has done no measurable work: no error ratios of round-off over round-off
        assert summary["books"]["energy_error_rel"] is None and summary["books"]["momentum_error_rel"] is None


def test_an_end_time_on_an_output_time_writes_no_extra_frame(tishock, tmp_path):
    out = tmp_path / "run"
    code, _, stderr = tishock("run", *SCENES[1], "--t-end-ns", 3.0, "--out", out, "--no-render")
    assert code == 0, stderr
    assert [t for t, _ in io.read_pvd(out)] == [3.0]
    summary = json.loads((out / "summary.json").read_text())
    assert [w["t_ns"] for w in summary["waves"]] == [3.0] and summary["waves"][0]["plastic"] is not None

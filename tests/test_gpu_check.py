"""Issue 8: the GPU check script runs end to end (here with --arch cpu: the bench, and the short 2D
slab in f32 against f64, which must agree within the script's tolerances)."""

import json
import tempfile

from tishock.commands import gpu_check


def test_gpu_check_script_runs_and_f32_agrees_with_f64(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where its short runs write
    assert gpu_check.main(["--arch", "cpu", "--n", "10000"]) == 0
    assert list(tmp_path.iterdir()) == []  # the short runs' output folders are removed
    out = capsys.readouterr().out
    report = json.loads(out[out.index("{"):])
    assert report["disagreements"] == []
    assert {(r["precision"], r["n"]) for r in report["bench"]} == {("f32", 10000), ("f64", 10000)}
    assert all(v > 0 for v in report["short_run_particle_steps_per_s"].values())

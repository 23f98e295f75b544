"""tishock sweep: grid parsing and validation, a 4-run sweep on a 2-worker local Dask cluster,
a killed sweep that resumes without re-running its finished runs, a failed run that does not stop
the sweep."""

import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from helpers import HANG_S
from tishock.commands import sweep
from tishock.io import scene_toml
from tishock.scenarios.diamond import DiamondScene

#: small 1D runs (160 particles, ~3-5 s each with start-up)
BASE = DiamondScene(dim=1, D_um=1.0, t_end_ns=7.0, length_um=150.0, output_times_ns=(5.0, 7.0))
GRID = {"Y_GPa": [60.0, 80.0], "poisson": [0.12, 0.18]}
SET_ARGS = ["--set", "Y_GPa=60,80", "--set", "poisson=0.12,0.18"]


def test_parse_values():
    assert sweep.parse_values("50,70,90", "Y_GPa") == [50, 70, 90]
    assert sweep.parse_values("0.05:0.25:5", "poisson") == [0.05, 0.1, 0.15, 0.2, 0.25]
    assert sweep.parse_values("linear_usup, generalized_mg", "eos") == ["linear_usup", "generalized_mg"]
    assert sweep.parse_values("6e12", "intensity_W_cm2") == [6e12]
    assert sweep.parse_set("Y_GPa=40:100:3") == ("Y_GPa", [40.0, 70.0, 100.0])
    for bad in ("1:2:x", "1:2:0", "1,,2", ""):
        with pytest.raises(ValueError, match="not allowed"):
            sweep.parse_values(bad, "Y_GPa")
    with pytest.raises(ValueError, match="KEY=VALUE"):
        sweep.parse_set("Y_GPa")


def test_grid_is_validated_before_any_run():
    points = sweep.grid_points(BASE, {"Y_GPa": [60, 80], "poisson": [0.12, 0.18]})
    assert [name for name, _, _ in points] == ["Y_GPa=60__poisson=0.12", "Y_GPa=60__poisson=0.18",
                                               "Y_GPa=80__poisson=0.12", "Y_GPa=80__poisson=0.18"]
    assert all(isinstance(p["Y_GPa"], float) for _, p, _ in points)  # whole numbers become floats
    assert points[3][2].Y_GPa == 80.0 and points[3][2].poisson == 0.18 and points[3][2].D_um == 1.0
    assert sweep.run_name({}) == "base"
    cases = {"Y_GP": "did you mean 'Y_GPa'", "output_times_ns": "cannot be swept"}
    for key, message in cases.items():
        with pytest.raises(ValueError, match=message):
            sweep.grid_points(BASE, {key: [1.0]})
    with pytest.raises(ValueError, match=r"Y_GPa=-1.*>= 0"):
        sweep.grid_points(BASE, {"Y_GPa": [50.0, -1.0]})
    with pytest.raises(ValueError, match="Y_GPa takes a number"):
        sweep.grid_points(BASE, {"Y_GPa": ["abc"]})
    with pytest.raises(ValueError, match="above the profile table"):
        sweep.grid_points(BASE, {"intensity_W_cm2": [6e12, 2e13]})
    with pytest.raises(ValueError, match="same run name"):
        sweep.grid_points(BASE, {"poisson": [0.15, 0.15000000000001]})


def test_sweep_folder_is_not_overwritten(tmp_path):
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="not a sweep folder"):
        sweep.prepare_sweep_dir(tmp_path / "other", resume=False, overwrite=True)
    assert (tmp_path / "other" / "notes.txt").exists()
    out = sweep.prepare_sweep_dir(tmp_path / "s", resume=False, overwrite=False)
    (out / "sweep.json").write_text("{}")
    with pytest.raises(ValueError, match="--resume"):
        sweep.prepare_sweep_dir(out, resume=False, overwrite=False)
    assert sweep.prepare_sweep_dir(out, resume=True, overwrite=False) == out
    with pytest.raises(ValueError, match="exclude each other"):
        sweep.prepare_sweep_dir(out, resume=True, overwrite=True)


@pytest.fixture(scope="module")
def clean_sweep(tmp_path_factory):
    """The 4-run sweep, uninterrupted, on a local cluster of 2 workers."""
    out = tmp_path_factory.mktemp("sweep") / "clean"
    rows = sweep.run_sweep(BASE, GRID, out, workers=2)
    return out, rows


def test_sweep_of_four_runs_on_two_workers(clean_sweep):
    out, rows = clean_sweep
    assert [(r["Y_GPa"], r["poisson"]) for r in rows] == [(60.0, 0.12), (60.0, 0.18), (80.0, 0.12), (80.0, 0.18)]
    assert all(r["status"] == "done" for r in rows)
    table = sweep.read_table(out / "sweep.csv")
    assert [(r["name"], r["Y_GPa"], r["poisson"], r["V_elastic_kms"]) for r in table] == \
        [(r["name"], r["Y_GPa"], r["poisson"], r["V_elastic_kms"]) for r in rows]
    for r in rows:
        run = out / r["run_dir"]
        assert (run / "summary.json").exists() and (run / "scene.toml").read_text() == scene_toml(
            dataclasses.replace(BASE, Y_GPa=r["Y_GPa"], poisson=r["poisson"]))
        assert 18.0 < r["V_elastic_kms"] < 21.0
        assert 16.0 < r["V_plastic_5ns_kms"] < r["V_elastic_kms"]
        assert r["particles"] > 100 and r["steps"] > 100
    by = {(r["Y_GPa"], r["poisson"]): r for r in rows}
    for Y in (60.0, 80.0):  # the precursor is slower at the larger Poisson ratio (smaller G/B)
        assert by[(Y, 0.12)]["V_elastic_kms"] - by[(Y, 0.18)]["V_elastic_kms"] > 0.4
    for eta in (0.12, 0.18):  # and its amplitude grows with Y (the HEL)
        assert by[(80.0, eta)]["u_elastic_kms"] > 1.2 * by[(60.0, eta)]["u_elastic_kms"]


def _finished_runs(out: Path) -> dict:
    """name -> (inode, mtime_ns) of summary.json of every run that has finished."""
    found = {}
    for run in (out / "runs").iterdir():
        if (run / "manifest.json").exists():
            st = (run / "summary.json").stat()
            found[run.name] = (st.st_ino, st.st_mtime_ns)
    return found


def test_killed_sweep_resumes_without_rerunning_finished_runs(clean_sweep, tmp_path):
    base_file = tmp_path / "base.toml"
    base_file.write_text(scene_toml(BASE))
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "tishock.commands.cli", "sweep", str(base_file), *SET_ARGS, "--out", str(out), "--workers", "2"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    table = out / "sweep.csv"
    deadline = time.monotonic() + HANG_S
    while not (table.exists() and len(table.read_text().splitlines()) >= 2):
        assert proc.poll() is None, "the sweep ended before any run finished"
        assert time.monotonic() < deadline, f"no run finished within {HANG_S} s"
        time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep, its Dask workers and their runs
    proc.wait()
    finished = _finished_runs(out)
    rows_at_kill = sweep.read_table(table)
    assert 1 <= len(rows_at_kill) < 4 and {r["name"] for r in rows_at_kill} <= set(finished)

    again = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=HANG_S)
    assert again.returncode == 0, again.stderr[-2000:]
    for name in finished:
        assert f"skipped {name}: finished in an earlier sweep" in again.stdout
    assert f"({len(finished)} finished before, {4 - len(finished)} to run)" in again.stdout
    after = _finished_runs(out)
    assert {name: after[name] for name in finished} == finished  # the same files: not run again
    assert len(after) == 4

    rows = sweep.read_table(table)
    clean = {r["name"]: r for r in clean_sweep[1]}
    assert [r["name"] for r in rows] == [r["name"] for r in clean_sweep[1]]
    for r in rows:  # resumed or not, every run gives what the uninterrupted sweep gave
        ref = clean[r["name"]]
        assert r["status"] == "done"
        for key in ("V_elastic_kms", "u_elastic_kms", "V_plastic_5ns_kms", "V_plastic_7ns_kms", "steps"):
            assert r[key] == pytest.approx(ref[key], rel=1e-12), (r["name"], key)

    refused = subprocess.run(cmd, capture_output=True, text=True, timeout=HANG_S)
    assert refused.returncode == 2 and "--resume" in refused.stderr


def test_failed_run_is_recorded_and_the_others_go_on(tmp_path):
    good, bad = (sweep.RunSpec(name, {}, text, str(tmp_path / "runs" / name), str(tmp_path / "logs" / f"{name}.log"),
                               "f64", "cpu", 1, False)
                 for name, text in (("good", scene_toml(BASE)), ("bad", "[scene]\nY_GPa = -1.0\n")))
    rows = {}
    sweep._execute([bad, good], None, 2, lambda row, seconds: rows.setdefault(row["name"], row))
    assert rows["good"]["status"] == "done" and 18 < rows["good"]["V_elastic_kms"] < 21
    assert rows["bad"]["status"] == "failed"
    assert "exit 2" in rows["bad"]["error"] and "Y_GPa=-1.0 is not allowed" in rows["bad"]["error"]
    assert "Y_GPa=-1.0 is not allowed" in (tmp_path / "logs" / "bad.log").read_text()
    assert (tmp_path / "logs" / "bad.scene.toml").read_text() == "[scene]\nY_GPa = -1.0\n"  # what it was given


def test_parquet_table_or_a_clear_error_without_pyarrow(clean_sweep, tmp_path):
    import importlib.util

    rows = clean_sweep[1]
    if importlib.util.find_spec("pyarrow") is None:
        with pytest.raises(ValueError, match="--parquet needs pyarrow"):
            sweep.run_sweep(BASE, GRID, tmp_path / "p", parquet=True)
        assert not (tmp_path / "p").exists()  # refused before anything is written
        return
    import pyarrow.parquet as pq

    sweep.write_table(tmp_path, rows, list(GRID), parquet=True)
    table = pq.read_table(tmp_path / "sweep.parquet").to_pylist()
    assert [(r["name"], r["V_elastic_kms"]) for r in table] == [(r["name"], r["V_elastic_kms"]) for r in rows]

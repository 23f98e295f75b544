"""tishock fit: the data format, model values from fronts, the misfit surface and its
uncertainties against an analytic linear model, and a fit of synthetic fronts made by tishock
with known Y and Poisson ratio that recovers them."""

import dataclasses
import json
import math

import numpy as np
import pytest

from tishock.commands import fit, sweep
from tishock.scenarios.diamond import DiamondScene


def test_paper_data_parse():
    data = fit.read_data(fit.PAPER_DATA)
    assert [(o.wave, o.quantity, o.value, o.error) for o in data] == [
        ("elastic", "speed", 19.0, 0.5), ("plastic", "speed", 17.2, 0.5), ("plastic", "speed", 15.2, 0.5)]
    assert all(o.t1_ns > o.t0_ns for o in data)
    assert data[1].label == "plastic_speed_4.5-5.5ns_kms"


@pytest.mark.parametrize("row, message", [
    ("shear,speed,4,5,19,0.5", "wave='shear' is not allowed"),
    ("elastic,velocity,4,5,19,0.5", "quantity='velocity' is not allowed"),
    ("elastic,speed,4,,19,0.5", "a speed needs a window"),
    ("elastic,speed,4,4.1,19,0.5", "a speed needs a window"),
    ("elastic,position,4,5,19,0.5", "leave t1_ns empty"),
    ("elastic,speed,4,5,19,0", "error='0' is not allowed"),
    ("elastic,speed,4,5,fast,0.5", "value='fast' is not allowed"),
    ("elastic,speed,-1,5,19,0.5", "t0_ns=-1 is not allowed"),
])
def test_bad_data_is_refused_with_its_line(tmp_path, row, message):
    path = tmp_path / "data.csv"
    path.write_text("# a comment\nwave,quantity,t0_ns,t1_ns,value,error\nplastic,position,6,,80,1\n" + row + "\n")
    with pytest.raises(ValueError, match=message) as err:
        fit.read_data(path)
    assert "line 4" in str(err.value)


def test_missing_column_is_named(tmp_path):
    path = tmp_path / "data.csv"
    path.write_text("wave,quantity,t0_ns,value,error\nelastic,speed,4,19,0.5\n")
    with pytest.raises(ValueError, match="missing column.*t1_ns"):
        fit.read_data(path)


def test_model_values_from_fronts():
    t = np.round(np.arange(0.1, 10.05, 0.1), 10)
    y_el = np.where(t >= 3.0, 19.0 * t - 3.0, np.nan)
    y_pl = np.where((t >= 3.0) & (t <= 8.0), 17.0 * t - 4.0 - 0.05 * (t - 3.0) ** 2, np.nan)
    fronts = (t, y_el, y_pl)
    obs = fit.Observation("elastic", "speed", 4.0, 9.0, 0.0, 1.0)
    assert fit.model_value(obs, fronts) == pytest.approx(19.0, rel=1e-12)
    # the plastic slope over 4.5..5.5: 17 - 0.1 (t - 3) at the centre
    assert fit.model_value(dataclasses.replace(obs, wave="plastic", t0_ns=4.5, t1_ns=5.5), fronts) == \
        pytest.approx(17.0 - 0.1 * 2.0, rel=1e-9)
    assert math.isnan(fit.model_value(dataclasses.replace(obs, wave="plastic", t0_ns=8.5, t1_ns=9.5), fronts))
    pos = fit.Observation("elastic", "position", 5.05, None, 0.0, 1.0)
    assert fit.model_value(pos, fronts) == pytest.approx(19.0 * 5.05 - 3.0, rel=1e-12)
    assert fit.model_value(dataclasses.replace(pos, t0_ns=8.0, wave="plastic"), fronts) == pytest.approx(
        17.0 * 8 - 4.0 - 0.05 * 25)
    assert math.isnan(fit.model_value(dataclasses.replace(pos, t0_ns=2.0), fronts))


def _linear_case(truth, A, b, errors, axes):
    """Runs on the grid `axes` whose measured values are A p + b (exactly linear in p)."""
    nodes = np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(axes), -1).T
    model = nodes @ A.T + b
    data = [fit.Observation("elastic", "speed", 1.0, 2.0, float(v), float(e))
            for v, e in zip(A @ truth + b, errors)]
    return nodes, model, data


def test_uncertainty_of_a_linear_model_is_its_covariance():
    """For model values linear in the parameters chi^2 is exactly quadratic: the profile
    Delta chi^2 = 1 half-widths are sqrt(diag((A^T W A)^-1))."""
    truth = np.array([63.0, 0.137])
    A = np.array([[0.02, -19.0], [0.03, -6.0], [0.01, 0.0]])  # km/s per GPa, per unit Poisson ratio (r = 0.74)
    b = np.array([21.0, 15.0, 16.0])
    errors = np.array([0.3, 0.2, 0.25])
    nodes, model, data = _linear_case(truth, A, b, errors, [np.linspace(40, 100, 7), np.linspace(0.05, 0.25, 5)])
    s = fit.misfit_surface(["Y_GPa", "poisson"], nodes, model, data)
    res = fit.best_fit(s)
    cov = np.linalg.inv(A.T @ np.diag(errors ** -2.0) @ A)
    sigma = np.sqrt(np.diag(cov))
    steps = [60 / 240, 0.2 / 240]
    for i, name in enumerate(("Y_GPa", "poisson")):
        u = res["uncertainty"][name]
        assert res["best"][name] == pytest.approx(truth[i], abs=steps[i])
        assert u["minus"] == pytest.approx(sigma[i], abs=1.5 * steps[i])
        assert u["plus"] == pytest.approx(sigma[i], abs=1.5 * steps[i])
        assert u["status"] == "constrained"
        # the joint 68 % region: half-width sqrt(2.30 cov_ii)
        lo, hi = res["joint_68"][name]
        assert 0.5 * (hi - lo) == pytest.approx(math.sqrt(2.30) * sigma[i], abs=1.5 * steps[i])
    # uniform inside the ellipse: the coordinates' correlation is the covariance's
    assert res["joint_68"]["correlation"] == pytest.approx(cov[0, 1] / (sigma[0] * sigma[1]), abs=0.02)
    assert res["chi2_min"] < 1e-3
    assert s.max_residual_sigma < 1e-9


def test_a_parameter_the_data_do_not_see_is_reported_unconstrained():
    truth = np.array([63.0, 0.137])
    A = np.array([[0.0, -19.0], [0.0, 2.0]])  # nothing depends on Y
    nodes, model, data = _linear_case(truth, A, np.array([21.0, 15.0]), np.array([0.3, 0.2]),
                                      [np.linspace(40, 100, 4), np.linspace(0.05, 0.25, 4)])
    res = fit.best_fit(fit.misfit_surface(["Y_GPa", "poisson"], nodes, model, data))
    assert res["uncertainty"]["Y_GPa"]["status"] == "unconstrained"
    assert "not constrained" in res["uncertainty"]["Y_GPa"]["note"]
    assert res["uncertainty"]["poisson"]["status"] == "constrained"
    # the truth outside the grid: the best fit sits on its edge and says so
    nodes, model, data = _linear_case(np.array([63.0, 0.30]), np.array([[0.03, -19.0], [0.03, 2.0]]),
                                      np.array([21.0, 15.0]), np.array([0.3, 0.2]),
                                      [np.linspace(40, 100, 4), np.linspace(0.05, 0.25, 4)])
    res = fit.best_fit(fit.misfit_surface(["Y_GPa", "poisson"], nodes, model, data))
    assert res["best"]["poisson"] == pytest.approx(0.25) and res["uncertainty"]["poisson"]["status"] == "edge"


#: the synthetic case: 1D runs of 160 particles; the truth between the grid's nodes
FIT_BASE = DiamondScene(dim=1, D_um=1.0, t_end_ns=8.0, length_um=150.0, output_times_ns=(5.0, 8.0))
TRUTH = {"Y_GPa": 62.0, "poisson": 0.13}
FIT_GRID = {"Y_GPa": [50.0, 65.0, 80.0], "poisson": [0.09, 0.14, 0.19]}
TEMPLATE = [fit.Observation("elastic", "speed", 3.5, 7.5, 0.0, 0.1),
            fit.Observation("plastic", "speed", 4.5, 5.5, 0.0, 0.15),
            fit.Observation("plastic", "speed", 7.0, 8.0, 0.0, 0.15),
            fit.Observation("elastic", "position", 7.0, None, 0.0, 0.5),
            fit.Observation("plastic", "position", 7.0, None, 0.0, 0.5)]


def test_fit_of_synthetic_fronts_recovers_the_truth(tmp_path):
    truth_rows = sweep.run_sweep(dataclasses.replace(FIT_BASE, **TRUTH), {}, tmp_path / "truth", workers=1)
    data = fit.synthetic_data(tmp_path / "truth" / truth_rows[0]["run_dir"], TEMPLATE)
    assert all(np.isfinite(o.value) for o in data)
    fit.write_data(tmp_path / "synthetic.csv", data)
    assert fit.read_data(tmp_path / "synthetic.csv") == data

    out = tmp_path / "fit"
    code = fit.main([str(tmp_path / "synthetic.csv"), "--base", str(_base_file(tmp_path)), "--out", str(out),
                     "--Y-GPa", "50,65,80", "--poisson", "0.09:0.19:3", "--workers", "2"])
    assert code == 0
    res = json.loads((out / "fit.json").read_text())
    assert res["parameters"] == ["Y_GPa", "poisson"] and res["runs"] == 9 and not res["failed_runs"]
    for name, span in (("Y_GPa", 30.0), ("poisson", 0.10)):
        u = res["uncertainty"][name]
        assert u["status"] == "constrained", u
        assert u["lo"] <= TRUTH[name] <= u["hi"], (name, res["best"][name], u)
        assert 0 < u["hi"] - u["lo"] < 0.5 * span  # finite, and it says something
    assert res["chi2_min"] < 1.0
    assert (out / "fit_surface.png").stat().st_size > 10_000
    misfit = sweep.read_table(out / "misfit.csv")
    assert len(misfit) == 9 and all(r["chi2"] is not None and r["chi2"] > 0 for r in misfit)


def _base_file(tmp_path):
    from tishock.io import scene_toml

    path = tmp_path / "base.toml"
    path.write_text(scene_toml(FIT_BASE))
    return path


def test_cli_refuses_bad_input_before_any_run(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("wave,quantity,t0_ns,t1_ns,value,error\nelastic,speed,4,11,19,-1\n")
    assert fit.main([str(bad), "--out", str(tmp_path / "f1")]) == 2
    assert "error='-1' is not allowed" in capsys.readouterr().err
    assert fit.main(["--out", str(tmp_path / "f2"), "--Y-GPa=-10,70"]) == 2
    assert "grid point Y_GPa=-10, poisson=0.05: Y_GPa=-10.0 is not allowed" in capsys.readouterr().err
    base = tmp_path / "short.toml"
    base.write_text("[scene]\ndim = 1\nD_um = 1.0\nt_end_ns = 8.0\n")
    assert fit.main(["--base", str(base), "--out", str(tmp_path / "f3")]) == 2
    assert "t_end_ns=8 is not allowed; the data need the fronts until 11 ns" in capsys.readouterr().err
    assert not any((tmp_path / f).exists() for f in ("f1", "f2", "f3"))

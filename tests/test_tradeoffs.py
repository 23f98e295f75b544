"""Issue 8: the trade study's machinery (tishock tradeoffs --quick): runs through the sweep, errors
against the finest run, the doc with its table, plot and presets."""

import pytest

from tishock.commands import tradeoffs

from helpers import paper_table1


def waves_by_time(summary: dict) -> dict:
    """(t_ns, wave) -> state of every wave a summary reports."""
    return {(float(w["t_ns"]), k): w[k] for w in summary["waves"] for k in ("elastic", "plastic") if w[k]}


def test_quick_trade_study_writes_the_doc(tmp_path):
    doc = tmp_path / "tradeoffs.md"
    table = tmp_path / "tradeoffs.csv"
    assert tradeoffs.main(["--quick", "--out", str(tmp_path / "study"), "--doc", str(doc), "--workers", "2",
                           "--table", str(table)]) == 0
    assert len(table.read_text().splitlines()) == 1 + 7  # the header and the quick study's seven runs (all 1D)
    text = doc.read_text()
    rows = [ln for ln in text.splitlines() if ln.startswith("| 1 |")]
    assert len(rows) == 7
    assert (tmp_path / "tradeoffs.png").stat().st_size > 10_000
    assert "## Presets" in text and "**quick**" in text and "**paper**" in text
    records = tradeoffs.run_study(tradeoffs.study(quick=True), tmp_path / "study", workers=2, resume=True,
                                  log=lambda *a: None)  # resumed: every run is found finished
    by = {(r["axis"], r["D_um"], r["precision"], r["cfl"]): r for r in records}
    ref = by[("D", 0.5, "f64", 0.3)]
    # one reference per contact-state order, its finest run; the others are measured against it: the
    # D = 1 run's errors recomputed here from the two summaries (the same arithmetic on the same
    # numbers: exact)
    ref2 = by[("second order", 0.5, "f64", 0.3)]
    assert [r for r in records if r["reference"]] == [ref, ref2] and ref["D_um"] == min(r["D_um"] for r in records)
    assert by[("second order", 1.0, "f64", 0.3)]["state_pct"] > 0
    coarse = by[("D", 1.0, "f64", 0.3)]
    a, b = waves_by_time(coarse["summary"]), waves_by_time(ref["summary"])
    common = [k for k in a if k in b]
    assert {t for t, _ in common} == {3.0, 5.0}  # the quick study ends at 6 ns
    state = max(100 * abs(a[k][q] / b[k][q] - 1) for k in common for q in ("u_kms", "P_GPa"))
    front = max(abs(a[k]["y_um"] - b[k]["y_um"]) for k in common if k[0] in tradeoffs.COMPARE_TIMES_NS)
    assert coarse["state_pct"] == state > 0 and coarse["front_um"] == front > 0
    # and the reference against the paper's Table 1, read here from the CSV
    table = paper_table1()
    ours = waves_by_time(ref["summary"])
    table1 = max(100 * abs(ours[(t, wave)][q] / table[t][wave][q] - 1) for t, wave in ours
                 if t in table and table[t][wave] for q in ("u_kms", "rho_gcc", "P_GPa"))
    assert ref["table1_pct"] == pytest.approx(table1, rel=1e-12) and ref["table1_pct"] > 0
    # coarser is worse; f32 changes nothing that matters; CFL 0.6 stays as close as CFL 0.3
    assert by[("D", 2.0, "f64", 0.3)]["front_um"] > by[("D", 1.0, "f64", 0.3)]["front_um"] > 0
    assert by[("f32", 1.0, "f32", 0.3)]["state_pct"] == pytest.approx(by[("D", 1.0, "f64", 0.3)]["state_pct"], abs=0.1)
    assert by[("CFL", 1.0, "f64", 0.6)]["front_um"] < 2 * by[("D", 1.0, "f64", 0.3)]["front_um"]


def test_presets_fill_what_the_command_line_leaves_open():
    from tishock import presets
    from tishock.commands import cli

    def parsed(*argv):
        args = cli.build_parser().parse_args(["run", *argv])
        cli._apply_preset(args)
        return args

    args = parsed("diamond-2d", "--preset", "quick")
    assert (args.D_um, args.precision) == (presets.PRESETS["quick"][2]["D_um"], presets.PRESETS["quick"][2]["precision"])
    args = parsed("diamond-1d", "--preset", "paper", "--D-um", "0.2", "--precision", "f32")
    assert (args.D_um, args.precision) == (0.2, "f32")
    assert parsed("diamond-1d").precision == "f64" and parsed("diamond-1d").D_um is None
    with pytest.raises(SystemExit):
        parsed("diamond-2d", "--preset", "fastest")
    with pytest.raises(ValueError, match="preset='fastest' is not known"):
        presets.options("fastest", 2)

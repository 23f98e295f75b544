"""Issue 8: the trade study's machinery (tishock tradeoffs --quick): runs through the sweep, errors
against the finest run, the doc with its table, plot and presets."""

import pytest

from tishock import tradeoffs


def test_quick_trade_study_writes_the_doc(tmp_path):
    doc = tmp_path / "tradeoffs.md"
    assert tradeoffs.main(["--quick", "--out", str(tmp_path / "study"), "--doc", str(doc), "--workers", "2"]) == 0
    text = doc.read_text()
    rows = [ln for ln in text.splitlines() if ln.startswith("| 1 |")]
    assert len(rows) == 5
    assert (tmp_path / "tradeoffs.png").stat().st_size > 10_000
    assert "## Presets" in text and "**quick**" in text and "**paper**" in text
    records = tradeoffs.run_study(tradeoffs.study(quick=True), tmp_path / "study", workers=2, resume=True,
                                  log=lambda *a: None)  # resumed: every run is found finished
    by = {(r["axis"], r["D_um"], r["precision"], r["cfl"]): r for r in records}
    ref = by[("D", 0.5, "f64", 0.3)]
    assert ref["reference"] and ref["state_pct"] == 0 and ref["front_um"] == 0
    # coarser is worse; f32 changes nothing that matters; CFL 0.6 stays as close as CFL 0.3
    assert by[("D", 2.0, "f64", 0.3)]["front_um"] > by[("D", 1.0, "f64", 0.3)]["front_um"] > 0
    assert by[("f32", 1.0, "f32", 0.3)]["state_pct"] == pytest.approx(by[("D", 1.0, "f64", 0.3)]["state_pct"], abs=0.1)
    assert by[("CFL", 1.0, "f64", 0.6)]["front_um"] < 2 * by[("D", 1.0, "f64", 0.3)]["front_um"]


def test_presets_fill_what_the_command_line_leaves_open():
    from tishock import cli, presets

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

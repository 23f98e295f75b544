"""Issue 35, point 8: every command that writes checks its output paths when it reads its command
line, before any work: a path it cannot write exits 2 with a message naming the option."""

import importlib

import pytest

#: (command module, its arguments with the path in the place of {path}, the option argparse names)
WRITERS = [
    ("bench", ["--n", "20000", "--json", "{path}/b.json"], "--json"),
    ("tradeoffs", ["--quick", "--out", "{file}/sub"], "--out"),
    ("tradeoffs", ["--quick", "--doc", "{path}/t.md"], "--doc"),
    ("tradeoffs", ["--quick", "--table", "{path}/t.csv"], "--table"),
    ("fit", ["--out", "{file}/sub"], "--out"),
    ("sweep", ["base.toml", "--set", "Y_GPa=50", "--out", "{file}"], "--out"),
    ("pci", ["{path}"], "run_dir"),
    ("pci", ["--out", "{file}/sub", "{path}"], "--out"),
    ("pci_image", ["shot.png", "--out", "{file}"], "--out"),
    ("eos", ["fit", "--out", "{path}/eos.json"], "--out"),
    ("eos", ["plot", "{path}/eos.png"], "out"),
    ("ablator", ["generate", "{path}/table.csv"], "out"),
    ("ablator", ["plot", "table.csv", "{file}/plots"], "out_dir"),
    ("render", ["{path}"], "RUN_DIR"),
    ("cli", ["run", "piston", "--json", "{path}/p.json"], "--json"),
    ("cli", ["run", "sod", "--json", "{path}/s.json"], "--json"),
]


@pytest.mark.parametrize("module, args, option", WRITERS,
                         ids=[f"{m} {' '.join(a[:1])} {o}" for m, a, o in WRITERS])
def test_a_path_that_cannot_be_written_is_refused_before_any_work(tmp_path, capsys, module, args, option):
    """A folder that does not exist (or a file where a folder should be): exit 2, the option named,
    nothing written."""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    argv = [a.format(path=tmp_path / "no" / "such" / "dir", file=blocker) for a in args]
    main = importlib.import_module(f"tishock.commands.{module}").main
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {option}" in err and ("does not exist" in err or "is a file" in err or "not a folder" in err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_a_read_only_folder_is_refused(tmp_path, capsys):
    from tishock.commands import paths

    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        import os

        if os.access(folder, os.W_OK):  # root writes anywhere: nothing to refuse here
            pytest.skip("this user can write into a read-only folder")
        with pytest.raises(Exception, match="is not writable"):
            paths.output_file(str(folder / "x.json"))
    finally:
        folder.chmod(0o700)


def test_good_paths_pass(tmp_path):
    from tishock.commands import paths

    assert paths.output_file(str(tmp_path / "x.json")) == str(tmp_path / "x.json")
    assert paths.output_folder(str(tmp_path / "new" / "deeper")) == str(tmp_path / "new" / "deeper")
    assert paths.run_folder(str(tmp_path)) == str(tmp_path)

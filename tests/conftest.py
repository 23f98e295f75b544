"""Shared fixtures: Taichi is started once per precision, on the CPU (tests are CPU tests)."""

import os

import pytest

from tishock import runtime


def use_runtime(precision: str = "f64"):
    """Start Taichi on the CPU at this precision unless it already runs so."""
    try:
        rt = runtime.current()
        if rt.precision == precision and not rt.is_gpu:
            return rt
    except RuntimeError:
        pass
    # under pytest-xdist the cores are shared out between its workers
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    threads = int(os.environ.get("TISHOCK_TEST_THREADS", "0")) or max(1, (os.cpu_count() or 1) // workers)
    return runtime.init(arch="cpu", precision=precision, threads=threads)


@pytest.fixture
def f64():
    return use_runtime("f64")


@pytest.fixture
def f32():
    return use_runtime("f32")


@pytest.fixture
def tishock(monkeypatch, capsys):
    """tishock.commands.cli.main in-process on the tests' CPU runtime: argv -> (exit code, stdout, stderr)."""
    from tishock.commands import cli

    use_runtime("f64")
    monkeypatch.setattr(runtime, "init", lambda arch, precision, threads: runtime.current())

    def run(*argv):
        try:
            code = cli.main([str(a) for a in argv])
        except SystemExit as exit_:  # argparse
            code = exit_.code
        out = capsys.readouterr()
        return code, out.out, out.err

    return run

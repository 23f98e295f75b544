"""``tishock sweep``: a grid of diamond runs over any scene options, on Dask distributed.

    tishock sweep BASE.toml --set Y_GPa=50,70,90 --set poisson=0.1:0.2:3 --out runs/sweep1
                  [--workers N | --scheduler tcp://host:8786] [--precision f64] [--arch cpu]
                  [--run-threads 1] [--resume | --overwrite] [--parquet]

BASE.toml is a scene file (a ``[scene]`` table, as ``tishock run scene`` reads); each ``--set
KEY=VALUES`` sweeps one of its options (a DiamondScene field) over a comma list (``50,70,90``,
``linear_usup,generalized_mg``) or a range ``START:STOP:COUNT`` (both ends included). The grid is
the product of all ``--set`` options; every scene of it is validated before any run starts.

Each run is its own process (``tishock run scene ... --no-render``, one Taichi runtime each),
started by a Dask task: on a local cluster of ``--workers`` processes with one thread each by
default (one run per CPU core), or on the cluster whose scheduler is at ``--scheduler`` (its
workers must have tishock installed and see the sweep folder at the same path; each run inherits
its worker's environment, so one worker per GPU with CUDA_VISIBLE_DEVICES set per worker gives one
run per GPU).

The sweep folder::

    OUT/sweep.json        the base scene, the grid, precision, arch, the run names
    OUT/sweep.csv         one row per finished run (rewritten atomically after each one)
    OUT/sweep.parquet     the same table (with --parquet; needs pyarrow)
    OUT/runs/NAME/        each run's folder (summary.json, fronts.csv, ...); NAME = KEY=VALUE__...
    OUT/logs/NAME.log     each run's output (a failed run's error is at its end)
    OUT/logs/NAME.scene.toml  the scene file the run was given

A sweep that stopped is continued with ``--resume``: a run whose folder holds a finished run of
the same scene and precision is skipped; one stopped half-way goes on from its checkpoint. A run
that fails is recorded (status "failed") and the others go on. Exit status: 0 when every run
finished, 1 when some failed, 2 on bad input (refused before any run starts), 130 when interrupted.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import difflib
import functools
import itertools
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import tomllib
from io import StringIO
from pathlib import Path

from tishock import io
from tishock.commands.cli import EXIT_BAD_INPUT
from tishock.commands.paths import output_folder

#: the table's columns after the swept parameters (V_plastic_<t>ns_kms columns go after u_elastic_kms)
RESULT_COLUMNS = ("status", "V_elastic_kms", "u_elastic_kms")
TAIL_COLUMNS = ("plastic_vanishes_ns", "particles", "steps", "wall_s", "run_dir", "error")
ARCH_CHOICES = ("cpu", "gpu", "auto")
CHILD_CODE = "import sys, tishock.commands.sweep as s; sys.exit(s.child_main(sys.argv[1:]))"


# ------------------------------------------------------------------------------------- the grid


def _scene_class():
    from tishock.scenarios.diamond import DiamondScene

    return DiamondScene


@functools.cache
def _field_types() -> dict[str, set]:
    """Each DiamondScene field -> the set of types its annotation allows."""
    from tishock.scenarios.diamond import field_types

    return {name: {kind, type(None)} if optional else {kind} for name, (kind, optional) in field_types().items()}


def _parse_scalar(text: str):
    """A TOML value (number, boolean, quoted string) or, failing that, the bare text."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_values(text: str, name: str) -> list:
    """The values of ``--set name=text``: ``START:STOP:COUNT`` (evenly spaced, ends included) or a
    comma list."""
    if text.count(":") == 2 and "," not in text:
        lo, hi, n = (_parse_scalar(p) for p in text.split(":"))
        if not (isinstance(lo, (int, float)) and isinstance(hi, (int, float)) and isinstance(n, int) and n >= 1):
            raise ValueError(f"{name}={text!r} is not allowed; a range is START:STOP:COUNT with numbers and "
                             "a whole COUNT >= 1")
        return [float(lo)] if n == 1 else [float(f"{lo + k * (hi - lo) / (n - 1):.12g}") for k in range(n)]
    values = [_parse_scalar(p.strip()) for p in text.split(",")]
    if not text.strip() or any(v == "" for v in values):
        raise ValueError(f"{name}={text!r} is not allowed; give VALUE,VALUE,... or START:STOP:COUNT")
    return values


def parse_set(text: str) -> tuple[str, list]:
    """``KEY=VALUES`` of a --set option -> (key, values)."""
    key, eq, values = text.partition("=")
    if not eq or not key.strip():
        raise ValueError(f"--set {text!r} is not allowed; write --set KEY=VALUE,VALUE,... (e.g. Y_GPa=50,70)")
    return key.strip(), parse_values(values, key.strip())


def _coerce(key: str, value):
    """`value` as the type the scene field `key` takes (whole numbers as floats for float fields);
    an error naming the field when it takes another type."""
    types = _field_types()[key] - {type(None)}
    if isinstance(value, bool):
        ok = bool in types
    elif isinstance(value, int):
        if float in types:
            return float(value)
        ok = int in types
    elif isinstance(value, float):
        if int in types and float not in types and value.is_integer():
            return int(value)
        ok = float in types
    else:
        ok = isinstance(value, tuple(types))
    if not ok:
        allowed = " or ".join(sorted("number" if t is float else t.__name__ for t in types))
        raise ValueError(f"{key}={value!r} is not allowed; {key} takes a {allowed}")
    return value


def check_grid_keys(grid: dict) -> None:
    """Every key is a DiamondScene field that holds one value (lists and tables cannot be swept)."""
    types = _field_types()
    for key in grid:
        if key not in types:
            near = difflib.get_close_matches(key, list(types), n=1)
            hint = f"did you mean {near[0]!r}?" if near else f"scene options are: {', '.join(types)}"
            raise ValueError(f"--set {key}: unknown scene option; {hint}")
        if types[key] & {tuple, dict}:
            raise ValueError(f"--set {key}: {key} is a list or table option and cannot be swept; "
                             "set it in the base scene")
        if not grid[key]:
            raise ValueError(f"--set {key}: no values")


def _value_text(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return format(v, ".10g")
    return str(v)


def run_name(params: dict) -> str:
    """The run's folder name, from its swept parameters: ``KEY=VALUE__KEY=VALUE`` ("base" for none)."""
    if not params:
        return "base"
    text = "__".join(f"{k}={_value_text(v)}" for k, v in params.items())
    return re.sub(r"[^A-Za-z0-9._+=-]", "_", text)


@functools.cache
def _profile_table(path):
    return _scene_class()(profiles=path).profile_table()


def grid_points(base, grid: dict) -> list[tuple[str, dict, object]]:
    """(name, params, scene) of every point of the grid (product of the values, in --set order),
    each scene validated (a bad value is an error naming it)."""
    check_grid_keys(grid)
    keys = list(grid)
    points, names = [], {}
    for combo in itertools.product(*(grid[k] for k in keys)):
        params = {k: _coerce(k, v) for k, v in zip(keys, combo)}
        label = ", ".join(f"{k}={_value_text(v)}" for k, v in params.items())
        try:
            scene = dataclasses.replace(base, **params)
            scene.check_intensity(_profile_table(scene.profiles))
        except (ValueError, OSError) as err:
            raise ValueError(f"grid point {label}: {err}") from err
        name = run_name(params)
        if name in names:
            raise ValueError(f"grid points {label} and {names[name]} give the same run name {name!r}; "
                             "give values that differ in their first 10 digits")
        names[name] = label
        points.append((name, params, scene))
    return points


# ------------------------------------------------------------------------------------- one run


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """What a Dask task needs to run one grid point (plain data: it travels to the worker)."""

    name: str
    params: dict
    scene_text: str  # the scene as TOML (tishock.io.scene_toml)
    run_dir: str  # absolute
    log_path: str  # absolute
    precision: str
    arch: str
    threads: int
    from_checkpoint: bool  # the folder holds a stopped run of this scene: go on from its checkpoint


def _stop_with_parent(parent_pid: int) -> None:
    """Ask Linux to send this process SIGTERM when the worker that started it dies (a run then
    checkpoints and stops instead of writing on after the sweep is gone)."""
    if sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM))
    if os.getppid() != parent_pid:
        sys.exit(130)


def child_main(argv: list[str]) -> int:
    """A sweep's run process: argv = [worker pid, tishock arguments...]."""
    from tishock.commands import cli

    _stop_with_parent(int(argv[0]))
    return cli.main(argv[1:])


def _commands(spec: RunSpec, scene_file: Path) -> list[list[str]]:
    """The tishock command lines to try, in order: resume from the checkpoint (when there is one),
    then a fresh run."""
    common = ["--no-render", "--threads", str(spec.threads), "--precision", spec.precision, "--arch", spec.arch]
    fresh = ["run", "scene", str(scene_file), "--out", spec.run_dir, "--overwrite", *common]
    tries = [["run", "resume", spec.run_dir, *common]] if spec.from_checkpoint else []
    return [[sys.executable, "-c", CHILD_CODE, str(os.getpid()), *args] for args in tries + [fresh]]


#: the start of the log lines Taichi writes itself ("[W 12/21/26 20:22:36.482 4906] ...", "[Taichi] ...")
TAICHI_LOG_LINE = re.compile(r"^\[(Taichi\]|[DIWE] \d)")


def _log_tail(path: Path) -> str:
    """The last line of a run's log that tishock wrote (its error, for a failed run), not a line
    of Taichi's own (a warning it prints at exit would otherwise stand for the run's error)."""
    lines = [ln.strip() for ln in path.read_text(errors="replace").splitlines() if ln.strip()]
    own = [ln for ln in lines if not TAICHI_LOG_LINE.match(ln)]
    return (own or lines or ["(no output)"])[-1]


def run_one(spec: RunSpec) -> tuple[dict, float]:
    """Run one grid point in its own process (the Dask task); returns (table row, seconds taken).
    A run that fails gives a row with status "failed" and the last line of its log. The scene
    file it is given is kept beside its log (logs/<name>.scene.toml: what the run was asked to
    do, also when it refused it; a temporary folder was left behind by killed workers)."""
    t0 = time.perf_counter()
    log_path = Path(spec.log_path)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    scene_file = log_path.with_suffix(".scene.toml")
    scene_file.write_text(spec.scene_text)
    with open(log_path, "wb") as log:
        for cmd in _commands(spec, scene_file):
            log.write(f"$ tishock {' '.join(cmd[4:])}\n".encode())
            log.flush()
            rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL).returncode
            if rc != EXIT_BAD_INPUT:  # a fresh run is tried only when the resume was refused
                break
    if rc != 0:
        return failed_row(spec, f"exit {rc}: {_log_tail(log_path)}"), time.perf_counter() - t0
    return result_row(spec), time.perf_counter() - t0


def failed_row(spec: RunSpec, error: str) -> dict:
    """The table row of a run that failed: its parameters, status "failed" and the error."""
    return {"name": spec.name, **spec.params, "status": "failed", "run_dir": f"runs/{spec.name}", "error": error}


def result_row(spec: RunSpec) -> dict:
    """The table row of a finished run: its parameters and results from summary.json and
    manifest.json (speeds km/s, times ns, the run's folder relative to the sweep folder)."""
    run_dir = Path(spec.run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    manifest = json.loads((run_dir / "manifest.json").read_text())
    elastic = [w["elastic"] for w in summary["waves"] if w["elastic"] is not None]
    row = {"name": spec.name, **spec.params, "status": "done",
           "V_elastic_kms": summary["speeds"]["elastic_kms"],
           "u_elastic_kms": elastic[-1]["u_kms"] if elastic else None}
    for t_ns, V_kms in summary["speeds"]["plastic_kms"]:
        row[plastic_column(t_ns)] = V_kms
    row.update(plastic_vanishes_ns=summary["plastic_vanishes_ns"], particles=manifest["particles"],
               steps=manifest["steps"], wall_s=manifest["wall_s"], run_dir=f"runs/{spec.name}", error="")
    return row


def plastic_column(t_ns: float) -> str:
    """The table column of the plastic wave's speed at an output time: V_plastic_<t>ns_kms."""
    return f"V_plastic_{t_ns:g}ns_kms"


def run_state(run_dir: Path, scene_text: str, precision: str) -> str:
    """'done' (a finished run of this scene and precision), 'stopped' (a run of this scene that
    left a checkpoint) or 'new'. A folder holding a run of another scene or precision is an error
    (a sweep never overwrites another run's results)."""
    toml = run_dir / "scene.toml"
    if not toml.exists():
        return "new"
    if toml.read_text() != scene_text:
        raise ValueError(f"{run_dir} holds a run of another scene than this sweep asks for (its scene.toml "
                         "differs); use another --out, or --overwrite to start the sweep again")
    manifest = run_dir / "manifest.json"
    if manifest.exists() and (run_dir / "summary.json").exists():
        got = json.loads(manifest.read_text())["precision"]
        if got != precision:
            raise ValueError(f"{run_dir} was run at precision {got}, this sweep asks for {precision}; "
                             "use another --out, or --overwrite to start the sweep again")
        return "done"
    from tishock.run import CHECKPOINT

    return "stopped" if (run_dir / CHECKPOINT).exists() else "new"


# ------------------------------------------------------------------------------------- the table


def table_columns(keys: list[str], rows: list[dict]) -> list[str]:
    """name, the swept parameters, the results (plastic speeds in time order), the run's books."""
    plastic = sorted({c for r in rows for c in r if c.startswith("V_plastic_")},
                     key=lambda c: float(c[len("V_plastic_"):-len("ns_kms")]))
    return ["name", *keys, *RESULT_COLUMNS, *plastic, *TAIL_COLUMNS]


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return repr(v) if isinstance(v, float) else _value_text(v)


def write_table(out: Path, rows: list[dict], keys: list[str], parquet: bool) -> None:
    """sweep.csv (and sweep.parquet) of the finished rows, atomically."""
    columns = table_columns(keys, rows)
    buf = StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    writer.writerows([_cell(r.get(c)) for c in columns] for r in rows)
    io.atomic_write_bytes(out / "sweep.csv", buf.getvalue().encode())
    if parquet:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
        with io.atomic_path(out / "sweep.parquet") as tmp:
            pq.write_table(table, tmp)


def read_table(path) -> list[dict]:
    """The rows of a sweep.csv, numbers as floats, empty cells as None."""
    def value(text):
        if text == "":
            return None
        try:
            return float(text)
        except ValueError:
            return text

    with open(path, newline="") as fh:
        return [{k: value(v) for k, v in row.items()} for row in csv.DictReader(fh)]


# ------------------------------------------------------------------------------------- the sweep


def prepare_sweep_dir(out, resume: bool, overwrite: bool) -> Path:
    """The sweep folder, absolute. A folder with files is refused unless resume (go on with the
    sweep in it) or overwrite (empty it; only a sweep folder, one with sweep.json)."""
    if resume and overwrite:
        raise ValueError("--resume and --overwrite exclude each other; choose one")
    out = Path(out).resolve()
    if out.exists() and any(out.iterdir()):
        if not (out / "sweep.json").exists():
            raise ValueError(f"out={str(out)!r} holds files but no sweep.json (not a sweep folder); "
                             "choose another folder")
        if overwrite:
            shutil.rmtree(out)
        elif not resume:
            raise ValueError(f"out={str(out)!r} already holds a sweep; pass --resume to go on with it "
                             "(finished runs are skipped) or --overwrite to start again")
    out.mkdir(parents=True, exist_ok=True)
    return out


class SweepProgress:
    """One line per finished run with the count and the time left; a rich bar on a terminal."""

    def __init__(self, total: int, done: int, log=print):
        self.total, self.done, self.new, self.log = total, done, 0, log
        self.t0 = time.perf_counter()
        self.bar = None
        if sys.stdout.isatty() and log is print:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

            self.bar = Progress(BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
            self.task = self.bar.add_task("sweep", total=total, completed=done)
            self.bar.start()

    def finished(self, row: dict, seconds: float) -> None:
        self.done += 1
        self.new += 1
        left = (time.perf_counter() - self.t0) / self.new * (self.total - self.done)
        line = (f"[{self.done:{len(str(self.total))}d}/{self.total}] {row['name']}: {describe(row)} "
                f"({seconds:.0f} s)" + (f", ~{left:.0f} s left" if self.done < self.total else ""))
        if self.bar is None:
            self.log(line)
        else:
            self.bar.console.print(line)
            self.bar.update(self.task, completed=self.done)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def describe(row: dict) -> str:
    """A short account of a row's results."""
    if row["status"] != "done":
        return f"FAILED {row['error']}"
    def f(v):
        return "-" if v is None else f"{v:.2f}"
    plastic = " ".join(f"{f(v)} ({c[len('V_plastic_'):-len('ns_kms')]} ns)" for c, v in row.items()
                       if c.startswith("V_plastic_"))
    return f"elastic {f(row['V_elastic_kms'])} km/s, plastic {plastic or '-'} km/s"


def _open_client(stack, scheduler: str | None, workers: int):
    from distributed import Client, LocalCluster

    if scheduler:
        return stack.enter_context(Client(scheduler))
    cluster = stack.enter_context(LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                               dashboard_address=None))
    return stack.enter_context(Client(cluster))


def _execute(specs: list[RunSpec], scheduler, workers: int, on_row) -> None:
    """Hand the runs to Dask; on_row(row, seconds) as each one finishes."""
    import contextlib

    from distributed import as_completed

    with contextlib.ExitStack() as stack:
        client = _open_client(stack, scheduler, workers)
        futures = {client.submit(run_one, s, key=f"tishock-run-{s.name}", pure=False): s for s in specs}
        for fut in as_completed(futures):
            try:
                row, seconds = fut.result()
            except Exception as err:  # the task itself broke (a worker died, ...): the run failed
                row, seconds = failed_row(futures[fut], f"{type(err).__name__}: {err}"), 0.0
            on_row(row, seconds)


def default_workers(arch: str, n_runs: int) -> int:
    """One worker per CPU core on the CPU (at most one per run); one on a GPU."""
    return max(1, min(n_runs, os.cpu_count() or 1)) if arch == "cpu" else 1


def run_sweep(base, grid: dict, out, *, workers: int | None = None, scheduler: str | None = None,
              precision: str = "f64", arch: str = "cpu", run_threads: int = 1, resume: bool = False,
              overwrite: bool = False, parquet: bool = False, log=print) -> list[dict]:
    """Run the grid of scenes (base with each combination of grid {field: [values]}) into the sweep
    folder `out`; returns the table rows in grid order (finished runs: status "done" or "failed").

    workers: local cluster size (default: one per CPU core, or 1 for a GPU arch); scheduler: a Dask
    scheduler address instead; run_threads: CPU threads of each run.
    """

    if precision not in ("f64", "f32") or arch not in ARCH_CHOICES:
        raise ValueError(f"precision={precision!r}, arch={arch!r}: allowed are f64|f32 and {'|'.join(ARCH_CHOICES)}")
    if parquet:
        import importlib.util

        if importlib.util.find_spec("pyarrow") is None:
            raise ValueError("--parquet needs pyarrow (pip install pyarrow); sweep.csv needs nothing more")
    points = grid_points(base, grid)
    out = prepare_sweep_dir(out, resume, overwrite)
    specs, states = [], {}
    for name, params, scene in points:
        text = io.scene_toml(scene)
        state = run_state(out / "runs" / name, text, precision)
        states[name] = state
        specs.append(RunSpec(name, params, text, str(out / "runs" / name), str(out / "logs" / f"{name}.log"),
                             precision, arch, run_threads, state == "stopped"))
    io.write_json_atomic(out / "sweep.json", {"base": io.scene_toml(base), "grid": grid, "precision": precision,
                                              "arch": arch, "run_threads": run_threads,
                                              "runs": [s.name for s in specs]})
    rows = {s.name: result_row(s) for s in specs if states[s.name] == "done"}
    for name in rows:
        log(f"skipped {name}: finished in an earlier sweep")
    pending = [s for s in specs if s.name not in rows]
    keys, order = list(grid), [s.name for s in specs]

    def table() -> list[dict]:
        return [rows[n] for n in order if n in rows]

    write_table(out, table(), keys, parquet)
    if pending:
        n_workers = workers or default_workers(arch, len(pending))
        where = f"scheduler {scheduler}" if scheduler else f"a local cluster of {n_workers} worker{'s' if n_workers > 1 else ''}"
        log(f"sweep: {len(specs)} runs ({len(rows)} finished before, {len(pending)} to run) on {where} -> {out}")
        progress = SweepProgress(len(specs), len(rows), log)

        def on_row(row, seconds):
            rows[row["name"]] = row
            write_table(out, table(), keys, parquet)
            progress.finished(row, seconds)

        try:
            _execute(pending, scheduler, n_workers, on_row)
        finally:
            progress.close()
    failed = [r["name"] for r in rows.values() if r["status"] != "done"]
    log(f"sweep: {len(rows) - len(failed)} of {len(specs)} runs done"
        + (f", {len(failed)} failed (logs in {out / 'logs'})" if failed else "") + f"; table {out / 'sweep.csv'}")
    return table()


# ------------------------------------------------------------------------------------- the CLI


def add_cluster_options(p: argparse.ArgumentParser) -> None:
    """The options of where and how the runs go (shared by tishock sweep and tishock fit)."""
    p.add_argument("--out", type=output_folder, required=True, help="the sweep folder")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None,
                       help="local cluster size (default: one per CPU core; 1 with --arch gpu|auto)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="a Dask scheduler (tcp://host:8786) instead of a local cluster")
    p.add_argument("--precision", choices=["f64", "f32"], default="f64")
    p.add_argument("--arch", choices=list(ARCH_CHOICES), default="cpu", help="each run's arch (default cpu)")
    p.add_argument("--run-threads", type=int, default=1, help="CPU threads of each run (default 1)")
    again = p.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true", help="go on with the sweep in --out, skipping finished runs")
    again.add_argument("--overwrite", action="store_true", help="empty the sweep folder --out and start again")
    p.add_argument("--parquet", action="store_true", help="also write the table as Parquet (needs pyarrow)")


def cluster_kwargs(args) -> dict:
    """run_sweep's keyword arguments from the options of add_cluster_options."""
    for name in ("workers", "run_threads"):
        v = getattr(args, name)
        if v is not None and v < 1:
            raise ValueError(f"--{name.replace('_', '-')}={v} is not allowed; give a whole number >= 1")
    return dict(out=args.out, workers=args.workers, scheduler=args.scheduler, precision=args.precision,
                arch=args.arch, run_threads=args.run_threads, resume=args.resume, overwrite=args.overwrite,
                parquet=args.parquet)


def _terminate(signum, frame):
    raise KeyboardInterrupt


def guarded(job, resume_hint: str) -> int:
    """Run job() (which returns an exit code) as a CLI command: 2 on bad input, 130 when
    interrupted (SIGINT or SIGTERM: the cluster is closed and its runs checkpoint)."""
    old = signal.signal(signal.SIGTERM, _terminate)
    try:
        return job()
    except (ValueError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"interrupted; finished runs are kept: go on with {resume_hint}", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, old)


def main(argv=None) -> int:
    """tishock sweep: 0 when every run finished, 1 when some failed, 2 on bad input, 130 when
    interrupted."""
    p = argparse.ArgumentParser(prog="tishock sweep", description=__doc__.splitlines()[0],
                                epilog="Example: tishock sweep base.toml --set Y_GPa=50,70,90 "
                                       "--set poisson=0.1:0.2:3 --out runs/sweep1 --workers 2")
    p.add_argument("base", help="the base scene file (TOML with a [scene] table)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUES",
                   help="a scene option and its values: KEY=V1,V2,... or KEY=START:STOP:COUNT (repeatable)")
    add_cluster_options(p)
    args = p.parse_args(argv)

    def job() -> int:
        grid = dict(parse_set(s) for s in args.set)
        if len(grid) != len(args.set):
            raise ValueError("--set names an option twice; give each option once")
        base = _scene_class().from_toml(args.base)
        rows = run_sweep(base, grid, **cluster_kwargs(args))
        return 0 if all(r["status"] == "done" for r in rows) else 1

    return guarded(job, f"the same command and --resume (--out {args.out})")


if __name__ == "__main__":
    sys.exit(main())

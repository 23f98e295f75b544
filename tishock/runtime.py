"""The one place that starts Taichi.

Nothing Taichi is created at import time anywhere in tishock: a program (the CLI, a script, the
pytest fixture) calls :func:`init` once, and every field, vector type and kernel is built after it.

Arch choice. ``ti.gpu`` is never used: on a machine without a GPU but with Mesa installed,
``ti.init(arch=ti.opengl)`` (part of the generic GPU list) crashes the process with a segmentation
fault (Taichi 1.7.4). ``ti.cuda`` and ``ti.vulkan`` fall back to x64 with a warning, so ``auto`` asks
for CUDA by name and reads back which arch it got; ``gpu`` asks for CUDA, then Vulkan, and refuses
to run on the CPU silently.
"""

from __future__ import annotations

import atexit
import contextlib
import fcntl
import logging
import os
import time
from dataclasses import dataclass
from pathlib import Path

from tishock.checks import check_choice

log = logging.getLogger("tishock")

ARCHS = ("auto", "cpu", "gpu")
PRECISIONS = ("f64", "f32")


@dataclass(frozen=True)
class RuntimeInfo:
    """What :func:`init` got: the arch Taichi runs on, the float precision, CPU threads."""

    arch: str  # Taichi's name of the backend it started on: "x64", "arm64", "cuda", "vulkan"
    precision: str  # "f64" or "f32"
    threads: int  # CPU threads Taichi may use (kernels on the CPU backend)

    @property
    def real(self):
        """The Taichi float type of every physics field."""
        import taichi as ti

        return ti.f64 if self.precision == "f64" else ti.f32

    @property
    def np_real(self):
        """The numpy dtype matching :attr:`real`."""
        import numpy as np

        return np.float64 if self.precision == "f64" else np.float32

    @property
    def is_gpu(self) -> bool:
        return self.arch in ("cuda", "vulkan", "metal", "opengl", "gles", "dx11", "dx12", "amdgpu")


_current: RuntimeInfo | None = None

#: the environment variable naming tishock's kernel cache folder (default ~/.cache/tishock/taichi)
CACHE_DIR_ENV = "TISHOCK_CACHE_DIR"
#: the lock file Taichi's offline cache takes while it reads or writes its index
TAICHI_CACHE_LOCK = "ticache.lock"
#: the kernel cache's size beyond which Taichi drops the least recently used quarter of it
#: (Taichi's default, 100 MB, is less than the test suite's kernels take)
CACHE_MAX_BYTES = 1 << 30
#: a Taichi cache lock file older than this (s) is a dead process's: Taichi holds it for the
#: milliseconds it takes to read or write the cache index
STALE_LOCK_S = 30.0


def cache_dir() -> Path:
    """Where tishock keeps its compiled kernels: $TISHOCK_CACHE_DIR, else ~/.cache/tishock/taichi.

    tishock's own folder, not Taichi's shared one, so that every process reading or writing it
    goes through :func:`cache_lock`."""
    env = os.environ.get(CACHE_DIR_ENV)
    return Path(env) if env else Path.home() / ".cache" / "tishock" / "taichi"


@contextlib.contextmanager
def cache_lock():
    """Hold tishock's lock on the kernel cache (an OS file lock: a process that dies drops it).

    Taichi reads its cache index when it starts and writes the index and new kernels when it is
    reset, each under a lock file of its own that it gives up on after a few tries: a process that
    loses the race warns "Lock ... ticache.lock failed", compiles every kernel from scratch and
    saves nothing, and a process killed while holding it leaves the file behind for good. tishock
    starts and resets Taichi only while holding this lock, so Taichi's lock is never contended,
    and a Taichi lock file found while holding it is a dead process's: it is removed."""
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "tishock.lock", "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            stale = folder / TAICHI_CACHE_LOCK
            if stale.exists() and time.time() - stale.stat().st_mtime > STALE_LOCK_S:
                log.info("removing %s, left by a process that stopped while holding it", stale)
                stale.unlink(missing_ok=True)
            yield folder
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _reset_taichi() -> None:
    """Reset Taichi under the cache lock (it writes the kernels compiled since it started)."""
    import taichi as ti

    from tishock.kernels import fields

    with cache_lock():
        ti.reset()
    fields.new_runtime()


def init(arch: str = "auto", precision: str = "f64", threads: int | None = None,
         debug: bool = False) -> RuntimeInfo:
    """Start (or restart) Taichi and return what it got.

    arch: "auto" (CUDA if Taichi finds it, else the CPU), "cpu", or "gpu" (CUDA, then Vulkan; an
    error if neither is there). precision: "f64" (default) or "f32" for every physics field.
    threads: CPU threads (default: all cores). Calling it again resets Taichi: fields and
    simulations made before become invalid.
    """
    return _start(arch, precision, threads, debug)


def _start(arch: str, precision: str, threads: int | None, debug: bool) -> RuntimeInfo:
    global _current
    check_choice("arch", arch, ARCHS)
    check_choice("precision", precision, PRECISIONS)
    if threads is not None and (not isinstance(threads, int) or threads < 1):
        raise ValueError(f"threads={threads!r} is not allowed; give a whole number >= 1")
    import taichi as ti

    from tishock.kernels import fields, pool

    real = ti.f64 if precision == "f64" else ti.f32
    n_threads = threads or os.cpu_count() or 1
    common = dict(default_fp=real, default_ip=ti.i32, cpu_max_num_threads=n_threads,
                  fast_math=False, debug=debug, log_level=ti.WARN, offline_cache=True,
                  offline_cache_file_path=str(cache_dir()), offline_cache_max_size_of_files=CACHE_MAX_BYTES)
    if arch == "cpu":
        candidates = [ti.cpu]
    elif arch == "auto":
        candidates = [ti.cuda]
    else:
        candidates = [ti.cuda, ti.vulkan]
    got = None
    for cand in candidates:
        with cache_lock():
            ti.init(arch=cand, **common)  # resets a running Taichi first (which writes its cache)
        fields.new_runtime()
        got = _arch_name(ti.lang.impl.current_cfg().arch)
        if arch != "gpu" or got not in ("x64", "arm64"):
            break
    if _current is None:
        atexit.register(_reset_taichi)  # at exit, too, Taichi writes its cache under the lock
    if arch == "gpu" and got in ("x64", "arm64"):
        raise RuntimeError("arch='gpu' was asked for but Taichi found neither CUDA nor Vulkan; "
                           "use arch='auto' or 'cpu' to run on the CPU")
    _current = RuntimeInfo(arch=got, precision=precision, threads=n_threads)
    pool.set_restart(lambda: _start(arch, precision, threads, debug))
    log.info("tishock runtime: arch=%s precision=%s threads=%d", got, precision, n_threads)
    return _current


def current() -> RuntimeInfo:
    """The runtime started by :func:`init`; an error if Taichi has not been started."""
    if _current is None:
        raise RuntimeError("Taichi is not started: call tishock.runtime.init(...) first")
    return _current


def _arch_name(arch) -> str:
    name = str(arch)
    return name.split(".")[-1]

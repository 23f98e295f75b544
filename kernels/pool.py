"""Solvers kept for reuse, so that a kernel is compiled once per process for each set of
compile-time switches, not once per simulation.

Taichi compiles a data-oriented object's kernels for that object (its fields are part of the
compiled code), and its offline cache finds them again only where the fields got the same ids.
A :class:`~tishock.kernels.sph.ContactSPH` holds every size as a value (particle and cell counts,
the drive table's extent) and is built for capacities, so a solver handed back when its
simulation ends (:func:`give_back`) serves the next simulation with the same switches and
precision that fits in it (:func:`take`), with all its kernels compiled: two simulations live in
one process side by side, each with its own solver, and a sweep worker or a test session that
runs scene after scene compiles each kind of scene once.

Capacities come in classes (:func:`capacity_class`), so that a slightly larger scene of the
same kind still fits; the pool keeps at most :data:`MAX_FREE` solvers it does not lend out, and
frees the least recently used beyond that.

Across processes. Taichi's offline cache keys a compiled kernel by the ids of the fields it
reads, and those ids only grow within a Taichi start. So a solver the pool has to build is built
right after a restart of Taichi (:func:`set_restart`: the runtime's own start, as it was last
asked for) whenever nothing is alive that the restart would take away: no solver lent out, no
field set but those of the pool's own free solvers (which go with it). Its fields then get the
ids of a fresh start, and any process that built the same switches and capacities before has left
its kernels in the cache. While simulations are alive, a new solver is built beside them and
compiles its kernels (the cache cannot know them by those ids). Kernels that took the field
shapes and counts as arguments (Taichi ndarrays) would not need this; they are not built.
"""

from __future__ import annotations

import gc
import math

from . import fields

#: solvers kept while no simulation uses them (the least recently used beyond are freed)
MAX_FREE = 8
#: the smallest particle capacity a solver is built for
MIN_CAPACITY = 1024
#: the field sets of one solver: its own, its grid's and its particle state's
FIELD_SETS_PER_SOLVER = 3

_free: list = []  # solvers handed back, least recently used first
_lent: set = set()  # ids of the solvers lent out now
_generation = -1  # the Taichi start the pool's solvers belong to
_built = 0  # solvers built since Taichi started (each compiles its kernels, or loads them from the cache)
_restart = None  # restarts Taichi as it was last started (set by tishock.runtime)


def set_restart(restart) -> None:
    """The function that restarts Taichi as it was last started (tishock.runtime's)."""
    global _restart
    _restart = restart


#: counts above this take finer capacity classes (2^(1/8) apart): a large run's memory matters
#: more than a second compile, which a process rarely needs at that size
FINE_ABOVE = 1 << 17


def capacity_class(n: int, smallest: int = 1) -> int:
    """The capacity a solver for n items is built with: the next of smallest * 2^(k/2), k = 0, 1,
    ... at or above n (at most 41 % above it, 19 % on average), and above FINE_ABOVE the next of
    2^(k/8) (at most 9 % above it)."""
    if n <= smallest:
        return int(smallest)
    steps = 8.0 if n > FINE_ABOVE else 2.0
    base = FINE_ABOVE if n > FINE_ABOVE else smallest
    k = math.ceil(steps * math.log2(n / base) - 1e-12)
    return max(int(n), int(math.ceil(base * 2.0 ** (k / steps))))


def _same_start() -> None:
    """Forget the solvers of an earlier Taichi start (their fields went with it)."""
    global _generation, _built
    if _generation != fields.generation():
        _free.clear()
        _lent.clear()
        _generation, _built = fields.generation(), 0


def take(switches, real, n: int, grid_capacity: int, drive_shape: tuple[int, int]):
    """A solver (tishock.kernels.sph.ContactSPH) for these switches and precision that holds n
    particles, grid_capacity cells and a drive table of drive_shape: the smallest fitting one
    handed back, else a new one (whose kernels compile as it first runs)."""
    from .sph import ContactSPH

    global _built
    _same_start()
    key = (switches, real)
    drive_shape = (int(drive_shape[0]), max(int(drive_shape[1]), 2))
    for attempt in range(2):
        fitting = [s for s in _free if s.key == key and s.fits(n, grid_capacity, drive_shape)]
        if fitting:
            solver = min(fitting, key=lambda s: s.capacity)
            _free.remove(solver)
            _lent.add(id(solver))
            return solver
        if attempt == 0:
            gc.collect()  # a simulation dropped in a reference cycle hands its solver back when collected
    if _restart is not None and _built and not _lent and fields.live_sets() == FIELD_SETS_PER_SOLVER * len(_free):
        _restart()  # (a new generation: the free solvers go with it)
        _same_start()
    _built += 1
    capacity = capacity_class(n, MIN_CAPACITY)
    # cells are cheap (12 bytes): room for as many as particles, so that every scene of the
    # capacity class fits (a lattice at h = 1.2 D puts 2.5^dim particles in a cell of 2.52 D)
    cells = capacity_class(max(grid_capacity, capacity), 256)
    solver = ContactSPH(switches, real, capacity, cells,
                        (capacity_class(drive_shape[0]), capacity_class(drive_shape[1], 2)))
    _lent.add(id(solver))
    return solver


def give_back(solver) -> None:
    """Keep a solver its simulation no longer uses for the next one (of an earlier Taichi start:
    dropped)."""
    _same_start()
    if solver.fields.generation != fields.generation():
        return
    _lent.discard(id(solver))
    _free.append(solver)
    while len(_free) > MAX_FREE:
        _free.pop(0).destroy()


def built() -> int:
    """Solvers built since Taichi started: the number of times the solver's kernels were compiled
    (or loaded from the offline cache)."""
    _same_start()
    return _built


def free() -> int:
    """Solvers kept for reuse now."""
    _same_start()
    return len(_free)

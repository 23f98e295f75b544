"""Fields that live in one SNode tree of their own and are freed together.

A field made with ``ti.field(dtype, shape)`` goes onto Taichi's implicit root: every batch of such
fields that a kernel launch (a ``from_numpy`` included) materialises becomes a new SNode tree that
is never freed. Taichi 1.7 holds at most 512 trees and crashes the process (a segmentation fault,
not an error) when it runs out: a process that builds ~70 simulations one after another (a test
session, a sweep worker) died that way. Every field of a solver, a grid or a probe is therefore
declared in a :class:`FieldSet`, laid out once by :meth:`FieldSet.finalize`, and freed by
:meth:`FieldSet.destroy`, which the solver pool calls when it lets a solver go
(tishock.kernels.pool), or when its owner is garbage-collected.

Each Taichi start is a generation (:func:`generation`): a set of an earlier one went with it.
The sets alive are counted (:func:`live_sets`), so that the solver pool can tell when nothing but
its own solvers holds fields and Taichi may be restarted (tishock.kernels.pool).
"""

import weakref

import taichi as ti

#: bumped by every Taichi start (tishock.runtime.init): a tree of an earlier start is gone already
_generation = 0
#: the finalized sets of this start whose tree is not destroyed yet
_live: "weakref.WeakSet[FieldSet]" = weakref.WeakSet()


def new_runtime() -> None:
    """Taichi was (re)started: the trees made before it are freed with it."""
    global _generation
    _generation += 1
    _live.clear()


def live_sets() -> int:
    """How many finalized sets of this Taichi start still hold their tree (collected ones do not)."""
    return len(_live)


def generation() -> int:
    """The number of the current Taichi start."""
    return _generation


@ti.kernel
def _settle():
    pass


class FieldSet:
    """Declare fields (:meth:`field`), then :meth:`finalize` them into one tree; values can be
    written only after that. The tree is freed by :meth:`destroy` or when the set is collected."""

    def __init__(self):
        self._builder = ti.FieldsBuilder()
        self._tree = None
        self.generation = _generation

    def field(self, dtype, shape=()):
        """A field of ``dtype`` (a Taichi scalar type, or a vector or matrix type such as
        ``ti.types.vector(2, ti.f64)``) and ``shape`` (an int, a tuple, or () for a scalar)."""
        self._check_open()
        f = dtype.field() if hasattr(dtype, "field") else ti.field(dtype)
        shape = (shape,) if isinstance(shape, int) else tuple(shape)
        if shape:
            self._builder.dense(ti.axes(*range(len(shape))), tuple(int(k) for k in shape)).place(f)
        else:
            self._builder.place(f)
        return f

    def interleave(self, n: int, fields) -> None:
        """Lay out fields made but not placed (``ti.field(dtype)``) along one axis of n, stored
        interleaved (an array of structs: element i of each field side by side)."""
        self._check_open()
        self._builder.dense(ti.i, int(n)).place(*fields)

    def _check_open(self) -> None:
        if self._tree is not None:
            raise RuntimeError("a FieldSet takes no new fields once finalized")

    def finalize(self) -> None:
        self._tree = self._builder.finalize()
        _live.add(self)
        # a kernel launch runs Taichi's checks of the fields made since the last one and forgets
        # them: a set collected before any kernel ran would otherwise leave freed fields there
        _settle()

    def destroy(self) -> None:
        """Free the fields' memory (the fields are unusable after it); a second call does nothing,
        nor does a call after Taichi was restarted."""
        if self._tree is not None and self.generation == _generation:
            self._tree.destroy()
            _live.discard(self)
        self._tree = None

    def __del__(self):
        self.destroy()

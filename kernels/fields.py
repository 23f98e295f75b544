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

Host copies. A set copies host arrays into its fields and back (:meth:`FieldSet.write`,
:meth:`FieldSet.read`) through two kernels per shape of its fields, each taking every field of that
shape (the ones asked for chosen by a value), the arrays packed side by side. Taichi's own
``from_numpy`` / ``to_numpy`` compile a kernel per field and direction, and a scalar's
``f[None] = v`` one per field component: a solver's set-up compiled 35 and 40 of them, and
its first run from an empty kernel cache took 1.1 s longer (docs/kernels.md). A per-step scalar read stays
``f[None]``: its host accessor is the cheapest call once compiled (~10 us against ~100 us for a
kernel launch that takes arrays).
"""

import math
import weakref

import numpy as np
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


def _element_shape(f) -> tuple[int, ...]:
    """The shape of one element of field f: () for a scalar field, (n,) for a vector, (n, m) for a matrix."""
    if not hasattr(f, "n"):
        return ()
    return (f.n,) if f.ndim == 1 else (f.n, f.m)


@ti.data_oriented
class FieldSet:
    """Declare fields (:meth:`field`), then :meth:`finalize` them into one tree; values can be
    written (:meth:`write`) and read back (:meth:`read`) only after that. The tree is freed by
    :meth:`destroy` or when the set is collected."""

    def __init__(self):
        self._builder = ti.FieldsBuilder()
        self._tree = None
        self.generation = _generation
        self._declared = []  # (field, shape) in the order declared

    def _declare(self, f, shape: tuple[int, ...]) -> None:
        if f.dtype not in (ti.f64, ti.f32, ti.i32):
            raise TypeError(f"a FieldSet holds f64, f32 and i32 fields, not {f.dtype}")
        self._declared.append((f, shape))

    def field(self, dtype, shape=()):
        """A field of ``dtype`` (a Taichi scalar type, or a vector or matrix type such as
        ``ti.types.vector(2, ti.f64)``) and ``shape`` (an int, a tuple, or () for a scalar)."""
        self._check_open()
        f = dtype.field() if hasattr(dtype, "field") else ti.field(dtype)
        shape = (shape,) if isinstance(shape, int) else tuple(shape)
        shape = tuple(int(k) for k in shape)
        if shape:
            self._builder.dense(ti.axes(*range(len(shape))), shape).place(f)
        else:
            self._builder.place(f)
        self._declare(f, shape)
        return f

    def interleave(self, n: int, fields) -> None:
        """Lay out fields made but not placed (``ti.field(dtype)``) along one axis of n, stored
        interleaved (an array of structs: element i of each field side by side)."""
        self._check_open()
        self._builder.dense(ti.i, int(n)).place(*fields)
        for f in fields:
            self._declare(f, (int(n),))

    def _check_open(self) -> None:
        if self._tree is not None:
            raise RuntimeError("a FieldSet takes no new fields once finalized")

    def finalize(self) -> None:
        shapes = list(dict.fromkeys(shape for _, shape in self._declared))
        #: the fields by shape (the groups :meth:`write` and :meth:`read` copy with one kernel each)
        self._groups = tuple(tuple(f for f, s in self._declared if s == shape) for shape in shapes)
        self._shapes = tuple(shapes)
        #: id(field) -> (its group, its place in the group)
        self._slot = {id(f): (g, k) for g, group in enumerate(self._groups) for k, f in enumerate(group)}
        self._tree = self._builder.finalize()
        _live.add(self)
        # a kernel launch runs Taichi's checks of the fields made since the last one and forgets
        # them: a set collected before any kernel ran would otherwise leave freed fields there
        _settle()

    # ---- host copies ------------------------------------------------------------------------
    def _lead(self, g: int, n: int | None) -> tuple[int, ...]:
        """The shape of group g's fields, or with n, of their first n entries along the first axis."""
        shape = self._shapes[g]
        if n is None or not shape:
            return shape
        if not 0 <= int(n) <= shape[0]:
            raise ValueError(f"n={n!r} entries do not fit fields of shape {shape}")
        return (int(n),) + shape[1:]

    def _layout(self, fields, n: int | None):
        """For each shape among these fields: (group, its copied shape, the first column of each of
        its fields in the packed arrays (-1: not copied), the packed arrays, real and integer)."""
        groups: dict[int, list] = {}
        for f in fields:
            if id(f) not in self._slot:
                raise ValueError("a field that is not in this FieldSet")
            groups.setdefault(self._slot[id(f)][0], []).append(f)
        for g, members in groups.items():
            lead = self._lead(g, n)
            cols = np.full(len(self._groups[g]), -1, dtype=np.int32)
            width = [0, 0]
            for f in members:
                kind = int(f.dtype == ti.i32)
                cols[self._slot[id(f)][1]] = width[kind]
                width[kind] += math.prod(_element_shape(f))
            rows = math.prod(lead)
            packed = [np.zeros((rows, max(w, 1)), dtype=t) for w, t in zip(width, (np.float64, np.int32))]
            yield g, lead, cols, packed

    def _columns_of(self, f, cols, packed, rows: int):
        """The view of f's columns in the packed arrays, one row per element."""
        first = int(cols[self._slot[id(f)][1]])
        return packed[int(f.dtype == ti.i32)][:rows, first: first + math.prod(_element_shape(f))]

    def write(self, values: dict, n: int | None = None) -> None:
        """Copy host arrays into fields of this set: ``values`` maps a field to an array of its
        shape and element shape (cast to its dtype), or with n, of its first n entries along the
        first axis (the others keep their values). One kernel launch per shape."""
        self._check_final()
        for g, lead, cols, packed in self._layout(values, n):
            rows = math.prod(lead)
            for f in values:
                if self._slot[id(f)][0] == g:
                    a = np.asarray(values[f])
                    if a.shape != lead + _element_shape(f):
                        raise ValueError(f"an array of shape {a.shape} for {lead} elements of shape "
                                         f"{_element_shape(f)}")
                    self._columns_of(f, cols, packed, rows)[:] = a.reshape(rows, -1)
            self._copy(g, True, rows, cols, packed[0], packed[1])

    def read(self, *fields, n: int | None = None) -> list[np.ndarray]:
        """Host copies of these fields of this set (in their dtype: f32 as f32), or of their first
        n entries along the first axis. One kernel launch per shape."""
        self._check_final()
        out = {}
        for g, lead, cols, packed in self._layout(fields, n):
            rows = math.prod(lead)
            self._copy(g, False, rows, cols, packed[0], packed[1])
            for f in fields:
                if self._slot[id(f)][0] == g:
                    a = self._columns_of(f, cols, packed, rows).reshape(lead + _element_shape(f))
                    out[id(f)] = a.astype(np.float32) if f.dtype == ti.f32 else a.copy()
        return [out[id(f)] for f in fields]

    def _check_final(self) -> None:
        if self._tree is None:
            raise RuntimeError("a FieldSet's values are copied only after finalize() and before destroy()")

    @ti.func
    def _index(self, g: ti.template(), i):
        """The index of flat element i of group g's shape (row-major)."""
        shape = ti.static(self._shapes[g])
        idx = ti.Vector([0] * ti.static(len(shape)), dt=ti.i32)
        rest = i
        for d in ti.static(range(len(shape) - 1, -1, -1)):
            idx[d] = rest % shape[d]
            rest //= shape[d]
        return idx

    @ti.func
    def _set(self, g: ti.template(), f: ti.template(), i, value):
        """Flat element i of field f of group g := value."""
        if ti.static(len(self._shapes[g]) == 0):
            f[()] = value
        else:
            f[self._index(g, i)] = value

    @ti.func
    def _value(self, g: ti.template(), f: ti.template(), i):
        """Flat element i of field f of group g."""
        if ti.static(len(self._shapes[g]) == 0):
            return f[()]
        else:
            return f[self._index(g, i)]

    @ti.func
    def _from_columns(self, f: ti.template(), packed: ti.template(), i, c):
        """An element of f's type from row i of packed, columns c on (row-major components)."""
        if ti.static(not hasattr(f, "n")):
            return ti.cast(packed[i, c], f.dtype)
        elif ti.static(f.ndim == 1):
            return ti.Vector([ti.cast(packed[i, c + a], f.dtype) for a in ti.static(range(f.n))])
        else:
            return ti.Matrix([[ti.cast(packed[i, c + a * f.m + b], f.dtype) for b in ti.static(range(f.m))]
                              for a in ti.static(range(f.n))])

    @ti.func
    def _to_columns(self, f: ti.template(), packed: ti.template(), i, c, x):
        """Element x of field f into row i of packed, columns c on (row-major components)."""
        if ti.static(not hasattr(f, "n")):
            packed[i, c] = x
        elif ti.static(f.ndim == 1):
            for a in ti.static(range(f.n)):
                packed[i, c + a] = x[a]
        else:
            for a, b in ti.static(ti.ndrange(f.n, f.m)):
                packed[i, c + a * f.m + b] = x[a, b]

    @ti.kernel
    def _copy(self, g: ti.template(), into_fields: ti.template(), rows: ti.i32, cols: ti.types.ndarray(),
              reals: ti.types.ndarray(), ints: ti.types.ndarray()):
        """Between the fields of group g and the packed arrays (field k at columns cols[k] on, where
        >= 0; i32 fields in ints, the others in reals): into the fields or out of them."""
        for i in range(rows):
            for k in ti.static(range(len(self._groups[g]))):
                f = ti.static(self._groups[g][k])
                c = cols[k]
                if c >= 0:
                    packed = ti.static(ints if f.dtype == ti.i32 else reals)
                    if ti.static(into_fields):
                        self._set(g, f, i, self._from_columns(f, packed, i, c))
                    else:
                        self._to_columns(f, packed, i, c, self._value(g, f, i))

    def destroy(self) -> None:
        """Free the fields' memory (the fields are unusable after it); a second call does nothing,
        nor does a call after Taichi was restarted."""
        if self._tree is not None and self.generation == _generation:
            self._tree.destroy()
            _live.discard(self)
        self._tree = None

    def __del__(self):
        self.destroy()

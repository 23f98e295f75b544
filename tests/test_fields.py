"""Fields are freed with their simulation: a process can build simulations one after another
without end (Taichi 1.7 holds at most 512 SNode trees and segfaults past them; before
kernels/fields.py each simulation left 8 trees behind, and a process died after ~64)."""

import gc

import taichi as ti

from tishock.materials import get
from tishock.scenarios import piston


def _trees() -> int:
    return ti.lang.impl.get_runtime().prog.get_snode_tree_size()


def test_simulations_built_one_after_another_leave_no_fields_behind(f64):
    """Three simulations, dropped (garbage-collected) or closed: the count of live trees is back
    where it was after each."""
    mat = get("diamond")
    gc.collect()  # what earlier tests left behind is not counted
    counts = []
    for close in (False, True, False):
        sim = piston.setup(mat, u_p_kms=1.0, length_um=5.0, D_um=0.5)
        sim.step()
        if close:
            sim.close()
        del sim
        gc.collect()
        counts.append(_trees())
    print(f"live SNode trees after each simulation: {counts}")
    assert counts[0] == counts[1] == counts[2]


def test_a_simulation_reuses_the_solver_of_one_that_ended(f64):
    """A simulation of the same kernel switches and precision takes the solver (fields and compiled
    kernels) of one that was closed or dropped, whatever its particle count; one built while
    another is alive gets a solver of its own, and the two step side by side to the same fields
    bit for bit as a simulation on a fresh solver."""
    from tishock.kernels import pool

    mat = get("diamond")
    first = piston.setup(mat, u_p_kms=1.0, length_um=5.0, D_um=0.5)
    solver = first.solver
    first.close()
    built = pool.built()
    again = piston.setup(mat, u_p_kms=1.0, length_um=6.0, D_um=0.25)  # another particle count
    assert again.solver is solver and pool.built() == built
    beside = piston.setup(mat, u_p_kms=1.0, length_um=6.0, D_um=0.25)  # `again` is alive
    assert beside.solver is not solver and pool.built() == built + 1
    for sim in (again, beside):
        for _ in range(5):
            sim.step()
    a, b = again.fields(), beside.fields()
    for k in ("x", "U", "rho", "e", "P"):
        assert (a[k] == b[k]).all(), k
    del again
    gc.collect()
    assert pool.free() >= 1  # the dropped simulation handed its solver back
    with_other_switches = piston.setup(mat, u_p_kms=1.0, length_um=6.0, D_um=0.25, strength=None)
    assert with_other_switches.solver is not solver


def test_a_solver_built_with_nothing_alive_gets_the_field_ids_of_a_fresh_start(f64):
    """Taichi's offline cache knows a kernel by its fields' ids: a solver the pool has to build
    while no simulation is alive is built right after a restart, so the same switches get the same
    ids however many simulations of other kinds came before, and another process finds their
    kernels cached. Built while another simulation is alive, it is not (no restart)."""
    from tishock import runtime
    from tishock.kernels import fields, pool

    mat = get("diamond")
    rt = runtime.current()
    runtime.init("cpu", rt.precision, rt.threads)  # a fresh start: no solver kept from earlier tests

    def build(**kw):
        return piston.setup(mat, u_p_kms=1.0, length_um=5.0, D_um=0.5, **kw)

    hydro = build(strength=None)
    ids = _field_ids(hydro)
    hydro.close()
    start = fields.generation()
    build().close()  # another kind: a restart, then its own solver
    assert fields.generation() == start + 1
    again = build(strength=None)  # hydro's solver went with the restart: built after one more
    assert fields.generation() == start + 2 and _field_ids(again) == ids
    beside = build()  # `again` is alive: no restart, new ids
    assert fields.generation() == start + 2 and _field_ids(beside) != ids
    assert pool.built() == 2


def _field_ids(sim) -> tuple[int, int]:
    """The ids Taichi's offline cache keys the rates kernel by: the first and the last field's."""
    return sim.state.x.snode.ptr.id, sim.state.P.snode.ptr.id


def test_capacity_classes_are_at_most_41_percent_above_the_count_and_9_percent_for_large_runs():
    from tishock.kernels.pool import FINE_ABOVE, capacity_class

    for n in (1, 2, 3, 1000, 1025, 40_000, FINE_ABOVE):
        c = capacity_class(n, 1024)
        assert max(n, 1024) <= c <= 1.4143 * max(n, 1024)
    for n in (FINE_ABOVE + 1, 151_200, 1_224_000):
        assert n <= capacity_class(n, 1024) <= 1.0906 * n
    assert capacity_class(1024, 1024) == 1024 and capacity_class(2048, 1024) == 2048
    assert len({capacity_class(n, 1024) for n in range(1025, 2049)}) == 2  # a class serves many counts


def test_a_field_set_copies_host_arrays_in_and_out_as_taichi_itself_does(f64):
    """FieldSet.write / read (two kernels per shape of the set's fields, instead of Taichi's kernel
    per field and direction): every kind of field a solver holds (f64, f32 and i32; scalars,
    vectors, matrices; one value, a table, interleaved arrays) reads back what Taichi's own
    to_numpy reads, which is the array written cast to the field's dtype; with n, only the first n
    entries are written (the rest keep theirs) or read; a wrong shape or a field of another set is
    refused by what is wrong."""
    import numpy as np
    import pytest

    from tishock.kernels.fields import FieldSet

    fs = FieldSet()
    a, b = fs.field(ti.f64, 5), fs.field(ti.i32, 5)
    v, m = fs.field(ti.types.vector(2, ti.f32), 5), fs.field(ti.types.matrix(2, 3, ti.f64), 5)
    table, one, pair = fs.field(ti.f64, (3, 4)), fs.field(ti.f32), fs.field(ti.types.vector(2, ti.i32))
    x, y = ti.field(ti.f64), ti.field(ti.i32)
    fs.interleave(7, [x, y])
    fs.finalize()
    other = FieldSet()  # (a set is declared and finalized before the next: a kernel launch needs it)
    foreign = other.field(ti.f64, 5)
    other.finalize()
    rng = np.random.default_rng(1)
    values = {a: rng.random(5), b: np.arange(5) - 2, v: rng.random((5, 2)), m: rng.random((5, 2, 3)),
              table: rng.random((3, 4)), one: 0.1, pair: np.array([3, -4]), x: rng.random(7), y: np.arange(7)}
    fs.write(values)
    for (f, written), got in zip(values.items(), fs.read(*values)):
        taichi_own = f.to_numpy()
        assert got.dtype == taichi_own.dtype and np.array_equal(got, taichi_own)
        assert np.array_equal(got, np.asarray(written).astype(taichi_own.dtype))
    assert fs.read(one)[0] == np.float32(0.1) and float(fs.read(one)[0]) != 0.1  # rounded to f32 once
    before = x.to_numpy()
    fs.write({x: np.full(2, 9.0), table: np.ones((2, 4))}, n=2)
    assert np.array_equal(x.to_numpy(), np.concatenate([[9.0, 9.0], before[2:]]))
    assert np.array_equal(fs.read(table, n=2)[0], np.ones((2, 4))) and table.to_numpy()[2].tolist() == values[table][2].tolist()
    with pytest.raises(ValueError, match=r"shape \(4,\) for \(5,\) elements of shape \(2,\)"):
        fs.write({v: np.zeros(4)})
    with pytest.raises(ValueError, match="not in this FieldSet"):
        fs.read(foreign)
    other.destroy()
    fs.destroy()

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


def _field_ids(sim) -> tuple[int, int]:
    """The ids Taichi's kernel cache keys the rates kernel by: the first and the last field's."""
    return sim.state.x.snode.ptr.id, sim.state.P.snode.ptr.id


def test_a_simulation_built_with_no_field_left_gets_the_same_field_ids(f64):
    """The same scene built again after the first is closed (or dropped) restarts Taichi and gets
    the same field ids, so its kernels are found in the cache; built while another simulation is
    alive, it leaves that one running (new ids, its kernels compiled), and both step to the same
    fields bit for bit."""
    from tishock import runtime
    from tishock.kernels import fields

    mat = get("diamond")
    first = piston.setup(mat, u_p_kms=1.0, length_um=5.0, D_um=0.5)
    ids = _field_ids(first)
    first.close()
    again = piston.setup(mat, u_p_kms=1.0, length_um=5.0, D_um=0.5)
    assert _field_ids(again) == ids
    beside = piston.setup(mat, u_p_kms=1.0, length_um=5.0, D_um=0.5)  # `again` is alive: no restart
    assert _field_ids(beside) != ids and fields.live_sets() > 0
    for sim in (again, beside):
        for _ in range(5):
            sim.step()
    a, b = again.fields(), beside.fields()
    for k in ("x", "U", "rho", "e", "P"):
        assert (a[k] == b[k]).all(), k
    assert not runtime.restart_if_idle()  # two simulations are alive
    del again, beside, sim
    assert runtime.restart_if_idle() and fields.trees_made() == 0

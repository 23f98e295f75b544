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

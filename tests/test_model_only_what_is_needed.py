"""Issue 8 (part): work a scene does not need is skipped without changing its results."""

import numpy as np
import pytest

from tishock.scenarios import diamond, sod


def _assert_same_run(a: dict, b: dict, u_scale_kms: float) -> None:
    """Two runs' fields agree to far below any physical resolution (the skip's REST_FRACTION)."""
    assert np.abs(a["x"] - b["x"]).max() < 1e-9
    assert np.abs(a["U"] - b["U"]).max() < 1e-9 * u_scale_kms
    assert np.abs(a["rho"] / b["rho"] - 1).max() < 1e-10
    assert np.abs(a["e"] - b["e"]).max() < 1e-9
    if "S" in a:
        assert np.abs(a["S"] - b["S"]).max() < 1e-7  # GPa


def test_skipping_particles_at_rest_changes_nothing(f64):
    """Particles ahead of the waves (slower than 1e-12 of the fastest) are not computed: every
    field stays equal to round-off (2D slab, strength on), and most particles were skipped."""
    runs = []
    for skip in (True, False):
        sim = diamond.setup(dim=2, D_um=2.0, depth_um=160.0, t_end_ns=4.0, trim=False, skip_at_rest=skip)
        assert sim.skip_at_rest is skip
        sim.run(4.0)
        runs.append(sim.fields())
        if skip:
            cut = sim.solver.active_cut_um()
    u_max = np.abs(runs[1]["U"]).max()
    _assert_same_run(runs[0], runs[1], u_max)
    y = runs[0]["x"][:, 1]
    assert np.mean(y > cut) > 0.1  # the precursor is at ~42 um of 160: 18 % of the particles were skipped


def test_skipping_is_off_where_rest_is_not_unstressed(f64):
    """Sod's tube starts at rest under pressure: nothing may be skipped there."""
    assert sod.setup(100).skip_at_rest is False
    assert diamond.setup(dim=1, D_um=1.0).skip_at_rest is True


def _common(full: dict, keep: np.ndarray) -> dict:
    return {k: v[keep] for k, v in full.items()}


@pytest.mark.parametrize("reconstruction", ["first", "second"])
def test_half_slab_equals_the_full_periodic_slab(f64, reconstruction):
    """The spot is symmetric: the half slab x in [0, W/2] between two symmetry planes gives the
    full periodic slab's particles in that half (same lattice) to round-off (in second order the
    mirror images carry their gradients mirrored)."""
    kw = dict(dim=2, D_um=3.0, depth_um=120.0, t_end_ns=5.0, trim=False, reconstruction=reconstruction)
    half = diamond.setup(half_slab=True, **kw)
    full = diamond.setup(half_slab=False, **kw)
    assert half.n_drive == full.n_drive // 2 and half.n == full.n // 2
    assert half.scene.spot_x_um == full.scene.spot_x_um
    # match the particles by their initial (exact lattice) positions
    x0_half, x0_full = half.fields()["x"], full.fields()["x"]
    for sim in (half, full):
        sim.run(5.0)
    fh, ff = half.fields(), full.fields()
    left = np.flatnonzero(x0_full[:, 0] < half.scene.spot_x_um)
    order = np.lexsort((x0_full[left, 0], x0_full[left, 1]))
    order_h = np.lexsort((x0_half[:, 0], x0_half[:, 1]))
    assert np.array_equal(x0_full[left[order]], x0_half[order_h])
    a, b = _common(ff, left[order]), _common(fh, order_h)
    moved = np.abs(a["U"][:, 1]).max()
    assert moved > 1.0  # the waves are in
    assert np.abs(a["x"] - b["x"]).max() < 1e-9
    assert np.abs(a["U"] - b["U"]).max() < 1e-9 * moved
    assert np.abs(a["rho"] / b["rho"] - 1).max() < 1e-10
    assert np.abs(a["S"] - b["S"]).max() < 1e-7  # GPa
    # the symmetry plane at the spot centre: no flow across it
    at_plane = fh["x"][:, 0] > half.scene.spot_x_um - 3.0
    assert np.abs(fh["U"][at_plane, 0]).max() < 0.05 * moved


def test_trimmed_sample_equals_the_whole_column(f64):
    """trim leaves out the sample no wave reaches by t_end: the particles kept evolve as in the
    whole column (to round-off), and the deepest kept ones are still at rest at the end."""
    runs = {}
    for trim in (True, False):
        sim = diamond.setup(dim=1, D_um=0.5, t_end_ns=5.0, trim=trim)
        sim.run(5.0)
        runs[trim] = (sim.n, sim.fields())
    n_trim, ft = runs[True]
    n_full, ff = runs[False]
    assert n_trim < 0.7 * n_full
    u_max = np.abs(ff["U"]).max()
    _assert_same_run(ft, {k: v[:n_trim] for k, v in ff.items()}, u_max)
    deepest = ft["x"][:, 0] > ft["x"][:, 0].max() - 4 * 2.4 * 0.5
    assert np.abs(ft["U"][deepest]).max() < 1e-20 * u_max

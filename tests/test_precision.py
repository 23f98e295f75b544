"""Issue 2, must-show 6: field dtypes follow the precision option; f32 runs and stays close to f64."""

import numpy as np
import pytest
import taichi as ti

from tishock import exact
from tishock import materials as M
from tishock.scenarios import piston

from conftest import use_runtime
from helpers import STATE_KEYS, run_two_wave


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_field_dtypes_follow_precision(precision):
    rt = use_runtime(precision)
    sim = piston.setup("diamond", u_p_kms=3.0, length_um=5.0, D_um=0.1, dim=2, strength="material")
    want = ti.f64 if precision == "f64" else ti.f32
    for name in sim.state.field_names:
        f = getattr(sim.state, name)
        assert f.dtype == (ti.i32 if name in ("mat", "drive", "failed") else want), name
    sim.run(0.05)
    assert sim.fields()["rho"].max() > 3.6
    assert rt.np_real == (np.float64 if precision == "f64" else np.float32)
    use_runtime("f64")


#: f32 against f64 on the same run (1D, a 3 km/s piston into diamond with strength, D = 0.1 um,
#: to 1 ns: ~750 steps): the states may differ by the f32 round-off (eps 6e-8) accumulated over the
#: steps (750 eps = 4.5e-5) and amplified ~10x where P comes from a small compression (the precursor:
#: rho/rho0 - 1 = 7 %): 5e-4. Measured: 4.4e-5 (the precursor's P), 1.1e-5 (the plastic u).
F32_STATE_RTOL = 5e-4
#: fronts and wave speeds: the same reasoning on positions of ~20 um (measured 2.3e-5 um, V 5e-6)
F32_FRONT_UM = 1e-3
F32_SPEED_RTOL = 1e-4


def test_f32_run_stays_close_to_f64():
    """The same two-wave run in f32 and in f64 (Taichi restarted between them): both fronts and
    their speeds, the precursor and plastic states agree within the f32 round-off (F32_*), and yet
    the fields are not equal: the f32 run really ran in f32."""
    mat = M.get("diamond")
    ex = exact.elastic_plastic_piston(mat, 3.0)
    runs = {}
    try:
        for precision in ("f64", "f32"):
            use_runtime(precision)
            sim = piston.setup(mat, u_p_kms=3.0, length_um=20.0, D_um=0.1, strength="material")
            assert sim.state.rho.dtype == (ti.f32 if precision == "f32" else ti.f64)
            runs[precision] = (run_two_wave(sim, 3.0, ex.precursor.u_kms, 1.0, n_samples=6), sim.fields()["rho"])
    finally:
        use_runtime("f64")
    (a, rho_a), (b, rho_b) = runs["f64"], runs["f32"]
    assert a.elastic_um[-1] - a.plastic_um[-1] > 1.0  # two waves, 10 D apart
    for key in STATE_KEYS:
        assert b.precursor[key] == pytest.approx(a.precursor[key], rel=F32_STATE_RTOL), ("precursor", key)
        assert b.plastic[key] == pytest.approx(a.plastic[key], rel=F32_STATE_RTOL), ("plastic", key)
    assert np.max(np.abs(b.elastic_um - a.elastic_um)) < F32_FRONT_UM
    assert np.max(np.abs(b.plastic_um - a.plastic_um)) < F32_FRONT_UM
    assert b.V_elastic_kms == pytest.approx(a.V_elastic_kms, rel=F32_SPEED_RTOL)
    assert b.V_plastic_kms == pytest.approx(a.V_plastic_kms, rel=F32_SPEED_RTOL)
    assert not np.array_equal(rho_a, rho_b)  # the f32 run rounds differently
    assert np.max(np.abs(rho_b / rho_a - 1)) > 1e-8

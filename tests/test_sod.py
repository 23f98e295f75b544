"""Issue 2, must-show 2: Sod's shock tube against the exact solution."""

import pytest

from tishock import exact
from tishock.scenarios import sod

LEFT = exact.GasState(1.0, 0.0, 1.0)
RIGHT = exact.GasState(0.125, 0.0, 0.1)


def l1_density_error(n_cells):
    r = sod.measure(sod.setup(n_cells))
    return r.l1_rho, r.p_star, r.u_star


def test_sod_l1_error_falls_with_resolution(f64):
    errs = {}
    for n in (100, 200, 400):
        errs[n] = l1_density_error(n)
    print({n: e[0] for n, e in errs.items()})
    assert errs[200][0] < 0.8 * errs[100][0]
    assert errs[400][0] < 0.8 * errs[200][0]
    assert errs[400][0] < 0.012
    p_star, u_star = exact.riemann_star(LEFT, RIGHT, sod.GAMMA)
    assert errs[400][1] == pytest.approx(p_star, rel=0.01)
    assert errs[400][2] == pytest.approx(u_star, rel=0.01)

"""The wave table's readings and their preconditions (tishock.diagnostics.wave_structure) on
synthetic profiles with known answers: the precursor's state is read on its plateau, and where a
release has reached the front there is no plateau to read, which the reading says."""

import numpy as np

from tishock import diagnostics as dg
from tishock.report import plateau_lines

D = 0.25  # um
U_HEL = 1.29  # km/s: the precursor's particle velocity


def _profile(u: np.ndarray, y: np.ndarray) -> dg.Profile:
    """A profile whose density and stress follow from u (an elastic wave's jump relations, here
    just monotonic stand-ins, so that a state read at a u can be checked)."""
    rho = 3.515 * (1.0 + u / 17.5)
    return dg.Profile(y_um=y, u_kms=u, rho_gcc=rho, P_GPa=31.0 * u, e_MJkg=0.5 * u ** 2, sigma_yy_GPa=-31.0 * u)


def _front(y: np.ndarray, y_front: float, behind: np.ndarray) -> np.ndarray:
    """u: `behind` behind a front at y_front that rises over 2 D (a smeared elastic front)."""
    rise = np.clip((y_front + D - y) / (2 * D), 0.0, 1.0)
    return behind * rise


def test_precursor_state_is_its_plateau_not_the_release_behind_it():
    """The 6e12 paper run at 12 ns (issue 37): the plastic wave has vanished, a 12 um plateau at
    the HEL (1.29 km/s) sits behind the front, and the release behind it falls to 0.5 km/s. The
    state is the plateau's exactly; the earlier rule averaged over the middle of all the
    compressed material and read 1.15 km/s, in the release."""
    y = np.arange(0.0, 120.0, D / 2)
    behind = np.where(y > 90.0, U_HEL, 0.5 + (U_HEL - 0.5) * np.clip((y - 20.0) / 70.0, 0.0, 1.0))
    el, pl = dg.wave_structure(_profile(_front(y, 100.0, behind), y), U_HEL, D)
    assert pl is None
    assert abs(el.y_um - 100.0) < D
    assert el.u_kms == U_HEL
    assert abs(el.P_GPa - 31.0 * U_HEL) < 1e-12
    # the plateau reaches back to where the release has fallen 2 % below the top (y = 87.7 um)
    # and on to the top of the front's rise (99.75 um)
    assert 11.5 < el.plateau_um < 12.5


def test_a_release_at_the_front_leaves_no_plateau_and_the_report_says_so():
    """The release has caught the front: u falls 0.1 km/s per um right behind its rise. The
    plateau is shorter than 5 D, the state is the front's top (within 2 % of its velocity), and
    the report says that it is not a plateau state."""
    y = np.arange(0.0, 120.0, D / 2)
    behind = np.clip(U_HEL - 0.1 * (100.0 - D - y), 0.0, None)
    el, pl = dg.wave_structure(_profile(_front(y, 100.0, behind), y), U_HEL, D)
    assert pl is None
    assert el.plateau_um < 5 * D
    assert abs(el.u_kms - U_HEL) <= 0.02 * U_HEL
    summary = {"D_um": D, "waves": [{"t_ns": 12.0, "elastic": el.as_dict(), "plastic": None}]}
    (line,) = plateau_lines(summary)
    assert "no precursor plateau" in line and "12 ns" in line


def test_with_a_plastic_wave_the_plateau_is_the_gap_between_the_fronts():
    """Two waves: the plateau runs from the plastic front to the elastic one and its state is the
    middle of it (unchanged by the plateau rule, which applies only where no plastic wave is
    left); the report adds nothing."""
    y = np.arange(0.0, 120.0, D / 2)
    behind = np.where(y > 80.0, U_HEL, 2.5)
    u = _front(y, 100.0, behind)
    u = np.where((y > 79.5) & (y < 80.5), U_HEL + (2.5 - U_HEL) * (80.5 - y), u)
    el, pl = dg.wave_structure(_profile(u, y), U_HEL, D)
    assert pl is not None and abs(pl.y_um - 80.0) < D
    assert el.u_kms == U_HEL
    assert abs(el.plateau_um - (el.y_um - pl.y_um)) < 1e-12
    summary = {"D_um": D, "waves": [{"t_ns": 8.0, "elastic": el.as_dict(), "plastic": pl.as_dict()}]}
    assert plateau_lines(summary) == []

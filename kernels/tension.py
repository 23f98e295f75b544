"""Tension: the artificial stress that counters the SPH tensile instability, and spall (numpy or Taichi).

Tensile instability (Swegle, Hicks & Attaway, JCP 116, 123 (1995)). Under a tension sigma the
pair force sigma V_j |W'(r)| pulls neighbours together, and beyond the inflection of W (r > 2h/3
for the cubic spline; the nearest neighbour sits at r = D = h/1.2) it grows as they approach: a
negative stiffness. The odd-even (zigzag) mode leaves every particle's volume unchanged, so no
pressure opposes it; only the Riemann solver's upwind dissipation slows it, and a uniform tension
pairs the particles up with an e-folding time ~ (rho c_l^2 / sigma) D / c_l.

Artificial stress (Monaghan, JCP 159, 290 (2000); Gray, Monaghan & Swift, CMAME 190, 6641
(2001)): each particle gets a repulsive stress R from its positive principal stresses,
R' = -eps sigma' where sigma' > 0 (principal axes), rotated back; the pair (i, j) adds the
traction f^n (R_i + R_j)/2 . e to its contact traction, f = W(r, h)/W(Delta p, h), n = 4. f grows
steeply as a pair closes, so the added repulsion outgrows the tension's pull and the zigzag mode
gets a positive stiffness. Here Delta p = h/h_factor, the pair's own mean spacing, so f depends on
r/D alone: a uniform stretch or compression leaves f (and the long-wave stiffness) unchanged.

Spall (a cutoff model): a particle whose largest principal stress (tension positive; the
out-of-plane components from uniaxial or plane strain, see ``strength``) exceeds the material's
spall strength fails for good: it carries no tension and no deviator, compression kept. The
material's criterion "principal_tensile_mean" asks the mean stress to be tensile too (P < 0).
"""

from __future__ import annotations

from . import ops



def artificial_stress_weight(f):
    """f^n with n = 4 (Monaghan 2000 for the cubic spline), as two products."""
    f2 = f * f
    return f2 * f2


def artificial_stress_uniaxial(s_xx, eps):
    """R_xx = -eps max(sigma_xx, 0) (1D, tension positive)."""
    return -eps * ops.maximum(s_xx, 0.0)


def artificial_stress_plane(s_xx, s_yy, s_xy, eps):
    """(R_xx, R_yy, R_xy) of an in-plane stress: principal stresses s_1,2 = m +- rad, m = (s_xx +
    s_yy)/2, rad = sqrt(((s_xx - s_yy)/2)^2 + s_xy^2), R'_k = -eps max(s_k, 0), rotated back with
    cos 2 theta = (s_xx - s_yy)/(2 rad), sin 2 theta = s_xy/rad:
    R = (R'_1 + R'_2)/2 I + (R'_1 - R'_2)/2 [[cos, sin], [sin, -cos]] (isotropic where rad = 0)."""
    m = 0.5 * (s_xx + s_yy)
    dxx = 0.5 * (s_xx - s_yy)
    rad = ops.sqrt(dxx * dxx + s_xy * s_xy)
    r1 = -eps * ops.maximum(m + rad, 0.0)
    r2 = -eps * ops.maximum(m - rad, 0.0)
    inv = 1.0 / ops.maximum(rad, 1e-30)
    mean, half = 0.5 * (r1 + r2), 0.5 * (r1 - r2)
    return mean + half * dxx * inv, mean - half * dxx * inv, half * s_xy * inv


def fails_in_tension(sig1, P, spall, tensile_mean):
    """The spall criterion (module docstring): the largest principal stress sig1 (GPa, tension
    positive) exceeds the spall strength, and, where ``tensile_mean`` is 1 (the material's
    criterion "principal_tensile_mean"), the mean stress is tensile too, P < 0. Under the
    criterion "principal" (tensile_mean 0) a released solid fails while still compressed once its
    deviator alone lifts sig1 past the strength: at reverse yield under uniaxial strain
    sig1 = -P + 2Y/3. Returns 1 where the particle fails, else 0 (written with :func:`ops.where`:
    inside a kernel Python's ``and`` would not look at the values)."""
    mean_allows = ops.where(tensile_mean > 0.5, ops.where(P < 0.0, 1, 0), 1)
    return ops.where(sig1 > spall, mean_allows, 0)


def largest_principal_uniaxial(P, s_xx):
    """Largest principal stress under uniaxial strain: max(-P + S_xx, -P - S_xx/2) (the lateral
    components S_yy = S_zz = -S_xx/2)."""
    return -P + ops.maximum(s_xx, -0.5 * s_xx)


def largest_principal_plane(P, s_xx, s_yy, s_xy):
    """Largest principal stress under plane strain: the larger in-plane eigenvalue
    -P + (S_xx + S_yy)/2 + rad, or sigma_zz = -P - (S_xx + S_yy)."""
    m = 0.5 * (s_xx + s_yy)
    dxx = 0.5 * (s_xx - s_yy)
    in_plane = m + ops.sqrt(dxx * dxx + s_xy * s_xy)
    return -P + ops.maximum(in_plane, -(s_xx + s_yy))

"""Smoothing kernels as pure formulas (numpy or Taichi; see ``ops``).

The code uses the cubic B-spline (M4) with support radius 2h (Monaghan, Rep. Prog. Phys. 68,
1703 (2005), eq. 2.6), h_ij = h_factor (D_i + D_j)/2 with D_i = (m_i/rho_i)^(1/dim): the smoothing
length follows the local particle spacing, which the paper's 40 % compressions require
(PHYSICS.md section 2).
"""

from __future__ import annotations

import math

from . import ops

#: support radius in units of h
SUPPORT = 2.0


def cubic_spline_sigma(dim: int) -> float:
    """Normalisation of M4: 2/3, 10/(7 pi), 1/pi in 1, 2, 3 dimensions."""
    return {1: 2.0 / 3.0, 2: 10.0 / (7.0 * math.pi), 3: 1.0 / math.pi}[dim]


def cubic_spline_shape(q):
    """w(q) = W h^dim / sigma = (2 - q)^3/4 - (1 - q)^3 (terms where positive): the kernel's shape."""
    a = ops.maximum(2.0 - q, 0.0)
    b = ops.maximum(1.0 - q, 0.0)
    return 0.25 * a * a * a - b * b * b


def cubic_spline(r, h, dim: int):
    """W(r, h) = sigma/h^dim * {1 - 3/2 q^2 + 3/4 q^3 (q < 1); (2 - q)^3/4 (1 <= q < 2); 0}."""
    return cubic_spline_sigma(dim) / h ** dim * cubic_spline_shape(r / h)


def cubic_spline_dwdr_abs(r, h, dim: int):
    """|dW/dr| = sigma/h^(dim+1) * {3 q - 9/4 q^2 (q < 1); 3/4 (2 - q)^2 (1 <= q < 2); 0}."""
    q = r / h
    a = ops.maximum(2.0 - q, 0.0)
    b = ops.maximum(1.0 - q, 0.0)
    return cubic_spline_sigma(dim) / h ** (dim + 1) * (0.75 * a * a - 3.0 * b * b)

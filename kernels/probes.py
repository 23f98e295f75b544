"""Probes: small reductions over a fixed set of particles, computed where the particles live, so
that a history sampled at every step reads back one number instead of the whole state."""

import numpy as np
import taichi as ti

from .fields import FieldSet


@ti.data_oriented
class WeightedVelocity:
    """sum_k w_k U_{i_k}[axis] over fixed particles i_k with fixed weights w_k (a serial sum in
    f64, reproducible): e.g. the mass-weighted velocity of the particles at a free surface."""

    def __init__(self, indices, weights, axis: int):
        indices = np.asarray(indices, dtype=np.int32)
        if indices.ndim != 1 or len(indices) == 0 or len(weights) != len(indices):
            raise ValueError(f"WeightedVelocity needs one weight per particle and at least one particle; got "
                             f"{len(indices)} indices and {len(weights)} weights")
        self.k, self.axis = len(indices), int(axis)
        fs = self.fields = FieldSet()
        self.idx, self.w, self.total = fs.field(ti.i32, self.k), fs.field(ti.f64, self.k), fs.field(ti.f64)
        fs.finalize()
        fs.write({self.idx: indices, self.w: np.asarray(weights, dtype=np.float64)})

    @ti.kernel
    def _sum(self, U: ti.template()):
        self.total[None] = 0.0
        ti.loop_config(serialize=True)
        for k in range(self.k):
            self.total[None] += self.w[k] * ti.cast(U[self.idx[k]][self.axis], ti.f64)

    def destroy(self) -> None:
        """Free the probe's fields."""
        self.fields.destroy()

    def value(self, U) -> float:
        """The weighted sum over the velocity field U (a ParticleState's)."""
        self._sum(U)
        return float(self.total[None])

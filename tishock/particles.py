"""Host-side particle sets: what a scene builds and hands to :class:`tishock.simulation.Simulation`.

Units: x um, U km/s, rho g/cm^3, e MJ/kg, mass g/cm^3 um^dim (per unit area in 1D, per unit
length in 2D; um^3, a ring's, in the axisymmetric geometry: :meth:`ParticleSet.as_rings`). ``drive`` is -1 for a free particle and the piston-table column for a particle of
the piston layer.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class ParticleSet:
    dim: int
    x: np.ndarray  # (n, dim)
    U: np.ndarray  # (n, dim)
    rho: np.ndarray  # (n,)
    e: np.ndarray  # (n,)
    mass: np.ndarray  # (n,)
    mat: np.ndarray  # (n,) material index
    drive: np.ndarray = field(default=None)  # (n,) piston column or -1

    def __post_init__(self):
        n = len(self.rho)
        if self.drive is None:
            self.drive = np.full(n, -1, dtype=np.int32)
        for name in ("x", "U"):
            arr = getattr(self, name)
            if arr.shape != (n, self.dim):
                raise ValueError(f"ParticleSet.{name} has shape {arr.shape}; expected ({n}, {self.dim})")
        for name in ("e", "mass", "mat", "drive"):
            if getattr(self, name).shape != (n,):
                raise ValueError(f"ParticleSet.{name} has shape {getattr(self, name).shape}; expected ({n},)")
        if n == 0:
            raise ValueError("ParticleSet is empty")
        if not (np.all(self.rho > 0) and np.all(self.mass > 0)):
            raise ValueError("ParticleSet: every rho and mass must be > 0")

    @property
    def n(self) -> int:
        return len(self.rho)

    @staticmethod
    def lattice(dim: int, lo_um, counts, D_um: float, rho: float, e: float = 0.0, mat: int = 0,
                drive=-1, U_kms=None) -> "ParticleSet":
        """A square lattice of spacing D: centres at lo + (k + 1/2) D, k = 0..counts-1 per axis.

        drive: -1 (free), a column index for all, or "column" to number the piston columns by
        their x index (2D layers whose velocity varies along x).
        """
        counts = [int(c) for c in np.atleast_1d(counts)]
        lo = np.asarray(lo_um, dtype=np.float64).reshape(dim)
        axes = [lo[d] + (np.arange(counts[d]) + 0.5) * D_um for d in range(dim)]
        grids = np.meshgrid(*axes, indexing="ij")
        x = np.stack([g.ravel() for g in grids], axis=1)
        n = len(x)
        if isinstance(drive, str):
            if drive != "column" or dim != 2:
                raise ValueError(f"drive={drive!r} is not allowed; give -1, a column index, or 'column' in 2D")
            ix = np.meshgrid(np.arange(counts[0]), np.arange(counts[1]), indexing="ij")[0].ravel()
            drive_arr = ix.astype(np.int32)
        else:
            drive_arr = np.full(n, int(drive), dtype=np.int32)
        U = np.zeros((n, dim)) if U_kms is None else np.tile(np.asarray(U_kms, dtype=np.float64), (n, 1))
        return ParticleSet(dim=dim, x=x, U=U, rho=np.full(n, float(rho)), e=np.full(n, float(e)),
                           mass=np.full(n, float(rho) * D_um ** dim), mat=np.full(n, int(mat), dtype=np.int32),
                           drive=drive_arr)

    def as_rings(self) -> "ParticleSet":
        """The same particles as rings about the axis x = 0 (the axisymmetric geometry, x = r,
        y = z): each mass 2 pi r times its plane mass (g/cm^3 um^3), so a lattice of spacing D
        holds rho A per radian and unit radius, A = D^2."""
        if self.dim != 2:
            raise ValueError(f"ParticleSet.as_rings: rings need 2D particles (r, z); these are {self.dim}D")
        if not np.all(self.x[:, 0] > 0):
            raise ValueError("ParticleSet.as_rings: every particle must lie off the axis (x = r > 0)")
        return ParticleSet(dim=2, x=self.x.copy(), U=self.U.copy(), rho=self.rho.copy(), e=self.e.copy(),
                           mass=2.0 * np.pi * self.x[:, 0] * self.mass, mat=self.mat.copy(), drive=self.drive.copy())

    def spacing_um(self, geometry: str = "planar") -> np.ndarray:
        """Each particle's spacing D = V^(1/dim), V = m/rho (rz: its area m/(2 pi r rho))."""
        volume = self.mass / self.rho
        if geometry == "rz":
            volume = volume / (2.0 * np.pi * self.x[:, 0])
        return volume ** (1.0 / self.dim)

    @staticmethod
    def concat(*sets: "ParticleSet") -> "ParticleSet":
        dims = {s.dim for s in sets}
        if len(dims) != 1:
            raise ValueError(f"cannot join particle sets of dimensions {sorted(dims)}")
        cat = {name: np.concatenate([getattr(s, name) for s in sets])
               for name in ("x", "U", "rho", "e", "mass", "mat", "drive")}
        return ParticleSet(dim=sets[0].dim, **cat)

    def ordered_drive_first(self) -> tuple["ParticleSet", np.ndarray]:
        """The same particles with the piston layer first (stable order within each group), and
        the permutation: new[k] = old[order[k]]."""
        order = np.argsort(self.drive < 0, kind="stable")
        return ParticleSet(dim=self.dim, **{name: getattr(self, name)[order]
                                            for name in ("x", "U", "rho", "e", "mass", "mat", "drive")}), order

"""Particle state: struct-of-arrays Taichi fields owned by one data-oriented class.

1D (uniaxial strain along x) and 2D (plane strain in x-y) share this class: the dimension and
whether the stress deviator exists are fixed when it is built (compile-time switches in every
kernel that reads it). The fields hold up to ``capacity`` particles; the live count n is a value
(``n_live``, which every loop reads), so one state and its compiled kernels serve any scene of
at most that many particles (tishock.kernels.pool). Units: x um, U km/s, rho g/cm^3, e MJ/kg, P and S GPa, mass
g/cm^3 um^dim (um^3 for the rings of the axisymmetric geometry, x = r, y = z: 2 pi r times the
area mass).
"""


import numpy as np
import taichi as ti

from .fields import FieldSet

#: the fields a gather reads of each neighbour j: stored interleaved, so that one neighbour's
#: state is one or two cache lines rather than one line from each of 14 arrays
NEIGHBOUR_READ = ("x", "U", "rho", "mass", "area_mass", "P", "S", "D", "cl", "Zt", "kn", "kf", "drive", "mat", "failed",
                  "gU", "gsig")

#: names of the stored deviator components
DEVIATOR_NAMES = {1: ("S_xx",), 2: ("S_xx", "S_yy", "S_xy")}


@ti.data_oriented
class ParticleState:
    """Fields of n particles. ``strength`` adds the deviator S, its rate, the shear impedance and
    the equivalent plastic strain eps_p;
    ``artificial_stress`` the artificial stress's share kf of the kernel normalisation (and its
    next value); ``spall`` the failure flag; ``gradients`` the velocity gradient gU (gU_ab =
    dU_a/dx_b) and the stress gradient gsig (rows: the stress components sigma_xx, sigma_yy,
    sigma_xy in 2D, sigma_xx in 1D; columns: d/dx_b) of the second-order contact states;
    ``rz`` (the axisymmetric geometry, x = r) the area mass m/(2 pi r) the pair sums weigh a
    particle by (``mass`` is then the ring's). ``capacity``: the particles the fields can hold
    (default n)."""

    def __init__(self, n: int, dim: int, real, strength: bool, artificial_stress: bool = False,
                 spall: bool = False, gradients: bool = False, capacity: int | None = None, rz: bool = False):
        if dim not in (1, 2):
            raise ValueError(f"dim={dim!r} is not allowed; tishock runs in 1 or 2 dimensions")
        self.capacity = max(int(n), int(capacity or 0))
        self.dim, self.real, self.strength = dim, real, bool(strength)
        self.artificial_stress, self.spall = bool(artificial_stress), bool(spall)
        self.gradients, self.rz = bool(gradients), bool(rz)
        self.n_S = len(DEVIATOR_NAMES[dim])
        vec = ti.types.vector(dim, real)
        svec = ti.types.vector(self.n_S, real)
        self.vec, self.svec = vec, svec
        # primary state, its copy at the start of the step, and its rates
        self.x, self.U, self.x_n, self.U_n, self.dU = (vec.field() for _ in range(5))
        self.rho, self.e, self.rho_n, self.e_n, self.de, self.theta_dot = (ti.field(real) for _ in range(6))
        self.mass, self.P, self.cl, self.D, self.kn, self.kn_next = (ti.field(real) for _ in range(6))
        self.mat, self.drive = ti.field(ti.i32), ti.field(ti.i32)
        names = ["x", "U", "x_n", "U_n", "dU", "rho", "e", "rho_n", "e_n", "de", "theta_dot",
                 "mass", "P", "cl", "D", "kn", "kn_next", "mat", "drive"]
        if self.strength:
            self.S, self.S_n, self.dS = (svec.field() for _ in range(3))
            self.Zt = ti.field(real)
            self.eps_p, self.eps_p_n = ti.field(real), ti.field(real)  # the equivalent plastic strain
            names += ["S", "S_n", "dS", "Zt", "eps_p", "eps_p_n"]
        if self.artificial_stress:
            self.kf, self.kf_next = ti.field(real), ti.field(real)
            names += ["kf", "kf_next"]
        if self.spall:
            self.failed = ti.field(ti.i32)
            names += ["failed"]
        if self.gradients:
            self.gU = ti.Matrix.field(dim, dim, real)
            self.gsig = ti.Matrix.field(self.n_S, dim, real)  # as many stress components as deviator ones
            names += ["gU", "gsig"]
        if self.rz:
            self.area_mass = ti.field(real)
            names += ["area_mass"]
        # two interleaved layouts (arrays of structs): what a gather reads of a neighbour j, and
        # what the step writes and reads of particle i only
        neighbour = [k for k in NEIGHBOUR_READ if k in names]
        self._fields = FieldSet()
        self._fields.interleave(self.capacity, [getattr(self, k) for k in neighbour])
        self._fields.interleave(self.capacity, [getattr(self, k) for k in names if k not in neighbour])
        self.n_live = self._fields.field(ti.i32)
        self._fields.finalize()
        self.field_names = tuple(names)
        self._used = False  # fresh fields are zero
        self.resize(n)

    def resize(self, n: int) -> None:
        """Hold n particles (at most the capacity) from now on, every value zero until uploaded
        (a state used before is cleared: a reused solver starts as a new one would)."""
        if not 0 < int(n) <= self.capacity:
            raise ValueError(f"n={n!r} particles is not allowed in a state of capacity {self.capacity}")
        if self._used:
            self._clear()
        self._used = True
        self.n = int(n)
        self.n_live[None] = self.n

    @ti.kernel
    def _clear(self):
        """Every particle field zero (one kernel, not an upload per field)."""
        for i in range(self.capacity):
            for name in ti.static(self.field_names):
                f = ti.static(getattr(self, name))
                f[i] = ti.zero(f[i])

    def evolved_names(self) -> list[str]:
        """The fields the step loop evolves (what a checkpoint holds to continue bit for bit)."""
        return (["x", "U", "rho", "e", "kn"] + (["S", "eps_p"] if self.strength else [])
                + (["kf"] if self.artificial_stress else []) + (["failed"] if self.spall else []))

    def rate_names(self) -> list[str]:
        """The fields of the last rates evaluation (which a one-evaluation integrator carries into
        the next step)."""
        return ["dU", "de", "theta_dot"] + (["dS"] if self.strength else [])

    def bytes_per_particle(self) -> int:
        """Device bytes of the particle fields per particle (the grid is counted by its owner)."""
        size = {ti.f64: 8, ti.f32: 4}[self.real]
        total = 0
        for name in self.field_names:
            f = getattr(self, name)
            comps = f.n * f.m if isinstance(f, ti.MatrixField) else 1
            total += comps * (4 if f.dtype == ti.i32 else size)
        return total

    def upload(self, arrays: dict[str, np.ndarray]) -> None:
        """Copy host arrays of the n live particles (names as the fields) into the fields, cast to
        the field dtype (the slots past n keep their values: zero, since :meth:`resize`)."""
        values = {}
        for name, value in arrays.items():
            value = np.asarray(value)
            if len(value) != self.n:
                raise ValueError(f"{name}: {len(value)} values for {self.n} particles")
            values[getattr(self, name)] = value
        self._fields.write(values, n=self.n)

    def download(self, names) -> dict[str, np.ndarray]:
        """Host copies of the n live particles' values of these fields."""
        names = list(names)
        return dict(zip(names, self._fields.read(*(getattr(self, k) for k in names), n=self.n)))

    def destroy(self) -> None:
        """Free the device memory of these fields (else freed when the state is collected)."""
        self._fields.destroy()

"""Cell-linked list for the neighbour search (1D and 2D), periodic along x on request.

Built by a counting sort: each particle's cell, per-cell counts, a two-level prefix sum (parallel
over blocks; Taichi's own PrefixSumExecutor runs on CUDA/Vulkan only), a scatter, and an
insertion sort inside each cell so that the particles of a cell are always in increasing index
order. Every physics loop is a gather over the 3^dim neighbouring cells in that fixed order, so
sums never depend on thread scheduling: a run is bit-for-bit reproducible on the CPU.

Sizes are values, not constants: the grid is allocated for at most ``particle_capacity``
particles and ``capacity`` cells, and the live counts (particles, cells) and the period are
stored in fields that its kernels read, so one grid (and its compiled kernels) serves every
scene that fits in it (:meth:`CellGrid.reset`, tishock.kernels.pool).

Nothing is dropped silently: a particle outside the grid, a cell smaller than the kernel support
or a grid needing more cells than were allocated is reported: the first by a bit of ``status``
that the host reads after each build (:meth:`CellGrid.build`), the second by the solver's own
status (it knows the smoothing lengths), the third by an error from :meth:`CellGrid.configure`.
"""


import math

import numpy as np
import taichi as ti

from .fields import FieldSet

#: status bit (the solver's own bits are 2 and 4)
OUT_OF_GRID = 1

_BLOCK = 256


@ti.data_oriented
class CellGrid:
    """Uniform cells of side >= the largest kernel support, over a box that covers the particles.

    dim: 1 or 2. n_particles: the particles it can sort (:meth:`reset` may take fewer).
    periodic_x: period along axis 0 (None: not periodic; a periodic grid stays periodic, its period
    may change with :meth:`reset`). capacity: the number of cells allocated (fixed for the life of
    the grid).
    """

    def __init__(self, n_particles: int, dim: int, capacity: int, real, periodic_x: float | None = None):
        self.particle_capacity = int(n_particles)
        self.dim = dim
        self.capacity = int(capacity)
        self.periodic = periodic_x is not None
        self.n_rows = 3 ** (dim - 1)  # rows of neighbour cells (each row: 3 cells along x)
        self.real = real
        self.n_blocks = (self.capacity + _BLOCK - 1) // _BLOCK
        ivec = ti.types.vector(dim, ti.i32)
        vec = ti.types.vector(dim, real)
        fs = self.fields = FieldSet()
        self.cell_of = fs.field(ti.i32, self.particle_capacity)
        self.sorted = fs.field(ti.i32, self.particle_capacity)
        self.count, self.fill = fs.field(ti.i32, self.capacity), fs.field(ti.i32, self.capacity)
        self.start = fs.field(ti.i32, self.capacity + 1)
        self.block_sum = fs.field(ti.i32, self.n_blocks)
        self.origin, self.lo, self.hi = (fs.field(vec) for _ in range(3))
        self.inv_cell, self.cell_size = fs.field(real), fs.field(real)
        self.dims = fs.field(ivec)
        self.status = fs.field(ti.i32)
        self.n_live, self.cells_live, self.period = fs.field(ti.i32), fs.field(ti.i32), fs.field(real)
        fs.finalize()
        self.n_cells = 0
        self.reset(n_particles, periodic_x)

    def reset(self, n_particles: int, periodic_x: float | None = None) -> None:
        """Make the grid sort n_particles particles (at most its particle capacity), periodic
        along x with period periodic_x if the grid is periodic; :meth:`configure` follows."""
        if not 0 < n_particles <= self.particle_capacity or (periodic_x is not None) != self.periodic:
            raise ValueError(f"a grid for at most {self.particle_capacity} particles, "
                             f"{'periodic' if self.periodic else 'not periodic'} along x, cannot hold "
                             f"{n_particles} particles with periodic_x={periodic_x!r}")
        self.n = int(n_particles)
        self.periodic_x = periodic_x
        self.n_cells = 0
        self.fields.write({self.n_live: self.n, self.period: periodic_x if self.periodic else 0.0, self.cells_live: 0})

    # ---- host side -----------------------------------------------------------------------
    def destroy(self) -> None:
        """Free the grid's fields."""
        self.fields.destroy()

    def configure(self, lo, hi, cell_size: float) -> None:
        """Lay cells of side >= cell_size over [lo, hi] (periodic x: over one period from lo[0])."""
        lo = np.asarray(lo, dtype=np.float64).reshape(self.dim)
        hi = np.asarray(hi, dtype=np.float64).reshape(self.dim)
        side = float(cell_size)
        if self.periodic_x is not None:
            nx = int(math.floor(self.periodic_x / cell_size * (1.0 + 1e-9)))  # L/(L/n) must give n
            if nx < 3:
                raise ValueError(f"the periodic width {self.periodic_x:g} um holds {nx} neighbour cells of "
                                 f"{cell_size:g} um; at least 3 are needed (make the domain wider or D smaller)")
            side = self.periodic_x / nx
        dims = np.maximum(np.ceil((hi - lo) / side).astype(np.int64), 1)
        if self.periodic_x is not None:
            dims[0] = nx
        total = int(np.prod(dims))
        if total > self.capacity:
            raise RuntimeError(f"neighbour grid overflow: {total} cells of side {side:.4g} um are needed to cover "
                               f"[{lo}, {hi}] um, {self.capacity} were allocated")
        self._lay(lo, side, dims, 1.0 / side)

    def geometry(self) -> dict[str, np.ndarray]:
        """The geometry :meth:`configure` laid (origin, cell size, its inverse, cell counts), as
        host values that :meth:`set_geometry` restores exactly."""
        origin, cell, inv_cell, dims = self.fields.read(self.origin, self.cell_size, self.inv_cell, self.dims)
        return {"origin": origin, "cell": np.float64(cell), "inv_cell": np.float64(inv_cell), "dims": dims}

    def cell_size_um(self) -> float:
        return float(self.cell_size[None])

    def set_geometry(self, origin, cell_size: float, dims, inv_cell: float) -> None:
        """Restore a geometry exactly as :meth:`configure` once laid it (from a checkpoint)."""
        dims = np.asarray(dims).reshape(self.dim)
        if int(np.prod(dims)) > self.capacity:
            raise RuntimeError(f"neighbour grid overflow: {int(np.prod(dims))} cells, {self.capacity} allocated")
        self._lay(np.asarray(origin, dtype=np.float64).reshape(self.dim), float(cell_size), dims, float(inv_cell))

    def _lay(self, origin: np.ndarray, cell_size: float, dims: np.ndarray, inv_cell: float) -> None:
        self.n_cells = int(np.prod(dims))
        self.fields.write({self.cells_live: self.n_cells, self.origin: origin, self.cell_size: cell_size,
                           self.inv_cell: inv_cell, self.dims: np.asarray(dims, dtype=np.int64)})

    def bounds(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box of the positions field x (host arrays)."""
        self._bounds(x)
        lo, hi = self.fields.read(self.lo, self.hi)
        return lo.astype(np.float64), hi.astype(np.float64)

    def build(self, x) -> int:
        """Sort the particles into cells; returns the status bits (0 when the grid is valid)."""
        self._assign(x)
        self._scan()
        self._scatter()
        return int(self.status[None])

    def pairs_within(self, x, radius: float, capacity: int) -> np.ndarray:
        """All pairs (i, j), i != j, closer than radius (minimum image along periodic x), found
        through the cells: an (m, 2) array sorted by (i, j). Needs radius <= the cell side, a
        built grid, and at most `capacity` pairs (an error otherwise, never a silent cut)."""
        if radius > float(self.cell_size[None]):
            raise ValueError(f"radius {radius} is larger than the cell side {float(self.cell_size[None])}")
        fs = FieldSet()
        out, count = fs.field(ti.i32, (capacity, 2)), fs.field(ti.i32)
        fs.finalize()
        self._pairs(x, radius, out, count)
        m = int(count[None])
        pairs = fs.read(out, n=min(m, capacity))[0]
        fs.destroy()
        if m > capacity:
            raise RuntimeError(f"neighbour pair capacity overflow: {m} pairs found, {capacity} allowed")
        return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]

    # ---- Taichi side ---------------------------------------------------------------------
    @ti.kernel
    def _pairs(self, x: ti.template(), radius: ti.f64, out: ti.template(), count: ti.template()):
        cap = out.shape[0]
        for i in range(self.n_live[None]):
            c = self.home_cell(x[i])
            for k_row in range(self.n_rows):
                b1, e1, b2, e2 = self.row_span(c, k_row)
                for q in range(e1 - b1 + e2 - b2):
                    j = self.sorted[ti.select(q < e1 - b1, b1 + q, b2 + q - (e1 - b1))]
                    if j != i and self.separation(x[i], x[j]).norm() < radius:
                        slot = ti.atomic_add(count[None], 1)
                        if slot < cap:
                            out[slot, 0] = i
                            out[slot, 1] = j

    @ti.func
    def cell_coords(self, xi):
        """Integer cell coordinates of position xi (not clamped)."""
        return ti.floor((xi - self.origin[None]) * self.inv_cell[None]).cast(ti.i32)

    @ti.func
    def home_cell(self, xi):
        """Cell coordinates of xi, wrapped along periodic x and clamped into the grid (a particle
        outside it is flagged by the build, which then leads to a regrid)."""
        c = self.cell_coords(xi)
        dims = self.dims[None]
        if ti.static(self.periodic):
            c[0] = (c[0] % dims[0] + dims[0]) % dims[0]
        for d in ti.static(range(self.dim)):
            c[d] = ti.max(0, ti.min(dims[d] - 1, c[d]))
        return c

    @ti.func
    def linear(self, c):
        idx = c[0]
        if ti.static(self.dim == 2):
            idx = c[1] * self.dims[None][0] + c[0]
        return idx

    @ti.func
    def separation(self, xi, xj):
        """x_j - x_i, with the minimum image along periodic x."""
        d = xj - xi
        if ti.static(self.periodic):
            L = self.period[None]
            d[0] -= L * ti.round(d[0] / L)
        return d

    @ti.func
    def row_span(self, c, k_row):
        """Particles of the cells (c_x - 1 .. c_x + 1, c_y + k_row - 1): one row of the 3^dim
        neighbour cells, which is one contiguous range of ``sorted`` (two where the row wraps
        around periodic x). Returns (b1, e1, b2, e2); an empty row (outside the grid) has
        b1 = e1 = b2 = e2 = 0. Rows run in a fixed order, cells left to right, particles by index:
        the fixed order of every gather."""
        dims = self.dims[None]
        b1, e1, b2, e2 = 0, 0, 0, 0
        row_ok = True
        base = 0
        if ti.static(self.dim == 2):
            cy = c[1] + k_row - 1
            row_ok = cy >= 0 and cy < dims[1]
            base = cy * dims[0]
        if row_ok:
            lo = c[0] - 1
            hi = c[0] + 1
            if ti.static(self.periodic):
                if lo < 0:  # cells nx-1 | 0 .. hi
                    b2 = self.start[base + dims[0] - 1]
                    e2 = self.start[base + dims[0]]
                    lo = 0
                if hi >= dims[0]:  # cells lo .. nx-1 | 0
                    b2 = self.start[base]
                    e2 = self.start[base + 1]
                    hi = dims[0] - 1
            else:
                lo = ti.max(lo, 0)
                hi = ti.min(hi, dims[0] - 1)
            b1 = self.start[base + lo]
            e1 = self.start[base + hi + 1]
        return b1, e1, b2, e2

    @ti.kernel
    def _bounds(self, x: ti.template()):
        big = ti.cast(1e30, self.real)
        for d in ti.static(range(self.dim)):
            self.lo[None][d] = big
            self.hi[None][d] = -big
        for i in range(self.n_live[None]):
            for d in ti.static(range(self.dim)):
                ti.atomic_min(self.lo[None][d], x[i][d])
                ti.atomic_max(self.hi[None][d], x[i][d])

    @ti.kernel
    def _assign(self, x: ti.template()):
        self.status[None] = 0
        for c in range(self.cells_live[None]):
            self.count[c] = 0
            self.fill[c] = 0
        dims = self.dims[None]
        for i in range(self.n_live[None]):
            raw = self.cell_coords(x[i])
            for d in ti.static(range(self.dim)):
                if ti.static(self.periodic and d == 0):
                    continue
                if raw[d] < 0 or raw[d] >= dims[d]:
                    ti.atomic_or(self.status[None], OUT_OF_GRID)
            lc = self.linear(self.home_cell(x[i]))
            self.cell_of[i] = lc
            ti.atomic_add(self.count[lc], 1)

    @ti.kernel
    def _scan(self):
        n_cells = self.cells_live[None]
        n_blocks = (n_cells + _BLOCK - 1) // _BLOCK
        for b in range(n_blocks):
            s = 0
            for k in range(_BLOCK):
                c = b * _BLOCK + k
                if c < n_cells:
                    self.start[c] = s
                    s += self.count[c]
            self.block_sum[b] = s
        ti.loop_config(serialize=True)
        for b in range(1, n_blocks):
            self.block_sum[b] += self.block_sum[b - 1]
        for c in range(n_cells):
            b = c // _BLOCK
            if b > 0:
                self.start[c] += self.block_sum[b - 1]
        self.start[n_cells] = self.n_live[None]

    @ti.kernel
    def _scatter(self):
        for i in range(self.n_live[None]):
            c = self.cell_of[i]
            k = ti.atomic_add(self.fill[c], 1)
            self.sorted[self.start[c] + k] = i
        for c in range(self.cells_live[None]):  # insertion sort: index order inside each cell
            b = self.start[c]
            e = self.start[c + 1]
            for k in range(b + 1, e):
                v = self.sorted[k]
                m = k - 1
                while m >= b and self.sorted[m] > v:
                    self.sorted[m + 1] = self.sorted[m]
                    m -= 1
                self.sorted[m + 1] = v

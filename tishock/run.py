"""Running a scene into a run folder (the output contract of DESIGN.md).

scene -> Simulation (with the scene's :class:`~tishock.simulation.SceneInfo`) -> step loop
(fronts sampled every ``sample_ns`` on the spot axis, frames at the output times and the end) ->
writers (frames/*.vtu + frames.pvd, fronts.csv, gauges.csv, summary.json, manifest.json,
scene.toml) -> renders and plots. The runner knows scenes only through their SceneInfo.
"""

from __future__ import annotations

import math
import shutil
import time
from pathlib import Path

import numpy as np

from tishock import diagnostics as dg
from tishock import exact, io
from tishock.runtime import current
from tishock.simulation import SimulationError

#: width (um) of the strip around the spot axis whose particles make the 2D axis profile
AXIS_STRIP_UM = 2.0


def hel_velocity_kms(material) -> float:
    """The precursor particle velocity of a material: its HEL state; 0 without strength, inf
    where it never yields (every wave is elastic)."""
    if not material.has_strength:
        return 0.0
    hel = exact.yielding_hel_state(material)
    return math.inf if hel is None else float(hel.u_kms)


def axis_profile(sim, fields: dict | None = None) -> dg.Profile:
    """The profile along the shock axis of the scene's sample material: the whole column in 1D, the strip around the spot
    centre (x = spot_x_um +- AXIS_STRIP_UM/2, at least one particle column; on the half slab the
    half of it inside the domain) in 2D."""
    f = sim.fields() if fields is None else fields
    if sim.dim == 1:
        return dg.axis_profile(f, material=sim.scene.sample_material)
    xc = sim.scene.spot_x_um
    half = _axis_strip_half_um(sim)
    return dg.axis_profile(f, (xc - half, xc + half), material=sim.scene.sample_material)


def _axis_strip_half_um(sim) -> float:
    return max(0.5 * AXIS_STRIP_UM, 0.6 * sim.scene.D_um)


class FaceVelocity:
    """A face's velocity history (what a VISAR or PDV records): the mass-weighted axial velocity
    of the particles (of ``material``, an index; None: every free particle) that start within one
    smoothing length h = h_factor D of the face at y_um, below it or (``above``) above it (on the
    spot axis in 2D, the axis strip), recorded after every step (dt < D/c_l). The rear free
    surface (below it), or an interface seen from the layer after it (at rest until the wave
    arrives; bonded, both sides move together)."""

    def __init__(self, sim, y_um: float, material: int | None = None, above: bool = False):
        f = sim.fields()
        axis = sim.dim - 1
        h = sim.options.h_factor * sim.scene.D_um
        y = f["x"][:, axis]
        near = (f["drive"] < 0) & ((y > y_um) & (y < y_um + h) if above else (y > y_um - h) & (y < y_um))
        if material is not None:
            near &= f["mat"] == material
        if sim.dim == 2:
            near &= np.abs(f["x"][:, 0] - sim.scene.spot_x_um) <= _axis_strip_half_um(sim)
        from tishock.kernels.probes import WeightedVelocity

        particles = np.flatnonzero(near)
        # summed where the particles live: a step reads back one number, not the whole state
        self.probe = WeightedVelocity(particles, f["mass"][particles] / np.sum(f["mass"][particles]), axis)
        self.rows: list[tuple[float, float]] = []  # (t_ns, u_kms)

    def record(self, sim) -> None:
        self.rows.append((sim.t_ns, self.probe.value(sim.state.U)))


class Interfaces:
    """The velocity histories of a layered target's interfaces (:class:`FaceVelocity` of each,
    from the layer after it), recorded after every step; ``names``: "before/after"."""

    def __init__(self, sim):
        layers, faces = sim.scene.layers, sim.scene.faces_um
        self.names = [f"{layers[k - 1]}/{layers[k]}" for k in range(1, len(layers))]
        self.faces = [FaceVelocity(sim, faces[k], k, above=True) for k in range(1, len(layers))]

    def record(self, sim) -> None:
        for face in self.faces:
            face.record(sim)

    def table(self) -> np.ndarray:
        """(steps, 1 + interfaces): t_ns, then each interface's u (km/s)."""
        if not self.faces:
            return np.zeros((0, 1))
        t = np.array([r[0] for r in self.faces[0].rows], dtype=np.float64)
        return np.column_stack([t] + [np.array([r[1] for r in f.rows], dtype=np.float64) for f in self.faces])


#: the per-layer books' quantities (layers.csv and layers_summary), per layer
LAYER_BOOKS = ("u_mean_kms", "kinetic", "internal", "P_max_GPa")


def layer_books(fields: dict, n_layers: int, axis: int) -> np.ndarray:
    """(n_layers, 4): each layer's (material k's free particles') mass-weighted axial velocity,
    kinetic energy sum m U^2/2 and internal energy sum m e (particle mass units x MJ/kg) and
    highest pressure (GPa): the per-layer books (LAYER_BOOKS)."""
    out = np.zeros((n_layers, len(LAYER_BOOKS)))
    for k in range(n_layers):
        mine = (fields["mat"] == k) & (fields["drive"] < 0)
        m = fields["mass"][mine]
        out[k] = (np.sum(m * fields["U"][mine, axis]) / np.sum(m), np.sum(0.5 * m * np.sum(fields["U"][mine] ** 2, axis=1)),
                  np.sum(m * fields["e"][mine]), np.max(fields["P"][mine]))
    return out


class LayerHistory:
    """The per-layer books of a layered target at every sample time (layer_books): what each
    layer holds of the energy as the waves cross it (layers.csv)."""

    def __init__(self, sim):
        self.names = list(sim.scene.layers)
        self.axis = sim.dim - 1
        self.rows: list[np.ndarray] = []  # (t_ns, then each layer's LAYER_BOOKS)

    def record(self, t_ns: float, fields: dict) -> None:
        self.rows.append(np.concatenate([[t_ns], layer_books(fields, len(self.names), self.axis).ravel()]))

    def table(self) -> np.ndarray:
        return np.array(self.rows, dtype=np.float64).reshape(-1, 1 + len(LAYER_BOOKS) * len(self.names))


class RangeWatch:
    """Warns, once per material and limit, when a material's pressure passes a limit of its
    parameters (:meth:`tishock.materials.Material.limits`: the end of its Us-up fit's data, a
    phase transition, decomposition), read at every sample time; ``warnings`` keeps the text
    (summary.json)."""

    def __init__(self, sim, log=print):
        self.names = list(sim.scene.layers) or [m.name for m in sim.materials]
        self.material_names = [m.name for m in sim.materials]
        self.limits = [m.limits() for m in sim.materials]
        self.log = log
        self.warnings: list[str] = []
        self._seen: set = set()

    def check(self, t_ns: float, fields: dict) -> None:
        free = fields["drive"] < 0
        for k, limits in enumerate(self.limits):
            if not limits:
                continue
            mine = free & (fields["mat"] == k)
            if not np.any(mine):
                continue
            P = float(np.max(fields["P"][mine]))
            for j, (P_lim, why) in enumerate(limits):
                if P > P_lim and (k, j) not in self._seen:
                    self._seen.add((k, j))
                    text = (f"t = {t_ns:.3g} ns: {self.names[k]} ({self.material_names[k]}) reached P = {P:.3g} GPa, "
                            f"past {P_lim:.3g} GPa: {why}; its parameters do not hold there")
                    self.warnings.append(text)
                    self.log(f"warning: {text}")

    def checkpoint(self) -> dict[str, np.ndarray]:
        """What a resumed run needs to warn each material and limit once: the warnings and the
        (material, limit) pairs they were for."""
        return {"range_warnings": np.array(self.warnings, dtype=str),
                "range_seen": np.array(sorted(self._seen), dtype=np.int64).reshape(-1, 2)}

    def restore(self, ck) -> None:
        self.warnings = [str(w) for w in ck["range_warnings"]]
        self._seen = {(int(k), int(j)) for k, j in ck["range_seen"]}


class Gauges:
    """Histories of u, rho, P, sigma_yy on the spot axis: fixed gauges at positions y (um, lab
    frame; interpolated in the axis profile) and Lagrangian gauges riding the particle that
    started nearest to (spot centre, y0)."""

    def __init__(self, sim, fixed_um, lagrangian_um):
        f = sim.fields()
        x = f["x"]
        free = np.flatnonzero(f["drive"] < 0)
        axis = sim.dim - 1
        centre = np.zeros(sim.dim)
        if sim.dim == 2:
            centre[0] = sim.scene.spot_x_um
        self.fixed = [float(y) for y in fixed_um]
        self.lagrangian = [float(y) for y in lagrangian_um]
        self.particles = []
        for y0 in self.lagrangian:
            target = centre.copy()
            target[axis] = y0
            self.particles.append(int(free[np.argmin(np.sum((x[free] - target) ** 2, axis=1))]))
        self.axis = axis
        self.rows: list[tuple] = []  # (t_ns, kind 0 fixed / 1 Lagrangian, y0_um, u, rho, P, sigma_yy)

    def record(self, t_ns: float, prof: dg.Profile, fields: dict) -> None:
        for y in self.fixed:
            vals = [float(np.interp(y, prof.y_um, getattr(prof, q), left=np.nan, right=np.nan)) for q in io.GAUGE_FIELDS]
            self.rows.append((t_ns, 0, y, *vals))
        for y0, k in zip(self.lagrangian, self.particles):
            S_axis = fields["S"][k, self.axis] if "S" in fields else 0.0
            self.rows.append((t_ns, 1, y0, fields["U"][k, self.axis], fields["rho"][k], fields["P"][k],
                              -fields["P"][k] + S_axis))




def spall_summary(failed_rows, fields: dict, material, axis: int) -> dict:
    """The sample's spall: its spall strength and criterion, how many particles have failed, the
    first sample time that shows a failed one (None: none failed) and where the failed ones are
    now along the shock axis (um; [lowest, highest])."""
    rows = np.array(failed_rows, dtype=np.float64).reshape(-1, 2)
    seen = rows[rows[:, 1] > 0, 0]
    failed = np.asarray(fields["failed"]) != 0
    y = fields["x"][failed, axis]
    return {"spall_GPa": material.spall_GPa, "spall_criterion": material.spall_criterion,
            "failed_particles": int(np.count_nonzero(failed)),
            "first_seen_ns": float(seen[0]) if len(seen) else None,
            "failed_y_um": [float(y.min()), float(y.max())] if len(y) else None}


def prepare_run_dir(out, overwrite: bool) -> Path:
    """Create the run folder; an existing non-empty one is refused unless overwrite is set (then
    it is emptied)."""
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        if not overwrite:
            raise ValueError(f"out={str(out)!r} already holds files; choose another folder or pass --overwrite")
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    return out


def sample_times_ns(t_end_ns: float, sample_ns: float) -> np.ndarray:
    """The times the fronts are sampled at: every sample_ns up to t_end_ns, and t_end_ns itself
    (a run of any end time ends on it, also one shorter than a sample interval)."""
    grid = np.round(np.arange(1, math.floor(t_end_ns / sample_ns + 1e-9) + 1) * sample_ns, 10)
    grid = grid[grid < t_end_ns - 1e-9]
    return np.append(grid, float(t_end_ns))


class Interrupted(RuntimeError):
    """A run stopped by SIGINT/SIGTERM after writing a checkpoint it can resume from."""


CHECKPOINT = Path("checkpoints") / "latest.npz"
#: a target's wave table drops a front this many particle sizes from its sample layer's rear
#: (SceneRun._within_sample): the front has reached the next layer
LEFT_LAYER_D = 2.0
_PROFILE_FIELDS = ("y_um", "u_kms", "rho_gcc", "P_GPa", "e_MJkg", "sigma_yy_GPa")
_WAVE_FIELDS = ("y_um", "u_kms", "rho_gcc", "P_GPa", "sigma_yy_GPa", "plateau_um")


def _wave_array(w) -> np.ndarray:
    return np.full(len(_WAVE_FIELDS), np.nan) if w is None else np.array([getattr(w, k) for k in _WAVE_FIELDS])


def _wave_from(a) -> dg.WaveState | None:
    """A wave state from its checkpoint row (a checkpoint of an earlier version has no plateau)."""
    return None if np.isnan(a[0]) else dg.WaveState(*[float(v) for v in a])


class Progress:
    """Simulated time, particle-steps per second and time left: a rich progress bar on a terminal,
    plain log lines (every `every_s` seconds) otherwise."""

    def __init__(self, t_end_ns: float, log=print, every_s: float = 5.0):
        import sys

        self.t_end, self.log, self.every_s = t_end_ns, log, every_s
        self.bar = None
        self.t0 = self.last = time.perf_counter()
        if sys.stdout.isatty() and log is print:
            from rich.progress import BarColumn, Progress as RichProgress, TextColumn, TimeRemainingColumn

            self.bar = RichProgress(TextColumn("t = {task.completed:6.2f} / {task.total:g} ns"), BarColumn(),
                                    TextColumn("{task.fields[rate]}"), TimeRemainingColumn())
            self.task = self.bar.add_task("run", total=t_end_ns, rate="")
            self.bar.start()

    def update(self, sim, t_start_ns: float) -> None:
        rate = f"{sim.n * sim.steps / max(sim.wall_s, 1e-9):.3g} particle-steps/s"
        if self.bar is not None:
            self.bar.update(self.task, completed=sim.t_ns, rate=rate)
            return
        now = time.perf_counter()
        if now - self.last >= self.every_s:
            self.last = now
            left = (now - self.t0) / max(sim.t_ns - t_start_ns, 1e-9) * (self.t_end - sim.t_ns)
            self.log(f"  t = {sim.t_ns:6.2f} / {self.t_end:g} ns   {rate}   ~{left:.0f} s left")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


class SceneRun:
    """A scene's simulation running into its run folder, resumable from its checkpoint."""

    def __init__(self, sim, out, checkpoint_every_ns: float = 1.0, log=print):
        if not (math.isfinite(checkpoint_every_ns) and checkpoint_every_ns > 0):
            raise ValueError(f"checkpoint_every_ns={checkpoint_every_ns!r} is not allowed; it must be a number > 0")
        if sim.scene is None:
            raise ValueError(f"{sim.name}: a run folder needs a scene's simulation (one with a SceneInfo, from a "
                             "scene module's setup)")
        self.sim, self.out, self.log = sim, Path(out), log
        self.scene = sim.scene
        mat = sim.sample
        self.u_hel = hel_velocity_kms(mat)
        hel = exact.yielding_hel_state(mat)
        self.rho_hel = None if hel is None else float(hel.rho_gcc)
        # the plastic flag's yield stress: each particle's material's (a fluid's 0: never plastic)
        Y_of = np.array([m.strength.Y_GPa if m.has_strength else 0.0 for m in sim.materials])
        self.Y = Y_of[sim.fields()["mat"]] if np.any(Y_of > 0) else None
        self.times = sample_times_ns(self.scene.t_end_ns, self.scene.sample_ns)
        self.outputs = {round(t, 6): k for k, t in enumerate(self.scene.output_times_ns)}
        self.end_key = round(float(self.times[-1]), 6)
        #: a run whose end time is no output time also writes its last state as a frame
        self.end_frame = None if self.end_key in self.outputs else len(self.outputs)
        self.end_profile: dg.Profile | None = None
        self.checkpoint_every_ns = checkpoint_every_ns
        #: a half target's symmetry plane (the half slab's, the rz axis): frames show both halves
        self.mirror_plane_x_um = self.scene.spot_x_um if sim.mirror_x is not None else None
        self.rows: list[tuple[float, float, float]] = []
        self.states: dict = {}
        self.gauges = Gauges(sim, self.scene.gauges_um, self.scene.lagrangian_gauges_um)
        rear_layer = len(self.scene.layers) - 1 if self.scene.layers else None
        self.free_surface = (FaceVelocity(sim, self.scene.rear_face_um, rear_layer)
                             if self.scene.rear_face_um is not None else None)
        self.interfaces = Interfaces(sim) if len(self.scene.layers) > 1 else None
        self.layer_history = LayerHistory(sim) if self.scene.layers else None
        self.range_watch = RangeWatch(sim, log)
        self.failed_rows: list[tuple[float, float]] = []  # (t_ns, failed particles) at every sample, with spall
        self.xt: list[np.ndarray] = []  # 1D: u(y) at every sample, for the x-t diagram
        self.xt_grid = np.linspace(-5.0, self.scene.axis_length_um, 800)
        self.books0 = sim.energy_books()  # energy and momentum at the start (t = 0)
        f = sim.fields()
        free = f["drive"] < 0
        self.energy_scale = float(np.sum(f["mass"][free]))  # sample mass x (1 km/s)^2
        self.kinetic0 = float(np.sum(0.5 * f["mass"][free] * np.sum(f["U"][free] ** 2, axis=1)))  # the layers moving at t = 0 (an impact)
        self._stop = None

    # ---- checkpoints ----
    def save_checkpoint(self) -> Path:
        data = {f"sim_{k}": v for k, v in self.sim.checkpoint().items()}
        data["rows"] = np.array(self.rows, dtype=np.float64).reshape(-1, 3)
        data["gauge_rows"] = np.array(self.gauges.rows, dtype=np.float64).reshape(-1, 7)
        if self.free_surface is not None:
            data["free_surface_rows"] = np.array(self.free_surface.rows, dtype=np.float64).reshape(-1, 2)
        if self.interfaces is not None:
            for k, face in enumerate(self.interfaces.faces):
                data[f"interface_rows_{k}"] = np.array(face.rows, dtype=np.float64).reshape(-1, 2)
        if self.layer_history is not None:
            data["layer_rows"] = self.layer_history.table()
        data["failed_rows"] = np.array(self.failed_rows, dtype=np.float64).reshape(-1, 2)
        data.update(self.range_watch.checkpoint())
        data["books0_energy"] = np.float64(self.books0["energy"])
        data["books0_momentum"] = np.asarray(self.books0["momentum"])
        data["checkpoint_every_ns"] = np.float64(self.checkpoint_every_ns)
        if self.xt:
            data["xt"] = np.array(self.xt)
        for key, (el, pl, prof) in self.states.items():
            data[f"wave_{key}_elastic"] = _wave_array(el)
            data[f"wave_{key}_plastic"] = _wave_array(pl)
            for name in _PROFILE_FIELDS:
                data[f"prof_{key}_{name}"] = getattr(prof, name)
        path = self.out / CHECKPOINT
        path.parent.mkdir(exist_ok=True)
        with io.atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, **data)
        return path

    def load_checkpoint(self) -> None:
        with np.load(self.out / CHECKPOINT) as ck:
            self.sim.restore({k[4:]: ck[k] for k in ck.files if k.startswith("sim_")})
            self.rows = [tuple(r) for r in ck["rows"]]
            self.gauges.rows = [tuple(r) for r in ck["gauge_rows"]]
            if self.free_surface is not None and "free_surface_rows" in ck.files:
                self.free_surface.rows = [tuple(r) for r in ck["free_surface_rows"]]
            if self.interfaces is not None:
                for k, face in enumerate(self.interfaces.faces):
                    face.rows = [tuple(r) for r in ck[f"interface_rows_{k}"]]
            if self.layer_history is not None and "layer_rows" in ck.files:
                self.layer_history.rows = list(ck["layer_rows"])
            if "failed_rows" in ck.files:
                self.failed_rows = [tuple(r) for r in ck["failed_rows"]]
            if "range_seen" in ck.files:
                self.range_watch.restore(ck)
            self.books0 = {"energy": float(ck["books0_energy"]), "momentum": np.array(ck["books0_momentum"])}
            self.xt = list(ck["xt"]) if "xt" in ck.files else []
            if "checkpoint_every_ns" in ck.files:  # the interval the run was started with
                self.checkpoint_every_ns = float(ck["checkpoint_every_ns"])
            keys = sorted({float(k.split("_")[1]) for k in ck.files if k.startswith("wave_")})
            for key in keys:
                prof = dg.Profile(**{n: ck[f"prof_{key}_{n}"] for n in _PROFILE_FIELDS})
                self.states[key] = (_wave_from(ck[f"wave_{key}_elastic"]), _wave_from(ck[f"wave_{key}_plastic"]), prof)

    def _within_sample(self, el, pl, prof: dg.Profile):
        """The fronts the wave table keeps: in a target whose sample layer has a layer behind it,
        a front within LEFT_LAYER_D particle sizes of the sample's rear (the profile's far end)
        has reached the next layer and is no longer the sample's (its state would be read at the
        interface, across the two materials); elsewhere both as found."""
        layers = self.scene.layers
        if not layers or self.scene.sample_material >= len(layers) - 1 or len(prof.y_um) == 0:
            return el, pl
        rear = float(prof.y_um[-1]) - LEFT_LAYER_D * self.scene.D_um
        return (None if el is None or el.y_um >= rear else el), (None if pl is None or pl.y_um >= rear else pl)

    # ---- the loop ----
    def _on_signal(self, signum, frame):
        self._stop = signum

    def run(self, render: bool = True) -> dict:
        import signal

        sim, scene = self.sim, self.scene
        old = {sig: signal.signal(sig, self._on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
        progress = Progress(scene.t_end_ns, self.log)
        t_start = sim.t_ns
        try:
            last_ck = sim.t_ns
            for t in self.times[self.times > sim.t_ns + 1e-9]:
                try:
                    sim.run(float(t), callback=self._record_faces)
                except SimulationError as err:
                    have = (f"the last good checkpoint (t = {last_ck:.3f} ns) is {self.out / CHECKPOINT}"
                            if (self.out / CHECKPOINT).exists() else "no checkpoint was written yet")
                    written = ", ".join(p.name for p in self.write_histories())
                    raise SimulationError(f"{err}. The run stopped; frames and {have}; what was measured until "
                                          f"then is in {written}.") from None
                fields = sim.fields()
                prof = axis_profile(sim, fields)
                self.gauges.record(sim.t_ns, prof, fields)
                self.range_watch.check(sim.t_ns, fields)
                if self.layer_history is not None:
                    self.layer_history.record(sim.t_ns, fields)
                if "failed" in fields:
                    self.failed_rows.append((sim.t_ns, float(np.count_nonzero(fields["failed"]))))
                if sim.dim == 1:
                    self.xt.append(np.interp(self.xt_grid, prof.y_um, prof.u_kms))
                el, pl = self._within_sample(*dg.wave_structure(prof, self.u_hel, scene.D_um, rho_hel_gcc=self.rho_hel),
                                             prof)
                self.rows.append((sim.t_ns, el.y_um if el else math.nan, pl.y_um if pl else math.nan))
                key = round(float(t), 6)
                if key in self.outputs:
                    io.write_frame(self.out, self.outputs[key], sim.t_ns, fields, self.Y, sim.geometry,
                                   self.mirror_plane_x_um)
                    self.states[key] = (el, pl, prof)
                elif key == self.end_key:
                    io.write_frame(self.out, self.end_frame, sim.t_ns, fields, self.Y, sim.geometry,
                                   self.mirror_plane_x_um)
                    self.end_profile = prof
                if self._stop is not None:
                    self.save_checkpoint()
                    raise Interrupted(f"stopped by signal {self._stop} at t = {sim.t_ns:.3f} ns; checkpoint in "
                                      f"{self.out / CHECKPOINT}; resume with: tishock run resume {self.out}")
                if sim.t_ns - last_ck >= self.checkpoint_every_ns - 1e-9:
                    self.save_checkpoint()
                    last_ck = sim.t_ns
                progress.update(sim, t_start)
        finally:
            progress.close()
            for sig, handler in old.items():
                signal.signal(sig, handler)
        return self.finish(render)

    def _record_faces(self, sim) -> None:
        """After every step: the rear free surface's and the interfaces' velocities."""
        if self.free_surface is not None:
            self.free_surface.record(sim)
        if self.interfaces is not None:
            self.interfaces.record(sim)

    def write_histories(self) -> list[Path]:
        """fronts.csv, gauges.csv and (with a rear free surface) free_surface.csv of what the run
        has measured so far; returns their paths."""
        rows = np.array(self.rows, dtype=np.float64).reshape(-1, 3)
        paths = [self.out / "fronts.csv", self.out / "gauges.csv"]
        io.write_fronts(paths[0], rows[:, 0], rows[:, 1], rows[:, 2])
        io.write_gauges(paths[1], self.gauges.rows)
        if self.free_surface is not None:
            fs = np.array(self.free_surface.rows, dtype=np.float64).reshape(-1, 2)
            paths.append(self.out / "free_surface.csv")
            io.write_free_surface(paths[-1], fs[:, 0], fs[:, 1])
        if self.interfaces is not None:
            paths.append(self.out / "interfaces.csv")
            io.write_interfaces(paths[-1], self.interfaces.names, self.interfaces.table())
        if self.layer_history is not None:
            paths.append(self.out / "layers.csv")
            io.write_layers(paths[-1], self.layer_history.names, LAYER_BOOKS, self.layer_history.table())
        return paths

    def finish(self, render: bool) -> dict:
        sim = self.sim
        self.write_histories()
        rows = np.array(self.rows, dtype=np.float64).reshape(-1, 3)
        t_arr, y_el, y_pl = rows[:, 0], rows[:, 1], rows[:, 2]
        summary = summarize(self.scene, sim, t_arr, y_el, y_pl, self.states)
        summary["books"] = books_summary(self.books0, sim.energy_books(), self.energy_scale, self.kinetic0)
        if self.free_surface is not None:
            fs = np.array(self.free_surface.rows, dtype=np.float64).reshape(-1, 2)
            rear = sim.sample if not sim.scene.layers else sim.materials[len(sim.scene.layers) - 1]
            failed = bool(sim.state.spall and np.any(sim.fields()["failed"] != 0))
            summary["free_surface"] = dg.free_surface_summary(fs[:, 0], fs[:, 1], rear, hel_velocity_kms(rear),
                                                              summary["speeds"]["elastic_kms"], failed=failed)
        if self.interfaces is not None:
            summary["interfaces"] = dg.interfaces_summary(self.interfaces.names, self.interfaces.table(),
                                                          [m.window_factor for m in sim.materials[1:]],
                                                          impedance_match_kms(sim))
        if sim.scene.layers:
            summary["layers"] = layers_summary(sim)
        summary["warnings"] = self.range_watch.warnings
        if sim.state.spall:
            summary["spall"] = spall_summary(self.failed_rows, sim.fields(), sim.sample, sim.dim - 1)
        io.write_json_atomic(self.out / "summary.json", summary)
        rt = current()
        io.write_manifest(self.out, arch=rt.arch, precision=rt.precision, threads=rt.threads, particles=sim.n,
                          steps=sim.steps, wall_s=sim.wall_s, t_end_ns=sim.t_ns, scene=sim.name, geometry=sim.geometry,
                          mirror_plane_x_um=self.mirror_plane_x_um)
        self.save_checkpoint()
        if render:
            profiles = [(key, self.states[key][2]) for key in sorted(self.states)]
            if not profiles and self.end_profile is not None:
                profiles = [(sim.t_ns, self.end_profile)]
            _pictures(self.out, sim, t_arr, y_el, y_pl, profiles)
            if self.free_surface is not None and len(self.free_surface.rows) >= 2:
                from tishock import render

                fs = np.array(self.free_surface.rows)
                render.plot_free_surface(self.out / "renders" / "free_surface.png", fs[:, 0], fs[:, 1],
                                         summary["free_surface"])
            if len(self.xt) >= 2:
                from tishock import render

                render.plot_xt(self.out / "renders" / "xt_u.png", t_arr, [self.xt_grid] * len(self.xt), self.xt,
                               "u (km/s)")
        return summary


def run_scene(sim, out, overwrite: bool = False, render: bool = True, log=print,
              checkpoint_every_ns: float = 1.0) -> dict:
    """Run a scene's simulation (e.g. from tishock.scenarios.diamond.setup) into the folder `out`;
    returns the summary (also written as summary.json)."""
    out = prepare_run_dir(out, overwrite)
    io.atomic_write_bytes(out / "scene.toml", io.scene_toml(sim.scene.options).encode())
    return SceneRun(sim, out, checkpoint_every_ns, log=log).run(render)


def checkpoint_precision(out) -> str:
    """The precision ("f64" or "f32") the stopped run in folder `out` was computed in."""
    path = Path(out) / CHECKPOINT
    if not path.exists():
        raise ValueError(f"resume: {path} does not exist; nothing to resume")
    with np.load(path) as ck:
        return str(ck["sim_precision"])


def resume_scene(out, setup_file, render: bool = True, log=print) -> dict:
    """Go on with the run in folder `out` from its last checkpoint (same scene, same precision);
    ``setup_file(path)`` sets the scene up again from the folder's scene.toml."""
    out = Path(out)
    if not (out / CHECKPOINT).exists():
        raise ValueError(f"resume: {out / CHECKPOINT} does not exist; nothing to resume")
    for p in io.remove_stale_temporaries(out):
        log(f"removed {p}, left by an interrupted write")
    sim = setup_file(out / "scene.toml")
    job = SceneRun(sim, out, log=log)
    job.load_checkpoint()
    log(f"resuming {out} at t = {sim.t_ns:.3f} ns (step {sim.steps})")
    return job.run(render)




def summarize(scene, sim, t, y_el, y_pl, states) -> dict:
    """summary.json of PHYSICS.md section 7: speeds and the wave states at the output times."""
    V_el = dg.local_speeds(t, y_el)
    V_pl = dg.local_speeds(t, y_pl)
    have_el = np.isfinite(y_el)
    elastic_speed = dg.precursor_speed_kms(t, y_el, scene.rear_face_um, scene.D_um)
    existed = np.flatnonzero(np.isfinite(y_pl))
    vanish = None
    if len(existed) and existed[-1] < len(t) - 1 and np.any(have_el[existed[-1] + 1:]):
        vanish = float(0.5 * (t[existed[-1]] + t[existed[-1] + 1]))
    waves = []
    for key in sorted(states):
        el, pl, _ = states[key]
        k = int(np.argmin(np.abs(t - key)))

        def entry(w, V):
            if w is None:
                return None
            d = w.as_dict()
            d["V_kms"] = None if not np.isfinite(V[k]) else float(V[k])
            return d

        waves.append({"t_ns": key, "elastic": entry(el, V_el), "plastic": entry(pl, V_pl)})
    entered = bool(np.any(np.isfinite(y_el)) or np.any(np.isfinite(y_pl)))
    note = None if entered else no_wave_note(sim)
    return {
        "note": note,
        "scene": sim.name, "dim": sim.dim, "geometry": sim.geometry, "reconstruction": sim.options.reconstruction,
        "intensity_W_cm2": scene.intensity_W_cm2, "D_um": scene.D_um,
        "Y_GPa": sim.sample.strength.Y_GPa if sim.sample.has_strength else 0.0,
        "eos": sim.sample.eos.kind, "material": sim.sample.name, "t_end_ns": sim.t_ns,
        "speeds": {"elastic_kms": elastic_speed,
                   "plastic_kms": [[float(w["t_ns"]), w["plastic"]["V_kms"]] for w in waves
                                   if w["plastic"] is not None and w["plastic"]["V_kms"] is not None]},
        "waves": waves,
        "plastic_vanishes_ns": vanish,
    }


#: books are not judged while the piston's work is below this fraction of the energy scale
BOOKS_MIN_WORK_FRACTION = 1e-9


def impedance_match_kms(sim) -> list[float | None]:
    """Each interface's velocity by the chain of hydrodynamic impedance matches
    (tishock.exact.interface_velocities) where the target has one: a constant drive (one table
    value) or an impact of its first layer alone onto the rest at rest, every layer a linear Us-up
    material; None for each interface otherwise."""
    scene = sim.scene.options
    n = len(scene.layers) - 1
    moving = [lay.velocity_kms for lay in scene.layers]
    if scene.drive == "laser":  # a pressure pulse that rises, declines and falls: no steady match
        return [None] * n
    if scene.drive == "impact":
        ok, value = moving[0] > 0 and not any(moving[1:]), moving[0]
    else:
        ok, value = len(set(scene.drive_values[1:])) <= 1 and not any(moving), scene.drive_values[-1]
    if not ok or value <= 0 or any(m.eos.kind != "linear_usup" for m in sim.materials):
        return [None] * n
    return exact.interface_velocities([m.eos for m in sim.materials], scene.drive, float(value))


def layers_summary(sim) -> list[dict]:
    """A layered target's layers: name, material, thickness and initial velocity, which one the
    wave table reads, and at the end its mass-weighted axial velocity (a flyer's rebound), its
    kinetic and internal energy (sum m U^2/2, sum m e: the per-layer books, in the particle mass
    units times MJ/kg) and its highest pressure."""
    scene = sim.scene.options
    books = layer_books(sim.fields(), len(sim.scene.layers), sim.dim - 1)
    out = []
    for k, (name, lay) in enumerate(zip(sim.scene.layers, scene.layers)):
        u, kinetic, internal, P_max = (float(v) for v in books[k])
        out.append({"name": name, "material": sim.materials[k].name, "thickness_um": float(lay.thickness_um),
                    "velocity_kms": float(lay.velocity_kms), "interface_before": lay.interface if k else None,
                    "sample": k == sim.scene.sample_material, "u_mean_end_kms": u, "kinetic_end": kinetic,
                    "internal_end": internal, "P_max_end_GPa": P_max})
    return out


def no_wave_note(sim) -> str:
    """What a run that ended before any wave entered the sample says about it."""
    arrives = sim.scene.drive_starts_ns
    when = ("the drive never moves the sample's face" if arrives is None else
            f"the drive starts to move the sample's face at {arrives:.3g} ns")
    return f"no wave has entered the sample yet by t = {sim.t_ns:.4g} ns ({when})"


def books_summary(start: dict, end: dict, energy_scale: float, kinetic0: float = 0.0) -> dict:
    """Energy and momentum books over a run (PHYSICS.md: the piston's work goes into kinetic and
    internal energy): E = sum m e + sum m U^2/2 (sample), W the piston's work, I its impulse along
    the shock axis (the last component; across it the symmetry planes of a half slab take
    momentum); errors relative to W and to |I|. Energies in g/cm^3 um^dim MJ/kg (the particle
    mass units). While W is below BOOKS_MIN_WORK_FRACTION of ``energy_scale`` (the sample's
    mass times 1 (km/s)^2: the drive has not yet done measurable work) the errors are None: they
    would be round-off over round-off. A target whose layers start moving (an impact: kinetic0,
    their kinetic energy at t = 0) is judged against |W| + kinetic0 and |I| + |p0| (p0 its
    momentum along the axis at t = 0) instead: without a drive, E and p are conserved."""
    dE = end["energy"] - start["energy"]
    W = end["piston_work"]
    p0 = float(np.asarray(start["momentum"])[-1])
    dp = float(np.asarray(end["momentum"])[-1]) - p0
    impulse = float(np.asarray(end["piston_impulse"])[-1])
    moving = kinetic0 > BOOKS_MIN_WORK_FRACTION * energy_scale
    judged = moving or abs(W) > BOOKS_MIN_WORK_FRACTION * energy_scale
    E_ref = abs(W) + kinetic0 if moving else W
    p_ref = abs(impulse) + abs(p0) if moving else abs(impulse)
    return {"piston_work": float(W), "energy_change": float(dE),
            "energy_error_rel": float((dE - W) / E_ref) if judged else None,
            "momentum_error_rel": abs(dp - impulse) / p_ref if judged and p_ref != 0 else None}


def _pictures(out: Path, sim, t, y_el, y_pl, profiles) -> None:
    """fronts.png, profiles.png (the profiles at the output times, or the last one) and, in 2D,
    the maps of every frame."""
    from tishock import render

    renders = out / "renders"
    renders.mkdir(exist_ok=True)
    render.plot_fronts(renders / "fronts.png", t, y_el, y_pl)
    if profiles:
        render.plot_profiles(renders / "profiles.png", profiles)
    if sim.dim == 2:
        render.render_run(out)

"""Every file format of tishock, each read and written here and nowhere else; all writes are
atomic.

Every file is written under a temporary name in its own folder, flushed to disk and renamed over
the final name (``os.replace``), so a crash leaves either the previous good file or the new one,
never a truncated file in its place.

Run folder (DESIGN.md, output contract)::

    RUN/frames/frame_NNNN.vtu   one per output time: particles as vertex cells, point data with units
    RUN/frames.pvd              ParaView collection listing every frame with its time (ns)
    RUN/fronts.csv              t_ns,y_elastic_um,y_plastic_um (empty: no such front then)
    RUN/gauges.csv              t_ns,kind,y0_um,u_kms,rho_gcc,P_GPa,sigma_yy_GPa
    RUN/free_surface.csv        t_ns,u_fs_kms: the rear free surface's velocity at every step
    RUN/interfaces.csv          a layered target: t_ns, each interface's velocity at every step
    RUN/layers.csv              a layered target: t_ns, each layer's books at every sample time
    RUN/summary.json            wave states and speeds, books (tishock.run.summarize)
    RUN/manifest.json           version, arch, precision, threads, particles, steps, speed, memory
    RUN/scene.toml              the resolved scene ([scene] table), from which it is set up again

Profile tables, CSV
-------------------
Long format, one row per sample, header ``intensity_W_cm2,t_ns,v_kms``. The rows of one profile
are contiguous and in increasing time; each profile has its own time grid (any number of samples,
at least 2). Lines starting with ``#`` are comments, kept in order as the table's metadata (write
the generator's inputs there); blank lines are skipped. Example::

    # MULTI, 25 um CH (SESAME 7590) on diamond (SESAME 7830), 5 ns square pulse, 0.51 um
    intensity_W_cm2,t_ns,v_kms
    1e12,0.0,0.0
    1e12,3.0,0.0
    1e12,3.1,3.2
    6e12,0.0,0.0
    6e12,2.0,0.0
    6e12,2.05,5.6

From a MULTI/HYADES/HELIOS run with arrays ``t``, ``v`` at intensity ``I``, one line appends a
profile: ``np.savetxt(f, np.column_stack([np.full_like(t, I), t, v]), delimiter=",")``.

Profile tables, NPZ
-------------------
Arrays ``intensity_W_cm2`` (n,), ``t_ns`` (n, m) or (m,) (a grid shared by all profiles),
``v_kms`` (n, m); optional ``metadata`` (k,) strings and ``n_samples`` (n,) integers: where the
profiles have different lengths, profile i uses the first ``n_samples[i]`` columns and the rest
is padding (NaN, ignored). :func:`save_profiles` writes ``n_samples`` only when it is needed.

Validation (before anything else, :class:`ValueError` naming the file, the field, the offending
value and its row, and what is allowed): the file exists (an NPZ file is a zip archive, as
``numpy.savez`` writes it); at least two intensities, each finite and > 0 and all
distinct; in each profile t_ns and v_kms of the same length (>= 2 samples), every value finite,
t_ns strictly increasing.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import json
import math
import os
import re
import resource
import secrets
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import meshio
import numpy as np

import tishock
from tishock.ablator import ProfileTable, num_text, validate_profiles
from tishock.kernels.strength import von_mises_plane, von_mises_uniaxial

#: The keys of :meth:`Simulation.fields` a frame needs (``S`` is optional: hydro runs have none).
FRAME_FIELDS = ("x", "U", "rho", "e", "P", "mat", "drive", "theta_dot")
#: The keys :func:`write_manifest` requires (the output contract's manifest).
MANIFEST_KEYS = ("arch", "precision", "threads", "particles", "steps", "wall_s")
#: Relative tolerance of the plastic flag: a particle is plastic where sigma_e >= (1 - tol) Y.
PLASTIC_RTOL = 1e-6

_FRAME_NAME = re.compile(r"frame_(\d+)\.vtu$")


def _fsync_dir(folder: Path) -> None:
    """Make a rename in `folder` durable (no-op where directories cannot be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path next to `path`; on success fsync it and rename it over `path`.

    If the body raises, the temporary file is removed and `path` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
    os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))  # mode as umask allows
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


def remove_stale_temporaries(folder) -> list[Path]:
    """Delete the temporary files :func:`atomic_path` leaves behind when its process was killed
    mid-write (the files they were to replace are intact); returns what was removed."""
    stale = sorted(Path(folder).rglob(".*.tmp"))
    for p in stale:
        p.unlink(missing_ok=True)
    return stale


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write `data` to `path` atomically (temporary file in the same folder, fsync, rename)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return path


def _jsonable(obj):
    """`obj` with numpy scalars/arrays as Python numbers/lists, paths as str, NaN/inf as None."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_json_atomic(path, obj) -> Path:
    """Write `obj` as indented JSON, atomically. numpy values become plain numbers/lists and
    non-finite floats become null (strict JSON has no NaN)."""
    text = json.dumps(_jsonable(obj), indent=2, allow_nan=False) + "\n"
    return atomic_write_bytes(path, text.encode("utf-8"))


def peak_memory_MiB() -> float:
    """Peak resident memory of this process so far (host memory only; Linux ru_maxrss is in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def write_manifest(run_dir, **info) -> Path:
    """Write ``run_dir/manifest.json``.

    Requires the keys of :data:`MANIFEST_KEYS` (``wall_s`` in seconds); adds ``version``
    (tishock's), ``particle_steps_per_s`` = particles x steps / wall_s and ``peak_memory_MiB``
    (this process's peak RSS) unless given. Any further keys are written as they are.
    """
    missing = [k for k in MANIFEST_KEYS if k not in info]
    if missing:
        raise ValueError(f"write_manifest: missing {missing}; required keys are {list(MANIFEST_KEYS)}")
    wall_s = float(info["wall_s"])
    if not wall_s > 0:
        raise ValueError(f"write_manifest: wall_s={info['wall_s']!r} is not allowed; it must be > 0")
    manifest = {"version": tishock.__version__}
    manifest.update(info)
    manifest.setdefault("particle_steps_per_s", float(info["particles"]) * float(info["steps"]) / wall_s)
    manifest.setdefault("peak_memory_MiB", peak_memory_MiB())
    return write_json_atomic(Path(run_dir) / "manifest.json", manifest)


def _check_fields(fields: dict) -> tuple[int, int]:
    """(n, dim) of a fields dict, after checking it has every key with a consistent shape."""
    missing = [k for k in FRAME_FIELDS if k not in fields]
    if missing:
        raise ValueError(f"fields: missing {missing}; a frame needs {list(FRAME_FIELDS)} (and S with strength)")
    x = np.asarray(fields["x"])
    if x.ndim != 2 or x.shape[1] not in (1, 2):
        raise ValueError(f"fields['x']: shape {x.shape} is not allowed; it must be (n, 1) or (n, 2)")
    n, dim = x.shape
    expected = {"U": (n, dim), "rho": (n,), "e": (n,), "P": (n,), "mat": (n,), "drive": (n,), "theta_dot": (n,)}
    if "S" in fields:
        expected["S"] = (n, 1 if dim == 1 else 3)
    if "failed" in fields:
        expected["failed"] = (n,)
    if "mass" in fields:
        expected["mass"] = (n,)
    for key, shape in expected.items():
        got = np.shape(fields[key])
        if got != shape:
            raise ValueError(f"fields[{key!r}]: shape {got} is not allowed; with x of shape {x.shape} it must be {shape}")
    return n, dim


def _deviator_3d(fields: dict, n: int, dim: int) -> dict[str, np.ndarray]:
    """S_xx, S_yy, S_zz, S_xy (GPa) of the full 3D deviator, and sigma_e (von Mises, S_zz included).

    1D (uniaxial strain along x): S_yy = S_zz = -S_xx/2. 2D (plane strain): S_zz = -(S_xx + S_yy).
    Zeros when the fields have no S (hydro).
    """
    if "S" not in fields:
        z = np.zeros(n)
        return {"S_xx_GPa": z, "S_yy_GPa": z, "S_xy_GPa": z, "S_zz_GPa": z, "sigma_e_GPa": z}
    S = np.asarray(fields["S"], dtype=np.float64)
    if dim == 1:
        s_xx = S[:, 0]
        return {"S_xx_GPa": s_xx, "S_yy_GPa": -0.5 * s_xx, "S_xy_GPa": np.zeros(n), "S_zz_GPa": -0.5 * s_xx,
                "sigma_e_GPa": von_mises_uniaxial(s_xx)}
    s_xx, s_yy, s_xy = S[:, 0], S[:, 1], S[:, 2]
    return {"S_xx_GPa": s_xx, "S_yy_GPa": s_yy, "S_xy_GPa": s_xy, "S_zz_GPa": -(s_xx + s_yy),
            "sigma_e_GPa": von_mises_plane(s_xx, s_yy, s_xy)}


def plastic_flag(sigma_e_GPa: np.ndarray, yield_stress_GPa) -> np.ndarray:
    """1 (int8) where sigma_e >= (1 - PLASTIC_RTOL) Y and Y > 0, else 0; all 0 when Y is None.

    Y (GPa) is one number or one per particle; materials without strength (Y = 0) are never plastic.
    """
    sigma_e_GPa = np.asarray(sigma_e_GPa)
    if yield_stress_GPa is None:
        return np.zeros(sigma_e_GPa.shape, dtype=np.int8)
    Y = np.broadcast_to(np.asarray(yield_stress_GPa, dtype=np.float64), sigma_e_GPa.shape)
    return ((Y > 0) & (sigma_e_GPa >= (1.0 - PLASTIC_RTOL) * Y)).astype(np.int8)


def frame_mesh(fields: dict, yield_stress_GPa=None, mirror_plane_x_um: float | None = None) -> meshio.Mesh:
    """The particles as a meshio Mesh: points (um) padded to 3D (z = 0), one vertex cell each, and
    the point data of a frame: rho_gcc, P_GPa, e_MJkg, velocity_kms (3 components, z = 0),
    S_xx_GPa, S_yy_GPa, S_xy_GPa, S_zz_GPa, sigma_e_GPa (von Mises with S_zz), plastic (int8),
    theta_dot_per_ns, material (int32), piston (int8, 1 for drive >= 0), failed (int8, 1 where the
    particle has spalled), mass (g/cm^3 um^dim: per unit area in 1D, per unit length along z in
    2D, as tishock.particles holds it; written when the fields hold it, as Simulation.fields
    does), eps_p (the equivalent plastic strain, with strength). Deviator fields are 0 without S,
    failed without a spall model. With `mirror_plane_x_um` (a half target: a half slab's symmetry
    plane, the rz axis) the mesh holds the whole cross-section: the particles and their mirror
    images (:func:`with_mirror_image`)."""
    n, dim = _check_fields(fields)
    points = np.zeros((n, 3))
    points[:, :dim] = fields["x"]
    velocity = np.zeros((n, 3))
    velocity[:, :dim] = fields["U"]
    dev = _deviator_3d(fields, n, dim)
    data = {
        "rho_gcc": np.asarray(fields["rho"], dtype=np.float64),
        "P_GPa": np.asarray(fields["P"], dtype=np.float64),
        "e_MJkg": np.asarray(fields["e"], dtype=np.float64),
        "velocity_kms": velocity,
        **dev,
        "plastic": plastic_flag(dev["sigma_e_GPa"], yield_stress_GPa),
        "theta_dot_per_ns": np.asarray(fields["theta_dot"], dtype=np.float64),
        "material": np.asarray(fields["mat"]).astype(np.int32),
        "piston": (np.asarray(fields["drive"]) >= 0).astype(np.int8),
        "failed": np.asarray(fields.get("failed", np.zeros(n))).astype(np.int8),
    }
    if "mass" in fields:
        data["mass"] = np.asarray(fields["mass"], dtype=np.float64)
    if "eps_p" in fields:
        data["eps_p"] = np.asarray(fields["eps_p"], dtype=np.float64)
    if mirror_plane_x_um is not None:
        points, data = with_mirror_image(points, data, float(mirror_plane_x_um))
    cells = [meshio.CellBlock("vertex", np.arange(len(points), dtype=np.int64).reshape(-1, 1))]
    return meshio.Mesh(points, cells, point_data=data)


#: point data of a frame that changes sign under the mirror x -> 2a - x: the x component of a
#: vector (the velocity's first column), the xy shear; every other field is even
MIRROR_ODD_FIELDS = ("S_xy_GPa",)
MIRROR_ODD_VECTORS = ("velocity_kms",)


def with_mirror_image(points: np.ndarray, data: dict, plane_x_um: float) -> tuple[np.ndarray, dict]:
    """The particles of a half target (a half slab's symmetry plane or the rz axis at x =
    plane_x_um) followed by their mirror images x -> 2 plane_x_um - x, the odd fields' signs
    turned; the point data ``image`` (int8) is 1 on the images, 0 on the particles."""
    image_points = points.copy()
    image_points[:, 0] = 2.0 * plane_x_um - image_points[:, 0]
    out = {}
    for name, values in data.items():
        mirror = np.array(values, copy=True)
        if name in MIRROR_ODD_FIELDS:
            mirror = -mirror
        elif name in MIRROR_ODD_VECTORS:
            mirror[:, 0] = -mirror[:, 0]
        out[name] = np.concatenate([values, mirror])
    n = len(points)
    out["image"] = np.concatenate([np.zeros(n, dtype=np.int8), np.ones(n, dtype=np.int8)])
    return np.concatenate([points, image_points]), out


def _add_field_data(path, name: str, value: int) -> None:
    """Give a VTU file one integer of field data (VTK's FieldData of the grid, which ParaView and
    meshio read; meshio's own VTU writer leaves field data out)."""
    text = Path(path).read_text(encoding="utf-8")
    block = (f'<UnstructuredGrid>\n<FieldData>\n<DataArray type="Int32" Name="{name}" NumberOfTuples="1" '
             f'format="ascii">{int(value)}</DataArray>\n</FieldData>')
    Path(path).write_text(text.replace("<UnstructuredGrid>", block, 1), encoding="utf-8")


def frame_relpath(index: int) -> str:
    """``frames/frame_NNNN.vtu``: a frame's path relative to the run folder (as the PVD lists it)."""
    return f"frames/frame_{index:04d}.vtu"


def frame_path(run_dir, index: int) -> Path:
    """``run_dir/frames/frame_NNNN.vtu``."""
    return Path(run_dir) / frame_relpath(index)


def frame_index(path) -> int:
    """NNNN of a ``frame_NNNN.vtu`` path."""
    m = _FRAME_NAME.search(Path(path).name)
    if not m:
        raise ValueError(f"{path}: not a frame file name; frames are named frame_NNNN.vtu")
    return int(m.group(1))


def read_pvd(run_dir) -> list[tuple[float, Path]]:
    """(t_ns, absolute path) of every frame listed in ``run_dir/frames.pvd``, in file order;
    an empty list when there is no collection yet."""
    pvd = Path(run_dir) / "frames.pvd"
    if not pvd.exists():
        return []
    try:
        root = ET.parse(pvd).getroot()
    except ET.ParseError as err:
        raise ValueError(f"{pvd}: not a readable ParaView collection ({err})") from err
    return [(float(ds.get("timestep")), Path(run_dir) / ds.get("file")) for ds in root.iter("DataSet")]


def write_pvd(run_dir, frames: dict[int, float]) -> Path:
    """Write ``run_dir/frames.pvd`` atomically: one DataSet per frame index (sorted), time in ns,
    file path relative to the run folder."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for index in sorted(frames):
        ET.SubElement(coll, "DataSet", timestep=repr(float(frames[index])), group="", part="0",
                      file=frame_relpath(index))
    ET.indent(root)
    data = ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"
    return atomic_write_bytes(Path(run_dir) / "frames.pvd", data)


def write_frame(run_dir, index: int, t_ns: float, fields: dict, yield_stress_GPa=None,
                geometry: str | None = None, mirror_plane_x_um: float | None = None) -> Path:
    """Write frame `index` at time `t_ns` (ns) to ``run_dir/frames/frame_NNNN.vtu`` and rewrite
    ``frames.pvd`` with every frame listed so far (a frame of the same index is replaced).

    `fields` is a :meth:`Simulation.fields` dict; `yield_stress_GPa` (one value or one per particle)
    sets the ``plastic`` flag; `geometry` ("planar" or "rz") is written as the field data
    ``axisymmetric`` (1: x is the radius r, y is z, each particle a ring; ParaView's Reflect about
    x = 0 shows the whole cross-section). With `mirror_plane_x_um` (a half target) the frame holds
    the whole cross-section: the particles and their mirror images, flagged by the point data
    ``image`` (ParaView: Threshold on image to see one half). Both files are written atomically;
    returns the frame's path.
    """
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise ValueError(f"write_frame: index={index!r} is not allowed; it must be an integer >= 0")
    if not math.isfinite(float(t_ns)):
        raise ValueError(f"write_frame: t_ns={t_ns!r} is not allowed; it must be a finite time in ns")
    mesh = frame_mesh(fields, yield_stress_GPa, mirror_plane_x_um)
    path = frame_path(run_dir, int(index))
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")
        if geometry is not None:
            _add_field_data(tmp, "axisymmetric", geometry == "rz")
    frames = {frame_index(p): t_old for t_old, p in read_pvd(run_dir)}
    frames[int(index)] = float(t_ns)
    write_pvd(run_dir, frames)
    return path


def read_frame(path, images: bool = False) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(points (n, 3) um, point data by name) of a frame file: the simulated particles only, unless
    `images` (then also the mirror images of a half target's frame, point data ``image`` = 1)."""
    mesh = meshio.read(path)
    points, data = mesh.points, dict(mesh.point_data)
    if images or "image" not in data:
        return points, data
    keep = np.asarray(data.pop("image")) == 0
    return points[keep], {name: values[keep] for name, values in data.items()}


def frame_geometry(path) -> str | None:
    """"rz" or "planar" as a frame file says (its field data ``axisymmetric``); None where it says
    nothing (a frame written before it was recorded)."""
    flag = meshio.read(path).field_data.get("axisymmetric")
    return None if flag is None else ("rz" if int(np.ravel(flag)[0]) else "planar")


CSV_FIELDS = ("intensity_W_cm2", "t_ns", "v_kms")


SUFFIXES = (".csv", ".npz")


def _csv_location(first_lines: list[int], lines: list[list[int]]):
    def where(k, j):
        return f"CSV line {first_lines[k]}" if j is None else f"CSV line {lines[k][j]}"
    return where


def _parse_csv_row(source: str, lineno: int, text: str) -> tuple[float, float, float]:
    fields = [f.strip() for f in text.split(",")]
    if len(fields) != len(CSV_FIELDS):
        raise ValueError(f"{source}: CSV line {lineno}: {len(fields)} field(s) in {text!r}; each row "
                         f"needs {len(CSV_FIELDS)}: {','.join(CSV_FIELDS)} (t_ns and v_kms the same length)")
    values = []
    for name, f in zip(CSV_FIELDS, fields):
        try:
            values.append(float(f))
        except ValueError:
            raise ValueError(f"{source}: CSV line {lineno}: field {name}: value {f!r} is not a number") from None
    return tuple(values)


def read_profiles_csv(path) -> ProfileTable:
    """Read the long-format CSV described in the module docstring."""
    source = str(path)
    metadata, header_seen = [], False
    profiles: dict[float, list] = {}  # intensity -> [first line, [lines], [t], [v]]
    last_I = None
    for lineno, raw in enumerate(Path(path).read_text().splitlines(), start=1):
        text = raw.strip()
        if not text:
            continue
        if text.startswith("#"):
            metadata.append(text[1:].strip())
            continue
        if not header_seen:
            if tuple(f.strip() for f in text.split(",")) != CSV_FIELDS:
                raise ValueError(f"{source}: CSV line {lineno}: header {text!r}; "
                                 f"the header must be {','.join(CSV_FIELDS)}")
            header_seen = True
            continue
        I, t, v = _parse_csv_row(source, lineno, text)
        if I != last_I and I in profiles:
            raise ValueError(f"{source}: field intensity_W_cm2 at CSV line {lineno}: value {num_text(I)} "
                             f"appears twice (rows from CSV line {profiles[I][0]} and again here); "
                             "intensities must be distinct and each profile's rows contiguous")
        entry = profiles.setdefault(I, [lineno, [], [], []])
        entry[1].append(lineno)
        entry[2].append(t)
        entry[3].append(v)
        last_I = I
    if not header_seen:
        raise ValueError(f"{source}: no header line; the header must be {','.join(CSV_FIELDS)}")
    entries = list(profiles.values())
    I = np.array(list(profiles), dtype=float)
    t = [np.array(e[2]) for e in entries]
    v = [np.array(e[3]) for e in entries]
    validate_profiles(source, I, t, v, _csv_location([e[0] for e in entries], [e[1] for e in entries]))
    return ProfileTable(I, t, v, tuple(metadata), source)


def write_profiles_csv(table: ProfileTable, path) -> None:
    """Write ``table`` as long-format CSV, metadata first as ``#`` lines; numbers read back exactly."""
    lines = [f"# {m}" for m in table.metadata] + [",".join(CSV_FIELDS)]
    for I, t, v in zip(table.I_W_cm2, table.t_ns, table.v_kms):
        lines += [f"{float(I)!r},{float(ti)!r},{float(vi)!r}" for ti, vi in zip(t, v)]
    Path(path).write_text("\n".join(lines) + "\n")


def _npz_rows(source: str, data, n: int) -> tuple[tuple, tuple]:
    """The per-profile (t, v) arrays of an NPZ file, shapes checked, padding cut by n_samples."""
    t, v = np.asarray(data["t_ns"], dtype=float), np.asarray(data["v_kms"], dtype=float)
    if v.ndim != 2 or v.shape[0] != n:
        raise ValueError(f"{source}: field v_kms has shape {v.shape}; it must be (n, m) with "
                         f"n = {n}, the length of intensity_W_cm2")
    if t.shape not in ((v.shape[1],), v.shape):
        raise ValueError(f"{source}: field t_ns has shape {t.shape}; it must be {v.shape} or "
                         f"({v.shape[1]},) to match v_kms {v.shape}")
    t = np.broadcast_to(t, v.shape)
    counts = np.asarray(data["n_samples"]) if "n_samples" in data else np.full(n, v.shape[1])
    if counts.shape != (n,) or not np.all((counts >= 0) & (counts <= v.shape[1])):
        raise ValueError(f"{source}: field n_samples: {counts.tolist()}; it must hold {n} counts "
                         f"between 0 and {v.shape[1]}")
    return (tuple(t[k, :c] for k, c in enumerate(counts)), tuple(v[k, :c] for k, c in enumerate(counts)))


def read_profiles_npz(path) -> ProfileTable:
    """Read the NPZ format described in the module docstring."""
    source = str(path)
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{source}: not an NPZ archive; it must be a zip of the arrays {', '.join(CSV_FIELDS)} "
                         "(numpy.savez)")
    with np.load(path, allow_pickle=False) as data:
        missing = [k for k in CSV_FIELDS if k not in data]
        if missing:
            raise ValueError(f"{source}: field(s) {missing} missing; the file holds {sorted(data)} and "
                             f"needs {list(CSV_FIELDS)}")
        I = np.atleast_1d(np.asarray(data["intensity_W_cm2"], dtype=float))
        if I.ndim != 1:
            raise ValueError(f"{source}: field intensity_W_cm2 has shape {I.shape}; it must be 1-D")
        t, v = _npz_rows(source, data, len(I))
        metadata = tuple(str(m) for m in data["metadata"]) if "metadata" in data else ()
    validate_profiles(source, I, t, v, lambda k, j: f"row {k}" if j is None else f"row {k}, column {j}")
    return ProfileTable(I, t, v, metadata, source)


def write_profiles_npz(table: ProfileTable, path) -> None:
    """Write ``table`` as NPZ: a shared (m,) t_ns grid where possible, else (n, m) NaN-padded."""
    arrays = {"intensity_W_cm2": np.asarray(table.I_W_cm2),
              "metadata": np.array(table.metadata, dtype=str)}
    if table.shared_grid():
        arrays["t_ns"] = np.asarray(table.t_ns[0])
        arrays["v_kms"] = np.stack(table.v_kms)
    else:
        counts = np.array([len(t) for t in table.t_ns])
        t = np.full((len(counts), counts.max()), np.nan)
        v = np.full_like(t, np.nan)
        for k, c in enumerate(counts):
            t[k, :c], v[k, :c] = table.t_ns[k], table.v_kms[k]
        arrays.update(t_ns=t, v_kms=v, n_samples=counts)
    with open(path, "wb") as f:  # a file object: np.savez would append .npz to other names
        np.savez(f, **arrays)


def _suffix(path) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"{path}: unknown suffix {suffix!r}; allowed: {', '.join(SUFFIXES)}")
    return suffix


def load_profiles(path) -> ProfileTable:
    """Read a profile table from ``.csv`` or ``.npz`` (chosen by the suffix)."""
    suffix = _suffix(path)
    if not Path(path).is_file():
        raise ValueError(f"{path}: no such file; give a profile table ({', '.join(SUFFIXES)})")
    return read_profiles_csv(path) if suffix == ".csv" else read_profiles_npz(path)


def save_profiles(table: ProfileTable, path) -> None:
    """Write a profile table to ``.csv`` or ``.npz`` (chosen by the suffix)."""
    (write_profiles_csv if _suffix(path) == ".csv" else write_profiles_npz)(table, path)


# ------------------------------------------------------------------------- run folder tables

#: the columns of fronts.csv
FRONT_COLUMNS = ("t_ns", "y_elastic_um", "y_plastic_um")
#: the columns of gauges.csv after t_ns, kind and y0_um
GAUGE_FIELDS = ("u_kms", "rho_gcc", "P_GPa", "sigma_yy_GPa")
GAUGE_KINDS = ("fixed", "lagrangian")


def _cell(v) -> str:
    """A CSV cell of a float: empty where it is not finite (no such front / no value there)."""
    return "" if not np.isfinite(v) else f"{v:.6g}"


def _read_columns(path, need) -> list[dict]:
    """The rows of a CSV file with a header that holds the columns ``need``."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    missing = [c for c in need if c not in (reader.fieldnames or [])]
    if missing:
        raise ValueError(f"{path}: missing columns {missing}; {Path(path).name} needs {list(need)}")
    return rows


def _float(text: str) -> float:
    return float(text) if text.strip() else np.nan


def write_fronts(path, t_ns, y_elastic_um, y_plastic_um) -> Path:
    """fronts.csv: the tracked fronts' positions on the spot axis (um) at every sample time (ns),
    an empty cell where a front does not exist."""
    text = ",".join(FRONT_COLUMNS) + "\n" + "".join(
        f"{a:.6g},{_cell(b)},{_cell(c)}\n" for a, b, c in zip(t_ns, y_elastic_um, y_plastic_um))
    return atomic_write_bytes(path, text.encode())


def read_fronts(path) -> dict[str, np.ndarray]:
    """The columns of a fronts.csv (``t_ns,y_elastic_um,y_plastic_um``) as float arrays, NaN where
    a cell is empty (that front does not exist at that time)."""
    rows = _read_columns(path, FRONT_COLUMNS)
    return {c: np.array([_float(r[c]) for r in rows]) for c in FRONT_COLUMNS}


def write_gauges(path, rows) -> Path:
    """gauges.csv: one row per gauge and sample, (t_ns, kind index into GAUGE_KINDS, y0_um, then
    the GAUGE_FIELDS values); an empty cell where a fixed gauge lies outside the sample."""
    head = "t_ns,kind,y0_um," + ",".join(GAUGE_FIELDS) + "\n"
    body = "".join(f"{r[0]:.6g},{GAUGE_KINDS[int(r[1])]},{r[2]:.6g}," + ",".join(_cell(v) for v in r[3:]) + "\n"
                   for r in rows)
    return atomic_write_bytes(path, (head + body).encode())


def read_gauges(path, kind: str = "fixed") -> dict[float, dict[str, np.ndarray]]:
    """The histories of one kind of gauge in a gauges.csv: {y0_um: {"t_ns": ..., field: ...}}."""
    if kind not in GAUGE_KINDS:
        raise ValueError(f"kind={kind!r} is not allowed; choose one of {', '.join(GAUGE_KINDS)}")
    out: dict[float, dict[str, list]] = {}
    for r in _read_columns(path, ("t_ns", "kind", "y0_um", *GAUGE_FIELDS)):
        if r["kind"] == kind:
            g = out.setdefault(float(r["y0_um"]), {k: [] for k in ("t_ns", *GAUGE_FIELDS)})
            for k in g:
                g[k].append(_float(r[k]))
    return {y: {k: np.array(v) for k, v in g.items()} for y, g in out.items()}


FREE_SURFACE_COLUMNS = ("t_ns", "u_fs_kms")


def write_free_surface(path, t_ns, u_fs_kms) -> Path:
    """free_surface.csv: the rear free surface's velocity (km/s) at every step (ns)."""
    text = ",".join(FREE_SURFACE_COLUMNS) + "\n" + "".join(f"{a:.9g},{b:.9g}\n" for a, b in zip(t_ns, u_fs_kms))
    return atomic_write_bytes(path, text.encode())


def read_free_surface(path) -> dict[str, np.ndarray]:
    rows = _read_columns(path, FREE_SURFACE_COLUMNS)
    return {c: np.array([_float(r[c]) for r in rows]) for c in FREE_SURFACE_COLUMNS}


def _write_table(path, columns, table: np.ndarray, digits: int = 9) -> Path:
    head = ",".join(columns) + "\n"
    body = "".join(",".join(f"{v:.{digits}g}" for v in row) + "\n" for row in table)
    return atomic_write_bytes(path, (head + body).encode())


def write_interfaces(path, names, table: np.ndarray) -> Path:
    """interfaces.csv: t_ns, then each interface's velocity (km/s; column "u_<before>/<after>_kms")
    at every step."""
    return _write_table(path, ["t_ns"] + [f"u_{n}_kms" for n in names], table)


def write_layers(path, names, quantities, table: np.ndarray) -> Path:
    """layers.csv: t_ns, then for each layer each quantity (column "<quantity>_<layer>": the
    per-layer books, tishock.run.layer_books) at every sample time, to 12 digits (books of a
    conserving run sum to their start to ~1e-11)."""
    return _write_table(path, ["t_ns"] + [f"{q}_{n}" for n in names for q in quantities], table, digits=12)


def read_json(path) -> dict:
    """A JSON file of a run folder (summary.json, manifest.json, ...); a clear error if it is missing."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path} does not exist")
    return json.loads(path.read_text(encoding="utf-8"))


def mirror_plane_x_um(run_dir) -> float | None:
    """The symmetry plane x (um) of a half-slab run, from its manifest.json; None for a whole slab
    or a run folder without a manifest."""
    path = Path(run_dir) / "manifest.json"
    plane = read_json(path).get("mirror_plane_x_um") if path.is_file() else None
    return None if plane is None else float(plane)


def run_geometry(run_dir) -> str:
    """The geometry of a run ("planar" or "rz"), from its manifest.json; "planar" for a run folder
    without one or written before the geometry was recorded."""
    path = Path(run_dir) / "manifest.json"
    return str(read_json(path).get("geometry", "planar")) if path.is_file() else "planar"


# ------------------------------------------------------------------------------------ scene.toml

def scene_toml(scene) -> str:
    """A scene's options (a dataclass of plain values and tables) as the TOML of a scene file:
    a run folder's scene.toml, from which the scene is set up again."""
    lines = ["# tishock scene, as run", "[scene]"]
    tables = []
    arrays = []
    for k, v in dataclasses.asdict(scene).items():
        if v is None:
            continue
        if isinstance(v, dict):
            tables.append((f"scene.{k}", v))
            continue
        if isinstance(v, (tuple, list)) and v and all(isinstance(x, dict) for x in v):
            arrays.append((f"scene.{k}", v))
            continue
        if isinstance(v, bool):
            lines.append(f"{k} = {'true' if v else 'false'}")
        elif isinstance(v, (int, float)):
            lines.append(f"{k} = {v!r}")
        elif isinstance(v, (tuple, list)):
            lines.append(f"{k} = [{', '.join(repr(float(x)) for x in v)}]")
        else:
            lines.append(f'{k} = "{v}"')
    for name, items in arrays:  # arrays of tables ([[scene.layers]])
        for item in items:
            tables.append((name, item, True))
    tables = [t if len(t) == 3 else (*t, False) for t in tables]
    while tables:
        name, table, element = tables.pop(0)
        lines.append(f"[[{name}]]" if element else f"[{name}]")
        subs = []
        for k, v in table.items():
            if v is None:
                continue
            if isinstance(v, dict):
                subs.append((f"{name}.{k}", v, False))
            elif isinstance(v, bool):
                lines.append(f"{k} = {'true' if v else 'false'}")
            elif isinstance(v, str):
                lines.append(f'{k} = "{v}"')
            elif isinstance(v, (tuple, list)):
                lines.append(f"{k} = [{', '.join(repr(x) for x in v)}]")
            else:
                lines.append(f"{k} = {v!r}")
        tables[:0] = subs  # a table's sub-tables follow it (an array element's belong to that element)
    return "\n".join(lines) + "\n"


def read_scene_table(path) -> dict:
    """The [scene] table of a scene file; errors name the file (unreadable, not TOML, other tables)."""
    from tishock.checks import read_toml

    data = read_toml(path, "scene file")
    if set(data) != {"scene"} or not isinstance(data["scene"], dict):
        raise ValueError(f"{path}: a scene file holds one [scene] table; found {sorted(data) or 'nothing'}")
    return dict(data["scene"])

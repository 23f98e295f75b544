"""Run-folder output: ParaView frames (VTU + PVD through meshio), JSON files, all written atomically.

Every file is written under a temporary name in its own folder, flushed to disk and renamed over
the final name (``os.replace``), so a crash leaves either the previous good file or the new one,
never a truncated file in its place.

Frame layout (DESIGN.md, output contract)::

    RUN/frames/frame_NNNN.vtu   one per output time: particles as vertex cells, point data with units
    RUN/frames.pvd              ParaView collection listing every frame with its time (ns)
    RUN/manifest.json           version, arch, precision, threads, particles, steps, speed, memory
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import resource
import secrets
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np

import tishock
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


def frame_mesh(fields: dict, yield_stress_GPa=None) -> meshio.Mesh:
    """The particles as a meshio Mesh: points (um) padded to 3D (z = 0), one vertex cell each, and
    the point data of a frame: rho_gcc, P_GPa, e_MJkg, velocity_kms (3 components, z = 0),
    S_xx_GPa, S_yy_GPa, S_xy_GPa, S_zz_GPa, sigma_e_GPa (von Mises with S_zz), plastic (int8),
    theta_dot_per_ns, material (int32), piston (int8, 1 for drive >= 0). Deviator fields are 0
    without S."""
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
    }
    cells = [meshio.CellBlock("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))]
    return meshio.Mesh(points, cells, point_data=data)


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


def write_frame(run_dir, index: int, t_ns: float, fields: dict, yield_stress_GPa=None) -> Path:
    """Write frame `index` at time `t_ns` (ns) to ``run_dir/frames/frame_NNNN.vtu`` and rewrite
    ``frames.pvd`` with every frame listed so far (a frame of the same index is replaced).

    `fields` is a :meth:`Simulation.fields` dict; `yield_stress_GPa` (one value or one per particle)
    sets the ``plastic`` flag. Both files are written atomically; returns the frame's path.
    """
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise ValueError(f"write_frame: index={index!r} is not allowed; it must be an integer >= 0")
    if not math.isfinite(float(t_ns)):
        raise ValueError(f"write_frame: t_ns={t_ns!r} is not allowed; it must be a finite time in ns")
    mesh = frame_mesh(fields, yield_stress_GPa)
    path = frame_path(run_dir, int(index))
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")
    frames = {frame_index(p): t_old for t_old, p in read_pvd(run_dir)}
    frames[int(index)] = float(t_ns)
    write_pvd(run_dir, frames)
    return path


def read_frame(path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(points (n, 3) um, point data by name) of a frame file."""
    mesh = meshio.read(path)
    return mesh.points, dict(mesh.point_data)

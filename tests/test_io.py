"""Run-folder output: VTU frames round-trip through meshio and pyvista, the PVD collection, atomic
writes, the manifest. Synthetic numpy fields only (no Taichi run)."""

import json
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
import pyvista as pv

from tishock import io


def make_fields(dim: int, strength: bool, n: int = 40, seed: int = 0) -> dict:
    """A fields dict shaped like Simulation.fields(): first 4 particles are the piston layer."""
    rng = np.random.default_rng(seed)
    fields = {
        "x": rng.uniform(0.0, 50.0, (n, dim)),
        "U": rng.normal(0.0, 2.0, (n, dim)),
        "rho": rng.uniform(3.0, 5.0, n),
        "e": rng.uniform(0.0, 2.0, n),
        "P": rng.uniform(0.0, 300.0, n),
        "mass": np.full(n, 1e-3),
        "mat": rng.integers(0, 2, n),
        "drive": np.where(np.arange(n) < 4, 0, -1),
        "theta_dot": rng.normal(0.0, 5.0, n),
    }
    if strength:
        fields["S"] = rng.normal(0.0, 20.0, (n, 1 if dim == 1 else 3))
    return fields


def expected_deviator(fields: dict) -> dict:
    """S_xx, S_yy, S_zz, S_xy and sigma_e computed by hand from the full 3D deviator."""
    n, dim = fields["x"].shape
    if "S" not in fields:
        z = np.zeros(n)
        return {"S_xx_GPa": z, "S_yy_GPa": z, "S_zz_GPa": z, "S_xy_GPa": z, "sigma_e_GPa": z}
    S = fields["S"]
    if dim == 1:
        sxx, syy, szz, sxy = S[:, 0], -S[:, 0] / 2, -S[:, 0] / 2, np.zeros(n)
    else:
        sxx, syy, sxy = S[:, 0], S[:, 1], S[:, 2]
        szz = -(sxx + syy)
    sig = np.sqrt(1.5 * (sxx**2 + syy**2 + szz**2 + 2 * sxy**2))
    return {"S_xx_GPa": sxx, "S_yy_GPa": syy, "S_zz_GPa": szz, "S_xy_GPa": sxy, "sigma_e_GPa": sig}


def check_frame_data(points, data, fields, yield_GPa):
    n, dim = fields["x"].shape
    padded = np.zeros((n, 3))
    padded[:, :dim] = fields["x"]
    np.testing.assert_array_equal(points, padded)
    for name, key in [("rho_gcc", "rho"), ("P_GPa", "P"), ("e_MJkg", "e"), ("theta_dot_per_ns", "theta_dot")]:
        np.testing.assert_array_equal(np.asarray(data[name]), fields[key], err_msg=name)
    vel = np.asarray(data["velocity_kms"])
    assert vel.shape == (n, 3)
    np.testing.assert_array_equal(vel[:, :dim], fields["U"])
    np.testing.assert_array_equal(vel[:, dim:], 0.0)
    for name, want in expected_deviator(fields).items():
        np.testing.assert_allclose(np.asarray(data[name]), want, rtol=1e-14, atol=1e-12, err_msg=name)
    sig = expected_deviator(fields)["sigma_e_GPa"]
    plastic = (sig >= (1 - 1e-6) * yield_GPa) if yield_GPa is not None else np.zeros(n, bool)
    np.testing.assert_array_equal(np.asarray(data["plastic"]), plastic.astype(int))
    np.testing.assert_array_equal(np.asarray(data["material"]), fields["mat"])
    np.testing.assert_array_equal(np.asarray(data["piston"]), (fields["drive"] >= 0).astype(int))


@pytest.mark.parametrize("dim", [1, 2])
@pytest.mark.parametrize("strength", [False, True])
def test_frame_round_trip_meshio_and_pyvista(tmp_path, dim, strength):
    fields = make_fields(dim, strength)
    Y = 25.0 if strength else None
    path = io.write_frame(tmp_path, 3, 1.25, fields, yield_stress_GPa=Y)
    assert path == tmp_path / "frames" / "frame_0003.vtu"

    points, data = io.read_frame(path)  # meshio
    check_frame_data(points, data, fields, Y)
    assert meshio.read(path).cells[0].type == "vertex"
    if strength:
        assert 0 < data["plastic"].sum() < len(fields["rho"])  # the test covers both cases

    grid = pv.read(path)  # VTK's own reader, as ParaView uses
    assert grid.n_points == grid.n_cells == len(fields["rho"])
    assert set(grid.celltypes) == {pv.CellType.VERTEX}
    check_frame_data(np.asarray(grid.points), {k: grid.point_data[k] for k in grid.point_data.keys()}, fields, Y)


def test_plastic_flag_at_yield():
    sig = np.array([0.0, 0.99, 1.0 - 1e-7, 1.0, 2.0, 5.0])
    np.testing.assert_array_equal(io.plastic_flag(sig, 1.0), [0, 0, 1, 1, 1, 1])
    np.testing.assert_array_equal(io.plastic_flag(sig, None), 0)
    # per-particle Y; a material without strength (Y = 0) is never plastic
    np.testing.assert_array_equal(io.plastic_flag(sig, [1, 1, 1, 1, 0, 10]), [0, 0, 1, 1, 0, 0])


def test_pvd_lists_every_frame_in_order(tmp_path):
    fields = make_fields(2, True)
    times = {2: 0.5, 0: 0.0, 1: 0.25}
    for index, t in times.items():  # written out of order
        io.write_frame(tmp_path, index, t, fields)
    io.write_frame(tmp_path, 1, 0.3, fields)  # rewriting a frame replaces its entry

    root = ET.parse(tmp_path / "frames.pvd").getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    sets = root.find("Collection").findall("DataSet")
    assert [float(d.get("timestep")) for d in sets] == [0.0, 0.3, 0.5]
    assert [d.get("file") for d in sets] == [f"frames/frame_{k:04d}.vtu" for k in range(3)]
    assert all(d.get("part") == "0" and d.get("group") == "" for d in sets)
    assert all((tmp_path / d.get("file")).is_file() for d in sets)

    reader = pv.get_reader(tmp_path / "frames.pvd")  # ParaView's collection reader conventions
    assert list(reader.time_values) == [0.0, 0.3, 0.5]
    reader.set_active_time_value(0.5)
    assert reader.read()[0].n_points == len(fields["rho"])
    assert [(t, p.name) for t, p in io.read_pvd(tmp_path)] == [(0.0, "frame_0000.vtu"), (0.3, "frame_0001.vtu"),
                                                               (0.5, "frame_0002.vtu")]


def no_temp_files(folder):
    return [p.name for p in folder.rglob("*") if p.name.endswith(".tmp")] == []


def test_failed_frame_write_keeps_previous_file(tmp_path, monkeypatch):
    fields = make_fields(2, True)
    path = io.write_frame(tmp_path, 0, 0.0, fields)
    good_frame, good_pvd = path.read_bytes(), (tmp_path / "frames.pvd").read_bytes()

    def half_write(filename, mesh, file_format=None, **kw):
        with open(filename, "wb") as f:
            f.write(b"<?xml version='1.0'?><VTKFile type='Unstruct")  # then the disk fills up
        raise OSError("simulated crash half-way through the frame")

    monkeypatch.setattr(io.meshio, "write", half_write)
    with pytest.raises(OSError, match="half-way"):
        io.write_frame(tmp_path, 0, 0.0, make_fields(2, True, seed=1))
    assert path.read_bytes() == good_frame
    assert (tmp_path / "frames.pvd").read_bytes() == good_pvd
    assert no_temp_files(tmp_path)
    check_frame_data(*io.read_frame(path), fields, None)


def test_atomic_path_failure_and_success(tmp_path):
    target = tmp_path / "sub" / "a.bin"
    io.atomic_write_bytes(target, b"good")
    with pytest.raises(RuntimeError):
        with io.atomic_path(target) as tmp:
            assert tmp.parent == target.parent and tmp != target
            tmp.write_bytes(b"par")
            raise RuntimeError("crash")
    assert target.read_bytes() == b"good"
    assert no_temp_files(tmp_path)
    io.atomic_write_bytes(target, b"better")
    assert target.read_bytes() == b"better"
    assert no_temp_files(tmp_path)


def test_bad_fields_are_refused(tmp_path):
    fields = make_fields(2, True)
    del fields["rho"]
    with pytest.raises(ValueError, match="'rho'"):
        io.write_frame(tmp_path, 0, 0.0, fields)
    fields = make_fields(2, True)
    fields["S"] = fields["S"][:, :2]
    with pytest.raises(ValueError, match=r"fields\['S'\].*\(40, 3\)"):
        io.write_frame(tmp_path, 0, 0.0, fields)
    with pytest.raises(ValueError, match="index=-1"):
        io.write_frame(tmp_path, -1, 0.0, make_fields(1, False))
    assert not (tmp_path / "frames.pvd").exists()


def test_manifest_and_json(tmp_path):
    io.write_manifest(tmp_path, arch="x64", precision="f64", threads=np.int32(4), particles=np.int64(1000),
                      steps=250, wall_s=np.float32(2.0), scene="piston")
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert m["version"] == "0.1.0" and m["arch"] == "x64" and m["threads"] == 4 and m["scene"] == "piston"
    assert m["particle_steps_per_s"] == pytest.approx(1000 * 250 / 2.0)
    assert m["peak_memory_MiB"] > 1
    with pytest.raises(ValueError, match="wall_s"):
        io.write_manifest(tmp_path, arch="x64", precision="f64", threads=1, particles=1, steps=1)

    io.write_json_atomic(tmp_path / "s.json", {"a": np.arange(3), "b": np.float32(1.5), "c": float("nan"),
                                               "d": (np.int16(2), tmp_path)})
    s = json.loads((tmp_path / "s.json").read_text())
    assert s == {"a": [0, 1, 2], "b": 1.5, "c": None, "d": [2, str(tmp_path)]}


@pytest.mark.parametrize("geometry", ["rz", "planar"])
def test_a_frame_says_its_geometry(tmp_path, geometry):
    """The VTU frame carries the field data axisymmetric (1 for rz) that meshio and ParaView read;
    a frame written without a geometry says nothing."""
    fields = make_fields(2, True, seed=3)
    path = io.write_frame(tmp_path, 0, 0.0, fields, geometry=geometry)
    assert io.frame_geometry(path) == geometry
    points, data = io.read_frame(path)
    assert len(points) == len(fields["rho"]) and "rho_gcc" in data
    assert io.frame_geometry(io.write_frame(tmp_path, 1, 0.5, fields)) is None


def test_a_half_targets_frame_holds_the_whole_cross_section(tmp_path):
    """With a symmetry plane (the rz axis, a half slab's plane) the VTU holds the particles and
    their mirror images x -> 2a - x, the radial velocity and the shear S_xy turned, flagged by
    ``image``; read_frame returns the particles as written, and with images=True both halves."""
    fields = make_fields(2, True, seed=4)
    n, plane = len(fields["rho"]), 0.0
    path = io.write_frame(tmp_path, 0, 1.0, fields, geometry="rz", mirror_plane_x_um=plane)
    mesh = meshio.read(path)
    assert len(mesh.points) == 2 * n
    image = np.asarray(mesh.point_data["image"])
    assert np.array_equal(image, np.repeat([0, 1], n))
    half, mirror = mesh.points[:n], mesh.points[n:]
    assert np.array_equal(mirror[:, 0], 2 * plane - half[:, 0]) and np.array_equal(mirror[:, 1], half[:, 1])
    v = mesh.point_data["velocity_kms"]
    assert np.array_equal(v[n:, 0], -v[:n, 0]) and np.array_equal(v[n:, 1], v[:n, 1])
    assert np.array_equal(mesh.point_data["S_xy_GPa"][n:], -mesh.point_data["S_xy_GPa"][:n])
    for even in ("rho_gcc", "P_GPa", "S_xx_GPa", "S_zz_GPa", "sigma_e_GPa", "plastic", "piston"):
        assert np.array_equal(mesh.point_data[even][n:], mesh.point_data[even][:n]), even
    points, data = io.read_frame(path)
    assert "image" not in data
    check_frame_data(points, data, fields, None)
    assert len(io.read_frame(path, images=True)[0]) == 2 * n
    assert len(pv.read(path).points) == 2 * n
    # a half slab's plane elsewhere than x = 0 mirrors about itself
    path = io.write_frame(tmp_path, 1, 1.0, fields, mirror_plane_x_um=-3.0)
    mirror = meshio.read(path).points[n:, 0]
    assert np.array_equal(mirror, -6.0 - fields["x"][:, 0])

"""The offline API against the library's properties: conformity, positive
orientation and exact volume of every mesh (checked by diamesh and again
with numpy here), round trips, readers of the written files."""
import os

import numpy as np
import pytest

import diamesh


def signed_volumes(mesh):
    """det(v1 - v0, ..., vd - v0) of every simplex, in integers (numpy int64
    is exact for these grids; float determinants are checked against it)."""
    v = mesh.vertices.astype(np.float64)
    s = mesh.simplices
    edges = np.stack([v[s[:, j]] - v[s[:, 0]] for j in range(1, mesh.dim + 1)], axis=1)
    return np.linalg.det(edges)


@pytest.mark.parametrize("dim,kind,level", [(2, "random", 6), (3, "sphere", 5), (3, "point", 6),
                                            (4, "random", 3), (5, "point", 2), (6, "uniform", 1)])
def test_triangulate_is_conforming_positive_and_exact(dim, kind, level):
    cubes = diamesh.generate(dim, kind, level, seed=3)
    assert cubes.dtype == np.int64 and cubes.shape[1] == dim + 1
    mesh = diamesh.triangulate(cubes)
    report = mesh.check()
    assert report["conforming"] is None and report["orientation"] is None
    assert report["volume"] is None
    assert 1 <= report["shape_classes"] <= dim
    assert mesh.simplices.dtype == np.int32 and mesh.simplices.shape[1] == dim + 1
    assert mesh.vertices.dtype == np.uint32 and mesh.vertices.shape[1] == dim
    assert mesh.level.shape == (len(mesh),) and mesh.diamond_class.shape == (len(mesh),)
    assert mesh.diamond_class.max() < dim
    # Independently: every determinant positive, and the volumes sum to the
    # domain's: sum det / d! = 2^(grid d).
    det = signed_volumes(mesh)
    assert (det > 0).all()
    fact = float(np.prod(np.arange(1, dim + 1)))
    assert abs(det.sum() / fact / float(1 << (mesh.grid * dim)) - 1.0) < 1e-9
    # Theorem 5.1 on the balanced cubes: |C| d! <= |S| <= |C| 2^d d!.
    balanced = diamesh.balance(cubes)
    assert diamesh.is_balanced(balanced)
    assert len(balanced) * fact <= len(mesh) <= len(balanced) * fact * 2 ** dim
    assert mesh.points.min() == 0.0 and mesh.points.max() == 1.0


def test_level_is_the_simplex_size():
    # d! times the simplex's volume is side^d / 2^class, side = 2^(grid - level).
    mesh = diamesh.triangulate(diamesh.generate(3, "random", 5, seed=8))
    det = np.rint(signed_volumes(mesh)).astype(np.int64)
    side = 1 << (mesh.grid - mesh.level.astype(np.int64))
    assert (det << mesh.diamond_class.astype(np.int64) == side ** 3).all()


def test_arrays_own_the_library_buffers():
    mesh = diamesh.triangulate(diamesh.generate(3, "sphere", 4))
    for a in (mesh.vertices, mesh.simplices, mesh.level, mesh.diamond_class):
        assert a.flags.c_contiguous and not a.flags.writeable
        assert a.base is not None  # a view of the capsule, no copy
    with pytest.raises(ValueError):
        mesh.simplices[0, 0] = 1


@pytest.mark.parametrize("dim,level", [(2, 7), (3, 5), (4, 3), (5, 2)])
def test_encode_decode_round_trip(dim, level):
    mesh = diamesh.triangulate(diamesh.generate(dim, "random", level, seed=dim))
    data = mesh.encode()
    assert data[:8] == b"DIAMONDS"
    again = diamesh.decode(data)
    assert again.family == "sigma_h"
    assert len(again) == len(mesh) and len(again.vertices) == len(mesh.vertices)

    def keyed(m):
        return sorted(zip(map(tuple, np.sort(m.vertices[m.simplices].reshape(len(m), -1), axis=1)
                              .tolist()), m.level.tolist(), m.diamond_class.tolist()))
    assert keyed(again) == keyed(mesh)
    if dim == 3:
        assert len(data) < 2 * len(mesh)  # well under 2 bytes per tetrahedron


def test_finest_level_round_trip_in_every_dim():
    # A hierarchy over the finest vertex grid of each d, refined at a
    # finest-scale diamond in two opposite corners (with their closures).
    for dim in range(2, 7):
        grid = diamesh.max_level(dim) + 1
        h = diamesh.Hierarchy(dim, grid)
        far = (1 << grid) - 1
        assert h.refine([[1] * dim, [far] * dim]) > 2 * dim
        mesh = h.mesh()
        mesh.check()
        assert mesh.grid == grid and int(mesh.level.max()) == grid - 1
        assert (signed_volumes(mesh) > 0).all()
        again = diamesh.decode(mesh.encode())
        assert again.family == "sigma_d" and len(again) == len(mesh)
        assert np.array_equal(np.sort(again.level), np.sort(mesh.level))
    # Octrees and quadtrees down to their finest level.
    for dim in (2, 3):
        mesh = diamesh.triangulate(diamesh.generate(dim, "point", diamesh.max_level(dim)))
        mesh.check()
        assert int(mesh.level.max()) == diamesh.max_level(dim)
        assert len(diamesh.decode(mesh.encode())) == len(mesh)


def test_cubes_files_round_trip(tmp_path):
    cubes = diamesh.generate(3, "point", 5, seed=2)
    diamesh.write_cubes(tmp_path / "c.cubes", cubes)
    back = diamesh.read_cubes(tmp_path / "c.cubes")
    assert sorted(map(tuple, back.tolist())) == sorted(map(tuple, cubes.tolist()))


def test_written_files_open_in_vtk_and_meshio(tmp_path):
    meshio = pytest.importorskip("meshio")
    mesh = diamesh.triangulate(diamesh.generate(3, "sphere", 4))
    for name in ("m.vtu", "m-ascii.vtu", "m.simplices", "m.diamonds", "m.msh", "m.vtk"):
        path = tmp_path / name
        mesh.write(path, ascii="ascii" in name)
        assert path.stat().st_size > 0
    for name in ("m.vtu", "m-ascii.vtu"):
        m = meshio.read(tmp_path / name)
        assert len(m.cells_dict["tetra"]) == len(mesh)
        assert "level" in m.cell_data and "diamond_class" in m.cell_data
    assert len(diamesh.decode((tmp_path / "m.diamonds").read_bytes())) == len(mesh)
    m = meshio.read(tmp_path / "m.msh")
    assert len(m.cells_dict["tetra"]) == len(mesh)
    try:
        import vtk
        from vtk.util.numpy_support import vtk_to_numpy
    except ImportError:
        pytest.skip("VTK (python3-vtk9) is not installed: checked with meshio only")
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(tmp_path / "m.vtu"))
    reader.Update()
    grid = reader.GetOutput()
    integ = vtk.vtkIntegrateAttributes()
    integ.SetInputData(grid)
    integ.Update()
    assert abs(integ.GetOutput().GetCellData().GetArray("Volume").GetValue(0) - 1.0) < 1e-9
    assert vtk_to_numpy(grid.GetCellData().GetArray("level")).tolist() == mesh.level.tolist()


def test_to_meshio_keeps_cell_and_point_data():
    pytest.importorskip("meshio")
    mesh = diamesh.adaptive_mesh(sphere_volume(17), 0.05)
    m = mesh.to_meshio()
    assert len(m.cells[0].data) == len(mesh)
    assert np.array_equal(m.point_data["value"], mesh.values)


def sphere_volume(n, dim=3):
    axes = np.meshgrid(*[np.linspace(0, 1, n)] * dim, indexing="ij")
    return np.sqrt(sum((a - 0.5) ** 2 for a in axes)).astype(np.float32)


@pytest.mark.parametrize("method", ["sigma_h", "sigma_d", "sigma_p"])
def test_adaptive_mesh_and_watertight_isosurface(method):
    volume = sphere_volume(33)
    mesh = diamesh.adaptive_mesh(volume, 0.01, relative=True, method=method)
    mesh.check()
    assert mesh.values.shape == (len(mesh.vertices),)
    # The values are the volume's samples at the vertices.
    n = mesh.vertices.astype(np.int64) * 32 // (1 << mesh.grid)
    on_samples = ((mesh.vertices.astype(np.int64) * 32) % (1 << mesh.grid) == 0).all(axis=1)
    x, y, z = n[on_samples].T
    assert np.allclose(mesh.values[on_samples], volume[z, y, x])
    points, triangles = diamesh.isosurface(mesh, mesh.values, 0.3)
    assert triangles.shape[1] == 3 and len(triangles) > 100
    r = np.linalg.norm(points - 0.5, axis=1)
    assert np.abs(r - 0.3).max() < 0.05


def test_hierarchy_refine_coarsen_and_error():
    h = diamesh.Hierarchy(3, 5)
    assert h.num_refined == 0
    refined = h.refine([[8, 8, 8]])
    assert refined >= 1 and h.num_refined == refined
    mesh = h.mesh()
    mesh.check()
    assert mesh.family == "sigma_d"
    assert len(diamesh.decode(h.encode())) == len(mesh)
    added = h.refine_to_error(sphere_volume(17), 0.02)
    assert added > 0
    h.mesh().check()
    with pytest.raises(diamesh.FailedPreconditionError):
        h.coarsen([[16, 16, 16]])  # the root has refined children


def test_table1_report():
    report = diamesh.table1(sphere_volume(17), error=0.05)
    assert report["pass"] is True
    assert [r["mesh"] for r in report["rows"]][:2] == ["C", "sigma_h"]
    assert all(c["pass"] for c in report["checks"])


def test_help_and_version():
    assert diamesh.__version__.count(".") == 2
    for f in (diamesh.triangulate, diamesh.generate, diamesh.Mesh.write, diamesh.Client.extract,
              diamesh.adaptive_mesh, diamesh.Hierarchy.refine):
        assert f.__doc__ and len(f.__doc__) > 40, f
    stubs = os.path.join(os.path.dirname(diamesh.__file__), "__init__.pyi")
    assert os.path.exists(stubs)

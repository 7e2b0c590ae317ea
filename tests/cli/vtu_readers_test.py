"""The .vtu files diamesh writes, read back by their consumers' own readers.

VTK's XML reader (what ParaView uses) and meshio read each file, in each
encoding (zlib-compressed binary, the default, and --ascii). Through
VTK's vtkIntegrateAttributes (ParaView's Integrate Variables) the total
volume of a 3D mesh must be 1, which it is only when no tetrahedron is
inverted; every cell's signed volume (area in 2D) must be positive. The
cell data (level, diamond_class; point data value for table1's meshes)
must reach both readers, and table1's cube mesh C must be hexahedra (or
quads) that meshio keeps.

  vtu_readers_test.py DIAMESH_BINARY WORK_DIR

Exits 77 (ctest's skip code) when VTK is not installed (python3-vtk9).
"""
import os
import subprocess
import sys

try:
    import numpy as np
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
except ImportError as e:  # pragma: no cover - depends on the machine
    print(f"SKIPPED: VTK or numpy is not installed ({e}); apt-get install python3-vtk9")
    sys.exit(77)

try:
    import meshio
except ImportError:
    meshio = None


def run(*args):
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)


def signed_measures(points, cells):
    """det(v1 - v0, ..., vd - v0) / d! per cell, in the cells' own dimension."""
    d = cells.shape[1] - 1
    p = points[:, :d]
    edges = np.stack([p[cells[:, j]] - p[cells[:, 0]] for j in range(1, d + 1)], axis=1)
    return np.linalg.det(edges) / (2.0 if d == 2 else 6.0)


def read_vtk(path):
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    return reader.GetOutput()


def check_vtk(path, dim, cell_arrays=("level", "diamond_class"), point_arrays=()):
    grid = read_vtk(path)
    n = grid.GetNumberOfCells()
    assert n > 0, f"{path}: VTK read no cells"
    for name in cell_arrays:
        a = grid.GetCellData().GetArray(name)
        assert a is not None and a.GetNumberOfTuples() == n, f"{path}: no cell data {name}"
    for name in point_arrays:
        a = grid.GetPointData().GetArray(name)
        assert a is not None and a.GetNumberOfTuples() == grid.GetNumberOfPoints(), \
            f"{path}: no point data {name}"
    types = {grid.GetCellType(i) for i in range(n)}
    want = vtk.VTK_TETRA if dim == 3 else vtk.VTK_TRIANGLE
    assert types == {want}, f"{path}: cell types {types}, expected {want}"
    points = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64)
    conn = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).reshape(n, dim + 1)
    measures = signed_measures(points, conn)
    bad = int(np.sum(measures <= 0))
    assert bad == 0, f"{path}: {bad} of {n} cells are not positively oriented (VTK)"
    if dim == 3:
        integ = vtk.vtkIntegrateAttributes()
        integ.SetInputData(grid)
        integ.Update()
        volume = integ.GetOutput().GetCellData().GetArray("Volume").GetValue(0)
        assert abs(volume - 1.0) < 1e-9, f"{path}: Integrate Variables gives volume {volume}"
    total = float(np.sum(measures))
    assert abs(total - 1.0) < 1e-9, f"{path}: signed measure {total}, not 1"
    return n


def cell_labels(path):
    """Sorted (centroid, level, diamond_class) of every cell, as VTK reads them."""
    grid = read_vtk(path)
    n = grid.GetNumberOfCells()
    points = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64)
    conn = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).reshape(n, -1)
    centroids = np.round(points[conn].mean(axis=1) * 2**20).astype(np.int64)
    level = vtk_to_numpy(grid.GetCellData().GetArray("level"))
    cls = vtk_to_numpy(grid.GetCellData().GetArray("diamond_class"))
    return sorted(zip(map(tuple, centroids.tolist()), level.tolist(), cls.tolist()))


def check_meshio(path, dim, expected_cells, cell_arrays=("level", "diamond_class")):
    if meshio is None:
        print(f"meshio not installed: {path} checked with VTK only")
        return
    m = meshio.read(path)
    kind = "tetra" if dim == 3 else "triangle"
    blocks = [c.data for c in m.cells if c.type == kind]
    assert blocks, f"{path}: meshio found no {kind} cells"
    cells = np.concatenate(blocks)
    assert len(cells) == expected_cells, f"{path}: meshio read {len(cells)} cells"
    for name in cell_arrays:
        assert name in m.cell_data, f"{path}: meshio sees no cell data {name}"
        assert sum(len(b) for b in m.cell_data[name]) == expected_cells
    measures = signed_measures(np.asarray(m.points, dtype=np.float64), cells)
    assert np.all(measures > 0), f"{path}: meshio sees inverted cells"
    assert abs(float(np.sum(measures)) - 1.0) < 1e-9


def main():
    diamesh, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)
    checked = 0
    for dim, kind, level in [(3, "sphere", 4), (3, "random", 4), (2, "random", 6), (2, "point", 7)]:
        base = os.path.join(work, f"{kind}{dim}")
        run(diamesh, "generate", "--dim", str(dim), "--kind", kind, "--level", str(level),
            "--seed", "3", "--out", base + ".cubes")
        run(diamesh, "triangulate", "--in", base + ".cubes", "--out", base + ".simplices",
            "--vtu", base + ".vtu")
        # The format by the extension of --out; ASCII on request.
        run(diamesh, "triangulate", "--in", base + ".cubes", "--out", base + "-out.vtu")
        run(diamesh, "triangulate", "--in", base + ".cubes", "--out", base + "-ascii.vtu",
            "--ascii")
        run(diamesh, "encode", "--in", base + ".cubes", "--out", base + ".diamonds")
        run(diamesh, "decode", "--in", base + ".diamonds", "--out", base + "-decoded.simplices",
            "--vtu", base + "-decoded.vtu")
        sizes = {}
        for path in (base + ".vtu", base + "-out.vtu", base + "-ascii.vtu",
                     base + "-decoded.vtu"):
            n = check_vtk(path, dim)
            check_meshio(path, dim, n)
            sizes[path] = (n, os.path.getsize(path))
            checked += 1
            print(f"ok: {path}: {n} cells, all positive, total volume 1")
        # Decoded from diamonds, each cell keeps the level and class the
        # triangulation gave it.
        assert cell_labels(base + ".vtu") == cell_labels(base + "-decoded.vtu"), base
        assert sizes[base + ".vtu"] == sizes[base + "-out.vtu"]
        assert sizes[base + ".vtu"][1] < sizes[base + "-ascii.vtu"][1]
        with open(base + "-out.vtu", "rb") as f:
            assert b'compressor="vtkZLibDataCompressor"' in f.read(2000)
    # d > 3 through exact slices: a 4D mesh cut at t = 0.37, a .pvd series
    # of 4 frames over t, and a 5D mesh cut twice. Each slice of the unit
    # cube has volume 1, every cell positive, the parent's cell data.
    import xml.etree.ElementTree as ET
    for dim, level, slices in [(4, 3, ["t=0.37"]), (5, 2, ["5=0.5", "t=0.3"])]:
        base = os.path.join(work, f"point{dim}")
        run(diamesh, "generate", "--dim", str(dim), "--kind", "point", "--level", str(level),
            "--out", base + ".cubes")
        args = [a for s in slices for a in ("--slice", s)]
        run(diamesh, "triangulate", "--in", base + ".cubes", "--out", base + "-slice.vtu", *args)
        n = check_vtk(base + "-slice.vtu", 3)
        check_meshio(base + "-slice.vtu", 3, n)
        checked += 1
        print(f"ok: {base}-slice.vtu: {dim}D cut by {' '.join(slices)}: {n} tetrahedra, volume 1")
    base = os.path.join(work, "point4")
    run(diamesh, "triangulate", "--in", base + ".cubes", "--out", base + ".pvd",
        "--series", "t=4")
    sets = ET.parse(base + ".pvd").getroot().find("Collection").findall("DataSet")
    assert [float(d.get("timestep")) for d in sets] == [0, 1 / 3, 2 / 3, 1], sets
    for d in sets:
        frame = os.path.join(work, d.get("file"))
        n = check_vtk(frame, 3)
        check_meshio(frame, 3, n)
        checked += 1
    print(f"ok: {base}.pvd: {len(sets)} frames over t, each volume 1")
    # table1's meshes: C as hexahedra (meshio keeps them; it drops voxels),
    # the others as tetrahedra, each with its point data "value".
    prefix = os.path.join(work, "t1")
    run(diamesh, "table1", "--synthetic", "sphere", "--level", "4", "--error", "0.05",
        "--relative", "--vtu-prefix", prefix)
    grid = read_vtk(prefix + "_C.vtu")
    n = grid.GetNumberOfCells()
    assert n > 0 and {grid.GetCellType(i) for i in range(n)} == {vtk.VTK_HEXAHEDRON}
    assert grid.GetPointData().GetArray("value") is not None
    cells = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).reshape(n, 8)
    points = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64)
    # Going round the bottom face, then the top one: the hexahedron's
    # volume by its diagonals' box is positive for every cell.
    lo, hi = points[cells[:, 0]], points[cells[:, 6]]
    assert np.all(hi > lo), f"{prefix}_C.vtu: corners not in VTK_HEXAHEDRON order"
    total = float(np.sum(np.prod(hi - lo, axis=1)))
    assert abs(total - 1.0) < 1e-9, f"{prefix}_C.vtu: the hexahedra cover {total}, not 1"
    if meshio is not None:
        m = meshio.read(prefix + "_C.vtu")
        assert sum(len(c.data) for c in m.cells if c.type == "hexahedron") == n
        assert "value" in m.point_data
    checked += 1
    hexahedra = n
    for key in ("sigma_h", "sigma_d"):
        path = prefix + "_" + key + ".vtu"
        n = check_vtk(path, 3, ("level",), ("value",))
        check_meshio(path, 3, n, ("level",))
        checked += 1
    print(f"ok: table1's C.vtu as {hexahedra} hexahedra, and its simplicial meshes")
    print(f"{checked} passed, 0 failed")


if __name__ == "__main__":
    main()

"""The .vtu files diamesh writes, read back by their consumers' own readers.

VTK's XML reader (what ParaView uses) and meshio read each file. Through
VTK's vtkIntegrateAttributes (ParaView's Integrate Variables) the total
volume of a 3D mesh must be 1, which it is only when no tetrahedron is
inverted; every cell's signed volume (area in 2D) must be positive.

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


def check_vtk(path, dim):
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    grid = reader.GetOutput()
    n = grid.GetNumberOfCells()
    assert n > 0, f"{path}: VTK read no cells"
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


def check_meshio(path, dim, expected_cells):
    if meshio is None:
        print(f"meshio not installed: {path} checked with VTK only")
        return
    m = meshio.read(path)
    kind = "tetra" if dim == 3 else "triangle"
    blocks = [c.data for c in m.cells if c.type == kind]
    assert blocks, f"{path}: meshio found no {kind} cells"
    cells = np.concatenate(blocks)
    assert len(cells) == expected_cells, f"{path}: meshio read {len(cells)} cells"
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
        run(diamesh, "encode", "--in", base + ".cubes", "--out", base + ".diamonds")
        run(diamesh, "decode", "--in", base + ".diamonds", "--out", base + "-decoded.simplices",
            "--vtu", base + "-decoded.vtu")
        for path in (base + ".vtu", base + "-decoded.vtu"):
            n = check_vtk(path, dim)
            check_meshio(path, dim, n)
            checked += 1
            print(f"ok: {path}: {n} cells, all positive, total volume 1")
    print(f"{checked} passed, 0 failed")


if __name__ == "__main__":
    main()

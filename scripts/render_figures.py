#!/usr/bin/python3
"""Offscreen PNG pictures of a `diamesh table1` run, in the style of Figure 8
of Weiss & De Floriani (IMR 2010): the meshes coloured by level, and the
isosurface.

Input: the files that

    diamesh table1 ... --vtu-prefix P --iso V --surface-prefix S

writes: P_C.vtu, P_sigma_h.vtu, P_sigma_p.vtu (3D), P_sigma_d.vtu (point data
"value", cell data "level") and S_C.ply, S_sigma_h.ply, ... (isosurfaces).

Output (OUT is --out-prefix, e.g. docs/figures/fuel):
    OUT_slice_<mesh>.png   a planar slice of each mesh, cells coloured by level,
                           cell edges drawn, the isocontour in black
    OUT_cells_<mesh>.png   (with --all) the cells that straddle the isovalue,
                           coloured by level
    OUT_isosurface.png     the isosurface of Sigma_h (Figure 8d)
    OUT_cracks.png         the surface extracted cell by cell from the octree C,
                           its open (crack) edges in red
    OUT_figure8.png        (a) C, (b) Sigma_h, (c) Sigma_d: the cells that
                           straddle the isovalue, coloured by level; (d) the
                           isosurface

Needs Debian's python3-vtk9 (run with /usr/bin/python3). VTK renders offscreen
(SetOffScreenRendering); a build that needs an X display anyway is re-run
under xvfb-run (package xvfb) when DISPLAY is unset.

    /usr/bin/python3 scripts/render_figures.py --vtu-prefix out/fuel \\
        --surface-prefix out/fuel --iso 30 --out-prefix docs/figures/fuel
"""

import argparse
import os
import shutil
import sys

MESHES = [("C", "C (octree)"), ("sigma_h", "Sigma_h (Algorithm 2)"),
          ("sigma_h_centres", "Sigma_h' (every centre)"),
          ("sigma_p", "Sigma_p (Plantinga-Vegter)"), ("sigma_d", "Sigma_d (diamonds)")]


def reexec_under_xvfb():
    if os.environ.get("DISPLAY") or os.environ.get("DIAMESH_NO_XVFB"):
        return
    xvfb = shutil.which("xvfb-run")
    if not xvfb:
        return  # try offscreen anyway (EGL/OSMesa builds need no display)
    os.environ["DIAMESH_NO_XVFB"] = "1"
    os.execv(xvfb, [xvfb, "-a", "-s", "-screen 0 1280x1024x24", sys.executable] + sys.argv)


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--vtu-prefix", required=True)
    p.add_argument("--surface-prefix", default="")
    p.add_argument("--iso", type=float, default=None,
                   help="isovalue (for the cells near the surface and the slice contour)")
    p.add_argument("--out-prefix", required=True)
    p.add_argument("--slice-axis", choices="xyz", default="z")
    p.add_argument("--slice-pos", type=float, default=0.5 + 1.0 / 1024,
                   help="in [0,1]; off the grid planes by default")
    p.add_argument("--size", type=int, default=560, help="picture side in pixels")
    p.add_argument("--azimuth", type=float, default=35.0)
    p.add_argument("--elevation", type=float, default=25.0)
    p.add_argument("--all", action="store_true",
                   help="also one OUT_cells_<mesh>.png per mesh (otherwise only in Figure 8)")
    return p.parse_args()


def main():
    reexec_under_xvfb()
    import vtk  # noqa: E402  (after the re-exec)

    args = parse_args()
    out_dir = os.path.dirname(args.out_prefix)
    if out_dir:
        os.makedirs(out_dir, exist_ok=True)

    def read_vtu(path):
        r = vtk.vtkXMLUnstructuredGridReader()
        r.SetFileName(path)
        r.Update()
        return r.GetOutput()

    def read_ply(path):
        r = vtk.vtkPLYReader()
        r.SetFileName(path)
        r.Update()
        return r.GetOutput()

    grids = {}
    for key, _ in MESHES:
        path = f"{args.vtu_prefix}_{key}.vtu"
        if os.path.exists(path):
            grids[key] = read_vtu(path)
    if "C" not in grids or "sigma_h" not in grids:
        sys.exit(f"render_figures: {args.vtu_prefix}_C.vtu and _sigma_h.vtu are needed")
    surfaces = {}
    if args.surface_prefix:
        for key, _ in MESHES:
            path = f"{args.surface_prefix}_{key}.ply"
            if os.path.exists(path):
                surfaces[key] = read_ply(path)

    levels = [int(v) for g in grids.values()
              for v in g.GetCellData().GetArray("level").GetRange()]
    lo, hi = min(levels), max(levels)

    def level_lut():
        lut = vtk.vtkLookupTable()
        n = hi - lo + 1
        lut.SetNumberOfTableValues(n)
        lut.SetTableRange(lo - 0.5, hi + 0.5)
        # Coarse = blue, fine = red, as discrete bands.
        ctf = vtk.vtkColorTransferFunction()
        ctf.AddRGBPoint(0.0, 0.23, 0.30, 0.75)
        ctf.AddRGBPoint(0.5, 0.87, 0.87, 0.87)
        ctf.AddRGBPoint(1.0, 0.71, 0.02, 0.15)
        for i in range(n):
            r, g, b = ctf.GetColor(i / max(n - 1, 1))
            lut.SetTableValue(i, r, g, b, 1.0)
        lut.Build()
        return lut

    def scalar_bar(lut):
        bar = vtk.vtkScalarBarActor()
        bar.SetLookupTable(lut)
        bar.SetTitle("level")
        bar.SetNumberOfLabels(hi - lo + 1)
        bar.SetLabelFormat("%.0f")
        bar.SetWidth(0.08)
        bar.SetHeight(0.45)
        bar.SetPosition(0.9, 0.05)
        bar.UnconstrainedFontSizeOn()
        for t in (bar.GetTitleTextProperty(), bar.GetLabelTextProperty()):
            t.SetColor(0, 0, 0)
            t.SetFontSize(12)
            t.ItalicOff()
            t.ShadowOff()
        return bar

    def caption(text, size=16):
        a = vtk.vtkTextActor()
        a.SetInput(text)
        a.GetTextProperty().SetColor(0, 0, 0)
        a.GetTextProperty().SetFontSize(size)
        a.SetPosition(8, 8)
        return a

    def level_actor(dataset, edges=True, edge_width=1.0):
        m = vtk.vtkDataSetMapper()
        m.SetInputData(dataset)
        m.SetScalarModeToUseCellFieldData()
        m.SelectColorArray("level")
        m.SetLookupTable(level_lut())
        m.UseLookupTableScalarRangeOn()
        m.SetColorModeToMapScalars()  # level is UInt8: map it, not a colour
        m.ScalarVisibilityOn()
        a = vtk.vtkActor()
        a.SetMapper(m)
        p = a.GetProperty()
        if edges:
            p.EdgeVisibilityOn()
            p.SetEdgeColor(0.15, 0.15, 0.15)
            p.SetLineWidth(edge_width)
        return a

    def new_renderer(viewport=(0, 0, 1, 1)):
        r = vtk.vtkRenderer()
        r.SetBackground(1, 1, 1)
        r.SetViewport(*viewport)
        return r

    def save(renderers, path, width, height):
        win = vtk.vtkRenderWindow()
        win.SetOffScreenRendering(1)
        win.SetSize(width, height)
        for r in renderers:
            win.AddRenderer(r)
        win.Render()
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(win)
        grab.ReadFrontBufferOff()
        grab.Update()
        w = vtk.vtkPNGWriter()
        w.SetCompressionLevel(9)
        w.SetFileName(path)
        w.SetInputConnection(grab.GetOutputPort())
        w.Write()
        win.Finalize()
        print(f"wrote {path} ({os.path.getsize(path)} bytes)")

    def view_3d(r, zoom=1.2):
        r.ResetCamera()
        cam = r.GetActiveCamera()
        cam.Azimuth(args.azimuth)
        cam.Elevation(args.elevation)
        cam.OrthogonalizeViewUp()
        r.ResetCamera()
        cam.Zoom(zoom)

    axis = "xyz".index(args.slice_axis)

    def view_slice(r):
        cam = r.GetActiveCamera()
        pos = [0.5, 0.5, 0.5]
        pos[axis] += 3.0
        cam.SetFocalPoint(0.5, 0.5, 0.5)
        cam.SetPosition(*pos)
        cam.SetViewUp(*((0, 0, 1) if axis != 2 else (0, 1, 0)))
        cam.ParallelProjectionOn()
        r.ResetCamera()
        cam.SetParallelScale(0.56)

    plane = vtk.vtkPlane()
    origin = [0.5, 0.5, 0.5]
    origin[axis] = args.slice_pos
    normal = [0, 0, 0]
    normal[axis] = 1
    plane.SetOrigin(*origin)
    plane.SetNormal(*normal)

    def slice_of(dataset):
        cut = vtk.vtkCutter()
        cut.SetCutFunction(plane)
        cut.SetInputData(dataset)
        cut.GenerateTrianglesOff()
        cut.Update()
        return cut.GetOutput()

    def contour_actor():
        src = surfaces.get("sigma_h")
        if src is None:
            return None
        line = slice_of(src)
        m = vtk.vtkPolyDataMapper()
        m.SetInputData(line)
        m.ScalarVisibilityOff()
        a = vtk.vtkActor()
        a.SetMapper(m)
        a.GetProperty().SetColor(0, 0, 0)
        a.GetProperty().SetLineWidth(2.5)
        # In front of the slice polygons.
        a.SetPosition(*[0.002 if k == axis else 0 for k in range(3)])
        return a

    def cells_near_iso(grid):
        """The cells whose vertex values straddle the isovalue."""
        values = grid.GetPointData().GetArray("value")
        ids = vtk.vtkIdList()
        keep = vtk.vtkIdList()
        for c in range(grid.GetNumberOfCells()):
            grid.GetCellPoints(c, ids)
            below = above = False
            for j in range(ids.GetNumberOfIds()):
                if values.GetValue(ids.GetId(j)) >= args.iso:
                    above = True
                else:
                    below = True
            if below and above:
                keep.InsertNextId(c)
        ex = vtk.vtkExtractCells()
        ex.SetInputData(grid)
        ex.SetCellList(keep)
        ex.Update()
        return ex.GetOutput(), keep.GetNumberOfIds()

    written = []
    label = dict(MESHES)
    # Slices.
    margin = 1.2  # the window is this much wider than tall: the level bar sits right
    for key, grid in grids.items():
        r = new_renderer((0, 0, 1 / margin, 1))
        s = slice_of(grid)
        r.AddActor(level_actor(s))
        ca = contour_actor()
        if ca is not None:
            r.AddActor(ca)
        r.AddActor2D(caption(f"{label[key]}: slice {args.slice_axis} = {args.slice_pos:.3f}"))
        view_slice(r)
        side = new_renderer((1 / margin, 0, 1, 1))
        bar = scalar_bar(level_lut())
        bar.SetPosition(0.15, 0.25)
        bar.SetWidth(0.5)
        bar.SetHeight(0.5)
        side.AddActor2D(bar)
        path = f"{args.out_prefix}_slice_{key}.png"
        save([r, side], path, int(args.size * margin), args.size)
        written.append(path)

    # Cells near the isosurface, the isosurface, the cracks, Figure 8.
    panels = {}
    if args.iso is not None:
        for key, grid in grids.items():
            near, n = cells_near_iso(grid)
            surf = vtk.vtkGeometryFilter()
            surf.SetInputData(near)
            surf.Update()
            panels[key] = (surf.GetOutput(), n)
            if not args.all:
                continue
            r = new_renderer()
            r.AddActor(level_actor(surf.GetOutput(), edge_width=0.6))
            r.AddActor2D(scalar_bar(level_lut()))
            noun = "cubes" if key == "C" else "tetrahedra"
            r.AddActor2D(caption(f"{label[key]}: {n} {noun} crossing iso {args.iso:g}"))
            view_3d(r)
            path = f"{args.out_prefix}_cells_{key}.png"
            save([r], path, args.size, args.size)
            written.append(path)

    def surface_actor(poly, colour=(0.85, 0.75, 0.45)):
        normals = vtk.vtkPolyDataNormals()
        normals.SetInputData(poly)
        normals.SplittingOff()
        normals.ConsistencyOn()
        normals.Update()
        m = vtk.vtkPolyDataMapper()
        m.SetInputConnection(normals.GetOutputPort())
        m.ScalarVisibilityOff()
        a = vtk.vtkActor()
        a.SetMapper(m)
        a.GetProperty().SetColor(*colour)
        a.GetProperty().SetSpecular(0.2)
        return a

    iso_renderer = None
    if "sigma_h" in surfaces:
        poly = surfaces["sigma_h"]
        r = new_renderer()
        r.AddActor(surface_actor(poly))
        r.AddActor2D(caption(f"isosurface {args.iso:g} on Sigma_h: "
                             f"{poly.GetNumberOfCells()} triangles, watertight"))
        view_3d(r)
        path = f"{args.out_prefix}_isosurface.png"
        save([r], path, args.size, args.size)
        written.append(path)
    if "C" in surfaces:
        poly = surfaces["C"]
        fe = vtk.vtkFeatureEdges()
        fe.SetInputData(poly)
        fe.BoundaryEdgesOn()
        fe.FeatureEdgesOff()
        fe.NonManifoldEdgesOff()
        fe.ManifoldEdgesOff()
        fe.Update()
        # Boundary edges on the domain's faces are not cracks.
        cracks = fe.GetOutput()
        inner = vtk.vtkIdList()
        pts = cracks.GetPoints()
        tol = 1e-9
        for c in range(cracks.GetNumberOfCells()):
            cell = cracks.GetCell(c)
            p0 = pts.GetPoint(cell.GetPointId(0))
            p1 = pts.GetPoint(cell.GetPointId(1))
            on_boundary = any((abs(p0[k]) < tol and abs(p1[k]) < tol) or
                              (abs(p0[k] - 1) < tol and abs(p1[k] - 1) < tol) for k in range(3))
            if not on_boundary:
                inner.InsertNextId(c)
        ex = vtk.vtkExtractCells()
        ex.SetInputData(cracks)
        ex.SetCellList(inner)
        ex.Update()
        cm = vtk.vtkDataSetMapper()
        cm.SetInputData(ex.GetOutput())
        cm.ScalarVisibilityOff()
        ca = vtk.vtkActor()
        ca.SetMapper(cm)
        ca.GetProperty().SetColor(0.9, 0.0, 0.0)
        ca.GetProperty().SetLineWidth(2.5)
        r = new_renderer()
        r.AddActor(surface_actor(poly, (0.75, 0.78, 0.85)))
        r.AddActor(ca)
        r.AddActor2D(caption(f"cell-by-cell on the octree C: "
                             f"{inner.GetNumberOfIds()} crack edges (red)"))
        view_3d(r)
        path = f"{args.out_prefix}_cracks.png"
        save([r], path, args.size, args.size)
        written.append(path)

    if panels and "sigma_d" in panels and "sigma_h" in surfaces:
        half = min(args.size, 380)
        rs = []
        for i, (key, tag) in enumerate([("C", "(a) C"), ("sigma_h", "(b) Sigma_h"),
                                        ("sigma_d", "(c) Sigma_d")]):
            x0, y0 = (i % 2) * 0.5, 0.5 - (i // 2) * 0.5
            r = new_renderer((x0, y0, x0 + 0.5, y0 + 0.5))
            r.AddActor(level_actor(panels[key][0], edge_width=0.5))
            r.AddActor2D(caption(tag, 18))
            if key == "sigma_d":
                r.AddActor2D(scalar_bar(level_lut()))
            view_3d(r, 1.3)
            rs.append(r)
        r = new_renderer((0.5, 0.0, 1.0, 0.5))
        r.AddActor(surface_actor(surfaces["sigma_h"]))
        r.AddActor2D(caption("(d) isosurface", 18))
        view_3d(r, 1.3)
        rs.append(r)
        path = f"{args.out_prefix}_figure8.png"
        save(rs, path, 2 * half, 2 * half)
        written.append(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())

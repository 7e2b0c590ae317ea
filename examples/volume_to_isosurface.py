"""A volume to an adaptive mesh and a crack-free isosurface, with numpy.

    python3 examples/volume_to_isosurface.py [OUT_DIR] [--small]

Reads the fuel volume (64^3 uint8) from ../shared/data when it is there,
and otherwise makes a synthetic one (two blobs). The adaptive mesh Sigma_h
follows the interpolation error (1% of the range); its isosurface at the
middle of the range is watertight (diamesh checks it), because the mesh is
conforming. Writes OUT_DIR/volume.vtu (the mesh with the field), .ply (the
surface) and .png (the surface rendered with matplotlib).
"""
import os
import sys

import numpy as np

import diamesh

HERE = os.path.dirname(os.path.abspath(__file__))
FUEL = os.path.join(HERE, "..", "..", "shared", "data", "fuel_64x64x64_uint8.raw")


def load_volume(small):
    if os.path.exists(FUEL) and not small:
        print(f"volume: fuel, {FUEL}")
        # x varies fastest: reshape to (z, y, x), diamesh's volume[..., j, i].
        return np.fromfile(FUEL, dtype=np.uint8).reshape(64, 64, 64).astype(np.float32)
    n = 17 if small else 65
    print(f"volume: synthetic, two blobs on {n}^3 samples"
          + ("" if small else " (../shared/data/fuel not found)"))
    z, y, x = np.meshgrid(*[np.linspace(0, 1, n)] * 3, indexing="ij")
    blob = lambda cx, cy, cz: np.exp(-((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2) / 0.02)
    return (blob(0.35, 0.4, 0.5) + blob(0.65, 0.6, 0.5)).astype(np.float32)


def write_ply(path, points, triangles):
    with open(path, "w") as f:
        f.write(f"ply\nformat ascii 1.0\nelement vertex {len(points)}\n"
                "property float x\nproperty float y\nproperty float z\n"
                f"element face {len(triangles)}\nproperty list uchar int vertex_indices\n"
                "end_header\n")
        np.savetxt(f, points, fmt="%.6f")
        np.savetxt(f, np.hstack([np.full((len(triangles), 1), 3), triangles]), fmt="%d")


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    small = "--small" in sys.argv
    out = args[0] if args else "."
    os.makedirs(out, exist_ok=True)
    volume = load_volume(small)
    mesh = diamesh.adaptive_mesh(volume, 0.01, relative=True)
    report = mesh.check()
    print(f"mesh: {len(mesh)} tetrahedra, {len(mesh.vertices)} vertices, "
          f"{report['shape_classes']} shape classes; conforming, positive, volume 1")
    iso = float(volume.min() + volume.max()) / 2
    points, triangles = diamesh.isosurface(mesh, mesh.values, iso)  # raises unless watertight
    print(f"isosurface at {iso:g}: {len(triangles)} triangles, watertight")
    mesh.write(os.path.join(out, "volume.vtu"))
    write_ply(os.path.join(out, "volume.ply"), points, triangles)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    ax.add_collection3d(Poly3DCollection(points[triangles], facecolor="#6a9fd4",
                                         edgecolor="#2b4d70", linewidths=0.1))
    ax.set(xlim=(0, 1), ylim=(0, 1), zlim=(0, 1), xlabel="x", ylabel="y", zlabel="z")
    fig.savefig(os.path.join(out, "volume.png"), dpi=100)
    print(f"wrote {out}/volume.vtu, volume.ply and volume.png")


if __name__ == "__main__":
    main()

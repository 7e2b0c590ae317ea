"""The offline API: numpy in, numpy out, the work in C++ without the GIL."""
import json
import os

import numpy as np

from . import _core
from .errors import InvalidArgumentError
from .mesh import Mesh

_INTEGER_KINDS = "iu"
# The library's limit on a volume (kMaxVolumeSamples), checked before any copy.
_MAX_SAMPLES = 1 << 28


def _integer_array(a, name, columns=None):
    """a as a C-contiguous int64 array, or InvalidArgumentError naming name."""
    arr = np.asarray(a)
    if arr.dtype == object or arr.dtype.kind not in _INTEGER_KINDS:
        raise InvalidArgumentError(
            f"{name}: expected an integer array, got dtype {arr.dtype}")
    if arr.ndim != 2 or (columns is not None and arr.shape[1] != columns):
        want = f"(n, {columns})" if columns is not None else "(n, d+1)"
        raise InvalidArgumentError(f"{name}: expected shape {want}, got {arr.shape}")
    if arr.dtype.kind == "u" and arr.size and arr.max() > np.iinfo(np.int64).max:
        raise InvalidArgumentError(f"{name}: a value does not fit in int64")
    return np.ascontiguousarray(arr, dtype=np.int64)


def _int(value, name, lo=-(1 << 31), hi=(1 << 31) - 1):
    """value as an int in [lo, hi], or InvalidArgumentError naming name."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidArgumentError(f"{name}: expected an integer, got {value!r}")
    if not lo <= int(value) <= hi:
        raise InvalidArgumentError(f"{name}: {value} is outside [{lo}, {hi}]")
    return int(value)


def _max_cells(value):
    """0 (the default: what fits in half the machine's memory) or the limit."""
    return 0 if value is None else _int(value, "max_cells", 1, (1 << 64) - 1)


def _float_volume(volume, name="volume"):
    """volume as a C-contiguous float32 array of 2 to 6 axes, all finite."""
    arr = np.asarray(volume)
    if arr.dtype == object or arr.dtype.kind not in "iuf":
        raise InvalidArgumentError(f"{name}: expected a numeric array, got dtype {arr.dtype}")
    if not 2 <= arr.ndim <= 6:
        raise InvalidArgumentError(f"{name}: {arr.ndim} axes; a volume has 2 to 6")
    if arr.size == 0:
        raise InvalidArgumentError(f"{name}: empty, shape {arr.shape}")
    if arr.size > _MAX_SAMPLES:
        raise InvalidArgumentError(
            f"{name}: {arr.size} samples, over the limit of 2^28 ({_MAX_SAMPLES}: 1 GiB "
            "as float32)")
    out = np.ascontiguousarray(arr, dtype=np.float32)
    if not np.isfinite(out).all():
        bad = np.argwhere(~np.isfinite(out))[0]
        raise InvalidArgumentError(
            f"{name}: sample {tuple(int(i) for i in bad)} is {out[tuple(bad)]}, not finite")
    return out


def generate(dim, kind="sphere", level=5, seed=1, max_cells=None):
    """An adaptive cube mesh (not balanced), as an (n, dim+1) int64 array of
    rows (level, position_1, ..., position_dim); cube (l, p) is the box
    prod_k [p_k, p_k + 1] / 2^l.

    kind: "uniform" (every cube at level), "sphere" (refined along the
    sphere |x - 0.5| = 0.375), "point" (towards one point, the worst case for
    balancing) or "random" (seeded). dim: 2 to 6; level: 0 to max_level(dim).
    max_cells: the most cubes to make; by default what fits in half the
    machine's memory. A mesh over it is refused (ResourceExhaustedError)
    before it is made, as on the command line.
    """
    return _core.generate(_int(dim, "dim"), str(kind), _int(level, "level"),
                          _int(seed, "seed", 0, (1 << 64) - 1), _max_cells(max_cells))


def balance(cubes, connect="edge", max_cells=None):
    """The coarsest refinement of cubes in which neighbours across a face,
    edge or vertex (connect: "face", "edge" or "vertex") differ by at most
    one level. cubes: an (n, d+1) integer array (see generate) that tiles
    [0,1]^d; InvalidArgumentError names the cube otherwise. max_cells: the
    most cubes the result may have (default: what fits in half the
    memory); the balancer stops before building more."""
    return _core.balance(_integer_array(cubes, "cubes"), str(connect), _max_cells(max_cells))


def is_balanced(cubes, connect="edge"):
    """Whether the cube mesh (which must tile [0,1]^d) is balanced across
    faces, edges or vertices."""
    return _core.is_balanced(_integer_array(cubes, "cubes"), str(connect))


def read_cubes(path):
    """A .cubes file (docs/formats.md) as an (n, d+1) int64 array, in Morton order."""
    return _core.read_cubes(os.fspath(path))


def write_cubes(path, cubes):
    """Writes an (n, d+1) integer array as a .cubes file."""
    _core.write_cubes(os.fspath(path), _integer_array(cubes, "cubes"))


def max_level(dim):
    """The finest cube level of dimension dim (64-bit Morton keys): 30, 19, 14, 10, 8."""
    return _core.max_level(_int(dim, "dim"))


def triangulate(cubes, balance=True, every_cube_centre=False, max_cells=None):
    """The bisection triangulation Sigma_h of a cube mesh (the paper's
    Algorithms 1-3): conforming, positively oriented, with level and
    diamond_class per simplex.

    cubes: an (n, d+1) integer array that tiles [0,1]^d. balance: edge-balance
    it first (the triangulation needs an edge-balanced mesh;
    InvalidArgumentError otherwise). every_cube_centre: also refine each
    cube's own centre (the variant whose counts match the paper's Table 1).
    max_cells: the most simplices (default: what fits in half the memory);
    a larger result is refused before it is built.
    """
    parts = _core.triangulate(_integer_array(cubes, "cubes"), bool(balance),
                              bool(every_cube_centre), _max_cells(max_cells))
    return Mesh(parts, "sigma_h")


def decode(data, max_cells=None):
    """The Mesh of a .diamonds file's bytes (Mesh.encode(), diamesh encode),
    with level and diamond_class. Checked: InvalidArgumentError names what is
    wrong (magic, checksum, truncation, records)."""
    if isinstance(data, (str, os.PathLike)):
        raise InvalidArgumentError(
            "decode: expected the file's bytes; use decode(open(path, 'rb').read())")
    parts, family = _core.decode(bytes(data), _max_cells(max_cells))
    return Mesh(parts, family)


def isosurface(mesh, values, iso, check=True):
    """The isosurface values = iso of a 2D or 3D mesh by marching simplices:
    (points (P, 3) float64 in [0,1]^3, cells (T, 3) int32 triangles, or (T, 2)
    segments in 2D). On diamesh's conforming meshes it is crack-free; with
    check, a surface that is not watertight raises. values: one finite value
    per vertex."""
    v = np.asarray(values)
    if v.ndim != 1 or len(v) != len(mesh.vertices):
        raise InvalidArgumentError(
            f"values: expected shape ({len(mesh.vertices)},), one per vertex, got {v.shape}")
    v = _float_volume(v.reshape(1, -1), "values").reshape(-1)
    return _core.isosurface(mesh.dim, mesh.grid, mesh.vertices, mesh.simplices, v,
                            float(iso), bool(check))


def adaptive_mesh(volume, error, relative=True, method="sigma_h", padding="clamp"):
    """An adaptive mesh of a sampled field (the paper's Section 6), with the
    field's values at its vertices (Mesh.values).

    volume: a numpy array of 2 to 6 axes, indexed volume[..., j, i] (x is the
    last axis, as numpy.fromfile(raw).reshape(nz, ny, nx) gives). It goes
    onto the smallest vertex grid (2^N + 1)^d that holds it, padded by
    padding ("clamp", "zero" or "min"). error: the interpolation error
    allowed; relative: as a fraction of the value range. method: "sigma_h"
    (cubes refined by error, balanced, triangulated), "sigma_d" (a hierarchy
    of diamonds refined by error) or "sigma_p" (3D, Plantinga & Vegter's
    triangulation of the same cubes, for comparison).
    """
    parts = _core.adaptive_mesh(_float_volume(volume), float(error), bool(relative),
                                str(method), str(padding))
    return Mesh(parts, "sigma_d" if method == "sigma_d" else "sigma_h")


def table1(volume, error=None, relative=True, target_cubes=None, iso=None, padding="clamp"):
    """The paper's Table 1 on a volume, as the dict `diamesh table1 --json`
    prints (rows, checks, stage times; docs/table1.md). Give error (relative
    or absolute) or target_cubes (epsilon searched so that |C| is within 1%)."""
    if (error is None) == (target_cubes is None):
        raise InvalidArgumentError("table1: give exactly one of error and target_cubes")
    text = _core.table1(_float_volume(volume),
                        None if error is None else float(error), bool(relative),
                        None if target_cubes is None else int(target_cubes),
                        None if iso is None else float(iso), str(padding))
    return json.loads(text)


class Hierarchy:
    """A hierarchy of diamonds over the vertex grid of level ``level``
    ((2^level + 1)^dim vertices), from the unrefined root; its mesh Sigma_d
    is conforming at every step.

    refine(centres) and coarsen(centres) take an (n, dim) integer array of
    diamond centres (grid points); refine adds the closure (the ancestors
    the diamond needs). refine_to_error(volume, error) refines every diamond
    whose interpolation error exceeds error, for a volume on the grid of
    level - 1 (or padded onto it).
    """

    def __init__(self, dim, level):
        self._h = _core.Hierarchy(_int(dim, "dim"), _int(level, "level"))

    @property
    def dim(self):
        return self._h.dim

    @property
    def level(self):
        return self._h.level

    @property
    def num_refined(self):
        """How many diamonds are refined."""
        return self._h.num_refined

    def __repr__(self):
        return f"<diamesh.Hierarchy dim={self.dim} level={self.level} refined={self.num_refined}>"

    def refine(self, centres):
        """Refines each diamond (a row of centres) after its unrefined
        ancestors; returns how many diamonds this refined in all."""
        return self._h.refine(_integer_array(np.atleast_2d(centres), "centres", self.dim))

    def coarsen(self, centres):
        """Undoes the refinement of each diamond in turn (FailedPreconditionError
        if one is not refined, or a child of it is)."""
        self._h.coarsen(_integer_array(np.atleast_2d(centres), "centres", self.dim))

    def refine_to_error(self, volume, error, relative=True, padding="clamp"):
        """Refines, with closure, every diamond whose interpolation error on
        volume exceeds error (relative: a fraction of the value range);
        returns how many diamonds this refined."""
        return self._h.refine_to_error(_float_volume(volume), float(error), bool(relative),
                                       str(padding))

    def mesh(self):
        """The current mesh Sigma_d, with level and diamond_class."""
        return Mesh(self._h.mesh(), "sigma_d")

    def encode(self):
        """The current mesh as .diamonds bytes (diamesh.decode reads them)."""
        return self._h.encode()

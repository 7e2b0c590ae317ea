"""Mesh: a conforming, positively oriented simplicial mesh on an integer grid."""
import os

import numpy as np

from . import _core
from .errors import InvalidArgumentError, PermissionDeniedError

# The formats diamesh writes itself; other extensions go to meshio.
_OWN_FORMATS = {".vtu": "vtu", ".simplices": "simplices"}


def _checked_int(value, name):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidArgumentError(f"{name}: expected an integer, got {value!r}")
    if not -(1 << 31) <= int(value) < (1 << 31):
        raise InvalidArgumentError(f"{name}: {value} is out of range")
    return int(value)


def _read_only(a):
    view = a.view()
    view.flags.writeable = False
    return view


def _checked_array(a, name, dtype, ndim):
    """a as a read-only C-contiguous array of dtype (None stays None): an
    integer array whose values fit dtype, with ndim axes."""
    if a is None:
        return None
    arr = np.asarray(a)
    if arr.dtype == object or arr.dtype.kind not in "iu":
        raise InvalidArgumentError(f"{name}: expected an integer array, got dtype {arr.dtype}")
    if arr.ndim != ndim:
        raise InvalidArgumentError(f"{name}: expected {ndim} axes, got shape {arr.shape}")
    info = np.iinfo(dtype)
    if arr.size and (arr.min() < info.min or arr.max() > info.max):
        raise InvalidArgumentError(f"{name}: values outside [{info.min}, {info.max}] ({dtype.__name__})")
    return _read_only(np.ascontiguousarray(arr, dtype=dtype))


class Mesh:
    """A simplicial mesh of [0,1]^d whose vertices lie on the grid of level ``grid``.

    Attributes (numpy arrays, read-only views of what the library made):

    - ``dim``: d, 2 to 6; ``grid``: K, vertex coordinates are integers in [0, 2^K].
    - ``vertices``: (V, d) uint32, the integer coordinates.
    - ``simplices``: (S, d+1) int32 vertex indices. Every simplex is positively
      oriented: det(v1 - v0, ..., vd - v0) > 0.
    - ``level``: (S,) uint8 or None, each simplex's level (that of its diamond's
      cube: the cubes of side 2^(scale+1)).
    - ``diamond_class``: (S,) uint8 or None, the class of each simplex's diamond.
    - ``values``: (V,) float32 or None, a scalar field at the vertices.
    - ``family``: "sigma_h" (a triangulation of cubes) or "sigma_d" (the mesh of
      a hierarchy of diamonds); it is written into ``encode()``'s bytes.
    - ``version``: the server's version for an extracted mesh, else None.
    """

    def __init__(self, parts, family="sigma_h", values=None, version=None):
        """A mesh from a dict of its arrays (dim, grid, vertices, simplices,
        and optionally level, diamond_class, values), as the library's calls
        make it. Given arrays are checked for dtype, range and shape and kept
        as read-only views (converted copies where the dtype differs); the
        indices are checked against the vertices when the mesh is used."""
        if family not in ("sigma_h", "sigma_d"):
            raise InvalidArgumentError(f"family: '{family}' is not sigma_h or sigma_d")
        self.dim = _checked_int(parts["dim"], "dim")
        self.grid = _checked_int(parts["grid"], "grid")
        self.vertices = _checked_array(parts["vertices"], "vertices", np.uint32, 2)
        self.simplices = _checked_array(parts["simplices"], "simplices", np.int32, 2)
        self.level = _checked_array(parts.get("level"), "level", np.uint8, 1)
        self.diamond_class = _checked_array(parts.get("diamond_class"), "diamond_class",
                                            np.uint8, 1)
        if values is None:
            values = parts.get("values")
        if values is not None:
            values = np.asarray(values)
            if values.dtype.kind not in "iuf" or values.shape != (len(self.vertices),):
                raise InvalidArgumentError(
                    f"values: expected ({len(self.vertices)},) numbers, one per vertex, "
                    f"got {values.dtype} {values.shape}")
            values = _read_only(np.ascontiguousarray(values, dtype=np.float32))
        self.values = values
        self.family = family
        self.version = version

    def __repr__(self):
        return (f"<diamesh.Mesh dim={self.dim} grid={self.grid} "
                f"vertices={len(self.vertices)} simplices={len(self.simplices)}>")

    def __len__(self):
        return len(self.simplices)

    @property
    def points(self):
        """(V, d) float64: the vertices in [0,1]^d (vertices / 2^grid)."""
        return self.vertices.astype(np.float64) / float(1 << self.grid)

    def _arrays(self):
        empty = np.zeros(0, np.uint8)
        return (self.dim, self.grid, self.vertices, self.simplices,
                self.level if self.level is not None else empty,
                self.diamond_class if self.diamond_class is not None else empty)

    def check(self, raise_on_failure=True):
        """Runs the validators: conformity (every interior facet in exactly two
        simplices), orientation (every det > 0), exact volume (the simplices'
        volumes sum to 1 in integer arithmetic); then counts the shape classes,
        the largest vertex valence and (with diamond classes) the diamonds.

        Returns a dict: ``conforming``, ``orientation``, ``volume`` (None when
        the check passed, else its message), ``shape_classes``,
        ``max_valence``, ``diamonds`` (-1 when not counted). With
        ``raise_on_failure`` (the default), a failed check raises
        InvalidArgumentError naming it instead.
        """
        report = _core.check(*self._arrays())
        failed = [f"{k}: {report[k]}" for k in ("conforming", "orientation", "volume")
                  if report[k] is not None]
        if failed and raise_on_failure:
            raise InvalidArgumentError("the mesh fails " + "; ".join(failed))
        return report

    def to_meshio(self):
        """A meshio.Mesh (dim 2 or 3): points in [0,1]^d, triangles or tetra,
        cell data level and diamond_class, point data value."""
        import meshio
        if self.dim not in (2, 3):
            raise InvalidArgumentError(
                f"to_meshio: a {self.dim}D mesh has no meshio cell type; cut it with "
                "diamesh's --slice (CLI) first")
        kind = "triangle" if self.dim == 2 else "tetra"
        cell_data = {}
        for name in ("level", "diamond_class"):
            a = getattr(self, name)
            if a is not None:
                cell_data[name] = [np.asarray(a)]
        point_data = {"value": np.asarray(self.values)} if self.values is not None else {}
        return meshio.Mesh(self.points, [(kind, np.asarray(self.simplices))],
                           cell_data=cell_data, point_data=point_data)

    def write(self, path, ascii=False):
        """Writes the mesh in the format of the path's extension: ``.vtu``
        (VTK XML, zlib-compressed binary, or text with ``ascii``; dim 2 or 3;
        cell data level and diamond_class, point data value), ``.simplices``
        (diamesh's text format), ``.diamonds`` (encode()), or any format meshio
        writes (dim 2 or 3)."""
        path = os.fspath(path)
        ext = os.path.splitext(path)[1].lower()
        if ext == ".diamonds":
            data = self.encode()
            try:
                with open(path, "wb") as f:
                    f.write(data)
            except OSError as e:
                raise PermissionDeniedError(f"{path}: cannot be written ({e.strerror})") from None
            return
        if ext in _OWN_FORMATS:
            values = None
            if self.values is not None:
                values = np.ascontiguousarray(self.values, dtype=np.float32)
            _core.write_mesh(path, _OWN_FORMATS[ext], *self._arrays(), values, bool(ascii))
            return
        if not ext:
            raise InvalidArgumentError(
                f"write: '{path}' has no extension; use .vtu, .simplices, .diamonds "
                "or one that meshio writes")
        meshio_mesh = self.to_meshio()
        import meshio
        try:
            meshio_mesh.write(path)
        except (KeyError, ValueError, meshio.ReadError, meshio.WriteError) as e:
            raise InvalidArgumentError(f"write: meshio cannot write '{path}': {e}") from None

    def encode(self):
        """The mesh as diamond records, serialized as a .diamonds file (bytes):
        one record per diamond, about 0.5 bytes per tetrahedron. Needs
        diamond_class (every mesh diamesh makes has it). diamesh.decode()
        reads it back."""
        if self.diamond_class is None:
            raise InvalidArgumentError("encode: the mesh has no diamond_class")
        return _core.encode(*self._arrays(), self.family)

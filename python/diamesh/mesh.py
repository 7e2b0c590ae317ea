"""Mesh: a conforming, positively oriented simplicial mesh on an integer grid."""
import os

import numpy as np

from . import _core
from .errors import InvalidArgumentError

# The formats diamesh writes itself; other extensions go to meshio.
_OWN_FORMATS = {".vtu": "vtu", ".simplices": "simplices"}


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
        self.dim = int(parts["dim"])
        self.grid = int(parts["grid"])
        self.vertices = parts["vertices"]
        self.simplices = parts["simplices"]
        self.level = parts.get("level")
        self.diamond_class = parts.get("diamond_class")
        self.values = values if values is not None else parts.get("values")
        self.family = family
        self.version = version
        for a in (self.vertices, self.simplices, self.level, self.diamond_class, self.values):
            if isinstance(a, np.ndarray):
                a.flags.writeable = False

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
            with open(path, "wb") as f:
                f.write(self.encode())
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

"""diamesh: conforming simplicial meshes from adaptive hypercubic meshes.

Weiss & De Floriani, "Bisection-based triangulations of nested hypercubic
meshes" (IMR 2010), for numpy, meshio and notebooks: offline, and as a
client of the diameshd server.

Offline (numpy arrays in and out; the work in C++, without the GIL)::

    import diamesh
    cubes = diamesh.generate(3, "sphere", 6)          # (n, 4): level, x, y, z
    mesh = diamesh.triangulate(cubes)                 # balanced, then Sigma_h
    mesh.check()                                      # conforming, positive, volume 1
    mesh.write("sphere.vtu")                          # or .simplices, .diamonds, meshio's
    again = diamesh.decode(mesh.encode())             # about 0.5 bytes per tetrahedron

With a server::

    with diamesh.Client("127.0.0.1:50051") as c:
        c.create("s", dim=3, max_level=6, kind="diamonds", field="sphere")
        for result in c.refine("s", [{"error": 0.01, "relative": True}]):
            print(result.version, result.counts)
        mesh = c.extract("s")

Errors are diamesh.errors classes (diamesh.Error and its subclasses, each
also a built-in exception: InvalidArgumentError is a ValueError,
NotFoundError a KeyError, ...).
"""
from . import _core
from .errors import (AlreadyExistsError, CancelledError, DataLossError, DeadlineExceededError,
                     Error, FailedPreconditionError, InvalidArgumentError, NotFoundError,
                     OutOfRangeError, PermissionDeniedError, ResourceExhaustedError,
                     UnauthenticatedError, UnavailableError)
from .mesh import Mesh
from .offline import (Hierarchy, adaptive_mesh, balance, decode, generate, is_balanced,
                      isosurface, max_level, read_cubes, table1, triangulate, write_cubes)

__version__ = _core.__version__


def __getattr__(name):
    # The client needs grpcio; import it on first use only.
    if name == "Client" or name == "RefineResult":
        from . import client
        return getattr(client, name)
    raise AttributeError(f"module 'diamesh' has no attribute '{name}'")


__all__ = [
    "Client", "RefineResult", "Mesh", "Hierarchy", "generate", "balance", "is_balanced",
    "read_cubes", "write_cubes", "max_level", "triangulate", "decode", "isosurface",
    "adaptive_mesh", "table1", "Error", "InvalidArgumentError", "OutOfRangeError",
    "NotFoundError", "AlreadyExistsError", "FailedPreconditionError", "ResourceExhaustedError",
    "UnavailableError", "DeadlineExceededError", "PermissionDeniedError",
    "UnauthenticatedError", "DataLossError", "CancelledError",
]

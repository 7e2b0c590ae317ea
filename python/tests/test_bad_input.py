"""Every bad input gets a diamesh error with a clear message, and nothing
crashes: wrong dtypes and shapes, NaN, non-contiguous arrays, dimensions
out of range, bad files and bytes, arrays past the limits."""
import re

import numpy as np
import pytest

import diamesh


def raises(cls, *words):
    """pytest.raises for cls whose message holds every word."""
    return pytest.raises(cls, match="(?s)" + "".join(f"(?=.*{re.escape(w)})" for w in words))


def test_errors_are_library_classes_and_builtins():
    assert issubclass(diamesh.InvalidArgumentError, ValueError)
    assert issubclass(diamesh.NotFoundError, KeyError)
    assert issubclass(diamesh.UnavailableError, ConnectionError)
    assert issubclass(diamesh.ResourceExhaustedError, MemoryError)
    for cls in (diamesh.InvalidArgumentError, diamesh.NotFoundError):
        assert issubclass(cls, diamesh.Error)
    assert str(diamesh.NotFoundError("no mesh 'x'")) == "no mesh 'x'"  # not KeyError's repr


def test_cube_arrays():
    with raises(diamesh.InvalidArgumentError, "integer array", "float64"):
        diamesh.triangulate(np.zeros((1, 4)))
    with raises(diamesh.InvalidArgumentError, "shape"):
        diamesh.triangulate(np.zeros(4, np.int64))
    with raises(diamesh.InvalidArgumentError, "dim 7"):
        diamesh.triangulate(np.zeros((1, 8), np.int64))
    with raises(diamesh.InvalidArgumentError, "dim 0"):
        diamesh.balance(np.zeros((1, 1), np.int64))
    with raises(diamesh.InvalidArgumentError, "cubes[0]", "level -1"):
        diamesh.triangulate(np.array([[-1, 0, 0, 0]]))
    with raises(diamesh.InvalidArgumentError, "cubes[1]", "position 2"):
        diamesh.triangulate(np.array([[1, 0, 0], [1, 2, 0], [1, 0, 1], [1, 1, 1]]))
    # Cubes that do not tile the domain: a gap.
    with raises(diamesh.InvalidArgumentError):
        diamesh.triangulate(np.array([[1, 0, 0], [1, 1, 0], [1, 0, 1]]))
    with raises(diamesh.InvalidArgumentError, "connect", "'diagonal'"):
        diamesh.balance(diamesh.generate(2, "uniform", 1), connect="diagonal")
    with raises(diamesh.InvalidArgumentError, "object"):
        diamesh.balance(np.array([[0, None, 0]], dtype=object))


def test_non_contiguous_and_other_integer_dtypes_are_accepted():
    cubes = diamesh.generate(3, "random", 3, seed=5)
    wide = np.zeros((len(cubes), 8), np.int16)
    wide[:, ::2] = cubes  # a strided view, int16
    mesh = diamesh.triangulate(wide[:, ::2])
    assert len(mesh) == len(diamesh.triangulate(cubes))
    assert len(diamesh.triangulate(cubes.astype(np.uint8))) == len(mesh)


def test_generate_arguments():
    with raises(diamesh.InvalidArgumentError, "kind", "'blob'"):
        diamesh.generate(3, "blob", 2)
    with raises(diamesh.InvalidArgumentError):
        diamesh.generate(9, "uniform", 1)
    with raises(diamesh.InvalidArgumentError):
        diamesh.generate(3, "uniform", 40)
    with raises(diamesh.InvalidArgumentError, "dim 1"):
        diamesh.max_level(1)


def test_volumes():
    with raises(diamesh.InvalidArgumentError, "not finite"):
        v = np.ones((9, 9, 9), np.float32)
        v[1, 2, 3] = np.nan
        diamesh.adaptive_mesh(v, 0.1)
    with raises(diamesh.InvalidArgumentError, "axes"):
        diamesh.adaptive_mesh(np.ones(9), 0.1)
    with raises(diamesh.InvalidArgumentError, "numeric"):
        diamesh.adaptive_mesh(np.array([["a", "b"], ["c", "d"]]), 0.1)
    with raises(diamesh.InvalidArgumentError, "method"):
        diamesh.adaptive_mesh(np.ones((5, 5)), 0.1, method="marching")
    with raises(diamesh.InvalidArgumentError, "error"):
        diamesh.adaptive_mesh(np.ones((5, 5)), -1.0)
    with raises(diamesh.InvalidArgumentError, "padding"):
        diamesh.adaptive_mesh(np.ones((5, 5)), 0.1, padding="mirror")
    with raises(diamesh.InvalidArgumentError, "3D"):
        diamesh.adaptive_mesh(np.ones((5, 5)), 0.1, method="sigma_p")
    with raises(diamesh.InvalidArgumentError, "exactly one"):
        diamesh.table1(np.ones((5, 5)))


def test_volume_past_the_sample_limit():
    # 2^28 samples is the limit (1 GiB of floats); a broadcast view costs no memory.
    big = np.broadcast_to(np.float32(0), (4097, 4097, 17))
    with raises(diamesh.InvalidArgumentError, "samples"):
        diamesh.adaptive_mesh(big, 0.1)


def test_decode_bad_bytes():
    mesh = diamesh.triangulate(diamesh.generate(2, "random", 4))
    data = bytearray(mesh.encode())
    with raises(diamesh.InvalidArgumentError, "magic"):
        diamesh.decode(b"NOTDIAMONDS" + bytes(40))
    with raises(diamesh.InvalidArgumentError):
        diamesh.decode(bytes(data[:-9]))
    data[40] ^= 0xFF
    with raises(diamesh.InvalidArgumentError):
        diamesh.decode(bytes(data))
    with raises(diamesh.InvalidArgumentError, "bytes"):
        diamesh.decode("mesh.diamonds")


def test_files(tmp_path):
    with raises(diamesh.NotFoundError, "nothing.cubes"):
        diamesh.read_cubes(tmp_path / "nothing.cubes")
    (tmp_path / "bad.cubes").write_text("3\n0 0 0 0\n1 0 0\n")
    with raises(diamesh.InvalidArgumentError, "bad.cubes"):
        diamesh.read_cubes(tmp_path / "bad.cubes")
    mesh = diamesh.triangulate(diamesh.generate(3, "uniform", 1))
    with raises(diamesh.PermissionDeniedError, "cannot be written"):
        mesh.write(tmp_path / "no" / "such" / "dir.vtu")
    with raises(diamesh.InvalidArgumentError, "no extension"):
        mesh.write(tmp_path / "mesh")
    with raises(diamesh.InvalidArgumentError, "meshio"):
        mesh.write(tmp_path / "mesh.unknownformat")
    four = diamesh.triangulate(diamesh.generate(4, "uniform", 1))
    with raises(diamesh.InvalidArgumentError, "dim"):
        four.write(tmp_path / "m4.vtu")
    with raises(diamesh.InvalidArgumentError, "4D"):
        four.to_meshio()


def test_isosurface_values():
    mesh = diamesh.triangulate(diamesh.generate(3, "uniform", 2))
    with raises(diamesh.InvalidArgumentError, "one per vertex"):
        diamesh.isosurface(mesh, np.zeros(3), 0.5)
    with raises(diamesh.InvalidArgumentError, "not finite"):
        diamesh.isosurface(mesh, np.full(len(mesh.vertices), np.inf), 0.5)


def test_hierarchy_arguments():
    with raises(diamesh.InvalidArgumentError):
        diamesh.Hierarchy(3, 0)
    h = diamesh.Hierarchy(3, 4)
    with raises(diamesh.InvalidArgumentError, "(n, 3)"):
        h.refine([[1, 2]])
    with raises(diamesh.InvalidArgumentError, "outside"):
        h.refine([[99, 1, 1]])
    with raises(diamesh.InvalidArgumentError):
        h.refine([[0, 0, 0]])  # a corner of the domain is no diamond's centre
    with raises(diamesh.FailedPreconditionError):
        h.coarsen([[8, 8, 8]])
    with raises(diamesh.InvalidArgumentError, "dim"):
        h.refine_to_error(np.ones((9, 9)), 0.1)


def hand_built(**changes):
    """A valid 2D mesh's parts, with some replaced."""
    m = diamesh.triangulate(diamesh.generate(2, "uniform", 1))
    parts = {"dim": 2, "grid": m.grid, "vertices": m.vertices, "simplices": m.simplices.copy(),
             "level": m.level, "diamond_class": m.diamond_class}
    parts.update(changes)
    return diamesh.Mesh(parts)


def test_hand_built_meshes_are_checked_before_use(tmp_path):
    base = hand_built()
    bad_index = base.simplices.copy()
    bad_index[0, 2] = 100
    negative = base.simplices.copy()
    negative[1, 0] = -5
    for parts, words in [
            ({"simplices": bad_index}, ("simplices[0]", "vertex index 100")),
            ({"simplices": negative}, ("simplices[1]", "-5")),
            ({"dim": 7}, ("dim 7",)),
            ({"dim": -1}, ("dim -1",)),
            ({"grid": 40}, ("grid 40",)),
            ({"grid": 0}, ("grid 0",)),
            ({"level": np.full(len(base), 9, np.uint8)}, ("level[0]",)),
            ({"diamond_class": np.full(len(base), 2, np.uint8)}, ("diamond_class[0]",)),
            ({"level": np.zeros(3, np.uint8)}, ("level", "3 entries")),
            ({"vertices": base.vertices * 9}, ("vertices[", "beyond 2^grid"))]:
        mesh = hand_built(**parts)
        calls = [lambda: mesh.check(False), mesh.encode,
                 lambda: mesh.write(tmp_path / "m.simplices"),
                 lambda: mesh.write(tmp_path / "m.vtu")]
        if "level" not in parts and "diamond_class" not in parts:  # the surface needs no labels
            calls.append(lambda: diamesh.isosurface(mesh, np.zeros(len(mesh.vertices)), 0.5))
        for call in calls:
            with raises(diamesh.InvalidArgumentError, *words):
                call()


def test_mesh_arrays_are_checked_for_dtype_and_range():
    with raises(diamesh.InvalidArgumentError, "simplices", "integer"):
        hand_built(simplices=np.zeros((2, 3)))
    with raises(diamesh.InvalidArgumentError, "simplices", "outside"):
        hand_built(simplices=np.full((2, 3), 2 ** 32, np.int64))
    with raises(diamesh.InvalidArgumentError, "level", "outside"):
        hand_built(level=np.full(8, 300))
    with raises(diamesh.InvalidArgumentError, "values", "one per vertex"):
        diamesh.Mesh({"dim": 2, "grid": 2, "vertices": np.zeros((3, 2), np.uint32),
                      "simplices": np.zeros((0, 3), np.int32)}, values=np.zeros(2))
    with raises(diamesh.InvalidArgumentError, "family"):
        diamesh.Mesh({"dim": 2, "grid": 2, "vertices": np.zeros((3, 2), np.uint32),
                      "simplices": np.zeros((0, 3), np.int32)}, family="octree")
    # The caller's arrays stay writeable: the mesh keeps read-only views.
    mine = hand_built().simplices.copy()
    hand_built(simplices=mine)
    assert mine.flags.writeable


def test_assembler_is_used_once():
    from diamesh.v1 import mesh_service_pb2 as pb
    request = pb.ExtractRequest(vertex_encoding=pb.VERTEX_ENCODING_DIAMONDS).SerializeToString()
    a = diamesh._core.ExtractAssembler(request)
    a.finish()
    with raises(diamesh.FailedPreconditionError, "already"):
        a.finish()
    with raises(diamesh.FailedPreconditionError, "already"):
        a.add(pb.ExtractResponse().SerializeToString())
    with raises(diamesh.Error, "not an ExtractResponse"):
        diamesh._core.ExtractAssembler(request).add(b"\xff\xff\xff")


def test_size_limits_are_the_command_lines():
    # 2^48 cubes: refused from the estimate, before any memory is taken.
    with raises(diamesh.ResourceExhaustedError, "cubes", "over the limit"):
        diamesh.generate(6, "uniform", 8)
    with raises(diamesh.ResourceExhaustedError, "max_cells"):
        diamesh.generate(3, "uniform", 3, max_cells=100)
    cubes = diamesh.generate(3, "point", 6)
    with raises(diamesh.ResourceExhaustedError, "simplices"):
        diamesh.triangulate(cubes, max_cells=1000)
    with raises(diamesh.ResourceExhaustedError, "cubes"):
        diamesh.balance(cubes, max_cells=10)
    mesh = diamesh.triangulate(cubes)
    with raises(diamesh.ResourceExhaustedError, "simplices"):
        diamesh.decode(mesh.encode(), max_cells=10)
    with raises(diamesh.InvalidArgumentError, "max_cells"):
        diamesh.generate(3, "uniform", 3, max_cells=-1)


def test_integer_arguments():
    for call, word in [(lambda: diamesh.generate(2, "uniform", 2 ** 40), "level"),
                       (lambda: diamesh.generate(2, "uniform", 2, seed=-1), "seed"),
                       (lambda: diamesh.generate(2.5, "uniform", 2), "dim"),
                       (lambda: diamesh.Hierarchy(3, 2 ** 40), "level"),
                       (lambda: diamesh.Hierarchy("3", 4), "dim")]:
        with raises(diamesh.InvalidArgumentError, word):
            call()


def test_is_balanced_needs_a_tiling():
    with raises(diamesh.InvalidArgumentError):
        diamesh.is_balanced(np.array([[1, 0, 0]]))  # a gap
    with raises(diamesh.InvalidArgumentError):
        diamesh.is_balanced(np.array([[0, 0, 0], [1, 0, 0]]))  # an overlap
    assert diamesh.is_balanced(diamesh.generate(2, "uniform", 2))


def test_refine_to_error_threshold():
    h = diamesh.Hierarchy(2, 4)
    volume = np.ones((9, 9), np.float32)
    for bad in (-1.0, float("nan"), float("inf")):
        with raises(diamesh.InvalidArgumentError, "error"):
            h.refine_to_error(volume, bad)
    assert h.num_refined == 0


def test_diamonds_file_that_cannot_be_written(tmp_path):
    mesh = diamesh.triangulate(diamesh.generate(2, "uniform", 1))
    with raises(diamesh.PermissionDeniedError, "cannot be written"):
        mesh.write(tmp_path / "no" / "dir" / "m.diamonds")

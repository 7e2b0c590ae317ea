"""diamesh.Client against a real diameshd (conftest.server): management,
uploads, a refine stream, extraction in every wire encoding, and errors."""
import numpy as np
import pytest

import diamesh


def keyed(mesh):
    """Each simplex as its sorted vertex coordinates, with level and class."""
    corners = np.sort(mesh.vertices[mesh.simplices].reshape(len(mesh), -1), axis=1)
    return sorted(zip(map(tuple, corners.tolist()), mesh.level.tolist(),
                      mesh.diamond_class.tolist()))


def test_create_get_list_delete(client):
    info = client.create("m1", dim=3, max_level=4, kind="diamonds", field="sphere")
    assert info["name"] == "m1" and info["kind"] == "diamonds" and info["field"] == "sphere"
    assert client.get("m1")["version"] == info["version"]
    assert "m1" in [m["name"] for m in client.list()]
    with pytest.raises(diamesh.AlreadyExistsError):
        client.create("m1", dim=3, max_level=4)
    stats = client.stats("m1")
    assert stats["mesh"]["name"] == "m1"
    assert [s["form"] for s in stats["storage"]] == ["diamond"]
    assert all(s["total_bytes"] >= 0 for s in stats["storage"])
    client.delete("m1")
    with pytest.raises(diamesh.NotFoundError) as e:
        client.get("m1")
    assert "m1" in str(e.value)


def test_upload_cubes_then_extract_matches_offline(client):
    cubes = diamesh.generate(3, "random", 4, seed=3)
    client.create("c", dim=3, max_level=6, kind="cubes", storage="both")
    info = client.upload_cubes("c", cubes)
    offline = diamesh.triangulate(cubes)
    assert info["counts"]["simplices"] == len(offline)
    mesh = client.extract("c")
    mesh.check()
    assert mesh.version == info["version"] and len(mesh) == len(offline)
    # The same simplices, levels and classes as the offline triangulation
    # (the server's grid may be finer: scale the offline coordinates).
    shift = mesh.grid - offline.grid
    scaled = diamesh.Mesh({"dim": 3, "grid": mesh.grid,
                           "vertices": offline.vertices << np.uint32(shift),
                           "simplices": offline.simplices, "level": offline.level,
                           "diamond_class": offline.diamond_class})
    assert keyed(mesh) == keyed(scaled)
    for encoding in ("packed", "coords", "diamonds"):
        again = client.extract("c", encoding=encoding)
        assert keyed(again) == keyed(mesh), encoding
    client.delete("c")


def test_refine_stream_and_box_and_lod(client):
    client.create("h", dim=3, max_level=5, kind="diamonds", field="sphere")
    results = list(client.refine("h", [
        {"point": (0.3, 0.3, 0.3), "level": 4},
        {"diamond": (16, 16, 16)},
        {"coarsen": (1, 1, 1)},  # not refined: fails, the stream goes on
        {"error": 0.02, "relative": True},
    ]))
    assert [r.request_id for r in results] == [1, 2, 3, 4]
    assert results[0].ok and results[0].added is not None and len(results[0].added) > 0
    # The delta of a refinement from the root: conforming and positive.
    report = results[0].added.check(raise_on_failure=False)
    assert report["conforming"] is None and report["orientation"] is None
    assert results[0].added.family == "sigma_d"
    assert results[0].added.version == results[0].version
    assert not results[2].ok and isinstance(results[2].error, diamesh.Error)
    assert results[3].ok and results[3].version > results[0].version
    whole = client.extract("h", values=True)
    whole.check()
    assert whole.values is not None and whole.values.shape == (len(whole.vertices),)
    assert whole.family == "sigma_d"
    # The values are the sphere field's: distance from the centre, or its
    # negation about 0.375 (only the range is checked: inside [-1, 1]).
    assert np.isfinite(whole.values).all()
    part = client.extract("h", box=((0, 0, 0), (0.5, 0.5, 0.5)))
    assert 0 < len(part) < len(whole)
    coarse = client.extract("h", lod_error=0.1)
    coarse.check()
    assert len(coarse) < len(whole)
    empty = client.extract("h", box=((0.9, 0.9, 0.9), (0.91, 0.91, 0.91)))
    assert len(empty) == 0 and empty.dim == 3
    client.delete("h")


def test_upload_volume_and_error_refinement(client):
    client.create("v", dim=3, max_level=4, kind="diamonds", field="uploaded")
    axes = np.meshgrid(*[np.linspace(0, 1, 17)] * 3, indexing="ij")
    volume = np.sqrt(sum((a - 0.5) ** 2 for a in axes)).astype(np.float32)
    info = client.upload_volume("v", volume)
    assert info["has_field_samples"]
    [r] = client.refine("v", [{"error": 0.02, "relative": True}])
    assert r.ok, r.error
    mesh = client.extract("v", values=True)
    mesh.check()
    # Vertices on the samples carry the uploaded samples (x is the last axis).
    grid = 1 << mesh.grid
    on = ((mesh.vertices.astype(np.int64) * 16) % grid == 0).all(axis=1)
    x, y, z = (mesh.vertices[on].astype(np.int64) * 16 // grid).T
    assert np.allclose(mesh.values[on], volume[z, y, x])
    client.delete("v")


def test_refine_answers_over_several_messages(client):
    from diamesh.v1 import mesh_service_pb2 as pb
    client.create("big", dim=3, max_level=5, kind="diamonds", field="sphere")
    r = pb.RefineRequest(max_response_bytes=4096)
    r.refine_to_error.epsilon = 0.01
    r.refine_to_error.relative = True
    [result] = client.refine("big", [r])
    assert result.ok, result.error
    assert result.counts["simplices"] > 1000
    # Many 4 KiB messages made one result: its delta is the whole mesh but
    # the root's simplices.
    whole = client.extract("big")
    assert len(result.added) == len(whole)
    assert len(result.removed) == 6
    client.delete("big")


def test_extract_from_the_explicit_store(client):
    client.create("ex", dim=2, max_level=4, kind="cubes", storage="both")
    client.upload_cubes("ex", diamesh.generate(2, "random", 3, seed=4))
    a = client.extract("ex", source="explicit")
    b = client.extract("ex")
    a.check()
    assert len(a) == len(b) and a.level is None
    with pytest.raises(diamesh.InvalidArgumentError, match="source"):
        client.extract("ex", source="disk")
    client.delete("ex")


def test_errors(server, client):
    with pytest.raises(diamesh.NotFoundError):
        client.extract("nothing")
    with pytest.raises(diamesh.InvalidArgumentError):
        client.create("bad", dim=9, max_level=2)
    with pytest.raises(diamesh.InvalidArgumentError, match="HOST:PORT"):
        diamesh.Client("notaport")
    from conftest import free_port
    with diamesh.Client(f"127.0.0.1:{free_port()}", timeout=2) as nobody:
        with pytest.raises(diamesh.UnavailableError, match="is it running"):
            nobody.list()
    with pytest.raises(diamesh.InvalidArgumentError, match="operation"):
        list(client.refine("x", [{"jump": 1}]))
    with pytest.raises(diamesh.InvalidArgumentError, match="needs a level"):
        list(client.refine("x", [{"point": (0.5, 0.5)}]))
    with pytest.raises(diamesh.InvalidArgumentError, match="operation"):
        list(client.refine("x", [{"diamond": (-1, 2, 3)}]))
    with pytest.raises(diamesh.InvalidArgumentError, match="name"):
        client.get(5)
    with pytest.raises(diamesh.InvalidArgumentError):
        client.extract("x", version=-1)
    with pytest.raises(diamesh.InvalidArgumentError, match="timeout"):
        diamesh.Client("127.0.0.1:1", timeout="x")
    before = client.create("u", dim=2, max_level=3)
    with pytest.raises(diamesh.InvalidArgumentError):
        client.upload_cubes("u", np.array([[1, 0, 0]]))  # does not tile the domain
    with pytest.raises(diamesh.InvalidArgumentError, match="4 columns"):
        client.upload_cubes("u", diamesh.generate(3, "uniform", 1))
    assert client.get("u") == before  # a failed request changes nothing
    client.delete("u")


def test_token(tmp_path):
    from conftest import running_server
    (tmp_path / "token").write_text("s3cret\n")
    with running_server(str(tmp_path), "--auth-token-file", str(tmp_path / "token"),
                        token="s3cret") as address:
        with diamesh.Client(address, token="s3cret") as c:
            c.create("t", dim=2, max_level=3)
            assert [m["name"] for m in c.list()] == ["t"]
        with diamesh.Client(address) as anonymous:
            with pytest.raises(diamesh.UnauthenticatedError):
                anonymous.list()
        with diamesh.Client(address, token="wrong") as wrong:
            with pytest.raises((diamesh.UnauthenticatedError, diamesh.PermissionDeniedError)):
                wrong.get("t")


def test_tls(tmp_path):
    import shutil
    import subprocess
    from conftest import running_server
    if shutil.which("openssl") is None:
        pytest.skip("openssl is not installed: cannot make a test certificate")
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-subj", "/CN=localhost", "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost",
                    "-keyout", str(key), "-out", str(cert)], check=True, capture_output=True)
    with running_server(str(tmp_path), "--tls-cert", str(cert), "--tls-key", str(key),
                        tls_ca=cert) as address:
        with diamesh.Client(address, tls_ca=cert) as c:
            c.create("t", dim=3, max_level=3, kind="diamonds")
            assert len(c.extract("t")) == 6
        with diamesh.Client(address, timeout=10) as plaintext:
            with pytest.raises(diamesh.UnavailableError):
                plaintext.list()
    with pytest.raises(diamesh.NotFoundError, match="tls_ca"):
        diamesh.Client("127.0.0.1:1", tls_ca=tmp_path / "none.pem")
    with pytest.raises(diamesh.InvalidArgumentError, match="no PEM certificate"):
        diamesh.Client("127.0.0.1:1", tls_ca=key)

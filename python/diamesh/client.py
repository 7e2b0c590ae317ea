"""diamesh.Client: diameshd over gRPC (grpcio, with the stubs generated from
proto/ at build time, diamesh.v1), with Extract decoded in C++."""
import os

import grpc
import numpy as np

from . import _core
from .errors import InvalidArgumentError, error_for
from .mesh import Mesh
from .v1 import mesh_service_pb2 as pb
from .v1 import mesh_service_pb2_grpc as pb_grpc

# Unary calls get this deadline unless timeout says otherwise; streams none
# (as the diamesh command line).
DEFAULT_UNARY_TIMEOUT = 30.0
# Messages of at most about 2 MiB for the uploads (the server's default
# limit is 4 MiB per message).
_CUBES_PER_MESSAGE = 1 << 17
_SAMPLES_PER_MESSAGE = 1 << 19

_KINDS = {"cubes": pb.MESH_KIND_CUBES, "diamonds": pb.MESH_KIND_DIAMONDS}
_STORAGE = {"diamond": pb.STORAGE_FORM_DIAMOND, "explicit": pb.STORAGE_FORM_EXPLICIT,
            "both": pb.STORAGE_FORM_BOTH}
_PADDING = {"clamp": pb.PADDING_CLAMP, "zero": pb.PADDING_ZERO, "min": pb.PADDING_MIN}
_SOURCES = {"diamond": pb.EXTRACT_SOURCE_DIAMOND, "explicit": pb.EXTRACT_SOURCE_EXPLICIT}
_ENCODINGS = {None: pb.VERTEX_ENCODING_UNSPECIFIED, "diamonds": pb.VERTEX_ENCODING_DIAMONDS,
              "packed": pb.VERTEX_ENCODING_PACKED, "coords": pb.VERTEX_ENCODING_COORDS}


def _mesh_info(m):
    """A Mesh descriptor message as a plain dict."""
    return {
        "name": m.name, "dim": m.dim, "max_level": m.max_level, "grid": m.grid,
        "kind": pb.MeshKind.Name(m.kind).replace("MESH_KIND_", "").lower(),
        "storage": pb.StorageForm.Name(m.storage).replace("STORAGE_FORM_", "").lower(),
        "field": (m.field.synthetic.kind if m.field.HasField("synthetic")
                  else "uploaded" if m.field.HasField("uploaded") else None),
        "has_field_samples": m.has_field_samples,
        "version": m.version,
        "counts": {"cubes": m.counts.cubes, "diamonds": m.counts.diamonds,
                   "refined_diamonds": m.counts.refined_diamonds,
                   "simplices": m.counts.simplices, "vertices": m.counts.vertices},
    }


def _box(box, dim=None):
    """((lo...), (hi...)) as a Box message."""
    if box is None:
        return None
    try:
        lo, hi = box
        lo = [float(x) for x in lo]
        hi = [float(x) for x in hi]
    except (TypeError, ValueError):
        raise InvalidArgumentError(f"box: expected (lo, hi), two sequences of floats, got {box!r}")
    return pb.Box(lo=lo, hi=hi)


class RefineResult:
    """One request's answer in Client.refine: ``request_id``, ``ok``,
    ``error`` (the exception a failed request would raise, else None),
    ``version`` (after the request), ``counts`` (dict), and the change as
    ``added`` and ``removed`` Meshes (None with counts_only)."""

    def __init__(self, request_id, error, version, counts, added, removed):
        self.request_id = request_id
        self.error = error
        self.ok = error is None
        self.version = version
        self.counts = counts
        self.added = added
        self.removed = removed

    def __repr__(self):
        state = "OK" if self.ok else f"{self.error.code}: {self.error}"
        return f"<RefineResult {self.request_id} {state} version={self.version}>"


def _refine_request(name, request_id, op, counts_only):
    """A RefineRequest from an operation dict (or the message itself)."""
    if isinstance(op, pb.RefineRequest):
        r = pb.RefineRequest()
        r.CopyFrom(op)
        r.name = name
        r.request_id = request_id
        r.counts_only = r.counts_only or bool(counts_only)
        r.delta_encoding = pb.DELTA_ENCODING_DIAMONDS
        return r
    try:
        return _refine_request_of_dict(name, request_id, op, counts_only)
    except (TypeError, ValueError) as e:  # protobuf's range and type errors
        if isinstance(e, InvalidArgumentError):
            raise
        raise InvalidArgumentError(f"refine: operation {op!r}: {e}") from None


def _refine_request_of_dict(name, request_id, op, counts_only):
    if isinstance(op, dict):
        r = pb.RefineRequest()
        keys = set(op)
        if "point" in keys:
            if "level" not in keys:
                raise InvalidArgumentError(f"refine: operation {op!r}: a point needs a level")
            r.refine_point.point.extend(float(x) for x in op["point"])
            r.refine_point.level = int(op["level"])
        elif "diamond" in keys:
            r.refine_diamond.centre.extend(int(x) for x in op["diamond"])
        elif "coarsen" in keys:
            r.coarsen_diamond.centre.extend(int(x) for x in op["coarsen"])
        elif "box" in keys and "level" in keys:
            r.refine_box.box.CopyFrom(_box(op["box"]))
            r.refine_box.level = int(op["level"])
        elif "error" in keys:
            r.refine_to_error.epsilon = float(op["error"])
            r.refine_to_error.relative = bool(op.get("relative", False))
            if op.get("box") is not None:
                r.refine_to_error.box.CopyFrom(_box(op["box"]))
        else:
            raise InvalidArgumentError(
                f"refine: operation {op!r} has none of point (with level), diamond, coarsen, "
                "box (with level) or error")
    else:
        raise InvalidArgumentError(
            f"refine: an operation is a dict or a RefineRequest, not {type(op).__name__}")
    r.name = name
    r.request_id = request_id
    r.counts_only = bool(counts_only)
    r.delta_encoding = pb.DELTA_ENCODING_DIAMONDS
    return r


class Client:
    """A connection to diameshd. Use it as a context manager, or close() it.

    address: "HOST:PORT". token: the server's bearer token (its
    --auth-token-file), sent with every call. tls_ca: a CA certificate file
    (PEM) to speak TLS to a server with --tls-cert; plaintext otherwise.
    timeout: seconds for every call; by default unary calls get 30 s and
    streams none.

    Errors are diamesh.errors classes: NotFoundError (a KeyError) for an
    unknown mesh, InvalidArgumentError (a ValueError) for a bad request,
    UnavailableError (a ConnectionError) when the server cannot be reached.
    """

    def __init__(self, address, token=None, tls_ca=None, timeout=None):
        if not isinstance(address, str) or address.rpartition(":")[2] == "" or \
                not address.rpartition(":")[2].isdigit():
            raise InvalidArgumentError(f"address: '{address}': expected HOST:PORT")
        if timeout is not None and (isinstance(timeout, bool) or
                                    not isinstance(timeout, (int, float)) or not timeout > 0):
            raise InvalidArgumentError(f"timeout: expected seconds > 0, got {timeout!r}")
        for arg, value in (("token", token), ("tls_ca", tls_ca)):
            if value is not None and not isinstance(value, (str, os.PathLike)):
                raise InvalidArgumentError(f"{arg}: expected a string, got {value!r}")
        self.address = address
        options = [("grpc.max_receive_message_length", -1),
                   ("grpc.max_send_message_length", -1)]
        if tls_ca is not None:
            try:
                with open(os.fspath(tls_ca), "rb") as f:
                    pem = f.read()
            except OSError as e:
                raise error_for("NOT_FOUND", f"tls_ca: {tls_ca}: {e.strerror}") from None
            if b"BEGIN CERTIFICATE" not in pem:
                raise InvalidArgumentError(f"tls_ca: {tls_ca} holds no PEM certificate")
            credentials = grpc.ssl_channel_credentials(pem)
            self._channel = grpc.secure_channel(address, credentials, options)
        else:
            self._channel = grpc.insecure_channel(address, options)
        self._metadata = (("authorization", f"Bearer {token}"),) if token else None
        self._timeout = timeout
        self._stub = pb_grpc.MeshServiceStub(self._channel)
        # Extract's answers stay serialized: the extension parses them.
        self._extract = self._channel.unary_stream(
            "/diamesh.v1.MeshService/Extract", request_serializer=None,
            response_deserializer=None)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        """Closes the channel."""
        self._channel.close()

    def _unary_timeout(self):
        return self._timeout if self._timeout is not None else DEFAULT_UNARY_TIMEOUT

    def _error(self, e):
        code = e.code().name if e.code() is not None else "UNKNOWN"
        details = e.details() or ""
        if code == "UNAVAILABLE":
            return error_for(code, f"cannot reach diameshd at {self.address} ({details}): "
                                   "is it running?")
        return error_for(code, details)

    @staticmethod
    def _message(cls, **fields):
        """cls(**fields), protobuf's type and range errors as InvalidArgumentError."""
        for key in ("name",):
            if key in fields and not isinstance(fields[key], str):
                raise InvalidArgumentError(f"{key}: expected a string, got {fields[key]!r}")
        try:
            return cls(**fields)
        except (TypeError, ValueError) as e:
            raise InvalidArgumentError(f"{cls.__name__}: {e}") from None

    def _call(self, method, request):
        try:
            return method(request, timeout=self._unary_timeout(), metadata=self._metadata)
        except grpc.RpcError as e:
            raise self._error(e) from None

    # Mesh management.

    def create(self, name, dim, max_level, kind="cubes", storage="diamond", field=None):
        """Creates an empty mesh (the root cube, or the unrefined root diamond)
        and returns its descriptor (dict). kind: "cubes" or "diamonds".
        storage: "diamond", "explicit" or "both". field: None, "uploaded"
        (upload_volume gives it), or a synthetic field's name ("sphere", ...)."""
        if kind not in _KINDS:
            raise InvalidArgumentError(f"kind: '{kind}' is not cubes or diamonds")
        if storage not in _STORAGE:
            raise InvalidArgumentError(f"storage: '{storage}' is not diamond, explicit or both")
        r = self._message(pb.CreateMeshRequest, name=name, dim=dim, max_level=max_level,
                          kind=_KINDS[kind], storage=_STORAGE[storage])
        if field == "uploaded":
            r.field.uploaded.SetInParent()
        elif field is not None:
            r.field.synthetic.kind = str(field)
        return _mesh_info(self._call(self._stub.CreateMesh, r))

    def get(self, name):
        """The mesh's descriptor: dim, kind, version, counts, ... (dict)."""
        return _mesh_info(self._call(self._stub.GetMesh, self._message(pb.GetMeshRequest, name=name)))

    def list(self):
        """Every mesh's descriptor (list of dicts)."""
        r = self._call(self._stub.ListMeshes, pb.ListMeshesRequest())
        return [_mesh_info(m) for m in r.meshes]

    def delete(self, name):
        """Deletes the mesh and everything stored for it."""
        self._call(self._stub.DeleteMesh, self._message(pb.DeleteMeshRequest, name=name))

    def stats(self, name, compact=False):
        """Counts and bytes on disk per storage form (dict); compact first
        flushes and compacts the mesh's data (seconds on big meshes)."""
        r = self._call(self._stub.Stats, self._message(pb.StatsRequest, name=name,
                                                       compact=bool(compact)))
        def value(message, field):
            v = getattr(message, field.name)
            if field.enum_type is not None:  # STORAGE_FORM_DIAMOND -> "diamond"
                name = field.enum_type.values_by_number[v].name
                return name.replace("STORAGE_FORM_", "").lower()
            return v
        out = {"mesh": _mesh_info(r.mesh)}
        for f in r.DESCRIPTOR.fields:
            if f.name != "mesh" and f.label == f.LABEL_REPEATED:
                out[f.name] = [{g.name: value(x, g) for g in x.DESCRIPTOR.fields}
                               for x in getattr(r, f.name)]
            elif f.name != "mesh" and f.message_type is None:
                out[f.name] = value(r, f)
        return out

    # Uploads.

    def _stream_call(self, method, requests):
        try:
            return method(requests, timeout=self._timeout, metadata=self._metadata)
        except grpc.RpcError as e:
            raise self._error(e) from None

    def upload_cubes(self, name, cubes):
        """Replaces a CUBES mesh by these cubes (an (n, d+1) integer array, see
        diamesh.generate): the server checks that they tile the domain,
        balances, triangulates and commits them as one version. Returns the
        new descriptor (dict)."""
        from .offline import _integer_array
        arr = _integer_array(cubes, "cubes")
        dim = self.get(name)["dim"]
        if arr.shape[1] != dim + 1:
            raise InvalidArgumentError(
                f"cubes: {arr.shape[1]} columns for the dim-{dim} mesh '{name}', which takes "
                f"{dim + 1} (level, then {dim} positions)")
        if arr.size and (arr.min() < 0 or arr.max() > 0xFFFFFFFF):
            raise InvalidArgumentError("cubes: levels and positions are in [0, 2^32)")
        flat = arr.astype(np.uint32).reshape(-1)
        step = _CUBES_PER_MESSAGE * arr.shape[1]

        def messages():
            for at in range(0, max(len(flat), 1), step):
                yield pb.UploadCubesRequest(name=name, cubes=flat[at:at + step].tolist())
        return _mesh_info(self._stream_call(self._stub.UploadCubes, messages()).mesh)

    def upload_volume(self, name, volume, padding="clamp"):
        """Stores a mesh's scalar field (the mesh was created with
        field="uploaded"): volume indexed volume[..., j, i] (x last, as
        numpy.fromfile(raw).reshape(nz, ny, nx) gives), padded onto the mesh's
        vertex grid. Returns the descriptor (dict)."""
        from .offline import _float_volume
        if padding not in _PADDING:
            raise InvalidArgumentError(f"padding: '{padding}' is not clamp, zero or min")
        v = _float_volume(volume)
        dims = list(reversed(v.shape))
        flat = v.reshape(-1)

        def messages():
            for at in range(0, len(flat), _SAMPLES_PER_MESSAGE):
                r = pb.UploadVolumeRequest(samples=flat[at:at + _SAMPLES_PER_MESSAGE].tolist())
                if at == 0:
                    r.name = name
                    r.dims.extend(dims)
                    r.padding = _PADDING[padding]
                yield r
        return _mesh_info(self._stream_call(self._stub.UploadVolume, messages()).mesh)

    # Refinement.

    def refine(self, name, ops, counts_only=False):
        """Applies each operation in order over one stream, and yields one
        RefineResult per operation as its answer arrives. An operation is a
        dict: {"point": (x, ...), "level": L}, {"diamond": (c, ...)},
        {"coarsen": (c, ...)}, {"box": (lo, hi), "level": L},
        {"error": eps, "relative": bool, "box": (lo, hi) or None}; or a
        diamesh.v1 RefineRequest. A failed operation changes nothing and its
        result carries the error; the stream goes on."""
        requests = [_refine_request(name, i + 1, op, counts_only) for i, op in enumerate(ops)]
        family = "sigma_d" if self.get(name)["kind"] == "diamonds" else "sigma_h"
        try:
            answers = self._stub.Refine(iter(requests), timeout=self._timeout,
                                        metadata=self._metadata)
            pending = None
            for r in answers:
                if pending is not None and pending["request_id"] != r.request_id:
                    raise error_for("INTERNAL", f"malformed Refine answer: request "
                                    f"{pending['request_id']}'s ended without its last message")
                if pending is None:
                    error = None
                    if r.status.code != 0:
                        error = error_for(grpc.StatusCode(
                            _grpc_code(r.status.code)).name, r.status.message)
                    pending = {"request_id": r.request_id, "error": error,
                               "version": r.version,
                               "counts": {f.name: getattr(r.counts, f.name)
                                          for f in r.counts.DESCRIPTOR.fields},
                               "added": None, "removed": None}
                for side in ("added", "removed"):
                    block = getattr(r, side + "_diamonds")
                    if block.count or block.dim:
                        if pending[side] is None:
                            pending[side] = _core.ExtractAssembler(_DIAMONDS_REQUEST)
                        pending[side].add(pb.ExtractResponse(
                            version=r.version, diamonds=block).SerializeToString())
                if r.last:
                    yield _finish_refine(pending, family)
                    pending = None
            if pending is not None:
                raise error_for("INTERNAL", f"malformed Refine answer: the stream ended inside "
                                f"request {pending['request_id']}'s answer")
        except grpc.RpcError as e:
            raise self._error(e) from None

    # Extraction.

    def extract(self, name, version=0, box=None, lod_error=0.0, values=False, encoding=None,
                source="diamond"):
        """The mesh (or the part of it whose diamonds' centres lie in box, or
        a coarser level of detail lod_error) at version (0: current), as a
        Mesh with level and diamond_class (from the diamond store); with
        values, the field at its vertices (Mesh.values). The wire carries the
        diamond records (about 0.5 bytes per tetrahedron) unless values ask
        for vertices; C++ decodes them inside the extension. encoding:
        None (that choice), "diamonds", "packed" or "coords". source:
        "diamond" (the diamond store) or "explicit" (a mesh stored as
        simplices too, storage "explicit" or "both"; vertices only, no
        level or diamond_class)."""
        if encoding not in _ENCODINGS:
            raise InvalidArgumentError(f"encoding: '{encoding}' is not diamonds, packed or coords")
        if source not in _SOURCES:
            raise InvalidArgumentError(f"source: '{source}' is not diamond or explicit")
        r = self._message(pb.ExtractRequest, name=name, version=version,
                          lod_error=float(lod_error), with_values=bool(values),
                          vertex_encoding=_ENCODINGS[encoding], source=_SOURCES[source])
        if box is not None:
            r.box.CopyFrom(_box(box))
        info = self.get(name)  # NOT_FOUND before the stream; the size hint
        hint = info["counts"]["simplices"] if box is None and version == 0 and not lod_error else 0
        request = _core.ExtractAssembler.request_for(r.SerializeToString())
        assembler = _core.ExtractAssembler(request, hint)
        try:
            for message in self._extract(request, timeout=self._timeout,
                                         metadata=self._metadata):
                assembler.add(message)
        except grpc.RpcError as e:
            raise self._error(e) from None
        parts = assembler.finish()
        if parts["dim"] == 0:  # nothing in the box
            d = info["dim"]
            parts = {"dim": d, "grid": info["grid"], "vertices": np.zeros((0, d), np.uint32),
                     "simplices": np.zeros((0, d + 1), np.int32), "version": parts["version"],
                     "values": np.zeros(0, np.float32) if values else None}
        family = "sigma_d" if info["kind"] == "diamonds" else "sigma_h"
        return Mesh(parts, family, version=parts["version"])


_DIAMONDS_REQUEST = pb.ExtractRequest(
    vertex_encoding=pb.VERTEX_ENCODING_DIAMONDS).SerializeToString()


def _grpc_code(value):
    """grpc.StatusCode's value tuple for an integer code."""
    for c in grpc.StatusCode:
        if c.value[0] == value:
            return c.value
    return grpc.StatusCode.UNKNOWN.value


def _finish_refine(pending, family):
    meshes = {}
    for side in ("added", "removed"):
        a = pending[side]
        meshes[side] = (Mesh(a.finish(), family, version=pending["version"])
                        if a is not None else None)
    return RefineResult(pending["request_id"], pending["error"], pending["version"],
                        pending["counts"], meshes["added"], meshes["removed"])

"""The Python package against its goals (issue 21), each figure next to a
baseline measured in the same run:

    PYTHONPATH=build/python python3 python/bench.py [--quick] [--reps R]
        [--diamesh build/bin/diamesh] [--diameshd build/bin/diameshd]

1. diamesh.triangulate from Python against the C++ call: `diamesh
   triangulate --json` on the same cubes reports the library's seconds
   (balance and triangulation; reading and writing excluded), and the
   Python call is timed in a fresh interpreter each time, as each C++
   process is fresh. Goal: the Python call within 1.10 times that.
2. Client.extract into numpy from a diameshd on loopback, in tetrahedra per
   second, with the diamond wire encoding and with packed vertices; the
   baseline is receiving the same stream's bytes in Python without
   decoding them. Goals: 50 M/s (diamonds) and 10 M/s (packed).

A 3D sphere octree of level 9 (2.17x10^7 tetrahedra; --quick: level 7).
Medians over R runs (default 3; --quick 1).
"""
import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time

# python/ itself holds the package's sources, without the built extension:
# import the built package (PYTHONPATH) instead.
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path = [p for p in sys.path if os.path.abspath(p or ".") != _HERE]
import diamesh  # noqa: E402
from diamesh.v1 import mesh_service_pb2 as pb  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def median_seconds(fn, reps):
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reps", type=int)
    ap.add_argument("--diamesh", default=os.path.join(ROOT, "build", "bin", "diamesh"))
    ap.add_argument("--diameshd", default=os.path.join(ROOT, "build", "bin", "diameshd"))
    a = ap.parse_args()
    reps = a.reps or (1 if a.quick else 3)
    level = 7 if a.quick else 9
    scratch = tempfile.mkdtemp(prefix="diamesh-pybench-")
    cubes = diamesh.generate(3, "sphere", level)
    path = os.path.join(scratch, "s.cubes")
    diamesh.write_cubes(path, cubes)

    # 1. triangulate: Python against the C++ call's own seconds, the two
    # interleaved. The Python call runs in a fresh interpreter each time, as
    # each C++ process is fresh: the same cold memory.
    timed = ("import sys, time, diamesh\n"
             "cubes = diamesh.read_cubes(sys.argv[1])\n"
             "t = time.perf_counter(); m = diamesh.triangulate(cubes)\n"
             "print(time.perf_counter() - t, len(m))\n")
    cpp, py = [], []
    for _ in range(reps):
        out = subprocess.run([a.diamesh, "triangulate", "--in", path, "--out",
                              os.path.join(scratch, "s.simplices"), "--json"],
                             check=True, capture_output=True, text=True).stdout
        cpp.append(json.loads(out)["seconds"])
        out = subprocess.run([sys.executable, "-c", timed, path], check=True,
                             capture_output=True, text=True).stdout.split()
        py.append(float(out[0]))
        n = int(out[1])
    cpp_s, py_s = statistics.median(cpp), statistics.median(py)
    print(f"triangulate: {n} tetrahedra from {len(cubes)} cubes (sphere level {level})")
    print(f"  C++ (diamesh triangulate --json seconds) {cpp_s:.3f} s, "
          f"Python diamesh.triangulate {py_s:.3f} s: ratio {py_s / cpp_s:.3f} (goal <= 1.10)")

    # 2. extract over loopback.
    port = free_port()
    address = f"127.0.0.1:{port}"
    log = open(os.path.join(scratch, "diameshd.log"), "wb")
    server = subprocess.Popen([a.diameshd, "--listen", address, "--data-dir",
                               os.path.join(scratch, "db"), "--max-cells", str(10 ** 9)],
                              stdout=log, stderr=subprocess.STDOUT)
    try:
        with diamesh.Client(address, timeout=600) as c:
            for _ in range(300):
                try:
                    c.list()
                    break
                except diamesh.UnavailableError:
                    time.sleep(0.1)
            c.create("s", dim=3, max_level=level + 1, kind="cubes")
            t = time.perf_counter()
            info = c.upload_cubes("s", cubes)
            upload_s = time.perf_counter() - t
            total = info["counts"]["simplices"]
            print(f"extract: {total} tetrahedra stored (upload of the cubes {upload_s:.1f} s)")
            raw = c._channel.unary_stream("/diamesh.v1.MeshService/Extract",
                                          request_serializer=None, response_deserializer=None)
            for encoding, goal in (("diamonds", 50e6), ("packed", 10e6)):
                request = diamesh._core.ExtractAssembler.request_for(pb.ExtractRequest(
                    name="s", vertex_encoding=(pb.VERTEX_ENCODING_DIAMONDS if encoding ==
                                               "diamonds" else pb.VERTEX_ENCODING_PACKED)
                ).SerializeToString())
                wire = 0

                def receive():
                    nonlocal wire
                    wire = sum(len(m) for m in raw(request, timeout=600))
                got = None

                def extract():
                    nonlocal got
                    got = None
                    got = c.extract("s", encoding=encoding)
                base_s = median_seconds(receive, reps)
                ext_s = median_seconds(extract, reps)
                assert len(got) == total, (len(got), total)
                rate = total / ext_s
                print(f"  {encoding}: {wire / total:.2f} bytes per tetrahedron on the wire; "
                      f"receiving the bytes {base_s:.3f} s, Client.extract into numpy "
                      f"{ext_s:.3f} s: ratio {ext_s / base_s:.2f}; {rate / 1e6:.1f} M "
                      f"tetrahedra/s ({rate / goal:.2f} of the goal {goal / 1e6:.0f} M/s)")
                del got
    finally:
        server.terminate()
        server.wait(timeout=60)
        log.close()


if __name__ == "__main__":
    sys.exit(main())

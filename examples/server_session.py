"""A session with diameshd from Python: create, upload, a refine stream,
extraction by box and by level of detail, stats.

    python3 examples/server_session.py HOST:PORT

The server must be running (diameshd --listen HOST:PORT --data-dir DIR).
"""
import sys

import numpy as np

import diamesh


def main():
    address = sys.argv[1] if len(sys.argv) > 1 else "127.0.0.1:50051"
    with diamesh.Client(address) as c:
        for name in ("example-octree", "example-diamonds"):
            try:
                c.delete(name)
            except diamesh.NotFoundError:
                pass
        # An octree uploaded as cubes: the server balances and triangulates it.
        c.create("example-octree", dim=3, max_level=7, kind="cubes")
        info = c.upload_cubes("example-octree", diamesh.generate(3, "sphere", 6))
        print(f"octree: {info['counts']['simplices']} tetrahedra at version {info['version']}")
        # A hierarchy of diamonds on a synthetic field, refined over one stream.
        c.create("example-diamonds", dim=3, max_level=6, kind="diamonds", field="sphere")
        for r in c.refine("example-diamonds", [
                {"point": (0.3, 0.3, 0.3), "level": 5},
                {"error": 0.01, "relative": True}]):
            added = len(r.added) if r.added is not None else 0
            print(f"refine {r.request_id}: {'OK' if r.ok else r.error}, version {r.version}, "
                  f"+{added} simplices, {r.counts['simplices']} in all")
        whole = c.extract("example-diamonds", values=True)
        whole.check()
        part = c.extract("example-diamonds", box=((0, 0, 0), (0.5, 0.5, 0.5)))
        coarse = c.extract("example-diamonds", lod_error=0.05)
        print(f"extract: {len(whole)} tetrahedra whole, {len(part)} in a box, "
              f"{len(coarse)} at level of detail 0.05")
        stats = c.stats("example-diamonds")
        print("stats:", {k: v for k, v in stats.items() if k != "mesh"})
        assert len(part) < len(whole) and len(coarse) < len(whole)
        assert np.isfinite(whole.values).all()


if __name__ == "__main__":
    main()

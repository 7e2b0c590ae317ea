"""The examples run, on small inputs: examples/volume_to_isosurface.py
(synthetic volume) and examples/server_session.py against a diameshd."""
import os
import subprocess
import sys

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "..", "examples")


def run(*args):
    r = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_volume_to_isosurface(tmp_path):
    out = run(os.path.join(EXAMPLES, "volume_to_isosurface.py"), str(tmp_path), "--small")
    assert "watertight" in out
    for name in ("volume.vtu", "volume.ply", "volume.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    with open(tmp_path / "volume.png", "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_server_session(server):
    out = run(os.path.join(EXAMPLES, "server_session.py"), server)
    assert "extract:" in out and "stats:" in out

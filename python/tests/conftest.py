"""Fixtures: the package from the build tree, and a real diameshd on a free
port and a temporary directory (DIAMESHD: its binary, set by ctest)."""
import os
import socket
import subprocess
import time

import pytest


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    """The address of a diameshd started for the session."""
    binary = os.environ.get("DIAMESHD")
    if not binary:
        pytest.skip("DIAMESHD is not set (ctest sets it to build/bin/diameshd)")
    import diamesh
    data = tmp_path_factory.mktemp("data")
    port = free_port()
    address = f"127.0.0.1:{port}"
    log = open(data.parent / "diameshd.log", "wb")
    proc = subprocess.Popen([binary, "--listen", address, "--data-dir", str(data / "db")],
                            stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                with diamesh.Client(address, timeout=2) as c:
                    c.list()
                break
            except diamesh.UnavailableError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"diameshd did not start: see {log.name}")
                time.sleep(0.1)
        yield address
    finally:
        proc.terminate()
        proc.wait(timeout=30)
        log.close()


@pytest.fixture
def client(server):
    import diamesh
    with diamesh.Client(server) as c:
        yield c

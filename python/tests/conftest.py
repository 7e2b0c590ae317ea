"""Fixtures: the package from the build tree, and a real diameshd on a free
port and a temporary directory (DIAMESHD: its binary, set by ctest)."""
import contextlib
import os
import socket
import subprocess
import time

import pytest


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def running_server(directory, *args, token=None, tls_ca=None):
    """A diameshd on a free port with its data in directory; yields its
    address once it answers (with token and tls_ca, when its args require
    them)."""
    binary = os.environ.get("DIAMESHD")
    if not binary:
        pytest.skip("DIAMESHD is not set (ctest sets it to build/bin/diameshd)")
    import diamesh
    address = f"127.0.0.1:{free_port()}"
    log_path = os.path.join(directory, "diameshd.log")
    with open(log_path, "wb") as log:
        proc = subprocess.Popen([binary, "--listen", address, "--data-dir",
                                 os.path.join(directory, "db"), *args],
                                stdout=log, stderr=subprocess.STDOUT)
        try:
            deadline = time.monotonic() + 30
            while True:
                try:
                    with diamesh.Client(address, token=token, tls_ca=tls_ca, timeout=2) as c:
                        c.list()
                    break
                except diamesh.UnavailableError:
                    if proc.poll() is not None or time.monotonic() > deadline:
                        raise RuntimeError(f"diameshd did not start: see {log_path}")
                    time.sleep(0.1)
            yield address
        finally:
            proc.terminate()
            proc.wait(timeout=30)


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    """The address of a diameshd started for the session."""
    with running_server(str(tmp_path_factory.mktemp("server"))) as address:
        yield address


@pytest.fixture
def client(server):
    import diamesh
    with diamesh.Client(server) as c:
        yield c

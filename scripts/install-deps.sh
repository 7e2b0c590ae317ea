#!/usr/bin/env bash
# Installs the Debian 12 packages diamesh needs that are missing.
#   install-deps.sh          build and test dependencies
#   install-deps.sh --bench  also the libraries the benchmarks compare with
set -euo pipefail
packages=(g++ cmake ninja-build pkg-config libabsl-dev libcli11-dev libfmt-dev
          libgtest-dev libgmock-dev libbenchmark-dev zlib1g-dev libdeflate-dev
          libzstd-dev liblz4-dev nlohmann-json3-dev
          libgrpc++-dev protobuf-compiler protobuf-compiler-grpc libprotobuf-dev
          grpc-proto librocksdb-dev libsnappy-dev
          python3 python3-numpy python3-vtk9 python3-meshio libopenmpi-dev)
# libdeflate-dev compresses .vtu blocks in zlib's format, faster than zlib.
# nlohmann-json3-dev writes the --json outputs that carry text (table1,
# stats): a well-kept JSON library, not a hand-written escaper per command.
# python3-vtk9 and python3-meshio read the written files back in the tests,
# as ParaView and meshio users do. VTK brings Open MPI's runtime, and then
# CMake's FindMPI needs the headers too (libopenmpi-dev).
# clang checks the server's lock annotations (thread_safety_test).
# help2man makes the man pages from --help (cmake/install.cmake).
packages+=(clang-14 help2man)
# The Python package (python/): pybind11 builds its extension; grpcio and
# grpc-tools make and run its client stubs; pytest runs its tests;
# matplotlib renders the example's PNG.
packages+=(pybind11-dev python3-dev python3-grpcio python3-grpc-tools python3-pytest
           python3-matplotlib)
if [[ "${1:-}" == "--bench" ]]; then
  packages+=(libp4est-dev libcgal-dev valgrind)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

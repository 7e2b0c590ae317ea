cmake_minimum_required(VERSION 3.25)
project(diamesh VERSION 0.9.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(DIAMESH_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(DIAMESH_BENCHMARKS "Build the benchmarks" ON)
# The Python package (python/): a pybind11 extension over the same
# libraries, which must then be position-independent.
set(DIAMESH_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH
    "the Python with Debian's numpy, grpcio, meshio and VTK packages")
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE ${DIAMESH_SYSTEM_PYTHON})
find_package(pybind11 CONFIG QUIET)
option(DIAMESH_PYTHON "Build the Python package (needs pybind11-dev)" ${pybind11_FOUND})
if(DIAMESH_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  # -fPIC alone lets a global function be interposed, so g++ would stop
  # inlining it within its own file; nothing here relies on interposition.
  add_compile_options(-fno-semantic-interposition)
endif()
if(DIAMESH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wno-sign-compare)
# x86-64-v2 (2009 on: SSE4.2, POPCNT): std::popcount is an instruction, not
# a libgcc call, in the triangulation's and decoder's inner loops.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(DIAMESH_MARCH "x86-64-v2" CACHE STRING "-march for x86-64 builds")
  add_compile_options(-march=${DIAMESH_MARCH})
endif()

find_package(absl CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(GTest CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
# libdeflate compresses the .vtu blocks in zlib's format, faster than zlib
# itself. Debian ships a pkg-config file only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# Module mode for protobuf; gRPC and RocksDB through their CONFIG files.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(RocksDB CONFIG REQUIRED)

# The modules, bottom up: each folder is one target (or one per subfolder)
# that links, and includes, only the modules below it.
include(cmake/diamesh_module.cmake)
# --version of both binaries: the version above and the tree's git describe.
find_package(Git QUIET)
set(DIAMESH_GIT_DESCRIBE "not a git checkout")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE describe OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE describe_rc ERROR_QUIET)
  if(describe_rc EQUAL 0)
    set(DIAMESH_GIT_DESCRIBE "${describe}")
  endif()
endif()
configure_file(cmake/diamesh_version.h.in ${PROJECT_BINARY_DIR}/generated/diamesh_version.h @ONLY)
add_library(diamesh_version INTERFACE)
target_include_directories(diamesh_version INTERFACE ${PROJECT_BINARY_DIR}/generated)
add_subdirectory(core)
add_subdirectory(experiment)  # the paper's Table 1, on core alone
add_subdirectory(proto)
add_subdirectory(store)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(cli)
if(DIAMESH_PYTHON)
  add_subdirectory(python)
endif()
diamesh_check_layers()
include(cmake/install.cmake)

enable_testing()
add_subdirectory(tests)
if(DIAMESH_BENCHMARKS)
  add_subdirectory(bench)
endif()

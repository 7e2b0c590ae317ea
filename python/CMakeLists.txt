# The Python package `diamesh` (python/diamesh): the extension diamesh._core
# (pybind11, over core, the experiment, the client library and the command
# line's limits), the pure
# Python layer, and the gRPC stubs generated from proto/ with grpc_tools.
# Everything lands in build/python/diamesh, so that PYTHONPATH=build/python
# imports it; `cmake --install` copies that package (cmake/install.cmake).
set(DIAMESH_PYTHON_DIR ${CMAKE_BINARY_DIR}/python PARENT_SCOPE)
set(package_dir ${CMAKE_BINARY_DIR}/python/diamesh)

pybind11_add_module(diamesh_python MODULE
  ext/status.h ext/status.cc ext/arrays.h ext/offline.cc ext/extract.cc ext/module.cc)
set_target_properties(diamesh_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_include_directories(diamesh_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(diamesh_python PRIVATE diamesh_core diamesh_experiment diamesh_client
  diamesh_cli_common diamesh_version)
set(ext_files)
foreach(f ext/status.h ext/status.cc ext/arrays.h ext/offline.cc ext/extract.cc ext/module.cc)
  list(APPEND ext_files ${CMAKE_CURRENT_SOURCE_DIR}/${f})
endforeach()
# diamesh_cli_common for the command line's memory limits
# (cli/resource_limits.h), the same refusals as the commands'.
diamesh_declare_module(diamesh_python FILES ${ext_files}
  DEPS diamesh_core diamesh_experiment diamesh_client diamesh_cli_common)

# The pure-Python layer, copied next to the extension.
set(py_sources __init__.py __init__.pyi errors.py mesh.py offline.py client.py _core.pyi py.typed)
set(py_outputs)
foreach(f ${py_sources})
  add_custom_command(OUTPUT ${package_dir}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/diamesh/${f} ${package_dir}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/diamesh/${f})
  list(APPEND py_outputs ${package_dir}/${f})
endforeach()

# The stubs: diamesh/v1/mesh_service_pb2{,_grpc}.py inside the package (the
# proto's package diamesh.v1 is then diamesh's subpackage v1).
set(proto ${PROJECT_SOURCE_DIR}/proto/diamesh/v1/mesh_service.proto)
set(stubs ${package_dir}/v1/mesh_service_pb2.py ${package_dir}/v1/mesh_service_pb2_grpc.py)
add_custom_command(OUTPUT ${stubs} ${package_dir}/v1/__init__.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${package_dir}/v1
  COMMAND ${DIAMESH_SYSTEM_PYTHON} -m grpc_tools.protoc -I${PROJECT_SOURCE_DIR}/proto
          --python_out=${CMAKE_BINARY_DIR}/python --grpc_python_out=${CMAKE_BINARY_DIR}/python
          ${proto}
  COMMAND ${CMAKE_COMMAND} -E touch ${package_dir}/v1/__init__.py
  DEPENDS ${proto}
  COMMENT "grpc_tools.protoc diamesh/v1/mesh_service.proto (Python)")
add_custom_target(diamesh_python_package ALL DEPENDS ${py_outputs} ${stubs} diamesh_python)

# Generated C++ for the diamesh.v1 API, for grpc.health.v1 (the client's
# `diamesh health`; the server uses gRPC's built-in health service) and for
# grpc.reflection.v1 (served by server/reflection_v1.cc: gRPC 1.51 has only
# v1alpha).
set(DIAMESH_HEALTH_PROTO_DIR /usr/share/grpc-proto)
set(proto_files
  ${CMAKE_CURRENT_SOURCE_DIR}/diamesh/v1/mesh_service.proto
  ${DIAMESH_HEALTH_PROTO_DIR}/grpc/health/v1/health.proto
  ${DIAMESH_HEALTH_PROTO_DIR}/grpc/reflection/v1/reflection.proto)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen_dir})
set(gen_srcs)
foreach(proto ${proto_files})
  if(proto MATCHES "^${CMAKE_CURRENT_SOURCE_DIR}/")
    set(root ${CMAKE_CURRENT_SOURCE_DIR})
  else()
    set(root ${DIAMESH_HEALTH_PROTO_DIR})
  endif()
  file(RELATIVE_PATH rel ${root} ${proto})
  string(REGEX REPLACE "\\.proto$" "" base ${rel})
  set(outs ${gen_dir}/${base}.pb.cc ${gen_dir}/${base}.pb.h
           ${gen_dir}/${base}.grpc.pb.cc ${gen_dir}/${base}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND protobuf::protoc
      --proto_path=${root}
      --cpp_out=${gen_dir}
      --grpc_out=${gen_dir}
      --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
      ${proto}
    DEPENDS ${proto} protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "protoc ${rel}")
  list(APPEND gen_srcs ${gen_dir}/${base}.pb.cc ${gen_dir}/${base}.grpc.pb.cc)
endforeach()
add_library(diamesh_proto ${gen_srcs})
target_include_directories(diamesh_proto PUBLIC ${gen_dir})
target_link_libraries(diamesh_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
# Generated code is not ours to lint.
target_compile_options(diamesh_proto PRIVATE -w)
diamesh_declare_module(diamesh_proto)

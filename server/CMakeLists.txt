# diameshd, the mesh service: requests' fields checked (request_parsing),
# one mesh in memory and its operations (mesh_state), a Refine answer cut
# into messages (refine_answer), the gRPC handlers (mesh_service, with auth and request_log),
# reflection, and main. diamesh_server is everything but main(), so that the
# unit tests link it.
diamesh_module(diamesh_server FILES
  request_parsing.h request_parsing.cc refine_answer.h refine_answer.cc
  mesh_state.h mesh_state.cc auth.h auth.cc request_log.h request_log.cc
  mesh_service.h mesh_service.cc reflection_v1.h reflection_v1.cc
  DEPS diamesh_store diamesh_validate
  LIBS gRPC::grpc++ absl::flat_hash_map absl::str_format absl::synchronization)

diamesh_module(diameshd EXECUTABLE FILES main.cc
  DEPS diamesh_server
  LIBS gRPC::grpc++_reflection CLI11::CLI11 diamesh_version)

# The paper's experiments as libraries over core: pure computation, no
# files (callers read the fields and write what they want from the reports).
diamesh_module(diamesh_experiment FILES
  table1_pipeline.h table1_pipeline.cc table1.h table1.cc table1_report.h table1_report.cc
  DEPS diamesh_core
  LIBS absl::status absl::statusor absl::strings fmt::fmt nlohmann_json::nlohmann_json)

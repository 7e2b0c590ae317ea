#include "server/reflection_v1.h"

#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/server_builder_plugin.h>
#include <grpcpp/impl/server_initializer.h>

#include <string>
#include <unordered_set>
#include <vector>

#include "google/protobuf/descriptor.h"
#include "google/protobuf/descriptor.pb.h"
#include "grpc/reflection/v1/reflection.grpc.pb.h"

namespace diamesh::server {
namespace {

namespace rv1 = grpc::reflection::v1;
namespace pb = google::protobuf;

class ReflectionV1Service final : public rv1::ServerReflection::Service {
 public:
  // Set once, before the server starts serving.
  void SetServiceList(const std::vector<std::string>& names) { services_ = names; }

  grpc::Status ServerReflectionInfo(
      grpc::ServerContext* /*context*/,
      grpc::ServerReaderWriter<rv1::ServerReflectionResponse, rv1::ServerReflectionRequest>* stream)
      override {
    rv1::ServerReflectionRequest request;
    while (stream->Read(&request)) {
      rv1::ServerReflectionResponse response;
      grpc::Status st;
      switch (request.message_request_case()) {
        case rv1::ServerReflectionRequest::kFileByFilename:
          st = File(pool_->FindFileByName(request.file_by_filename()), "File not found.", &response);
          break;
        case rv1::ServerReflectionRequest::kFileContainingSymbol:
          st = File(pool_->FindFileContainingSymbol(request.file_containing_symbol()),
                    "Symbol not found.", &response);
          break;
        case rv1::ServerReflectionRequest::kFileContainingExtension: {
          const rv1::ExtensionRequest& ext = request.file_containing_extension();
          const pb::Descriptor* type = pool_->FindMessageTypeByName(ext.containing_type());
          if (!type) {
            st = grpc::Status(grpc::StatusCode::NOT_FOUND, "Type not found.");
            break;
          }
          const pb::FieldDescriptor* field = pool_->FindExtensionByNumber(type, ext.extension_number());
          st = File(field ? field->file() : nullptr, "Extension not found.", &response);
          break;
        }
        case rv1::ServerReflectionRequest::kAllExtensionNumbersOfType: {
          const std::string& name = request.all_extension_numbers_of_type();
          const pb::Descriptor* type = pool_->FindMessageTypeByName(name);
          if (!type) {
            st = grpc::Status(grpc::StatusCode::NOT_FOUND, "Type not found.");
            break;
          }
          std::vector<const pb::FieldDescriptor*> exts;
          pool_->FindAllExtensions(type, &exts);
          rv1::ExtensionNumberResponse* out = response.mutable_all_extension_numbers_response();
          out->set_base_type_name(name);
          for (const pb::FieldDescriptor* f : exts) out->add_extension_number(f->number());
          break;
        }
        case rv1::ServerReflectionRequest::kListServices:
          for (const std::string& s : services_) {
            response.mutable_list_services_response()->add_service()->set_name(s);
          }
          break;
        case rv1::ServerReflectionRequest::MESSAGE_REQUEST_NOT_SET:
          st = grpc::Status(grpc::StatusCode::UNIMPLEMENTED, "no message_request set");
          break;
      }
      if (!st.ok()) {
        response.mutable_error_response()->set_error_code(st.error_code());
        response.mutable_error_response()->set_error_message(st.error_message());
      }
      response.set_valid_host(request.host());
      *response.mutable_original_request() = request;
      if (!stream->Write(response)) break;
    }
    return grpc::Status::OK;
  }

 private:
  // The file's descriptor, then each of its transitive dependencies once,
  // as the v1alpha service sends them.
  grpc::Status File(const pb::FileDescriptor* file, const char* not_found,
                    rv1::ServerReflectionResponse* response) {
    if (!file) return grpc::Status(grpc::StatusCode::NOT_FOUND, not_found);
    std::unordered_set<std::string> seen;
    AddFile(file, response->mutable_file_descriptor_response(), seen);
    return grpc::Status::OK;
  }
  void AddFile(const pb::FileDescriptor* file, rv1::FileDescriptorResponse* out,
               std::unordered_set<std::string>& seen) {
    if (!seen.insert(file->name()).second) return;
    pb::FileDescriptorProto proto;
    file->CopyTo(&proto);
    out->add_file_descriptor_proto(proto.SerializeAsString());
    for (int i = 0; i < file->dependency_count(); ++i) AddFile(file->dependency(i), out, seen);
  }

  const pb::DescriptorPool* pool_ = pb::DescriptorPool::generated_pool();
  std::vector<std::string> services_;
};

class ReflectionV1Plugin final : public grpc::ServerBuilderPlugin {
 public:
  std::string name() override { return "diamesh_reflection_v1"; }
  void InitServer(grpc::ServerInitializer* si) override { si->RegisterService(service_); }
  void Finish(grpc::ServerInitializer* si) override {
    if (const std::vector<std::string>* names = si->GetServiceList()) service_->SetServiceList(*names);
  }
  void ChangeArguments(const std::string& /*name*/, void* /*value*/) override {}
  bool has_sync_methods() const override { return true; }
  bool has_async_methods() const override { return false; }

 private:
  std::shared_ptr<ReflectionV1Service> service_ = std::make_shared<ReflectionV1Service>();
};

class ReflectionV1BuilderOption final : public grpc::ServerBuilderOption {
 public:
  void UpdateArguments(grpc::ChannelArguments* /*args*/) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    plugins->push_back(std::make_unique<ReflectionV1Plugin>());
  }
};

}  // namespace

std::unique_ptr<grpc::ServerBuilderOption> ReflectionV1Option() {
  return std::make_unique<ReflectionV1BuilderOption>();
}

}  // namespace diamesh::server

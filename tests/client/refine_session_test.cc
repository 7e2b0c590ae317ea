// RefineSession::Read against servers of both kinds of Refine answers: a
// fake MeshService (the generated base class, on loopback) that answers
// each request with one message and no "diamesh-refine-answers" metadata,
// as servers before chunked answers did, and one that splits every answer
// in two and says so.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <memory>

#include "absl/strings/str_cat.h"
#include "client/mesh_client.h"
#include "diamesh/v1/mesh_service.grpc.pb.h"

namespace diamesh::client {
namespace {

// Answers request i with version i + 1 and one added simplex per message
// (2D, grid 1), in `parts` messages; announces the chunking when asked.
class FakeService : public v1::MeshService::Service {
 public:
  FakeService(int parts, bool announce) : parts_(parts), announce_(announce) {}
  grpc::Status Refine(grpc::ServerContext* context,
                      grpc::ServerReaderWriter<v1::RefineResponse, v1::RefineRequest>* stream)
      override {
    if (announce_) context->AddInitialMetadata("diamesh-refine-answers", "chunked");
    v1::RefineRequest req;
    for (uint64_t i = 0; stream->Read(&req); ++i) {
      for (int p = 0; p < parts_; ++p) {
        v1::RefineResponse r;
        r.set_request_id(req.request_id());
        r.set_version(i + 1);
        if (p == 0) r.mutable_status()->set_code(0);
        v1::Simplices* s = r.mutable_added();
        s->set_dim(2);
        s->set_grid(1);
        for (uint32_t c : {0u, 0u, 2u, 0u, 2u, 2u}) s->add_coords(c);
        if (announce_) r.set_last(p + 1 == parts_);
        if (!stream->Write(r)) return grpc::Status::OK;
      }
    }
    return grpc::Status::OK;
  }

 private:
  int parts_;
  bool announce_;
};

std::vector<v1::RefineResponse> RunAgainst(FakeService& service, int requests) {
  grpc::ServerBuilder b;
  int port = 0;
  b.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  b.RegisterService(&service);
  std::unique_ptr<grpc::Server> server = b.BuildAndStart();
  EXPECT_NE(port, 0);
  absl::StatusOr<MeshClient> c = MeshClient::Connect(absl::StrCat("127.0.0.1:", port), {});
  EXPECT_TRUE(c.ok()) << c.status();
  std::vector<v1::RefineRequest> reqs(requests);
  for (int i = 0; i < requests; ++i) reqs[i].set_request_id(100 + i);
  absl::StatusOr<std::vector<v1::RefineResponse>> out = c->RefineAll(reqs);
  EXPECT_TRUE(out.ok()) << out.status();
  server->Shutdown();
  return out.ok() ? *out : std::vector<v1::RefineResponse>{};
}

TEST(RefineSession, AServerWithoutChunkedAnswersGivesOneMessagePerAnswer) {
  FakeService old_server(/*parts=*/1, /*announce=*/false);
  const std::vector<v1::RefineResponse> out = RunAgainst(old_server, 3);
  ASSERT_EQ(out.size(), 3u);
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].request_id(), 100 + i);
    EXPECT_EQ(out[i].version(), i + 1);
    EXPECT_TRUE(out[i].last());
    EXPECT_EQ(out[i].added().coords_size(), 6);
  }
}

TEST(RefineSession, ChunkedAnswersAreMergedInOrder) {
  FakeService server(/*parts=*/2, /*announce=*/true);
  const std::vector<v1::RefineResponse> out = RunAgainst(server, 3);
  ASSERT_EQ(out.size(), 3u);
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].request_id(), 100 + i);
    EXPECT_EQ(out[i].version(), i + 1);
    EXPECT_TRUE(out[i].last());
    EXPECT_EQ(out[i].added().coords_size(), 12);  // both messages' simplices
    EXPECT_EQ(out[i].added().dim(), 2);
  }
}

}  // namespace
}  // namespace diamesh::client

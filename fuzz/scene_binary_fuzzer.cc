// libFuzzer target: binary laminate.v1.Scene bytes (what a gRPC SubmitJob
// carries) -> parse -> validated solver scene (SceneFromProto), and the cache
// key. Either the bytes are rejected or validation answers with a value or an
// InvalidArgument status; never a crash, a hang, a leak or undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "laminate/v1/scene.pb.h"
#include "proto_convert/scene_convert.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  laminate::v1::Scene scene;
  if (!scene.ParseFromArray(data, static_cast<int>(size))) return 0;
  if (laminate::convert::SceneHash(scene).size() != 64) std::abort();
  auto solver_scene = laminate::convert::SceneFromProto(scene);
  if (!solver_scene.ok() && !absl::IsInvalidArgument(solver_scene.status())) std::abort();
  return 0;
}

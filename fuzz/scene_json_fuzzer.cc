// libFuzzer target: scene JSON text -> laminate.v1.Scene (SceneFromJson) ->
// validated solver scene (SceneFromProto), plus the cache key of whatever
// parsed. Any input must give a value or an InvalidArgument status: never a
// crash, a hang, a leak or undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "absl/strings/string_view.h"
#include "proto_convert/scene_convert.h"
#include "proto_convert/scene_json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const absl::string_view json(reinterpret_cast<const char*>(data), size);
  auto scene = laminate::convert::SceneFromJson(json);
  if (!scene.ok()) {
    if (!absl::IsInvalidArgument(scene.status())) std::abort();
    return 0;
  }
  // Hashing works on any scene, valid or not.
  if (laminate::convert::SceneHash(*scene).size() != 64) std::abort();
  auto solver_scene = laminate::convert::SceneFromProto(*scene);
  if (!solver_scene.ok() && !absl::IsInvalidArgument(solver_scene.status())) std::abort();
  return 0;
}

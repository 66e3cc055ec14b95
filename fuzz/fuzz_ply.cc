// PLY tables (binary and ASCII), the labelled point cloud readers (vertex labels, or face ids as
// in Replica's mesh_semantic.ply) and the field reader on them.
#include "framework/io/instance_ground_truth.h"
#include "framework/io/ply.h"
#include "framework/scene/field_ply.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ccgs;
  const auto path = fuzz::WriteInput("input.ply", data, size);
  fuzz::Refusable([&] { io::ReadPly(path); });
  fuzz::Refusable([&] { io::ReadSegmentedPointCloudPly(path); });
  fuzz::Refusable([&] { io::ReadInstanceGroundTruthPly(path); });
  fuzz::Refusable([&] { scene::ReadFieldOrPointCloudPly(path, 0.01f); });
  return 0;
}

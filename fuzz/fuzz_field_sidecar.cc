// The field sidecar JSON (classifier, class names) beside a fixed two-Gaussian field file.
#include "framework/scene/field_ply.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ccgs;
  static const std::filesystem::path ply = [] {
    sdk::GaussianField field;
    field.identity_dim = 2;
    field.means = {0, 0, 0, 1, 0, 0};
    field.log_scales.assign(6, -3.0f);
    field.rotations = {1, 0, 0, 0, 1, 0, 0, 0};
    field.opacity_logits = {0, 0};
    field.sh.assign(6, 0.0f);
    field.identity = {1, 0, 0, 1};
    field.labels = {1, 2};
    const auto p = fuzz::WorkDir() / "field.ply";
    scene::WriteFieldPly(p, field, {.identity = true, .sidecar = false});
    return p;
  }();
  fuzz::WriteFile(scene::FieldSidecarPath(ply), data, size);
  scene::FieldMetadata metadata;
  fuzz::Refusable([&] { scene::ReadFieldPly(ply, &metadata); });
  return 0;
}

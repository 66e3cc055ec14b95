#include "framework/run/run_outputs.h"

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/io/image_io.h"
#include "framework/io/ply.h"
#include "framework/scene/field_ply.h"

namespace ccgs::run {
namespace fs = std::filesystem;

std::vector<std::string> WriteRunOutputs(const pipeline::PipelineResult& result, std::span<const sdk::Frame> frames,
                                         const fs::path& output_dir) {
  core::EnsureWritableDirectory(output_dir);
  std::vector<std::string> written;
  const auto& masks = result.association.masks.empty() ? result.masks : result.association.masks;
  if (!masks.empty()) {
    core::EnsureWritableDirectory(output_dir / "masks" / "preview");
    core::ParallelFor(static_cast<std::int64_t>(masks.size()), [&](std::int64_t i) {
      const std::string name = i < static_cast<std::int64_t>(frames.size()) ? frames[i].name : std::to_string(i);
      io::WriteLabelPng(output_dir / "masks" / (name + ".png"), masks[i].labels);
      io::WriteImagePng(output_dir / "masks" / "preview" / (name + ".png"), io::ColourizeLabels(masks[i].labels));
    });
    written.push_back("masks/ (" + std::to_string(masks.size()) + " id images and previews)");
  }
  if (result.association.cloud.size() > 0) {
    io::WriteSegmentedPointCloudPly(output_dir / "segmented_cloud.ply", result.association.cloud);
    written.push_back("segmented_cloud.ply");
  }
  if (result.has_field) {
    scene::FieldMetadata metadata;
    metadata.up = result.up;
    scene::WriteFieldPly(output_dir / "field.ply", result.field, {}, &metadata);
    written.push_back("field.ply");
  }
  return written;
}

}  // namespace ccgs::run

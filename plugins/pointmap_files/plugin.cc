// The pointmap_files plugin: per-frame .npy pointmaps (DUSt3R / MASt3R form); see pointmap_files.h.
#include <stdexcept>

#include "ccgs/sdk/plugin.h"
#include "plugins/pointmap_files/pointmap_files.h"

namespace ccgs::pointmap_files {
namespace {

const sdk::OptionSchema<PointmapFilesOptions>& PointmapFilesSchema() {
  using O = PointmapFilesOptions;
  static const sdk::OptionSchema<O> schema{
      sdk::Text("dir", &O::dir, "folder of <frame name>.npy (or <index>.npy) and optional <name>_conf.npy").Required(),
      sdk::Number("min_confidence", &O::min_confidence, sdk::AnyNumber(), "confidences at or below become 0 (point unused)")};
  return schema;
}

class FilesPointmapProvider : public sdk::PointmapProvider {
 public:
  explicit FilesPointmapProvider(const PointmapFilesOptions& options) : options_(options) {
    if (!std::filesystem::is_directory(options_.dir)) {
      throw std::invalid_argument("option 'dir': '" + options_.dir.string() + "' is not a folder");
    }
  }
  sdk::Status Compute(std::span<const sdk::Frame> frames, const sdk::ProgressCallback& progress,
                      std::vector<sdk::Pointmap>* out) override {
    return sdk::Guard([&] {
      out->clear();
      for (std::size_t i = 0; i < frames.size(); ++i) {
        out->push_back(ReadFramePointmap(frames[i], options_));
        if (!sdk::ReportProgress(progress, {"pointmaps", static_cast<std::int64_t>(i + 1),
                                            static_cast<std::int64_t>(frames.size()), {}})) {
          break;
        }
      }
      return sdk::Status::Ok();
    });
  }

 private:
  PointmapFilesOptions options_;
};

}  // namespace
}  // namespace ccgs::pointmap_files

CCGS_PLUGIN(ccgs::sdk::PointmapProvider, ccgs::pointmap_files::FilesPointmapProvider, "org.ccgs.pointmap.files", "1.0.0",
            "Reads per-frame .npy pointmaps (H x W x 3 world points, optional _conf.npy), as DUSt3R/MASt3R give",
            ccgs::pointmap_files::PointmapFilesSchema)

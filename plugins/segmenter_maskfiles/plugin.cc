// The segmenter_maskfiles plugin: precomputed masks (SAM folders or id PNGs); see mask_files.h.
#include <stdexcept>

#include "ccgs/sdk/plugin.h"
#include "plugins/segmenter_maskfiles/mask_files.h"

namespace ccgs::segmenter_maskfiles {
namespace {

struct MaskFilesOptions {
  std::filesystem::path dir;
};

const sdk::OptionSchema<MaskFilesOptions>& MaskFilesSchema() {
  static const sdk::OptionSchema<MaskFilesOptions> schema{
      sdk::Text("dir", &MaskFilesOptions::dir, "folder holding <frame>/metadata.csv folders or <frame>.png id images")
          .Required()};
  return schema;
}

class MaskFilesSegmenter : public sdk::Segmenter {
 public:
  explicit MaskFilesSegmenter(const MaskFilesOptions& options) : dir_(options.dir) {
    if (!std::filesystem::is_directory(dir_)) throw std::invalid_argument("option 'dir': '" + dir_.string() + "' is not a folder");
  }
  sdk::Status Segment(const sdk::Frame& frame, sdk::MaskSet* out) override {
    return sdk::Guard([&] {
      *out = ReadFrameMasks(frame, dir_);
      return sdk::Status::Ok();
    });
  }

 private:
  std::filesystem::path dir_;
};

}  // namespace
}  // namespace ccgs::segmenter_maskfiles

CCGS_PLUGIN(ccgs::sdk::Segmenter, ccgs::segmenter_maskfiles::MaskFilesSegmenter, "org.ccgs.segmenter.maskfiles", "1.0.0",
            "Reads precomputed masks: SAM automatic-mask-generator folders (binary PNGs + metadata.csv, "
            "smaller on top) or single-channel id PNGs",
            ccgs::segmenter_maskfiles::MaskFilesSchema)

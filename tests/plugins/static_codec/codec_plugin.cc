// A segmenter that labels every pixel with the version of the codec it calls: its own static copy
// (2) or, when the host's copy took the call over, the host's (1).
#include "ccgs/sdk/sdk.h"

extern "C" int ccgs_test_codec_version();

using namespace ccgs::sdk;

namespace {

class CodecSegmenter : public Segmenter {
 public:
  explicit CodecSegmenter(const NoOptions&) {}
  Status Segment(const Frame& frame, MaskSet* out) override {
    out->labels = LabelImage(frame.rgb.width, frame.rgb.height, 1, static_cast<label_t>(ccgs_test_codec_version()));
    out->masks.clear();
    return Status::Ok();
  }
};

}  // namespace

CCGS_PLUGIN(Segmenter, CodecSegmenter, PLUGIN_ID, "1.0.0", "Labels pixels with its codec's version (test)",
            ccgs::sdk::NoOptionSchema)

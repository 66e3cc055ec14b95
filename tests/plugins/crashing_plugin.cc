// A segmenter that dereferences a null pointer on the frame with index 2 (the first two frames
// succeed): what a buggy third-party plugin does. The host must name the stage, the plugin and the
// frame before the process ends, and leave no staging folder behind. The undefined-behaviour
// sanitizer is off for this one function: under it the store would be reported and turned into
// SIGABRT, while the crash being tested is the segmentation fault a release build gets.
#include "ccgs/sdk/sdk.h"

using namespace ccgs::sdk;

namespace {

class CrashingSegmenter : public Segmenter {
 public:
  explicit CrashingSegmenter(const NoOptions&) {}
  __attribute__((no_sanitize("undefined"))) Status Segment(const Frame& frame, MaskSet* out) override {
    if (frame.index == 2) {
      volatile int* nowhere = nullptr;
      *nowhere = 1;
    }
    out->labels = LabelImage(frame.rgb.width, frame.rgb.height, 1);
    out->masks.clear();
    return Status::Ok();
  }
};

}  // namespace

CCGS_PLUGIN(Segmenter, CrashingSegmenter, "org.ccgs.test.crashing", "1.0.0", "Crashes on frame 2 (test)",
            ccgs::sdk::NoOptionSchema)

// An example third-party segmenter: connected regions of pixels brighter than a threshold,
// 4-connected, each region one mask; regions smaller than min_area are dropped.
#include <cstdint>
#include <vector>

#include "ccgs/sdk/sdk.h"

namespace {

using namespace ccgs::sdk;

// The options, with their defaults. Each is declared once more, in the table below: key, member,
// range, help. The host checks a config against that table before it creates anything, the SDK
// parses and range-checks the values, and `ccgs plugins` shows the table.
struct ThresholdOptions {
  double threshold = 128;
  std::int64_t min_area = 16;
};

const OptionSchema<ThresholdOptions>& ThresholdSchema() {
  static const OptionSchema<ThresholdOptions> schema{
      Number("threshold", &ThresholdOptions::threshold, Between(0, 255), "brightness cut-off"),
      Int("min_area", &ThresholdOptions::min_area, 1, 1 << 30, "smallest region kept, in pixels")};
  return schema;
}

class ThresholdSegmenter : public Segmenter {
 public:
  // Receives the parsed, checked options; may throw (the message reaches the user).
  explicit ThresholdSegmenter(const ThresholdOptions& options)
      : threshold_(options.threshold), min_area_(options.min_area) {}

  Status Segment(const Frame& frame, MaskSet* out) override {
    // Guard turns any exception into an error Status: nothing may cross the plugin boundary.
    return Guard([&] {
      const ImageRgb8& rgb = frame.rgb;
      if (rgb.channels != 3 || rgb.empty()) return Status::Error(frame.name + ": expected a non-empty RGB image");
      out->frame = frame.index;
      out->labels = LabelImage(rgb.width, rgb.height, 1, kNoObject);
      out->masks.clear();
      std::vector<int> stack;
      label_t next = 1;
      for (int start = 0; start < rgb.width * rgb.height; ++start) {
        if (out->labels.pixels[start] != kNoObject || !Bright(rgb, start)) continue;
        std::vector<int> region;
        stack.push_back(start);
        out->labels.pixels[start] = next;
        while (!stack.empty()) {
          const int p = stack.back();
          stack.pop_back();
          region.push_back(p);
          const int x = p % rgb.width, y = p / rgb.width;
          const int neighbours[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
          for (const auto& n : neighbours) {
            if (n[0] < 0 || n[1] < 0 || n[0] >= rgb.width || n[1] >= rgb.height) continue;
            const int q = n[1] * rgb.width + n[0];
            if (out->labels.pixels[q] == kNoObject && Bright(rgb, q)) {
              out->labels.pixels[q] = next;
              stack.push_back(q);
            }
          }
        }
        if (static_cast<std::int64_t>(region.size()) < min_area_) {
          for (int p : region) out->labels.pixels[p] = -1;  // visited, too small
          continue;
        }
        out->masks.push_back({next, 1.0f, static_cast<std::int64_t>(region.size())});
        ++next;
      }
      for (auto& l : out->labels.pixels) {
        if (l < 0) l = kNoObject;
      }
      return Status::Ok();
    });
  }

 private:
  bool Bright(const ImageRgb8& rgb, int p) const {
    const std::uint8_t* c = &rgb.pixels[static_cast<std::size_t>(p) * 3];
    return (c[0] + c[1] + c[2]) / 3.0 > threshold_;
  }
  double threshold_;
  std::int64_t min_area_;
};

}  // namespace

CCGS_PLUGIN(ccgs::sdk::Segmenter, ThresholdSegmenter, "org.example.segmenter.threshold", "1.0.0",
            "Connected bright regions (example third-party plugin)", ThresholdSchema)

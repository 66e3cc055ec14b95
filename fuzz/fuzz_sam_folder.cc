// A SAM automatic-mask folder as the segmenter_maskfiles plugin reads it: the input is
// metadata.csv; masks 0.png and 1.png exist (4x3, one pixel each).
#include "framework/io/image_io.h"
#include "fuzz/fuzz_input.h"
#include "plugins/segmenter_maskfiles/mask_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ccgs;
  static const std::filesystem::path dir = [] {
    const auto d = fuzz::WorkDir() / "masks";
    std::filesystem::create_directories(d / "rgb_0");
    for (int i = 0; i < 2; ++i) {
      sdk::LabelImage mask(4, 3, 1, 0);
      mask.pixels[static_cast<std::size_t>(i)] = 1;
      io::WriteLabelPng(d / "rgb_0" / (std::to_string(i) + ".png"), mask);
    }
    return d;
  }();
  fuzz::WriteFile(dir / "rgb_0" / "metadata.csv", data, size);
  sdk::Frame frame;
  frame.name = "rgb_0";
  frame.rgb = sdk::ImageRgb8(4, 3, 3);
  fuzz::Refusable([&] { segmenter_maskfiles::ReadFrameMasks(frame, dir); });
  return 0;
}

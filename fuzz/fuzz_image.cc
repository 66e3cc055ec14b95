// The image decode path (PNG, JPEG and whatever else OpenCV recognises) as colour, depth and ids.
#include "framework/io/image_io.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ccgs;
  const auto path = fuzz::WriteInput("input.png", data, size);
  fuzz::Refusable([&] { io::ReadImageRgb8(path); });
  fuzz::Refusable([&] { io::ReadDepthPng(path); });
  fuzz::Refusable([&] { io::ReadLabelPng(path); });
  return 0;
}

// NumPy .npy arrays, and the pointmap_files plugin's reading of them as a frame's pointmap.
#include "framework/io/npy.h"
#include "fuzz/fuzz_input.h"
#include "plugins/pointmap_files/pointmap_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ccgs;
  const auto path = fuzz::WriteInput("pm/rgb_0.npy", data, size);
  fuzz::Refusable([&] { io::ReadNpy(path); });
  pointmap_files::PointmapFilesOptions options;
  options.dir = path.parent_path();
  sdk::Frame frame;
  frame.name = "rgb_0";
  frame.rgb = sdk::ImageRgb8(8, 6, 3);
  fuzz::Refusable([&] { pointmap_files::ReadFramePointmap(frame, options); });
  return 0;
}

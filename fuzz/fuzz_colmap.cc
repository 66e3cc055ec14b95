// COLMAP models, text and binary. The first byte picks the form; the next two give where the
// input splits into the cameras file and the images file.
#include "framework/io/dataset.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ccgs;
  if (size < 3) return 0;
  const bool binary = data[0] & 1;
  const std::size_t split = std::min<std::size_t>(size - 3, (std::size_t{data[1]} << 8) | data[2]);
  const auto root = fuzz::WorkDir() / "colmap";
  std::filesystem::remove_all(root);
  std::filesystem::create_directories(root / "images");
  const std::string extension = binary ? ".bin" : ".txt";
  fuzz::WriteFile(root / "sparse" / "0" / ("cameras" + extension), data + 3, split);
  fuzz::WriteFile(root / "sparse" / "0" / ("images" + extension), data + 3 + split, size - 3 - split);
  fuzz::Refusable([&] { io::ScanColmap(root.string()); });
  return 0;
}

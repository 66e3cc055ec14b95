// The text metadata of the Replica and ScanNet layouts: traj_w_c.txt, a ScanNet pose file and
// ScanNet intrinsics. The first byte picks which file the rest of the input becomes; the images
// are two fixed 4x3 frames written once.
#include "framework/io/dataset.h"
#include "framework/io/image_io.h"
#include "fuzz/fuzz_input.h"

namespace {

const std::filesystem::path& Layouts() {
  static const std::filesystem::path root = [] {
    using namespace ccgs;
    const auto r = fuzz::WorkDir() / "layouts";
    const sdk::ImageRgb8 image(4, 3, 3, 128);
    std::filesystem::create_directories(r / "replica" / "rgb");
    std::filesystem::create_directories(r / "scannet" / "color");
    for (int i = 0; i < 2; ++i) {
      io::WriteImagePng(r / "replica" / "rgb" / ("rgb_" + std::to_string(i) + ".png"), image);
      io::WriteImagePng(r / "scannet" / "color" / (std::to_string(i) + ".png"), image);
    }
    return r;
  }();
  return root;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ccgs;
  if (size < 1) return 0;
  const auto& root = Layouts();
  static const std::string kIdentity = "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  static const std::string kIntrinsics = "2 0 2 0\n0 2 1.5 0\n0 0 1 0\n0 0 0 1\n";
  const auto text = [](const std::string& s) { return reinterpret_cast<const std::uint8_t*>(s.data()); };
  switch (data[0] % 3) {
    case 0:
      fuzz::WriteFile(root / "replica" / "traj_w_c.txt", data + 1, size - 1);
      fuzz::Refusable([&] { io::ScanReplica((root / "replica").string()); });
      break;
    case 1:
      fuzz::WriteFile(root / "scannet" / "intrinsic" / "intrinsic_color.txt", text(kIntrinsics), kIntrinsics.size());
      fuzz::WriteFile(root / "scannet" / "pose" / "0.txt", text(kIdentity), kIdentity.size());
      fuzz::WriteFile(root / "scannet" / "pose" / "1.txt", data + 1, size - 1);
      fuzz::Refusable([&] { io::ScanScanNet((root / "scannet").string()); });
      break;
    default:
      fuzz::WriteFile(root / "scannet" / "intrinsic" / "intrinsic_color.txt", data + 1, size - 1);
      fuzz::WriteFile(root / "scannet" / "pose" / "1.txt", text(kIdentity), kIdentity.size());
      fuzz::Refusable([&] { io::ScanScanNet((root / "scannet").string()); });
      break;
  }
  return 0;
}

#include "framework/io/image_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "framework/core/check.h"

namespace ccgs::io {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("ccgs_io_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void Truncate(const fs::path& path, std::size_t keep) {
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(std::min(keep, bytes.size())));
}

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ImageIo, RgbRoundTripKeepsChannelOrder) {
  const fs::path dir = TempDir("rgb");
  sdk::ImageRgb8 image(7, 5, 3);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = static_cast<std::uint8_t>(i * 7);
  WriteImagePng(dir / "a.png", image);
  const sdk::ImageRgb8 back = ReadImageRgb8(dir / "a.png");
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 5);
  EXPECT_EQ(back.channels, 3);
  EXPECT_EQ(back.pixels, image.pixels);
  const ImageFileInfo info = ReadImageInfo(dir / "a.png");
  EXPECT_EQ(info.width, 7);
  EXPECT_EQ(info.channels, 3);
  // A grey image comes back as RGB with equal channels.
  sdk::ImageRgb8 grey(4, 3, 1, 77);
  WriteImagePng(dir / "g.png", grey);
  const sdk::ImageRgb8 grey_back = ReadImageRgb8(dir / "g.png");
  ASSERT_EQ(grey_back.channels, 3);
  EXPECT_EQ(grey_back.at(2, 1)[1], 77);
  fs::remove_all(dir);
}

TEST(ImageIo, DepthRoundTripWithinHalfMillimetre) {
  const fs::path dir = TempDir("depth");
  sdk::DepthImage depth(16, 9, 1);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> d(0.2f, 8.0f);
  for (float& v : depth.pixels) v = d(rng);
  depth.pixels[5] = 0.0f;
  depth.pixels[6] = 100.0f;  // beyond 16-bit range: written as "no reading"
  WriteDepthPng(dir / "d.png", depth);
  const sdk::DepthImage back = ReadDepthPng(dir / "d.png");
  ASSERT_EQ(back.pixels.size(), depth.pixels.size());
  for (std::size_t i = 0; i < depth.pixels.size(); ++i) {
    if (i == 5 || i == 6) {
      EXPECT_EQ(back.pixels[i], 0.0f);
    } else {
      EXPECT_NEAR(back.pixels[i], depth.pixels[i], 0.0005f + 1e-6f);
    }
  }
  fs::remove_all(dir);
}

TEST(ImageIo, LabelsRoundTripSixteenBitAndRefuseNegative) {
  const fs::path dir = TempDir("labels");
  sdk::LabelImage labels(6, 4, 1);
  for (std::size_t i = 0; i < labels.pixels.size(); ++i) labels.pixels[i] = static_cast<sdk::label_t>(i * 2700);
  WriteLabelPng(dir / "l.png", labels);
  EXPECT_EQ(ReadLabelPng(dir / "l.png").pixels, labels.pixels);
  labels.pixels[3] = -1;
  EXPECT_THROW(WriteLabelPng(dir / "bad.png", labels), Error);
  EXPECT_FALSE(fs::exists(dir / "bad.png"));
  // A colour image is not a label image.
  sdk::ImageRgb8 colour(3, 3, 3);
  colour.pixels[1] = 200;
  WriteImagePng(dir / "c.png", colour);
  const std::string message = ErrorOf([&] { ReadLabelPng(dir / "c.png"); });
  EXPECT_NE(message.find("c.png"), std::string::npos) << message;
  EXPECT_NE(message.find("single-channel"), std::string::npos) << message;
  fs::remove_all(dir);
}

TEST(ImageIo, ErrorsNameTheFile) {
  const fs::path dir = TempDir("errors");
  std::string message = ErrorOf([&] { ReadImageRgb8(dir / "missing.png"); });
  EXPECT_NE(message.find("missing.png"), std::string::npos) << message;
  EXPECT_NE(message.find("not found"), std::string::npos) << message;

  { std::ofstream(dir / "junk.png") << "this is not an image"; }
  message = ErrorOf([&] { ReadImageRgb8(dir / "junk.png"); });
  EXPECT_NE(message.find("junk.png"), std::string::npos) << message;

  sdk::ImageRgb8 image(64, 48, 3);
  std::mt19937 rng(1);
  for (auto& v : image.pixels) v = static_cast<std::uint8_t>(rng());
  WriteImagePng(dir / "cut.png", image);
  Truncate(dir / "cut.png", fs::file_size(dir / "cut.png") / 2);
  message = ErrorOf([&] { ReadImageRgb8(dir / "cut.png"); });
  EXPECT_NE(message.find("cut.png"), std::string::npos) << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;

  // A JPEG written by OpenCV and cut: the decoder alone would return a grey-filled image.
  WriteImagePng(dir / "whole.jpg", image);
  Truncate(dir / "whole.jpg", fs::file_size(dir / "whole.jpg") - 100);
  message = ErrorOf([&] { ReadImageRgb8(dir / "whole.jpg"); });
  EXPECT_NE(message.find("whole.jpg"), std::string::npos) << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  fs::remove_all(dir);
}

TEST(ImageIo, OnlyKnownFormatsReachTheDecoders) {
  const fs::path dir = TempDir("formats");
  // What the image fuzzer found: 'DICM' at byte 128 makes OpenCV hand the bytes to GDCM's DICOM
  // reader, which aborts the process on this input. It must be an error naming the file.
  std::string dicom(120, 'c');
  dicom += std::string("\x89PNG\r\n\x1a\nDICMND\x1a", 16);
  { std::ofstream(dir / "frame.png", std::ios::binary) << dicom; }
  std::string message = ErrorOf([&] { ReadImageRgb8(dir / "frame.png"); });
  EXPECT_NE(message.find("frame.png"), std::string::npos) << message;
  EXPECT_NE(message.find("not an image of a format read here"), std::string::npos) << message;
  // A well-formed image of another kind OpenCV could decode (Radiance HDR) is refused the same way.
  { std::ofstream(dir / "sky.png", std::ios::binary) << "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 1\n\x80\x80\x80\x80"; }
  message = ErrorOf([&] { ReadImageRgb8(dir / "sky.png"); });
  EXPECT_NE(message.find("not an image of a format read here"), std::string::npos) << message;
  // The formats read still are (OpenCV writes each by the file's extension).
  sdk::ImageRgb8 image(8, 6, 3);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = static_cast<std::uint8_t>(i * 7);
  for (const char* name : {"a.png", "a.jpg", "a.tif", "a.bmp", "a.ppm"}) {
    const fs::path file = dir / name;
    WriteImagePng(file, image);  // the format follows the file name
    const sdk::ImageRgb8 read = ReadImageRgb8(file);
    EXPECT_EQ(read.width, 8) << name;
    EXPECT_EQ(read.height, 6) << name;
    if (std::string(name) != "a.jpg") {
      EXPECT_EQ(read.pixels, image.pixels) << name;  // the lossless formats give the pixels back
    }
  }
  fs::remove_all(dir);
}

TEST(ImageIo, ResizeNearestKeepsIdsAndAreaAverages) {
  sdk::LabelImage labels(4, 4, 1);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) labels.at(x, y)[0] = (x < 2 ? 1 : 2) + (y < 2 ? 0 : 10);
  const sdk::LabelImage small = ResizeLabels(labels, 2, 2);
  EXPECT_EQ(small.pixels, (std::vector<sdk::label_t>{1, 2, 11, 12}));
  const sdk::LabelImage big = ResizeLabels(labels, 8, 8);
  EXPECT_EQ(big.at(7, 7)[0], 12);
  EXPECT_EQ(big.at(0, 0)[0], 1);

  sdk::ImageRgb8 rgb(2, 2, 3);
  for (int i = 0; i < 4; ++i) std::fill_n(rgb.pixels.begin() + i * 3, 3, static_cast<std::uint8_t>(i * 40));
  const sdk::ImageRgb8 one = ResizeRgb(rgb, 1, 1);
  EXPECT_NEAR(one.pixels[0], (0 + 40 + 80 + 120) / 4, 1);
}

TEST(ImageIo, LabelColoursAreStableAndDistinct) {
  EXPECT_EQ(LabelColour(0), (std::array<std::uint8_t, 3>{0, 0, 0}));
  EXPECT_EQ(LabelColour(17), LabelColour(17));
  for (int a = 1; a < 40; ++a) {
    const auto ca = LabelColour(a), cb = LabelColour(a + 1);
    const int diff = std::abs(ca[0] - cb[0]) + std::abs(ca[1] - cb[1]) + std::abs(ca[2] - cb[2]);
    EXPECT_GT(diff, 30) << a;
  }
  sdk::LabelImage labels(2, 1, 1);
  labels.pixels = {0, 5};
  const sdk::ImageRgb8 preview = ColourizeLabels(labels);
  EXPECT_EQ(preview.pixels[0], 0);
  EXPECT_EQ(preview.pixels[3], LabelColour(5)[0]);
}

}  // namespace
}  // namespace ccgs::io

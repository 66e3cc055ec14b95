#include "framework/io/image_io.h"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/io/input_file.h"
#include "framework/io/limits.h"

namespace ccgs::io {
namespace fs = std::filesystem;
namespace {

std::vector<std::uint8_t> ReadBytes(const fs::path& path) {
  CheckRegularFile(path);
  std::ifstream in(path, std::ios::binary);
  CCGS_CHECK_INPUT(in, path.string() << ": cannot open for reading");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  CCGS_CHECK_INPUT(size <= std::streamoff{INT_MAX}, path.string() << ": image file of " << size
                                                                  << " bytes is larger than an image decoder reads (2 GiB)");
  in.seekg(0, std::ios::beg);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(std::max<std::streamoff>(size, 0)));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  CCGS_CHECK_INPUT(in.gcount() == static_cast<std::streamsize>(bytes.size()),
                   path.string() << ": read failed");
  CCGS_CHECK_INPUT(!bytes.empty(), path.string() << ": file is empty");
  return bytes;
}

// The formats read, by their leading bytes: PNG, JPEG, TIFF (and BigTIFF), BMP, WebP and
// PNM (P1..P6). OpenCV would otherwise hand any other bytes to whichever of its decoders claims
// them, among them DICOM through GDCM, which aborts the process on a malformed file (the image
// fuzzer found one); an unknown format is an error naming the file before any decoder runs.
enum class ImageFormat { kUnknown, kPng, kJpeg, kTiff, kBmp, kWebp, kPnm };

ImageFormat FormatOf(const std::vector<std::uint8_t>& b) {
  const auto starts = [&](std::initializer_list<std::uint8_t> magic, std::size_t at = 0) {
    return b.size() >= at + magic.size() && std::equal(magic.begin(), magic.end(), b.begin() + static_cast<std::ptrdiff_t>(at));
  };
  if (starts({0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A})) return ImageFormat::kPng;
  if (starts({0xFF, 0xD8, 0xFF})) return ImageFormat::kJpeg;
  if (starts({'I', 'I', 0x2A, 0x00}) || starts({'M', 'M', 0x00, 0x2A}) || starts({'I', 'I', 0x2B, 0x00}) ||
      starts({'M', 'M', 0x00, 0x2B}))
    return ImageFormat::kTiff;
  if (starts({'B', 'M'})) return ImageFormat::kBmp;
  if (starts({'R', 'I', 'F', 'F'}) && starts({'W', 'E', 'B', 'P'}, 8)) return ImageFormat::kWebp;
  if (b.size() >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6' && std::isspace(b[2])) return ImageFormat::kPnm;
  return ImageFormat::kUnknown;
}

// OpenCV's decoders fill a truncated JPEG with grey and sometimes accept a PNG cut after its last
// IDAT chunk, so look for the end markers ourselves.
void CheckComplete(const fs::path& path, const std::vector<std::uint8_t>& b, ImageFormat format) {
  if (format == ImageFormat::kPng) {
    static const std::uint8_t kIend[4] = {'I', 'E', 'N', 'D'};
    const std::size_t tail = std::min<std::size_t>(b.size(), 64);
    const bool found =
        std::search(b.end() - static_cast<std::ptrdiff_t>(tail), b.end(), kIend, kIend + 4) != b.end();
    CCGS_CHECK_INPUT(found, path.string() << ": truncated PNG (no IEND chunk at the end)");
  } else if (format == ImageFormat::kJpeg) {
    const std::size_t tail = std::min<std::size_t>(b.size(), 1024);
    bool found = false;
    for (std::size_t i = b.size() - tail; i + 1 < b.size(); ++i) {
      if (b[i] == 0xFF && b[i + 1] == 0xD9) found = true;
    }
    CCGS_CHECK_INPUT(found, path.string() << ": truncated JPEG (no end-of-image marker)");
  }
}

// The size a PNG or JPEG header declares, checked against the pixel limit before the decoder
// allocates for it ({0, 0} for other formats, which OpenCV bounds with CV_IO_MAX_IMAGE_PIXELS).
void CheckDeclaredSize(const fs::path& path, const std::vector<std::uint8_t>& b, ImageFormat format) {
  const auto be32 = [&](std::size_t at) {
    return (std::uint64_t{b[at]} << 24) | (std::uint64_t{b[at + 1]} << 16) | (std::uint64_t{b[at + 2]} << 8) | b[at + 3];
  };
  if (format == ImageFormat::kPng && b.size() >= 24 && std::equal(b.begin() + 12, b.begin() + 16, "IHDR")) {
    CheckImageSize(path, be32(16), be32(20));
    return;
  }
  if (format != ImageFormat::kJpeg) return;
  // JPEG: walk the marker segments to the first start-of-frame.
  std::size_t at = 2;
  while (at + 9 < b.size()) {
    if (b[at] != 0xFF) return;
    const std::uint8_t marker = b[at + 1];
    if (marker == 0xFF) {
      ++at;
      continue;
    }
    const std::size_t length = (std::size_t{b[at + 2]} << 8) | b[at + 3];
    const bool start_of_frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (start_of_frame) {
      const std::uint64_t height = (std::uint64_t{b[at + 5]} << 8) | b[at + 6];
      const std::uint64_t width = (std::uint64_t{b[at + 7]} << 8) | b[at + 8];
      CheckImageSize(path, width, height);
      return;
    }
    if (length < 2) return;
    at += 2 + length;
  }
}

cv::Mat Decode(const fs::path& path) {
  const std::vector<std::uint8_t> bytes = ReadBytes(path);
  const ImageFormat format = FormatOf(bytes);
  CCGS_CHECK_INPUT(format != ImageFormat::kUnknown,
                   path.string() << ": not an image of a format read here (PNG, JPEG, TIFF, BMP, WebP or PNM)");
  CheckComplete(path, bytes, format);
  CheckDeclaredSize(path, bytes, format);
  cv::Mat mat;
  try {
    mat = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<std::uint8_t*>(bytes.data())),
                       cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    CCGS_CHECK_INPUT(false, path.string() << ": cannot decode image: " << e.err);
  } catch (const std::bad_alloc&) {
    CCGS_CHECK_INPUT(false, path.string() << ": not enough memory to decode the image");
  }
  CCGS_CHECK_INPUT(!mat.empty(), path.string() << ": not a readable image (unknown format or corrupt data)");
  return mat;
}

cv::Mat SingleChannel(const fs::path& path, const cv::Mat& mat, const char* what) {
  CCGS_CHECK_INPUT(mat.depth() == CV_8U || mat.depth() == CV_16U,
                   path.string() << ": " << what << " image must be 8- or 16-bit, not OpenCV depth " << mat.depth());
  if (mat.channels() == 1) return mat;
  // Some tools save grey ids as RGB with equal channels; accept that, refuse real colour.
  std::vector<cv::Mat> planes;
  cv::split(mat, planes);
  for (std::size_t c = 1; c < std::min<std::size_t>(planes.size(), 3); ++c) {
    CCGS_CHECK_INPUT(cv::countNonZero(planes[c] != planes[0]) == 0,
                     path.string() << ": " << what << " image must be single-channel, found " << mat.channels()
                                   << " differing channels");
  }
  return planes[0];
}

template <typename T>
cv::Mat WrapConst(const sdk::Image<T>& image, int type) {
  return cv::Mat(image.height, image.width, CV_MAKETYPE(type, image.channels), const_cast<T*>(image.pixels.data()));
}

void WriteMat(const fs::path& path, const cv::Mat& mat) {
  core::WriteFileAtomically(path, [&](const fs::path& temporary) {
    bool ok = false;
    try {
      ok = cv::imwrite(temporary.string(), mat);
    } catch (const cv::Exception& e) {
      CCGS_CHECK(false, path.string() << ": cannot encode image: " << e.what());
    }
    CCGS_CHECK(ok, path.string() << ": cannot write image");
  });
}

void CheckSize(int width, int height) {
  CCGS_CHECK(width > 0 && height > 0, "resize target " << width << "x" << height << " must be positive");
}

}  // namespace

sdk::ImageRgb8 ReadImageRgb8(const fs::path& path) {
  const cv::Mat mat = Decode(path);
  CCGS_CHECK_INPUT(mat.depth() == CV_8U, path.string() << ": colour image must be 8-bit per channel");
  cv::Mat rgb;
  switch (mat.channels()) {
    case 1: cv::cvtColor(mat, rgb, cv::COLOR_GRAY2RGB); break;
    case 3: cv::cvtColor(mat, rgb, cv::COLOR_BGR2RGB); break;
    case 4: cv::cvtColor(mat, rgb, cv::COLOR_BGRA2RGB); break;
    default: CCGS_CHECK_INPUT(false, path.string() << ": unsupported channel count " << mat.channels());
  }
  sdk::ImageRgb8 out(rgb.cols, rgb.rows, 3);
  for (int y = 0; y < rgb.rows; ++y) std::copy_n(rgb.ptr<std::uint8_t>(y), rgb.cols * 3, out.at(0, y));
  return out;
}

sdk::DepthImage ReadDepthPng(const fs::path& path, float scale, bool treat_max_as_invalid) {
  const cv::Mat mat = SingleChannel(path, Decode(path), "depth");
  // An 8-bit depth image is almost always a visualisation saved by mistake: at the usual 1 mm per
  // unit it could not hold anything beyond 0.255 m.
  CCGS_CHECK_INPUT(mat.depth() == CV_16U, path.string() << ": depth image is 8-bit; depth must be a 16-bit PNG of "
                                                        << scale * 1000.0f << " mm per unit (8 bits end at "
                                                        << 255.0f * scale << " m)");
  sdk::DepthImage out(mat.cols, mat.rows, 1);
  for (int y = 0; y < mat.rows; ++y) {
    float* dst = out.at(0, y);
    for (int x = 0; x < mat.cols; ++x) {
      const int v = mat.at<std::uint16_t>(y, x);
      dst[x] = (v == 0 || (treat_max_as_invalid && v == 65535)) ? 0.0f : static_cast<float>(v) * scale;
    }
  }
  return out;
}

sdk::LabelImage ReadLabelPng(const fs::path& path) {
  const cv::Mat mat = SingleChannel(path, Decode(path), "label");
  sdk::LabelImage out(mat.cols, mat.rows, 1);
  for (int y = 0; y < mat.rows; ++y) {
    sdk::label_t* dst = out.at(0, y);
    for (int x = 0; x < mat.cols; ++x) {
      dst[x] = mat.depth() == CV_16U ? mat.at<std::uint16_t>(y, x) : mat.at<std::uint8_t>(y, x);
    }
  }
  return out;
}

ImageFileInfo ReadImageInfo(const fs::path& path) {
  const cv::Mat mat = Decode(path);
  return {mat.cols, mat.rows, mat.channels(), mat.depth() == CV_16U ? 16 : 8};
}

void WriteImagePng(const fs::path& path, const sdk::ImageRgb8& image) {
  CCGS_CHECK(image.channels == 1 || image.channels == 3,
             path.string() << ": can write 1- or 3-channel images, not " << image.channels);
  CCGS_CHECK(!image.empty(), path.string() << ": image is empty");
  cv::Mat mat = WrapConst(image, CV_8U);
  if (image.channels == 3) {
    cv::Mat bgr;
    cv::cvtColor(mat, bgr, cv::COLOR_RGB2BGR);
    WriteMat(path, bgr);
  } else {
    WriteMat(path, mat);
  }
}

void WriteDepthPng(const fs::path& path, const sdk::DepthImage& depth, float scale) {
  CCGS_CHECK(depth.channels == 1 && !depth.empty(), path.string() << ": depth image must be single-channel");
  CCGS_CHECK(scale > 0, path.string() << ": depth scale must be positive");
  cv::Mat mat(depth.height, depth.width, CV_16U);
  for (int y = 0; y < depth.height; ++y) {
    const float* src = depth.at(0, y);
    for (int x = 0; x < depth.width; ++x) {
      const double v = std::round(static_cast<double>(src[x]) / scale);
      mat.at<std::uint16_t>(y, x) = (std::isfinite(v) && v > 0 && v <= 65534) ? static_cast<std::uint16_t>(v) : 0;
    }
  }
  WriteMat(path, mat);
}

void WriteLabelPng(const fs::path& path, const sdk::LabelImage& labels) {
  CCGS_CHECK(labels.channels == 1 && !labels.empty(), path.string() << ": label image must be single-channel");
  cv::Mat mat(labels.height, labels.width, CV_16U);
  for (int y = 0; y < labels.height; ++y) {
    const sdk::label_t* src = labels.at(0, y);
    for (int x = 0; x < labels.width; ++x) {
      CCGS_CHECK(src[x] >= 0 && src[x] <= 65535,
                 path.string() << ": id " << src[x] << " at (" << x << ", " << y << ") does not fit 16 bits");
      mat.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(src[x]);
    }
  }
  WriteMat(path, mat);
}

sdk::ImageRgb8 ResizeRgb(const sdk::ImageRgb8& image, int width, int height) {
  CheckSize(width, height);
  if (image.width == width && image.height == height) return image;
  const bool shrink = width <= image.width && height <= image.height;
  cv::Mat dst;
  cv::resize(WrapConst(image, CV_8U), dst, cv::Size(width, height), 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  sdk::ImageRgb8 out(width, height, image.channels);
  for (int y = 0; y < height; ++y) std::copy_n(dst.ptr<std::uint8_t>(y), width * image.channels, out.at(0, y));
  return out;
}

namespace {
template <typename T>
sdk::Image<T> ResizeNearest(const sdk::Image<T>& image, int width, int height) {
  CheckSize(width, height);
  if (image.width == width && image.height == height) return image;
  sdk::Image<T> out(width, height, image.channels);
  // Sample at the source pixel whose centre is nearest to the target pixel's centre.
  for (int y = 0; y < height; ++y) {
    const int sy = std::min(image.height - 1, static_cast<int>((y + 0.5) * image.height / height));
    for (int x = 0; x < width; ++x) {
      const int sx = std::min(image.width - 1, static_cast<int>((x + 0.5) * image.width / width));
      std::copy_n(image.at(sx, sy), image.channels, out.at(x, y));
    }
  }
  return out;
}
}  // namespace

sdk::LabelImage ResizeLabels(const sdk::LabelImage& labels, int width, int height) {
  return ResizeNearest(labels, width, height);
}

sdk::DepthImage ResizeDepth(const sdk::DepthImage& depth, int width, int height) {
  return ResizeNearest(depth, width, height);
}

std::array<std::uint8_t, 3> LabelColour(sdk::label_t id) {
  if (id == sdk::kNoObject) return {0, 0, 0};
  // Golden-ratio hue steps give neighbouring ids clearly different colours; a hashed saturation
  // and value keep ids far apart in the sequence distinguishable too.
  std::uint32_t h = static_cast<std::uint32_t>(id) * 2654435761u;
  h ^= h >> 16;
  const double hue = std::fmod(static_cast<double>(id) * 0.618033988749895, 1.0) * 6.0;
  const double s = 0.55 + 0.45 * ((h & 0xFF) / 255.0);
  const double v = 0.70 + 0.30 * (((h >> 8) & 0xFF) / 255.0);
  const int sector = static_cast<int>(hue) % 6;
  const double f = hue - std::floor(hue);
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = 0, g = 0, b = 0;
  switch (sector) {
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
  }
  auto to8 = [](double c) { return static_cast<std::uint8_t>(std::lround(std::clamp(c, 0.0, 1.0) * 255)); };
  return {to8(r), to8(g), to8(b)};
}

sdk::ImageRgb8 ColourizeLabels(const sdk::LabelImage& labels) {
  sdk::ImageRgb8 out(labels.width, labels.height, 3);
  for (std::size_t i = 0; i < labels.pixel_count(); ++i) {
    const auto c = LabelColour(labels.pixels[i * labels.channels]);
    std::copy(c.begin(), c.end(), out.pixels.begin() + static_cast<std::ptrdiff_t>(i * 3));
  }
  return out;
}

}  // namespace ccgs::io

// Reading and writing the image files datasets are made of (colour, 16-bit depth, label PNGs),
// resizing them to a working resolution and colourising label images for previews. OpenCV stays
// inside image_io.cc; callers see only sdk::Image types. Every error names the file at fault.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>

#include "ccgs/sdk/types.h"

namespace ccgs::io {

// Any 8-bit colour or grey image (PNG, JPEG, …) as 3-channel RGB; an alpha channel is dropped.
// Throws ccgs::InputError naming the file when it is missing, unreadable, truncated or not 8-bit.
sdk::ImageRgb8 ReadImageRgb8(const std::filesystem::path& path);

// A single-channel 16-bit depth PNG as metres: value * scale. 0 stays 0 ("no reading"); 65535
// becomes 0 when treat_max_as_invalid (some sensors write it for invalid pixels). An 8-bit image
// is refused naming the file (it cannot hold metric depth).
sdk::DepthImage ReadDepthPng(const std::filesystem::path& path, float scale = 1.0f / 1000.0f,
                             bool treat_max_as_invalid = true);

// A single-channel 8- or 16-bit PNG whose pixel values are ids (instance or class).
sdk::LabelImage ReadLabelPng(const std::filesystem::path& path);

// Width, height and channel count of an image file, decoding it fully (checks it is readable).
struct ImageFileInfo {
  int width = 0;
  int height = 0;
  int channels = 0;
  int bit_depth = 8;
};
ImageFileInfo ReadImageInfo(const std::filesystem::path& path);

// Writers; each goes through core::WriteFileAtomically. The format follows the extension (.png
// for depth and labels, which need 16 bits).
void WriteImagePng(const std::filesystem::path& path, const sdk::ImageRgb8& image);  // 1 or 3 channels
// Depth in metres to a 16-bit PNG of round(depth / scale); values beyond 65534 * scale or
// non-finite are written as 0 (no reading).
void WriteDepthPng(const std::filesystem::path& path, const sdk::DepthImage& depth,
                   float scale = 1.0f / 1000.0f);
// Ids to a 16-bit PNG; throws when an id is negative or above 65535.
void WriteLabelPng(const std::filesystem::path& path, const sdk::LabelImage& labels);

// Resizing to a working resolution. RGB uses area averaging when shrinking and bilinear when
// enlarging; labels and depth use nearest neighbour (no invented ids, no depth mixed across edges).
sdk::ImageRgb8 ResizeRgb(const sdk::ImageRgb8& image, int width, int height);
sdk::LabelImage ResizeLabels(const sdk::LabelImage& labels, int width, int height);
sdk::DepthImage ResizeDepth(const sdk::DepthImage& depth, int width, int height);

// A stable, well-spread colour for an id (the same id always gets the same colour in every
// preview); kNoObject is black.
std::array<std::uint8_t, 3> LabelColour(sdk::label_t id);
// A label image rendered as colours with LabelColour.
sdk::ImageRgb8 ColourizeLabels(const sdk::LabelImage& labels);

}  // namespace ccgs::io

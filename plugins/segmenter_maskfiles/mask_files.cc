#include "plugins/segmenter_maskfiles/mask_files.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/io/image_io.h"
#include "framework/io/input_file.h"
#include "framework/io/limits.h"
#include "plugins/common/frame_samples.h"
#include "plugins/common/mask_set.h"

namespace ccgs::segmenter_maskfiles {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) {
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
    cells.push_back(cell);
  }
  return cells;
}

struct SamMask {
  std::string id;
  double area = -1;
  float score = 1.0f;
};

// An id image may hold at most the mask limit of distinct ids: the associator's work grows with
// the square of the mask count.
void CheckMaskCount(const fs::path& path, const sdk::LabelImage& labels) {
  std::vector<sdk::label_t> ids(labels.pixels.begin(), labels.pixels.end());
  std::sort(ids.begin(), ids.end());
  const std::uint64_t count = static_cast<std::uint64_t>(std::unique(ids.begin(), ids.end()) - ids.begin()) -
                              (!ids.empty() && ids.front() == sdk::kNoObject ? 1 : 0);
  io::CheckLimit(path, "the number of mask ids", count, io::Limits().max_masks_per_frame, "CCGS_MAX_MASKS_PER_FRAME");
}

// A mask id names a file in the mask folder, so it may not reach outside it.
void CheckMaskId(const fs::path& csv, int row, const std::string& id) {
  CCGS_CHECK_INPUT(id.find('/') == std::string::npos && id.find('\\') == std::string::npos && id != "." &&
                       id.find("..") == std::string::npos && id.find('\0') == std::string::npos,
                   csv.string() << ": row " << row << ": mask id '" << id
                                << "' is not a file name in the mask folder (no '/', '\\' or '..')");
}

// A number cell; the whole cell must be the number.
double NumberCell(const fs::path& csv, int row, const std::string& column, const std::string& cell) {
  double value = 0;
  std::size_t used = 0;
  try {
    value = std::stod(cell, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  CCGS_CHECK_INPUT(used > 0 && used == cell.size() && std::isfinite(value),
                   csv.string() << ": row " << row << ": " << column << " '" << cell << "' is not a finite number");
  return value;
}

// SAM's folder: masks painted largest first so smaller masks end on top. The rows are checked
// against the mask limit before any image is read, and masks are painted one at a time (a
// missing area column costs a second pass that counts pixels), so memory stays one mask image.
sdk::LabelImage ReadSamFolder(const fs::path& folder, std::map<sdk::label_t, float>* scores) {
  const fs::path csv = folder / "metadata.csv";
  io::CheckRegularFile(csv);
  std::ifstream in(csv);
  CCGS_CHECK_INPUT(in, csv.string() << ": cannot be read");
  std::string line;
  CCGS_CHECK_INPUT(std::getline(in, line), csv.string() << ": empty (expected a header row)");
  const std::vector<std::string> header = SplitCsv(line);
  int area_col = -1, iou_col = -1;
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (header[c] == "area") area_col = static_cast<int>(c);
    if (header[c] == "predicted_iou") iou_col = static_cast<int>(c);
  }
  const std::uint64_t limit = io::Limits().max_masks_per_frame;
  std::vector<SamMask> masks;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = SplitCsv(line);
    CCGS_CHECK_INPUT(!cells.empty() && !cells[0].empty(), csv.string() << ": row " << row << " has no mask id");
    io::CheckLimit(csv, "the mask count", masks.size() + 1, limit, "CCGS_MAX_MASKS_PER_FRAME");
    SamMask m;
    m.id = cells[0];
    CheckMaskId(csv, row, m.id);
    if (area_col >= 0 && area_col < static_cast<int>(cells.size())) {
      m.area = NumberCell(csv, row, "area", cells[area_col]);
    }
    if (iou_col >= 0 && iou_col < static_cast<int>(cells.size())) {
      m.score = static_cast<float>(NumberCell(csv, row, "predicted_iou", cells[iou_col]));
    }
    masks.push_back(m);
  }
  const auto mask_path = [&](const SamMask& m) { return folder / (m.id + ".png"); };
  int width = 0, height = 0;
  const auto read_mask = [&](const SamMask& m) {
    sdk::LabelImage image = io::ReadLabelPng(mask_path(m));
    if (width == 0) width = image.width, height = image.height;
    CCGS_CHECK_INPUT(image.width == width && image.height == height,
                     mask_path(m).string() << ": is " << image.width << "x" << image.height << " but the other masks are "
                                           << width << "x" << height);
    return image;
  };
  for (SamMask& m : masks) {
    if (m.area >= 0) continue;
    const sdk::LabelImage image = read_mask(m);
    m.area = static_cast<double>(std::count_if(image.pixels.begin(), image.pixels.end(), [](sdk::label_t v) { return v != 0; }));
  }
  std::stable_sort(masks.begin(), masks.end(), [](const SamMask& a, const SamMask& b) { return a.area > b.area; });
  sdk::LabelImage labels;
  sdk::label_t next = 1;
  for (const SamMask& m : masks) {
    const sdk::LabelImage image = read_mask(m);
    if (labels.empty()) labels = sdk::LabelImage(image.width, image.height, 1, sdk::kNoObject);
    const sdk::label_t id = next++;
    (*scores)[id] = m.score;
    for (std::size_t p = 0; p < image.pixels.size(); ++p) {
      if (image.pixels[p] != 0) labels.pixels[p] = id;
    }
  }
  return labels;
}

}  // namespace

sdk::MaskSet ReadFrameMasks(const sdk::Frame& frame, const fs::path& dir) {
  std::vector<std::string> stems;
  if (!frame.name.empty()) stems.push_back(frame.name);
  stems.push_back(std::to_string(frame.index));
  sdk::LabelImage labels;
  std::map<sdk::label_t, float> scores;
  fs::path source;
  for (const std::string& stem : stems) {
    if (fs::exists(dir / stem / "metadata.csv")) {
      source = dir / stem;
      labels = ReadSamFolder(source, &scores);
      break;
    }
    if (fs::exists(dir / (stem + ".png"))) {
      source = dir / (stem + ".png");
      labels = io::ReadLabelPng(source);
      CheckMaskCount(source, labels);
      break;
    }
  }
  CCGS_CHECK_INPUT(!source.empty(), plugins::DescribeFrame(frame) << ": no masks in " << dir.string() << " (looked for "
                                                         << stems.front() << ".png and " << stems.front()
                                                         << "/metadata.csv)");
  auto [w, h] = plugins::FrameSize(frame);
  if (labels.empty()) {
    CCGS_WARN(source.string() << ": no masks");
    labels = sdk::LabelImage(w, h, 1, sdk::kNoObject);
  }
  if (w > 0 && h > 0 && (labels.width != w || labels.height != h)) {
    CCGS_WARN(source.string() << ": masks are " << labels.width << "x" << labels.height << ", resized to the frame's "
                              << w << "x" << h << " (nearest neighbour)");
    labels = io::ResizeLabels(labels, w, h);
  }
  sdk::MaskSet set = plugins::MakeMaskSet(frame.index, std::move(labels));
  for (auto& info : set.masks) {
    const auto it = scores.find(info.id);
    if (it != scores.end()) info.score = it->second;
  }
  return set;
}

}  // namespace ccgs::segmenter_maskfiles

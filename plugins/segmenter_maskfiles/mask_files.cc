#include "plugins/segmenter_maskfiles/mask_files.h"

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/io/image_io.h"
#include "plugins/association_common/frame_samples.h"
#include "plugins/association_common/mask_set.h"

namespace ccgs::association {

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

// SAM's folder: masks painted largest first so smaller masks end on top.
sdk::LabelImage ReadSamFolder(const fs::path& folder, std::map<sdk::label_t, float>* scores) {
  const fs::path csv = folder / "metadata.csv";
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
  std::vector<SamMask> masks;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = SplitCsv(line);
    CCGS_CHECK_INPUT(!cells.empty() && !cells[0].empty(), csv.string() << ": row " << row << " has no mask id");
    SamMask m;
    m.id = cells[0];
    try {
      if (area_col >= 0 && area_col < static_cast<int>(cells.size())) m.area = std::stod(cells[area_col]);
      if (iou_col >= 0 && iou_col < static_cast<int>(cells.size())) m.score = std::stof(cells[iou_col]);
    } catch (const std::exception&) {
      CCGS_CHECK_INPUT(false, csv.string() << ": row " << row << " has a value that is not a number");
    }
    masks.push_back(m);
  }
  sdk::LabelImage labels;
  std::vector<std::pair<sdk::LabelImage, SamMask>> images;
  for (const SamMask& m : masks) {
    sdk::LabelImage image = io::ReadLabelPng(folder / (m.id + ".png"));
    if (labels.empty()) {
      labels = sdk::LabelImage(image.width, image.height, 1, sdk::kNoObject);
    }
    CCGS_CHECK_INPUT(image.width == labels.width && image.height == labels.height,
                     (folder / (m.id + ".png")).string() << ": is " << image.width << "x" << image.height
                                                         << " but the other masks are " << labels.width << "x" << labels.height);
    SamMask counted = m;
    if (counted.area < 0) counted.area = static_cast<double>(std::count_if(image.pixels.begin(), image.pixels.end(), [](sdk::label_t v) { return v != 0; }));
    images.emplace_back(std::move(image), counted);
  }
  std::stable_sort(images.begin(), images.end(), [](const auto& a, const auto& b) { return a.second.area > b.second.area; });
  sdk::label_t next = 1;
  for (const auto& [image, m] : images) {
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
      break;
    }
  }
  CCGS_CHECK_INPUT(!source.empty(), DescribeFrame(frame) << ": no masks in " << dir.string() << " (looked for "
                                                         << stems.front() << ".png and " << stems.front()
                                                         << "/metadata.csv)");
  auto [w, h] = FrameSize(frame);
  if (labels.empty()) {
    CCGS_WARN(source.string() << ": no masks");
    labels = sdk::LabelImage(w, h, 1, sdk::kNoObject);
  }
  if (w > 0 && h > 0 && (labels.width != w || labels.height != h)) {
    CCGS_WARN(source.string() << ": masks are " << labels.width << "x" << labels.height << ", resized to the frame's "
                              << w << "x" << h << " (nearest neighbour)");
    labels = io::ResizeLabels(labels, w, h);
  }
  sdk::MaskSet set = MakeMaskSet(frame.index, std::move(labels));
  for (auto& info : set.masks) {
    const auto it = scores.find(info.id);
    if (it != scores.end()) info.score = it->second;
  }
  return set;
}

}  // namespace ccgs::association

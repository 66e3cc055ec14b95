#include "plugins/segmenter_noisy_gt/noisy_masks.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <limits>
#include <string>
#include <unordered_set>

#include "framework/core/check.h"

namespace ccgs::segmenter_noisy_gt {

const sdk::OptionSchema<MaskNoiseOptions>& MaskNoiseSchema() {
  using O = MaskNoiseOptions;
  using sdk::Fraction;
  using sdk::Number;
  static const sdk::OptionSchema<O> schema{
      sdk::Int("seed", &O::seed, 0, std::numeric_limits<std::int64_t>::max(),
               "noise seed (each frame draws its own noise from it)"),
      Number("split_rate", &O::split_rate, Fraction(), "chance a mask is cut in two"),
      Number("part_rate", &O::part_rate, Fraction(), "chance a nested part mask is carved out of a mask"),
      Number("merge_rate", &O::merge_rate, Fraction(), "chance per touching pair that two masks come as one"),
      Number("drop_rate", &O::drop_rate, Fraction(), "chance a mask is missing"),
      sdk::Int("boundary_px", &O::boundary_px, 0, 64, "masks are eroded or dilated by up to this many pixels"),
      sdk::Int("min_area", &O::min_area, 0, 1 << 30, "masks smaller than this many pixels are dropped")};
  return schema;
}

void MaskNoiseOptions::Check() const { MaskNoiseSchema().Check(*this); }

namespace {

struct Box {
  int x0, y0, x1, y1;  // inclusive
};

std::map<sdk::label_t, Box> Boxes(const sdk::LabelImage& img) {
  std::map<sdk::label_t, Box> boxes;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const sdk::label_t l = img.pixels[static_cast<std::size_t>(y) * img.width + x];
      if (l == sdk::kNoObject) continue;
      auto [it, fresh] = boxes.emplace(l, Box{x, y, x, y});
      if (!fresh) {
        Box& b = it->second;
        b.x0 = std::min(b.x0, x), b.y0 = std::min(b.y0, y), b.x1 = std::max(b.x1, x), b.y1 = std::max(b.y1, y);
      }
    }
  }
  return boxes;
}

// One step of 4-neighbour erosion (grow = false) or dilation of mask `m` inside its box.
void MorphStep(sdk::LabelImage* img, sdk::label_t m, Box* box, bool grow) {
  const int w = img->width, h = img->height;
  if (grow) box->x0 = std::max(0, box->x0 - 1), box->y0 = std::max(0, box->y0 - 1),
            box->x1 = std::min(w - 1, box->x1 + 1), box->y1 = std::min(h - 1, box->y1 + 1);
  std::vector<std::size_t> change;
  auto at = [&](int x, int y) { return img->pixels[static_cast<std::size_t>(y) * w + x]; };
  for (int y = box->y0; y <= box->y1; ++y) {
    for (int x = box->x0; x <= box->x1; ++x) {
      const bool inside = at(x, y) == m;
      if (inside == grow) continue;
      bool edge = false;
      const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
      for (int k = 0; k < 4 && !edge; ++k) {
        if (nx[k] < 0 || ny[k] < 0 || nx[k] >= w || ny[k] >= h) continue;
        edge = (at(nx[k], ny[k]) == m) != inside;
      }
      if (edge) change.push_back(static_cast<std::size_t>(y) * w + x);
    }
  }
  for (std::size_t p : change) img->pixels[p] = grow ? m : sdk::kNoObject;
}

}  // namespace

sdk::LabelImage MakeNoisyMasks(const sdk::LabelImage& ground_truth, const MaskNoiseOptions& options, sdk::frame_t frame) {
  options.Check();
  CCGS_CHECK_INPUT(ground_truth.channels == 1 && ground_truth.pixels.size() == ground_truth.pixel_count(),
                   "noisy masks: ground truth must be a one-channel label image");
  std::seed_seq seq{static_cast<std::uint32_t>(options.seed), static_cast<std::uint32_t>(options.seed >> 32),
                    static_cast<std::uint32_t>(frame), 0x9e3779b9u};
  std::mt19937_64 rng(seq);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  sdk::LabelImage img = ground_truth;
  const int w = img.width, h = img.height;
  sdk::label_t next = 1;
  for (sdk::label_t l : img.pixels) next = std::max(next, static_cast<sdk::label_t>(l + 1));

  // Boundary jitter, masks in random order (a dilated mask bleeds over its neighbours).
  auto boxes = Boxes(img);
  std::vector<sdk::label_t> order;
  for (const auto& [id, box] : boxes) order.push_back(id);
  std::shuffle(order.begin(), order.end(), rng);
  if (options.boundary_px > 0) {
    for (sdk::label_t m : order) {
      const int steps = std::uniform_int_distribution<int>(-options.boundary_px, options.boundary_px)(rng);
      for (int s = 0; s < std::abs(steps); ++s) MorphStep(&img, m, &boxes[m], steps > 0);
    }
  }
  // Merges of touching masks: each mask takes part in at most one merge.
  std::set<std::pair<sdk::label_t, sdk::label_t>> touching;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const sdk::label_t a = img.pixels[static_cast<std::size_t>(y) * w + x];
      if (a == sdk::kNoObject) continue;
      const sdk::label_t r = x + 1 < w ? img.pixels[static_cast<std::size_t>(y) * w + x + 1] : sdk::kNoObject;
      const sdk::label_t d = y + 1 < h ? img.pixels[static_cast<std::size_t>(y + 1) * w + x] : sdk::kNoObject;
      for (sdk::label_t b : {r, d}) {
        if (b != sdk::kNoObject && b != a) touching.emplace(std::min(a, b), std::max(a, b));
      }
    }
  }
  std::vector<std::pair<sdk::label_t, sdk::label_t>> pairs(touching.begin(), touching.end());
  std::shuffle(pairs.begin(), pairs.end(), rng);
  std::map<sdk::label_t, sdk::label_t> merged_into;
  std::unordered_set<sdk::label_t> in_merge;
  for (const auto& [a, b] : pairs) {
    if (in_merge.count(a) || in_merge.count(b) || uniform(rng) >= options.merge_rate) continue;
    in_merge.insert(a);
    in_merge.insert(b);
    merged_into[b] = a;
  }
  if (!merged_into.empty()) {
    for (sdk::label_t& l : img.pixels) {
      auto it = merged_into.find(l);
      if (it != merged_into.end()) l = it->second;
    }
  }
  // Splits and part masks, computed from each mask's pixels.
  std::map<sdk::label_t, std::vector<std::size_t>> pixels_of;
  for (std::size_t p = 0; p < img.pixels.size(); ++p) {
    if (img.pixels[p] != sdk::kNoObject) pixels_of[img.pixels[p]].push_back(p);
  }
  for (auto& [id, pixels] : pixels_of) {
    if (pixels.size() < 2) continue;
    if (uniform(rng) < options.split_rate) {
      double cx = 0, cy = 0;
      for (std::size_t p : pixels) cx += static_cast<double>(p % w), cy += static_cast<double>(p / w);
      cx /= pixels.size(), cy /= pixels.size();
      const double angle = uniform(rng) * M_PI;
      const double nx = std::cos(angle), ny = std::sin(angle);
      const sdk::label_t other = next++;
      for (std::size_t p : pixels) {
        if ((static_cast<double>(p % w) - cx) * nx + (static_cast<double>(p / w) - cy) * ny > 0) img.pixels[p] = other;
      }
    }
    if (uniform(rng) < options.part_rate) {
      const std::size_t seed_pixel = pixels[std::uniform_int_distribution<std::size_t>(0, pixels.size() - 1)(rng)];
      const double radius = 0.5 * std::sqrt(static_cast<double>(pixels.size()) / M_PI);
      const double sx = static_cast<double>(seed_pixel % w), sy = static_cast<double>(seed_pixel / w);
      const sdk::label_t part = next++;
      const sdk::label_t owner = img.pixels[seed_pixel];
      for (std::size_t p : pixels) {
        const double dx = static_cast<double>(p % w) - sx, dy = static_cast<double>(p / w) - sy;
        if (img.pixels[p] == owner && dx * dx + dy * dy <= radius * radius) img.pixels[p] = part;
      }
    }
  }
  // Drops, then fresh random ids.
  std::map<sdk::label_t, std::int64_t> area;
  for (sdk::label_t l : img.pixels) {
    if (l != sdk::kNoObject) ++area[l];
  }
  std::map<sdk::label_t, sdk::label_t> fresh;
  std::unordered_set<sdk::label_t> used;
  std::uniform_int_distribution<sdk::label_t> random_id(1, 999999);
  for (const auto& [id, a] : area) {
    if (a < options.min_area || uniform(rng) < options.drop_rate) {
      fresh[id] = sdk::kNoObject;
      continue;
    }
    sdk::label_t r;
    do {
      r = random_id(rng);
    } while (!used.insert(r).second);
    fresh[id] = r;
  }
  for (sdk::label_t& l : img.pixels) {
    if (l != sdk::kNoObject) l = fresh[l];
  }
  return img;
}

}  // namespace ccgs::segmenter_noisy_gt

#include "framework/pipeline/stage_contract.h"

#include <cmath>
#include <map>
#include <set>

#include "framework/core/check.h"
#include "framework/io/limits.h"
#include "framework/scene/field_check.h"

namespace ccgs::pipeline {
namespace {

// "segment stage (org.x.segmenter): frame rgb_0003: "
std::string Prefix(const StageOf& by, const std::string& what) {
  return by.stage + " stage (" + by.plugin + "): " + what + ": ";
}

bool Finite3(const float* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

}  // namespace

void CheckMaskSet(const sdk::MaskSet& m, const sdk::Frame& frame, const StageOf& by) {
  const std::string at = Prefix(by, "frame " + frame.name);
  CCGS_CHECK(m.labels.width == frame.rgb.width && m.labels.height == frame.rgb.height && m.labels.channels == 1 &&
                 m.labels.pixels.size() == m.labels.pixel_count(),
             at << "masks are " << m.labels.width << "x" << m.labels.height << "x" << m.labels.channels
                << ", the frame is " << frame.rgb.width << "x" << frame.rgb.height << "x1");
  std::map<sdk::label_t, std::int64_t> areas;
  for (std::size_t i = 0; i < m.labels.pixels.size(); ++i) {
    const sdk::label_t l = m.labels.pixels[i];
    CCGS_CHECK(l >= 0, at << "negative id " << l << " at pixel (" << i % m.labels.width << ", "
                          << i / m.labels.width << ")");
    if (l != sdk::kNoObject) ++areas[l];
  }
  sdk::label_t previous = sdk::kNoObject;
  for (const sdk::MaskInfo& info : m.masks) {
    CCGS_CHECK(info.id > previous, at << "mask list id " << info.id << " is not above the one before it ("
                                      << previous << "): ids must be > 0, ascending, each once");
    previous = info.id;
    const auto it = areas.find(info.id);
    CCGS_CHECK(it != areas.end(), at << "mask list names id " << info.id << ", which no pixel carries");
    CCGS_CHECK(info.area == it->second,
               at << "mask " << info.id << " has area " << info.area << " in the list, " << it->second << " pixels");
    CCGS_CHECK(std::isfinite(info.score) && info.score >= 0 && info.score <= 1,
               at << "mask " << info.id << " has score " << info.score << ", not in [0, 1]");
  }
  CCGS_CHECK(areas.size() == m.masks.size(), at << areas.size() << " ids in the label image, " << m.masks.size()
                                                << " in the mask list");
  // Every segmenter's output, not only mask files: the association's time grows about with the
  // cube of the masks per frame, so past the limit a run would take hours instead of failing.
  const std::uint64_t limit = io::Limits().max_masks_per_frame;
  CCGS_CHECK_INPUT(m.masks.size() <= limit, at << m.masks.size() << " masks, above the limit of " << limit
                                               << " per frame (raise it with CCGS_MAX_MASKS_PER_FRAME)");
}

void CheckPointmap(const sdk::Pointmap& map, const sdk::Frame& frame, const StageOf& by) {
  const std::string at = Prefix(by, "pointmap of frame " + frame.name);
  CCGS_CHECK(map.width > 0 && map.height > 0, at << "size " << map.width << "x" << map.height);
  const std::size_t n = static_cast<std::size_t>(map.width) * map.height;
  CCGS_CHECK(map.xyz.size() == 3 * n && map.confidence.size() == n,
             at << map.xyz.size() << " xyz values and " << map.confidence.size() << " confidences for "
                << map.width << "x" << map.height << " pixels (expected " << 3 * n << " and " << n << ")");
  for (std::size_t i = 0; i < n; ++i) {
    const float c = map.confidence[i];
    CCGS_CHECK(std::isfinite(c) && c >= 0, at << "confidence " << c << " at pixel " << i << " (must be finite, >= 0)");
    CCGS_CHECK(c == 0 || Finite3(&map.xyz[3 * i]), at << "non-finite point at pixel " << i << " of confidence " << c);
  }
}

void CheckAssociation(const sdk::AssociationResult& r, std::span<const sdk::Frame> frames, const StageOf& by) {
  CCGS_CHECK(r.masks.size() == frames.size(), Prefix(by, "result") << r.masks.size() << " mask sets for "
                                                                   << frames.size() << " frames");
  std::set<sdk::label_t> ids;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    CheckMaskSet(r.masks[i], frames[i], by);
    for (const sdk::MaskInfo& info : r.masks[i].masks) ids.insert(info.id);
  }
  const sdk::SegmentedPointCloud& c = r.cloud;
  const std::string at = Prefix(by, "segmented point cloud");
  CCGS_CHECK(c.xyz.size() == 3 * c.labels.size() && c.rgb.size() == 3 * c.labels.size(),
             at << c.xyz.size() << " xyz, " << c.rgb.size() << " rgb values and " << c.labels.size()
                << " labels (expected 3:3:1)");
  for (std::size_t i = 0; i < c.labels.size(); ++i) {
    CCGS_CHECK(Finite3(&c.xyz[3 * i]), at << "point " << i << " is not finite");
    const sdk::label_t l = c.labels[i];
    CCGS_CHECK(l == sdk::kNoObject || ids.count(l), at << "point " << i << " has label " << l
                                                       << ", which no mask of the sequence uses");
  }
}

void CheckField(const sdk::GaussianField& f, const StageOf& by) {
  const std::string at = by.stage + " stage (" + by.plugin + "): field";
  // The checks of every field reader and writer; a violation here is the plugin's fault, not the
  // user's input, so it is reported as a failure rather than an input error.
  try {
    scene::CheckField(f, at);
  } catch (const InputError& e) {
    throw Error(e.what());
  }
  std::size_t bad = 0, first = 0;
  for (std::size_t r = 0; r < f.size(); ++r)
    if (!scene::FiniteGaussian(f, r) && bad++ == 0) first = r;
  CCGS_CHECK(bad == 0, at << ": " << bad << " of " << f.size()
                          << " Gaussians have a NaN or infinite parameter (first in row " << first << ")");
}

}  // namespace ccgs::pipeline

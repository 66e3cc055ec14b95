#include "plugins/association/pointmap_association.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <memory>
#include <sstream>
#include <unordered_map>

#include "ccgs/sdk/options.h"
#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/algorithms/linear_assignment.h"
#include "framework/algorithms/point_index.h"
#include "plugins/common/frame_samples.h"
#include "plugins/association/label_field.h"
#include "plugins/common/mask_set.h"
#include "plugins/association/surface_prior.h"
#include "framework/algorithms/voxel_map.h"

namespace ccgs::association {

const sdk::OptionSchema<PointmapAssociationOptions>& PointmapAssociationSchema() {
  using O = PointmapAssociationOptions;
  using sdk::AtLeast;
  using sdk::Number;
  const sdk::Range share{0, 1, true, false};  // (0, 1]
  static const sdk::OptionSchema<O> schema{
      sdk::Choice("mode", &O::mode, {{"accumulated", AssociationMode::kAccumulated}, {"adjacent", AssociationMode::kAdjacent}},
                  "'accumulated' (match against the voxelised field of all earlier frames) or 'adjacent' (the "
                  "paper: previous frame only)"),
      sdk::Choice("search", &O::search, {{"kdtree", NeighbourSearch::kKdTree}, {"voxel", NeighbourSearch::kVoxelHash}},
                  "adjacent mode nearest-partner search, 'kdtree' (exact) or 'voxel' (hash, approximate)"),
      Number("voxel_size", &O::voxel_size, AtLeast(0),
             "voxel edge of the field and of P^s in world units; 0 = twice the median point spacing"),
      Number("tau", &O::tau, AtLeast(0), "adjacent mode farthest partner distance; 0 = twice the voxel size"),
      Number("max_cost", &O::max_cost, sdk::Fraction(),
             "pairs with cost 1 - overlap/min(|Ma|,|Mb|) above this stay unmatched (new id)"),
      sdk::Int("sample_stride", &O::sample_stride, 0, 64,
               "match every n-th pixel in x and y; 0 = about 20000 samples per frame"),
      Number("min_confidence", &O::min_confidence, sdk::AnyNumber(), "points with confidence <= this are ignored"),
      Number("join_fraction", &O::join_fraction, share,
             "an unmatched mask with this share of its points on one object joins it (while merging, in the "
             "relabelling pass)"),
      Number("split_share", &O::split_share, share, "least share of a mask an absorbed object must make up"),
      Number("split_cover", &O::split_cover, share,
             "a mask covering this fraction of an object's visible points absorbs it; a mask absorbing two "
             "objects is split between them"),
      sdk::Int("min_absorbed", &O::min_absorbed, 1, 1 << 30, "fewest samples of an object a mask must cover to absorb it"),
      sdk::Int("merge_min_frames", &O::merge_min_frames, 0, 1 << 30,
               "ids one mask covers together in this many frames of the sequence (0 = never merge) ..."),
      Number("merge_fraction", &O::merge_fraction, share,
             "... and in this fraction of the frames that see both become one id"),
      sdk::Flag("merge_surfaces", &O::merge_surfaces,
                "two ids on one plane that touch (pieces of a wall) need one such frame, not merge_min_frames"),
      Number("new_part_fraction", &O::new_part_fraction, share,
             "a matched mask with this fraction of its points on unknown space gives that part a provisional id "
             "(1 = off)"),
      sdk::Int("min_object_voxels", &O::min_object_voxels, 0, 1 << 30,
               "relabelling pass: a mask whose id owns fewer voxels of the finished field takes the id its points "
               "land on most (0 = off)"),
      sdk::Flag("refine", &O::refine, "relabel every frame against the finished field")};
  return schema;
}

void PointmapAssociationOptions::Check() const {
  PointmapAssociationSchema().Check(*this);
  if (max_objects < 1 || max_objects > sdk::kMaxLabel) {
    throw std::invalid_argument("pointmap association: 'max_objects' must be in [1, 2^31 - 1]");
  }
}

namespace {

// Fewest unlanded samples that make a provisional new part.
constexpr int kMinNewPart = 16;

std::uint64_t PairKey(sdk::label_t a, sdk::label_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

// Hands out global ids up to a limit, with a clear message past it.
class IdSource {
 public:
  explicit IdSource(std::int64_t max_objects) : max_(max_objects) {}
  sdk::label_t Next(const sdk::Frame& frame) {
    CCGS_CHECK_INPUT(next_ <= max_, plugins::DescribeFrame(frame)
                                        << ": more than " << max_
                                        << " objects: the association ran out of object ids (label_t)");
    return static_cast<sdk::label_t>(next_++);
  }
  sdk::label_t last() const { return static_cast<sdk::label_t>(next_ - 1); }

 private:
  std::int64_t max_;
  std::int64_t next_ = 1;
};

// The masks of one frame against the ids it overlaps: a dense histogram over the touched ids.
struct Overlap {
  std::vector<sdk::label_t> columns;  // id of each column
  std::vector<int> counts;            // [masks * columns]
  std::vector<int> column_visible;    // [columns]: samples of the frame landing on the id
  int masks = 0;
  int at(int m, int c) const { return counts[static_cast<std::size_t>(m) * columns.size() + c]; }
};

// Builds the histogram from per-sample (mask, id) pairs; `visible_ids` are ids of every landed
// sample (mask or not), `sample_masks` the masks of the samples (-1 none).
Overlap CountOverlap(int masks, const std::vector<int>& sample_masks, const std::vector<sdk::label_t>& sample_ids) {
  Overlap o;
  o.masks = masks;
  std::unordered_map<sdk::label_t, int> column_of;
  for (sdk::label_t id : sample_ids) {
    if (id != sdk::kNoObject && column_of.emplace(id, static_cast<int>(o.columns.size())).second) {
      o.columns.push_back(id);
    }
  }
  const std::size_t cols = o.columns.size();
  o.counts.assign(static_cast<std::size_t>(masks) * cols, 0);
  o.column_visible.assign(cols, 0);
  int last_id = sdk::kNoObject, last_col = -1;
  for (std::size_t s = 0; s < sample_ids.size(); ++s) {
    const sdk::label_t id = sample_ids[s];
    if (id == sdk::kNoObject) continue;
    if (id != last_id) {
      last_id = id;
      last_col = column_of.at(id);
    }
    ++o.column_visible[last_col];
    if (sample_masks[s] >= 0) ++o.counts[static_cast<std::size_t>(sample_masks[s]) * cols + last_col];
  }
  return o;
}

// Partial Hungarian on C(a, b) = 1 - overlap / min(|M_a|, |M_b|). Returns per mask its column.
// With `containment` (accumulated mode), C also rises to 1 - overlap / landed(M_a), landed being
// the mask's samples that land on any object: the min-normalised cost alone matches a mask to an
// object the mask merely contains (a wall mask holding the whole of a small bin scores 0 against
// the bin), and a mask that takes a small object's id carries it onto everything else it covers.
// A mask matches an object it is part of, not one that is part of it.
std::vector<int> MatchMasks(const Overlap& o, const std::vector<int>& mask_size,
                            const std::vector<int>& column_size, double max_cost, bool containment) {
  const int rows = o.masks, cols = static_cast<int>(o.columns.size());
  std::vector<int> landed(rows, 0);
  for (int m = 0; m < rows && containment; ++m) {
    for (int c = 0; c < cols; ++c) landed[m] += o.at(m, c);
  }
  std::vector<double> cost(static_cast<std::size_t>(rows) * cols, 1.0);
  for (int m = 0; m < rows; ++m) {
    for (int c = 0; c < cols; ++c) {
      const int overlap = o.at(m, c);
      const int denom = std::max(std::min(mask_size[m], column_size[c]), containment ? landed[m] : 0);
      if (overlap > 0 && denom > 0) cost[static_cast<std::size_t>(m) * cols + c] = 1.0 - std::min(1.0, double(overlap) / denom);
    }
  }
  return algorithms::SolvePartialAssignment(cost, rows, cols, max_cost);
}

// Per mask of a frame: its id, the ids it is split between (landed pixels keep the id they land
// on when it is one of them) and the id of its pixels that land nowhere (kNoObject: its own id).
struct FrameResult {
  std::vector<sdk::label_t> mask_label;
  std::vector<std::vector<sdk::label_t>> absorbed;
  std::vector<sdk::label_t> new_part;
  std::vector<sdk::label_t> cell_landed;  // per grid cell: the id its sample landed on
};

// Writes a frame's consistent label image.
sdk::LabelImage WriteLabels(const plugins::FrameSamples& f, const FrameResult& r) {
  sdk::LabelImage out(f.width, f.height, 1, sdk::kNoObject);
  std::vector<char> per_pixel(r.mask_label.size());
  for (std::size_t m = 0; m < per_pixel.size(); ++m) {
    per_pixel[m] = !r.absorbed[m].empty() || r.new_part[m] != sdk::kNoObject;
  }
  core::ParallelFor(f.height, [&](std::int64_t y) {
    const int gy = static_cast<int>(y) / f.stride;
    const int* local = &f.local[static_cast<std::size_t>(y) * f.width];
    sdk::label_t* row = &out.pixels[static_cast<std::size_t>(y) * f.width];
    for (int x = 0; x < f.width; ++x) {
      const int m = local[x];
      if (m < 0) continue;
      sdk::label_t label = r.mask_label[m];
      if (per_pixel[m]) {
        const sdk::label_t landed = r.cell_landed[static_cast<std::size_t>(gy) * f.grid_width + x / f.stride];
        if (landed == sdk::kNoObject) {
          if (r.new_part[m] != sdk::kNoObject) label = r.new_part[m];
        } else if (std::find(r.absorbed[m].begin(), r.absorbed[m].end(), landed) != r.absorbed[m].end()) {
          label = landed;
        }
      }
      row[x] = label;
    }
  }, 16);
  return out;
}

// Accumulated-mode state shared by the forward, merging and refining passes.
struct FieldState {
  LabelField field;
  LabelUnion merges;
  // Refining pass: per resolved id, the voxels of the finished field whose majority it is.
  std::vector<std::int32_t> owned;
  int joins = 0, splits = 0, merged = 0, new_ids = 0, new_parts = 0, unowned = 0;
  explicit FieldState(float voxel) : field(voxel) {}
};

// The id each sample lands on in the field (kNoObject: unknown space), ids resolved through the
// merges; `cell_landed` (optional) gets the same per grid cell.
std::vector<sdk::label_t> LandSamples(const FieldState& state, const sdk::Pointmap& pointmap, const plugins::FrameSamples& f,
                                      std::vector<sdk::label_t>* cell_landed) {
  std::vector<sdk::label_t> sample_ids(f.samples.size(), sdk::kNoObject);
  core::ParallelForRange(static_cast<std::int64_t>(f.samples.size()), 4096, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t s = b; s < e; ++s) {
      const std::int32_t voxel = state.field.Find(&pointmap.xyz[static_cast<std::size_t>(f.sample_pixel[s]) * 3]);
      if (voxel == algorithms::VoxelMap::kMissing) continue;
      const sdk::label_t id = state.field.MajorityLabel(voxel, state.merges);
      sample_ids[s] = id;
      if (cell_landed) (*cell_landed)[f.samples[s]] = id;
    }
  });
  return sample_ids;
}

// Matches one frame against the field. In the forward pass unmatched masks get new ids; in the
// refining pass (`previous` given) unmatched masks keep their forward-pass id.
FrameResult MatchAgainstField(const PointmapAssociationOptions& opt, const sdk::Frame& frame,
                              const sdk::Pointmap& pointmap, const plugins::FrameSamples& f, FieldState* state,
                              IdSource* ids, const std::vector<sdk::label_t>* previous) {
  const int masks = static_cast<int>(f.ids.size());
  FrameResult r;
  r.cell_landed.assign(f.cell_count(), sdk::kNoObject);
  const std::vector<sdk::label_t> sample_ids = LandSamples(*state, pointmap, f, &r.cell_landed);
  const Overlap o = CountOverlap(masks, f.sample_mask, sample_ids);
  const int cols = static_cast<int>(o.columns.size());
  const std::vector<int> match = MatchMasks(o, f.mask_size, o.column_visible, opt.max_cost, /*containment=*/true);
  r.mask_label.assign(masks, sdk::kNoObject);
  r.absorbed.assign(masks, {});
  r.new_part.assign(masks, sdk::kNoObject);
  for (int m = 0; m < masks; ++m) {
    if (match[m] != algorithms::kUnassigned) r.mask_label[m] = o.columns[match[m]];
  }
  // Fragments: mostly inside one object, yet not its one-to-one match. While merging is on, the
  // forward pass gives them provisional ids instead: joining there would let a mask that is in
  // truth a second object (seen merged with the first when it first came into view) vote the
  // first object's id into its voxels for good; as an id of its own it stays apart unless masks
  // keep covering it with the first (MergeFragments), and the refining pass joins what is left.
  const bool join_fragments = previous != nullptr || opt.merge_min_frames == 0;
  for (int m = 0; m < masks && join_fragments; ++m) {
    if (r.mask_label[m] != sdk::kNoObject || f.mask_size[m] == 0) continue;
    int best = -1;
    for (int c = 0; c < cols; ++c) {
      if (best < 0 || o.at(m, c) > o.at(m, best)) best = c;
    }
    if (best >= 0 && o.at(m, best) >= opt.join_fraction * f.mask_size[m]) {
      r.mask_label[m] = o.columns[best];
      ++state->joins;
    }
  }
  // Merged masks: a mask that absorbs two or more objects is split between them (whether they
  // are one object seen in fragments is decided later, over the whole sequence: MergeFragments).
  const bool forward = previous == nullptr;
  for (int m = 0; m < masks; ++m) {
    if (f.mask_size[m] == 0) continue;
    int best_overlap = 0;
    sdk::label_t best = sdk::kNoObject;
    std::vector<sdk::label_t> absorbed;
    for (int c = 0; c < cols; ++c) {
      const int overlap = o.at(m, c);
      if (overlap >= opt.min_absorbed && overlap >= opt.split_share * f.mask_size[m] &&
          overlap >= opt.split_cover * o.column_visible[c]) {
        absorbed.push_back(o.columns[c]);
        if (overlap > best_overlap) best_overlap = overlap, best = o.columns[c];
      }
    }
    if (absorbed.size() < 2) continue;
    r.mask_label[m] = best;  // pixels that land nowhere go with the largest share
    std::sort(absorbed.begin(), absorbed.end());
    r.absorbed[m] = std::move(absorbed);
    ++state->splits;
  }
  for (int m = 0; m < masks; ++m) {
    if (r.mask_label[m] != sdk::kNoObject) continue;
    if (forward) {
      r.mask_label[m] = ids->Next(frame);
      state->merges.Grow(r.mask_label[m]);
      ++state->new_ids;
    } else {
      r.mask_label[m] = (*previous)[m];
      // A forward-pass id that owns (almost) no voxel of the finished field is one the consensus
      // of all views overruled: a fragment born in one frame whose voxels later masks outvoted,
      // typically on a thin object whose neighbours' masks keep bleeding over it. Its mask takes
      // the id most of its points carry now rather than keep an id nothing else in 3D has.
      const sdk::label_t root = state->merges.Find(r.mask_label[m]);
      if (static_cast<std::size_t>(root) < state->owned.size() && state->owned[root] < opt.min_object_voxels) {
        int best = -1;
        for (int c = 0; c < cols; ++c) {
          if (o.at(m, c) > 0 && (best < 0 || o.at(m, c) > o.at(m, best))) best = c;
        }
        if (best >= 0) r.mask_label[m] = o.columns[best], ++state->unowned;
      }
    }
  }
  if (forward && opt.new_part_fraction < 1) {
    // New territory inside a matched mask: its own provisional id, merged back by MergeFragments
    // when later frames keep showing it with the mask's object.
    std::vector<int> unlanded(masks, 0);
    for (std::size_t i = 0; i < f.samples.size(); ++i) {
      if (f.sample_mask[i] >= 0 && sample_ids[i] == sdk::kNoObject) ++unlanded[f.sample_mask[i]];
    }
    for (int m = 0; m < masks; ++m) {
      const int landed = f.mask_size[m] - unlanded[m];
      if (landed < opt.min_absorbed || unlanded[m] < kMinNewPart || unlanded[m] < opt.new_part_fraction * f.mask_size[m]) continue;
      const sdk::label_t part = ids->Next(frame);
      state->merges.Grow(part);
      r.new_part[m] = part;
      ++state->new_parts;
    }
  }
  return r;
}

void AddFrameToField(const plugins::FrameSamples& f, const sdk::Frame& frame, const sdk::Pointmap& pointmap,
                     const sdk::LabelImage& labels, LabelField* field) {
  const bool has_rgb = frame.rgb.width == f.width && frame.rgb.height == f.height && frame.rgb.channels == 3;
  for (std::size_t s = 0; s < f.samples.size(); ++s) {
    const std::size_t p = static_cast<std::size_t>(f.sample_pixel[s]);
    field->Add(&pointmap.xyz[p * 3], has_rgb ? &frame.rgb.pixels[p * 3] : nullptr, labels.pixels[p]);
  }
}

// Adjacent mode: the previous frame's points and masks, searchable.
class PreviousFrame {
 public:
  PreviousFrame(const PointmapAssociationOptions& opt, const plugins::FrameSamples& f, const sdk::Pointmap& pm, float tau)
      : tau2_(tau * tau), inv_tau_(1.0f / tau), search_(opt.search) {
    if (search_ == NeighbourSearch::kKdTree) {
      std::vector<float> xyz(f.samples.size() * 3);
      for (std::size_t s = 0; s < f.samples.size(); ++s) {
        std::copy_n(&pm.xyz[static_cast<std::size_t>(f.sample_pixel[s]) * 3], 3, &xyz[s * 3]);
      }
      index_ = std::make_unique<algorithms::PointIndex>(xyz);
      sample_mask_ = f.sample_mask;
    } else {
      for (std::size_t s = 0; s < f.samples.size(); ++s) {
        const std::uint64_t key = algorithms::VoxelKey(&pm.xyz[static_cast<std::size_t>(f.sample_pixel[s]) * 3], inv_tau_);
        if (key == algorithms::kNoVoxel) continue;
        bool inserted = false;
        const std::int32_t v = voxels_.FindOrInsert(key, &inserted);
        if (inserted) votes_.push_back({-1, 0});
        auto& [mask, count] = votes_[v];  // one-slot majority vote
        if (count == 0) {
          mask = f.sample_mask[s];
          count = 1;
        } else if (mask == f.sample_mask[s]) {
          ++count;
        } else {
          --count;
        }
      }
    }
  }
  // Mask of the partner of a point, -1 when none within tau (or it has no mask).
  int PartnerMask(const float* xyz) const {
    if (search_ == NeighbourSearch::kKdTree) {
      float d2 = 0;
      const std::int64_t i = index_->Nearest(xyz, &d2);
      return (i >= 0 && d2 <= tau2_) ? sample_mask_[i] : -1;
    }
    const std::uint64_t key = algorithms::VoxelKey(xyz, inv_tau_);
    if (key == algorithms::kNoVoxel) return -1;
    const std::int32_t v = voxels_.Find(key);
    return (v == algorithms::VoxelMap::kMissing || votes_[v].second == 0) ? -1 : votes_[v].first;
  }

 private:
  float tau2_, inv_tau_;
  NeighbourSearch search_;
  std::unique_ptr<algorithms::PointIndex> index_;
  std::vector<int> sample_mask_;
  algorithms::VoxelMap voxels_;
  std::vector<std::pair<int, int>> votes_;
};

// The sampling stride: as given, or the one that samples about kAutoSamples pixels per frame.
int StrideFor(const PointmapAssociationOptions& opt, const sdk::Pointmap& pointmap) {
  if (opt.sample_stride > 0) return opt.sample_stride;
  constexpr double kAutoSamples = 20000;
  const double pixels = static_cast<double>(pointmap.width) * pointmap.height;
  return std::max(1, static_cast<int>(std::lround(std::sqrt(pixels / kAutoSamples))));
}

// Fragments of one object are ids that masks keep covering together; two objects are ids that
// masks keep apart (a segmenter merges touching objects now and then, and splits one object now
// and then, but not in most of the frames that see both). Over the whole sequence, against the
// finished field: for every pair of ids visible in one frame (each with at least min_absorbed
// samples landing on it), the frame counts "together" when one mask covers at least split_cover
// of both. Pairs together in at least merge_min_frames frames and at least merge_fraction of the
// frames that see both (each frame weighted by the samples of the less visible of the two) merge;
// repeated until nothing merges, since a merged group is seen anew.
// Returns the number of merges.
int MergeFragments(const PointmapAssociationOptions& opt, const sdk::AssociationInput& input, std::size_t frames,
                   FieldState* state) {
  struct PairCount {
    int together = 0;                                // frames
    double together_weight = 0, covisible_weight = 0;  // the same, weighted by the lesser visibility
  };
  constexpr int kMaxRounds = 8;
  int merged = 0;
  for (int round = 0; round < kMaxRounds; ++round) {
    std::unordered_map<std::uint64_t, PairCount> pairs;
    for (std::size_t t = 0; t < frames; ++t) {
      const plugins::FrameSamples f = plugins::SampleFrame(input.frames[t], input.masks[t], input.pointmaps[t],
                                         StrideFor(opt, input.pointmaps[t]), opt.min_confidence);
      const int masks = static_cast<int>(f.ids.size());
      const Overlap o = CountOverlap(masks, f.sample_mask, LandSamples(*state, input.pointmaps[t], f, nullptr));
      std::vector<int> visible;
      for (int c = 0; c < static_cast<int>(o.columns.size()); ++c) {
        if (o.column_visible[c] >= opt.min_absorbed) visible.push_back(c);
      }
      for (std::size_t i = 0; i < visible.size(); ++i) {
        for (std::size_t j = i + 1; j < visible.size(); ++j) {
          const int a = visible[i], b = visible[j];
          bool together = false;
          for (int m = 0; m < masks && !together; ++m) {
            together = o.at(m, a) >= opt.split_cover * o.column_visible[a] &&
                       o.at(m, b) >= opt.split_cover * o.column_visible[b];
          }
          // A frame that barely sees one of the two (a few boundary voxels) says little about it.
          const double weight = std::min(o.column_visible[a], o.column_visible[b]);
          PairCount& count = pairs[PairKey(o.columns[a], o.columns[b])];
          count.covisible_weight += weight;
          if (together) ++count.together, count.together_weight += weight;
        }
      }
    }
    // Strongest evidence first, and each id joins at most one other per round: a fragment that
    // straddles two objects (born of a merged mask) is together with each of them in some frames,
    // and merging both pairs at once would chain the two objects into one.
    // Pairs short of merge_min_frames alone merge when they are two pieces of one flat surface.
    std::vector<std::pair<double, std::uint64_t>> candidates, coplanar;
    std::vector<sdk::label_t> surface_ids;
    for (const auto& [key, count] : pairs) {
      if (count.together == 0 || count.together_weight < opt.merge_fraction * count.covisible_weight) continue;
      const double ratio = count.together_weight / count.covisible_weight;
      if (count.together >= opt.merge_min_frames) {
        candidates.push_back({ratio, key});
      } else if (opt.merge_surfaces) {
        coplanar.push_back({ratio, key});
        surface_ids.push_back(static_cast<sdk::label_t>(key >> 32));
        surface_ids.push_back(static_cast<sdk::label_t>(key & 0xffffffffu));
      }
    }
    if (!coplanar.empty()) {
      const SurfacePrior surfaces(state->field, state->merges, surface_ids);
      for (const auto& [ratio, key] : coplanar) {
        if (surfaces.CoplanarNeighbours(static_cast<sdk::label_t>(key >> 32), static_cast<sdk::label_t>(key & 0xffffffffu))) {
          candidates.push_back({ratio, key});
        }
      }
    }
    std::sort(candidates.begin(), candidates.end(), std::greater<>());
    std::unordered_map<sdk::label_t, bool> touched;
    int merged_now = 0;
    for (const auto& [ratio, key] : candidates) {
      const auto a = static_cast<sdk::label_t>(key >> 32), b = static_cast<sdk::label_t>(key & 0xffffffffu);
      if (touched[a] || touched[b]) continue;
      touched[a] = touched[b] = true;
      state->merges.Union(a, b);
      ++merged_now;
    }
    merged += merged_now;
    if (merged_now == 0) break;
  }
  return merged;
}

}  // namespace

PointmapAssociation::PointmapAssociation(PointmapAssociationOptions options) : options_(options) {
  options_.Check();
}

void PointmapAssociation::Run(const sdk::AssociationInput& input, const sdk::ProgressCallback& progress,
                              sdk::AssociationResult* out) const {
  const core::Timer timer;
  const std::size_t n = input.frames.size();
  CCGS_CHECK_INPUT(input.masks.size() == n, "association: " << n << " frames but " << input.masks.size()
                                                             << " mask sets");
  CCGS_CHECK_INPUT(input.pointmaps.size() == n,
                   "association: the pointmap associator needs one pointmap per frame (" << n << " frames, "
                                                                                        << input.pointmaps.size()
                                                                                        << " pointmaps)");
  *out = sdk::AssociationResult{};
  out->masks.resize(n);
  if (n == 0) {
    out->summary.brief = "no frames";
    return;
  }
  const PointmapAssociationOptions& opt = options_;
  IdSource ids(opt.max_objects);
  float voxel = static_cast<float>(opt.voxel_size);
  std::int64_t skipped_points = 0;
  std::unique_ptr<FieldState> state;
  std::unique_ptr<PreviousFrame> previous;
  std::vector<sdk::label_t> previous_labels;  // adjacent mode: per mask of the previous frame
  plugins::FrameSamples previous_samples;
  bool stopped = false;
  std::size_t processed = 0;
  core::Timer phase;
  double sample_ms = 0, match_ms = 0, write_ms = 0, field_ms = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const sdk::Frame& frame = input.frames[t];
    phase.Restart();
    plugins::FrameSamples f = plugins::SampleFrame(frame, input.masks[t], input.pointmaps[t], StrideFor(opt, input.pointmaps[t]), opt.min_confidence);
    sample_ms += phase.Milliseconds();
    phase.Restart();
    skipped_points += f.non_finite;
    if (f.no_masks) CCGS_WARN("association: " << plugins::DescribeFrame(frame) << " has no masks");
    if (voxel <= 0 && f.samples.size() >= 16) voxel = static_cast<float>(2.0 * plugins::MedianSampleSpacing(f, input.pointmaps[t]));
    if (!state && voxel > 0) state = std::make_unique<FieldState>(voxel);
    const int masks = static_cast<int>(f.ids.size());
    FrameResult r;
    r.mask_label.assign(masks, sdk::kNoObject);
    r.absorbed.assign(masks, {});
    r.new_part.assign(masks, sdk::kNoObject);
    r.cell_landed.assign(f.cell_count(), sdk::kNoObject);
    if (opt.mode == AssociationMode::kAccumulated && state) {
      r = MatchAgainstField(opt, frame, input.pointmaps[t], f, state.get(), &ids, nullptr);
    } else if (opt.mode == AssociationMode::kAdjacent && previous) {
      std::vector<int> counts_samples(f.samples.size(), -1);
      // Overlap |M_a ∩phi M_b| over partnered pixels.
      std::vector<sdk::label_t> partner(f.samples.size(), sdk::kNoObject);
      core::ParallelForRange(static_cast<std::int64_t>(f.samples.size()), 2048, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t s = b; s < e; ++s) {
          if (f.sample_mask[s] < 0) continue;
          const int pm = previous->PartnerMask(&input.pointmaps[t].xyz[static_cast<std::size_t>(f.sample_pixel[s]) * 3]);
          if (pm >= 0) partner[s] = pm + 1;  // column ids 1-based so 0 means "no partner"
        }
      });
      const Overlap o = CountOverlap(masks, f.sample_mask, partner);
      std::vector<int> column_size(o.columns.size());
      for (std::size_t c = 0; c < o.columns.size(); ++c) column_size[c] = previous_samples.mask_size[o.columns[c] - 1];
      const std::vector<int> match = MatchMasks(o, f.mask_size, column_size, opt.max_cost, /*containment=*/false);
      for (int m = 0; m < masks; ++m) {
        if (match[m] != algorithms::kUnassigned) r.mask_label[m] = previous_labels[o.columns[match[m]] - 1];
      }
    }
    for (int m = 0; m < masks; ++m) {
      if (r.mask_label[m] == sdk::kNoObject) {
        r.mask_label[m] = ids.Next(frame);
        if (state) state->merges.Grow(r.mask_label[m]);
      }
    }
    match_ms += phase.Milliseconds();
    phase.Restart();
    sdk::LabelImage labels = WriteLabels(f, r);
    write_ms += phase.Milliseconds();
    phase.Restart();
    if (state) AddFrameToField(f, frame, input.pointmaps[t], labels, &state->field);
    field_ms += phase.Milliseconds();
    if (opt.mode == AssociationMode::kAdjacent && voxel > 0) {
      const float tau = static_cast<float>(opt.tau > 0 ? opt.tau : 2 * voxel);
      previous = std::make_unique<PreviousFrame>(opt, f, input.pointmaps[t], tau);
      previous_labels = r.mask_label;
      previous_samples = std::move(f);
    }
    out->masks[t].frame = frame.index;
    out->masks[t].labels = std::move(labels);
    processed = t + 1;
    if (!sdk::ReportProgress(progress, {"associate", static_cast<std::int64_t>(t + 1), static_cast<std::int64_t>(n), {}})) {
      stopped = true;
      break;
    }
  }
  if (skipped_points > 0) {
    CCGS_WARN("association: " << skipped_points << " pointmap points were NaN or infinite and were ignored");
  }
  phase.Restart();
  const double forward_seconds = timer.Seconds();
  LabelUnion no_merges;
  const LabelUnion& merges = state ? state->merges : no_merges;
  if (opt.mode == AssociationMode::kAccumulated && opt.merge_min_frames > 0 && state && !stopped) {
    state->merged = MergeFragments(opt, input, processed, state.get());
  }
  const double merge_ms = phase.Milliseconds();
  phase.Restart();
  if (opt.mode == AssociationMode::kAccumulated && opt.refine && state && !stopped) {
    state->owned = state->field.OwnedVoxels(state->merges, ids.last());
    for (std::size_t t = 0; t < processed; ++t) {
      const sdk::Frame& frame = input.frames[t];
      plugins::FrameSamples f = plugins::SampleFrame(frame, input.masks[t], input.pointmaps[t], StrideFor(opt, input.pointmaps[t]), opt.min_confidence);
      // Forward-pass id of each mask: the resolved majority of its pixels in the forward output.
      const int masks = static_cast<int>(f.ids.size());
      std::vector<sdk::label_t> forward(masks, sdk::kNoObject);
      const sdk::LabelImage& labels = out->masks[t].labels;
      for (std::size_t p = 0; p < labels.pixels.size(); ++p) {
        if (f.local[p] >= 0 && forward[f.local[p]] == sdk::kNoObject) forward[f.local[p]] = labels.pixels[p];
      }
      for (auto& l : forward) l = state->merges.Find(l);
      FrameResult r = MatchAgainstField(opt, frame, input.pointmaps[t], f, state.get(), &ids, &forward);
      out->masks[t].labels = WriteLabels(f, r);
    }
  }
  const double refine_ms = phase.Milliseconds();
  phase.Restart();
  // Resolve merges and compact ids to 1..K in order of first appearance.
  std::vector<sdk::label_t> compact(static_cast<std::size_t>(ids.last()) + 1, sdk::kNoObject);
  sdk::label_t objects = 0;
  for (std::size_t t = 0; t < processed; ++t) {
    sdk::LabelImage& labels = out->masks[t].labels;
    for (sdk::label_t& l : labels.pixels) {
      if (l == sdk::kNoObject) continue;
      const sdk::label_t root = merges.Find(l);
      if (compact[root] == sdk::kNoObject) compact[root] = ++objects;
      l = compact[root];
    }
  }
  for (std::size_t t = 0; t < processed; ++t) {
    out->masks[t] = plugins::MakeMaskSet(input.frames[t].index, std::move(out->masks[t].labels));
  }
  for (std::size_t t = processed; t < n; ++t) out->masks[t].frame = input.frames[t].index;
  if (state) out->cloud = state->field.ToCloud(merges, compact);
  const double seconds = timer.Seconds();
  const double finish_ms = phase.Milliseconds();
  auto& s = out->summary;
  s.stopped_early = stopped;
  s.figures = {{"frames", static_cast<double>(processed)},
               {"objects", static_cast<double>(objects)},
               {"voxel_size", voxel},
               {"cloud_points", static_cast<double>(out->cloud.size())},
               {"seconds", seconds},
               {"ms_per_frame", processed ? 1e3 * seconds / processed : 0.0}};
  if (state) {
    s.figures.push_back({"field_voxels", static_cast<double>(state->field.size())});
    s.figures.push_back({"field_mb", state->field.memory_bytes() / 1048576.0});
    s.figures.push_back({"joined_fragments", static_cast<double>(state->joins)});
    s.figures.push_back({"split_masks", static_cast<double>(state->splits)});
    s.figures.push_back({"merged_ids", static_cast<double>(state->merged)});
    s.figures.push_back({"new_parts", static_cast<double>(state->new_parts)});
    s.figures.push_back({"relabelled_unowned_masks", static_cast<double>(state->unowned)});
  }
  s.figures.push_back({"skipped_points", static_cast<double>(skipped_points)});
  const double per = processed ? 1.0 / processed : 0.0;
  s.figures.push_back({"forward_ms_per_frame", 1e3 * forward_seconds * per});
  s.figures.push_back({"sample_ms_per_frame", sample_ms * per});
  s.figures.push_back({"match_ms_per_frame", match_ms * per});
  s.figures.push_back({"write_ms_per_frame", write_ms * per});
  s.figures.push_back({"field_ms_per_frame", field_ms * per});
  s.figures.push_back({"merge_ms_per_frame", merge_ms * per});
  s.figures.push_back({"refine_ms_per_frame", refine_ms * per});
  s.figures.push_back({"finish_ms_per_frame", finish_ms * per});
  std::ostringstream brief;
  brief << objects << " objects over " << processed << " frames ("
        << (opt.mode == AssociationMode::kAccumulated ? "accumulated field" : "adjacent frames") << ", voxel "
        << voxel << ")";
  s.brief = brief.str();
}

}  // namespace ccgs::association

// The CCGS pointmap associator: per-frame masks with arbitrary ids become globally consistent
// object ids by matching masks in 3D.
//
// Adjacent mode (the paper): phi(i, j) is the pixel of the previous frame whose 3D point is
// nearest (k-d tree or voxel hash; partners farther than tau do not count), overlap
// |M_a ∩phi M_b| is counted over partnered pixels, cost C(a, b) = 1 - overlap / min(|M_a|, |M_b|),
// a partial Hungarian assignment keeps pairs with C <= max_cost, and every unmatched mask starts a
// new id.
// Accumulated mode (default): every frame is matched against the voxelised labelled field of all
// earlier frames, so an object that leaves the view and comes back gets its old id. The cost is
// containment-aware: C(a, b) is at least 1 - overlap / landed(M_a), so a mask matches an object it
// lies on, never a small object it merely contains. On top of the same assignment it handles what
// dominates under SAM-like noise: merged masks (a mask covering most of two established objects is
// split along their 3D boundary), fragments (a mask mostly inside an object already matched starts
// a provisional id), a merging pass over the whole sequence (ids that masks keep covering together become one; ids that masks keep apart stay two),
// and a final pass that relabels every frame against the finished field, where what is left of
// the fragments joins the object they lie in (and an id that owns next to nothing of the finished
// field is dropped for the id its points carry).
#pragma once

#include <cstdint>
#include <string>

#include "ccgs/sdk/associator.h"
#include "ccgs/sdk/options.h"

namespace ccgs::association {

enum class AssociationMode { kAdjacent, kAccumulated };
enum class NeighbourSearch { kKdTree, kVoxelHash };

struct PointmapAssociationOptions {
  AssociationMode mode = AssociationMode::kAccumulated;
  // Adjacent mode: how the nearest partner is found. kVoxelHash takes the majority mask of the
  // previous frame's points in the query's voxel of size tau (approximate, faster).
  NeighbourSearch search = NeighbourSearch::kKdTree;
  // Voxel edge of the labelled field (and of P^s) in world units; 0 = automatic: twice the median
  // spacing of neighbouring sampled points of the first frame with points.
  double voxel_size = 0;
  // Adjacent mode: farthest partner distance; 0 = twice the voxel size.
  double tau = 0;
  // Pairs with cost 1 - overlap / min(|M_a|, |M_b|) above this stay unmatched.
  double max_cost = 0.5;
  // Every sample_stride-th pixel in x and y is matched (1 = every pixel); 0 = automatic: about
  // 20000 samples per frame (2 at 320x240, 4 at 640x480), so the cost per frame does not grow with
  // the resolution.
  int sample_stride = 0;
  // Points with confidence <= this are ignored.
  double min_confidence = 0;
  // Accumulated mode: an unmatched mask whose pixels land on one object for at least this fraction
  // joins it (fragments); 1 disables. While merging is on (merge_min_frames > 0) this applies in
  // the refining pass; the forward pass gives fragments provisional ids that merging settles.
  double join_fraction = 0.5;
  // Accumulated mode: a mask covering at least split_cover of an object's visible pixels, with that
  // object making at least split_share of the mask, absorbs it; a mask absorbing two or more
  // objects is split between them. split_share 1 disables.
  double split_share = 0.01;
  double split_cover = 0.5;
  // ... and at least this many of its samples (fewer: too little seen to judge).
  int min_absorbed = 8;
  // Accumulated mode, after the forward pass, over the whole sequence against the finished field:
  // two ids that one mask covers together (at least split_cover of each one's visible samples) in
  // at least merge_min_frames frames, and in at least merge_fraction of the frames that see both,
  // become one id. 0 disables. On the generated room under default noise this takes the ids from
  // about 2x the true count to at most 1.5x (bench_association, docs/DEVIATIONS.md).
  int merge_min_frames = 3;
  double merge_fraction = 0.5;
  // ... except that two ids whose voxels lie on one plane and touch (surface_prior.h: two pieces of
  // a wall, floor or ceiling seen from different places) need only one such frame, still in at
  // least merge_fraction of the frames that see both.
  bool merge_surfaces = true;
  // Accumulated mode: when at least this fraction of a matched mask lands on no known voxel, that
  // part gets a provisional id of its own (merged back by the evidence rule when it is the same
  // object); 1 disables.
  double new_part_fraction = 1.0;
  // Accumulated mode: relabel every frame against the finished field.
  bool refine = true;
  // Accumulated mode, relabelling pass: an unmatched mask whose forward-pass id owns fewer than this
  // many voxels of the finished field (the majority of no more than that) takes the id most of its
  // points land on; 0 disables. On the generated room this removes the fragments of the thin lamp
  // that no later mask confirms (bench_association: 32 -> 23 ids on noise seed 1).
  int min_object_voxels = 8;
  // Largest number of global ids handed out (the label type allows kMaxLabel).
  std::int64_t max_objects = 0x7fffffff;

  void Check() const;  // the schema's ranges and max_objects; throws std::invalid_argument naming the field
};

// The associator_pointmap plugin's option table: the fields above by name (mode=accumulated|adjacent,
// search=kdtree|voxel), each with its range.
const sdk::OptionSchema<PointmapAssociationOptions>& PointmapAssociationSchema();

class PointmapAssociation {
 public:
  explicit PointmapAssociation(PointmapAssociationOptions options);
  // Throws ccgs::InputError for bad input (sizes, missing pointmaps, too many objects).
  void Run(const sdk::AssociationInput& input, const sdk::ProgressCallback& progress,
           sdk::AssociationResult* out) const;

 private:
  PointmapAssociationOptions options_;
};

}  // namespace ccgs::association

// Per-object cleaning: an object's Gaussians are split into spatial clusters (Gaussians closer
// than a radius derived from the field's spacing are linked); clusters that are small against the
// object's main body (its largest cluster) and far from it — specks a few views' masks put on a
// wall, the other side of the room — are relabelled to the object whose Gaussians surround them,
// or to unlabelled when none does. Boxes, meshes and exports then bound the object itself.
// Used by the run's final pass (framework/pipeline) and `ccgs edit --clean`; the clusters also
// drive `ccgs edit --split`.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::scene {

struct CleanOptions {
  // Cluster linking radius (field units); 0: radius_factor x the field's spacing (FieldSpacing).
  double radius = 0;
  double radius_factor = 3.0;
  // A cluster is a stray when it holds at most this share of the main body's Gaussians ...
  double max_fraction = 0.1;
  // ... and none of its Gaussians is within this distance of the main body; 0: far_factor x the
  // field's spacing.
  double min_distance = 0;
  double far_factor = 10.0;
  // Gaussians of other labels within `radius` of a stray vote for its new label; the stray goes
  // to unlabelled when unlabelled Gaussians win or nothing is near.
  void Check() const;  // throws ccgs::InputError naming the field
};

struct ObjectCleaning {
  sdk::label_t id = sdk::kNoObject;
  std::size_t gaussians = 0;   // before cleaning
  std::size_t clusters = 0;    // spatial clusters found
  std::size_t main_body = 0;   // Gaussians of the largest cluster
  std::size_t moved = 0;       // Gaussians relabelled
  std::map<sdk::label_t, std::size_t> moved_to;  // new label (kNoObject: unlabelled) -> count
};

struct CleanSummary {
  double spacing = 0;        // median nearest-neighbour distance of the field's Gaussians
  double radius = 0;         // the linking radius used
  double min_distance = 0;   // the distance a stray must keep from the main body
  std::size_t moved = 0;     // Gaussians relabelled in all
  std::vector<ObjectCleaning> objects;  // every object, ascending id
  // "moved 248 of 3103 Gaussians of object 5 (to unlabelled 200, to 7: 48); ..." — the objects that changed.
  std::string Brief() const;
};

// Median distance from a Gaussian centre to its nearest neighbour (over at most 20000 sampled
// centres, deterministic); 0 for fewer than two Gaussians.
double FieldSpacing(std::span<const float> means);

// Spatial clusters of the centres `indices` ([i] indexes `means`, [N * 3]): Gaussians closer than
// `radius` are in one cluster. Clusters are returned largest first (ties by first index), each
// with its indices ascending.
std::vector<std::vector<std::uint32_t>> SpatialClusters(std::span<const float> means,
                                                        std::span<const std::uint32_t> indices, double radius);

// Cleans every object of `field` in place (labels only; nothing else changes). Decisions are made
// on the labels as they were, so the result does not depend on the order of the objects.
CleanSummary CleanObjectLabels(sdk::GaussianField& field, const CleanOptions& options = {});

}  // namespace ccgs::scene

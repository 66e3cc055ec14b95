// Per-object cleaning, two steps. First a neighbourhood vote: every Gaussian takes the label most
// of its nearest Gaussians within the linking radius carry (itself among them), so the rim of
// floor or wall a few views' masks gave to the object standing on it, and single specks inside
// another object, go to the object around them. Then an object's Gaussians are split into spatial clusters (Gaussians closer
// than a radius derived from the field's spacing are linked); clusters that are small against the
// object's main body (its largest cluster) and far from it — specks a few views' masks put on a
// wall, the other side of the room — are relabelled to the object whose Gaussians surround them
// (more of their neighbours carry it than their own label), or to unlabelled when they are tiny
// (at most `tiny_fraction` of the main body) and nothing surrounds them; a separate piece of a
// wall or of a sparsely seen ceiling, which no other object surrounds, stays. Boxes, meshes and
// exports then bound the object itself.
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
  // The neighbourhood vote over this many nearest Gaussians (itself included) within the linking
  // radius below; 0: no vote. A tie keeps the Gaussian's own label when it is among the most
  // voted, else the smallest of them.
  int neighbours = 32;
  // Cluster linking radius (field units); 0: radius_factor x the field's spacing (algorithms::MedianSpacing),
  // and for an object's own clusters radius_factor x the larger of that and the object's spacing
  // (a sparse object links over its own gaps).
  double radius = 0;
  double radius_factor = 4.0;
  // A cluster is a stray when it holds at most this share of the main body's Gaussians ...
  double max_fraction = 0.1;
  // ... and none of its Gaussians is within this distance of the main body; 0: far_factor x the
  // field's spacing.
  double min_distance = 0;
  double far_factor = 10.0;
  // Gaussians within `radius` of a stray vote for its new label: it takes the other label with
  // the most votes when that one has more than the stray's own label; otherwise a stray of at most
  // this share of the main body goes to unlabelled, a larger one stays.
  double tiny_fraction = 0.05;
  void Check() const;  // throws ccgs::InputError naming the field
};

struct ObjectCleaning {
  sdk::label_t id = sdk::kNoObject;
  std::size_t gaussians = 0;   // before cleaning
  std::size_t clusters = 0;    // spatial clusters found
  std::size_t main_body = 0;   // Gaussians of the largest cluster
  std::size_t moved = 0;       // Gaussians relabelled (by the vote and as strays)
  std::size_t voted_away = 0;  // ... of them by the neighbourhood vote
  std::map<sdk::label_t, std::size_t> moved_to;  // new label (kNoObject: unlabelled) -> count
};

struct CleanSummary {
  double spacing = 0;        // median nearest-neighbour distance of the field's Gaussians
  double radius = 0;         // the linking radius used
  double min_distance = 0;   // the distance a stray must keep from the main body
  std::size_t moved = 0;     // Gaussians relabelled in all
  std::size_t voted = 0;     // ... of them by the neighbourhood vote (unlabelled ones included)
  std::vector<ObjectCleaning> objects;  // every object, ascending id
  // "moved 248 of 3103 Gaussians of object 5 (to unlabelled 200, to 7: 48); ..." — the objects that changed.
  std::string Brief() const;
};

// Spatial clusters of the centres `indices` ([i] indexes `means`, [N * 3]): Gaussians closer than
// `radius` are in one cluster. Clusters are returned largest first (ties by first index), each
// with its indices ascending.
std::vector<std::vector<std::uint32_t>> SpatialClusters(std::span<const float> means,
                                                        std::span<const std::uint32_t> indices, double radius);

// Cleans every object of `field` in place (labels only; nothing else changes). Decisions are made
// on the labels as they were, so the result does not depend on the order of the objects.
CleanSummary CleanObjectLabels(sdk::GaussianField& field, const CleanOptions& options = {});

}  // namespace ccgs::scene

// The host's check of what each stage plugin returns against the stage contract (sdk/README.md):
// sizes, ids, the mask list against the label image, finite numbers. A violation throws
// ccgs::Error naming the stage and the plugin that broke it, so a bad result is reported where it
// was made rather than as a failure of the next stage.
#pragma once

#include <span>
#include <string>

#include "ccgs/sdk/associator.h"
#include "ccgs/sdk/types.h"

namespace ccgs::pipeline {

// Which plugin of which stage produced the value being checked ("segment", "org.x.segmenter").
struct StageOf {
  std::string stage;
  std::string plugin;
};

// Labels at the frame's RGB size, every label >= 0; one mask entry per id present, ascending,
// id > 0, area = the id's pixel count, score finite in [0, 1].
void CheckMaskSet(const sdk::MaskSet& masks, const sdk::Frame& frame, const StageOf& by);

// xyz [H*W*3] and confidence [H*W] for the pointmap's own size; confidence finite and >= 0; the
// point finite wherever its confidence is > 0.
void CheckPointmap(const sdk::Pointmap& map, const sdk::Frame& frame, const StageOf& by);

// One mask set per frame (each as CheckMaskSet); P^s arrays of one length with finite positions and
// every label 0 or an id the masks use.
void CheckAssociation(const sdk::AssociationResult& result, std::span<const sdk::Frame> frames, const StageOf& by);

// The field's consistency (scene::CheckField: array lengths, SH degree, classifier) and finite
// parameters (scene::FiniteGaussian).
void CheckField(const sdk::GaussianField& field, const StageOf& by);

}  // namespace ccgs::pipeline

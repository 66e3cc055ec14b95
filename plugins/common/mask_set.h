// Helpers every segmenter and associator shares: building a MaskSet from a label image, checking a
// MaskSet against its frame, and compacting arbitrary mask ids to local indices.
#pragma once

#include <string>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::plugins {

// A MaskSet whose infos list every id present in `labels` (ascending, with its area, score 1).
sdk::MaskSet MakeMaskSet(sdk::frame_t frame, sdk::LabelImage labels);

// Frame description for messages: "frame 3 ('name')".
std::string DescribeFrame(const sdk::Frame& frame);

// Throws ccgs::InputError when the masks are not a one-channel label image of width x height or
// hold negative ids. An empty label image means "no masks" (allowed; *empty is set).
void CheckMaskSet(const sdk::Frame& frame, int width, int height, const sdk::MaskSet& masks, bool* empty);

// Maps each nonzero id of a label image to a dense local index 0..count-1 (ascending id order);
// pixels without a mask get -1. Returns the ids in local-index order.
std::vector<sdk::label_t> LocalIndices(const sdk::LabelImage& labels, std::vector<int>* local);

}  // namespace ccgs::plugins

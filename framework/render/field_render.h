// The CPU render of a finished field for people and metrics: colour clamped to [0, 1] and the
// rendered segmentation (classifier argmax on the blended identity feature). The held-out view
// metrics and the report's object thumbnails use it.
#pragma once

#include <array>

#include "ccgs/sdk/types.h"

namespace ccgs::render {

// Renders `field` from `camera` on the CPU: colour in [0, 1] (3 channels, clamped) and, when
// `labels` is given and the field has a classifier, the segmentation (argmax of the classifier
// on the rendered identity feature; kNoObject where the accumulated alpha is below alpha_threshold).
// `background` is the colour behind the field: the one it was trained over (black for ccgs by
// default; trainers elsewhere use other colours, which a field keeps in its semi-transparent
// pixels).
void RenderField(const sdk::GaussianField& field, const sdk::Camera& camera, sdk::Image<float>* rgb,
                 sdk::LabelImage* labels = nullptr, float alpha_threshold = 0.5f,
                 const std::array<float, 3>& background = {0, 0, 0});

}  // namespace ccgs::render

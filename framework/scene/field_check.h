// The consistency check of a Gaussian segmentation field that every reader and writer of fields
// runs (field files, the scene graph).
#pragma once

#include <string>

#include "ccgs/sdk/types.h"

namespace ccgs::scene {

// Throws ccgs::InputError naming `what` (a file, usually) when the field's arrays disagree in
// length, the SH degree or identity size is out of range, or the classifier is inconsistent.
void CheckField(const sdk::GaussianField& field, const std::string& what);

}  // namespace ccgs::scene

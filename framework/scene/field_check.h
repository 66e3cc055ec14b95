// The consistency check of a Gaussian segmentation field that every reader and writer of fields
// runs (field files, the scene graph).
#pragma once

#include <cstddef>
#include <string>

#include "ccgs/sdk/types.h"

namespace ccgs::scene {

// Throws ccgs::InputError naming `what` (a file, usually) when the field's arrays disagree in
// length, the SH degree or identity size is out of range, or the classifier is inconsistent.
void CheckField(const sdk::GaussianField& field, const std::string& what);

// Whether every parameter of Gaussian `row` is finite, its scales also after exp (log-scale below
// 88). The field must have passed CheckField.
bool FiniteGaussian(const sdk::GaussianField& field, std::size_t row);

}  // namespace ccgs::scene

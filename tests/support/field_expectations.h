// Expectations on Gaussian fields for tests whose stage must leave a field's geometry and colour
// as they were (the lift, the identity-only refinement, ccgs segment). Header-only: any test
// program may include it.
#pragma once

#include <gtest/gtest.h>

#include "ccgs/sdk/types.h"

namespace ccgs::test {

// Centres, scales, rotations, opacities and SH coefficients (and the SH degree) equal bit for bit.
inline void ExpectSameGeometryAndColour(const sdk::GaussianField& actual, const sdk::GaussianField& expected) {
  EXPECT_EQ(actual.sh_degree, expected.sh_degree);
  EXPECT_EQ(actual.means, expected.means);
  EXPECT_EQ(actual.log_scales, expected.log_scales);
  EXPECT_EQ(actual.rotations, expected.rotations);
  EXPECT_EQ(actual.opacity_logits, expected.opacity_logits);
  EXPECT_EQ(actual.sh, expected.sh);
}

}  // namespace ccgs::test

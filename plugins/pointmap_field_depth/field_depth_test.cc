#include "plugins/pointmap_field_depth/field_depth.h"

#include <gtest/gtest.h>

#include <cmath>

#include "framework/render/random_scene.h"

namespace ccgs::field_depth {
namespace {

// An opaque wall of small Gaussians on the plane z = 2, covering x, y in [-1.5, 1.5].
sdk::GaussianField Wall() {
  sdk::GaussianField f;
  f.identity_dim = 0;
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j) {
      f.means.insert(f.means.end(), {-1.5f + 0.03f * i, -1.5f + 0.03f * j, 2.f});
      f.log_scales.insert(f.log_scales.end(), {std::log(0.03f), std::log(0.03f), std::log(0.001f)});
      f.rotations.insert(f.rotations.end(), {1, 0, 0, 0});
      f.opacity_logits.push_back(4.f);
      f.sh.insert(f.sh.end(), {0.f, 0.f, 0.f});
      f.labels.push_back(0);
    }
  return f;
}

TEST(FieldDepth, PointsLieOnTheSurfaceTheCameraSees) {
  const sdk::GaussianField wall = Wall();
  // Looking at the wall from (0.3, -0.2, 0.5), obliquely at (0, 0.1, 2).
  const double eye[3] = {0.3, -0.2, 0.5}, target[3] = {-0.1, 0.1, 2.0};
  const sdk::Camera camera = render::LookAtCamera(48, 40, 40, eye, target);
  const sdk::Pointmap map = FieldPointmap(wall, camera, 0.5);
  ASSERT_EQ(map.width, 48);
  ASSERT_EQ(map.height, 40);
  int valid = 0;
  for (int p = 0; p < 48 * 40; ++p) {
    if (map.confidence[p] <= 0) continue;
    ++valid;
    EXPECT_NEAR(map.xyz[p * 3 + 2], 2.0, 0.04) << "pixel " << p;
    EXPECT_GE(map.confidence[p], 0.5f);
    EXPECT_LE(map.confidence[p], 1.0f);
    // The point lies on the pixel's ray: its direction from the eye projects back to the pixel.
    const double d[3] = {map.xyz[p * 3] - eye[0], map.xyz[p * 3 + 1] - eye[1], map.xyz[p * 3 + 2] - eye[2]};
    double c[3];
    for (int r = 0; r < 3; ++r)
      c[r] = camera.cam_to_world[0 * 4 + r] * d[0] + camera.cam_to_world[1 * 4 + r] * d[1] +
             camera.cam_to_world[2 * 4 + r] * d[2];
    EXPECT_NEAR(camera.fx * c[0] / c[2] + camera.cx, p % 48, 1e-2);
    EXPECT_NEAR(camera.fy * c[1] / c[2] + camera.cy, p / 48, 1e-2);
  }
  EXPECT_EQ(valid, 48 * 40);  // the wall fills the view
}

TEST(FieldDepth, PixelsThatSeeNothingHaveNoPoint) {
  const sdk::GaussianField wall = Wall();
  // Looking away from the wall: nothing in view.
  const double eye[3] = {0, 0, 0}, away[3] = {0, 0, -1};
  const sdk::Pointmap none = FieldPointmap(wall, render::LookAtCamera(32, 24, 30, eye, away), 0.5);
  for (float c : none.confidence) EXPECT_EQ(c, 0.f);
  // Looking at the wall's edge: the half beyond x = 1.5 has no point, the rest has.
  const double edge_eye[3] = {1.5, 0, 0}, edge[3] = {1.5, 0, 2};
  const sdk::Pointmap half = FieldPointmap(wall, render::LookAtCamera(32, 24, 30, edge_eye, edge), 0.5);
  for (int y = 0; y < 24; ++y) {
    EXPECT_GT(half.confidence[y * 32 + 4], 0.f);
    EXPECT_EQ(half.confidence[y * 32 + 28], 0.f);
  }
}

}  // namespace
}  // namespace ccgs::field_depth

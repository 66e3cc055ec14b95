#include "framework/eval/field_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "framework/render/field_render.h"

namespace ccgs::eval {
namespace {

sdk::Image<float> RandomImage(int w, int h, int c, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  sdk::Image<float> image(w, h, c);
  for (float& v : image.pixels) v = u(rng);
  return image;
}

TEST(FieldMetrics, PsnrOfKnownError) {
  sdk::Image<float> a(8, 4, 3, 0.5f), b(8, 4, 3, 0.6f);
  EXPECT_NEAR(Psnr(a, b), 20.0, 1e-4);  // MSE 0.01
  EXPECT_TRUE(std::isinf(Psnr(a, a)));
}

TEST(FieldMetrics, SsimIsOneForIdenticalAndLowerForNoise) {
  const auto a = RandomImage(24, 16, 3, 1);
  EXPECT_NEAR(Ssim(a, a), 1.0, 1e-5);
  auto b = a;
  std::mt19937 rng(2);
  std::normal_distribution<float> noise(0.f, 0.2f);
  for (float& v : b.pixels) v += noise(rng);
  const double s = Ssim(b, a);
  EXPECT_LT(s, 0.9);
  EXPECT_GT(s, 0.0);
}

TEST(FieldMetrics, SsimGradientMatchesFiniteDifferences) {
  auto a = RandomImage(13, 9, 2, 3);
  const auto b = RandomImage(13, 9, 2, 4);
  std::vector<float> grad;
  Ssim(a, b, &grad);
  ASSERT_EQ(grad.size(), a.pixels.size());
  const float eps = 1e-3f;
  for (std::size_t i : {0ul, 7ul, 40ul, 117ul, a.pixels.size() - 1}) {
    const float keep = a.pixels[i];
    a.pixels[i] = keep + eps;
    const double up = Ssim(a, b);
    a.pixels[i] = keep - eps;
    const double down = Ssim(a, b);
    a.pixels[i] = keep;
    const double numeric = (up - down) / (2 * eps);
    EXPECT_NEAR(grad[i], numeric, 2e-4 + 2e-2 * std::abs(numeric)) << "pixel value " << i;
  }
}

TEST(FieldMetrics, Miou3dIsOneForRenamedLabelsAndPenalisesFloaters) {
  // Two ground-truth classes on two separated lines of points.
  std::vector<float> gt_xyz;
  std::vector<sdk::label_t> gt_labels;
  for (int i = 0; i < 20; ++i) {
    gt_xyz.insert(gt_xyz.end(), {0.1f * i, 0.f, 0.f});
    gt_labels.push_back(3);
    gt_xyz.insert(gt_xyz.end(), {0.1f * i, 5.f, 0.f});
    gt_labels.push_back(9);
  }
  // Gaussians at the same points with other names for the classes.
  std::vector<float> means = gt_xyz;
  std::vector<sdk::label_t> labels;
  for (sdk::label_t l : gt_labels) labels.push_back(l == 3 ? 41 : 17);
  Miou3dOptions options;
  options.gamma = 0.2;
  auto exact = Miou3d(means, labels, gt_xyz, gt_labels, options);
  EXPECT_NEAR(exact.miou, 1.0, 1e-12);
  EXPECT_EQ(exact.matched.at(3), 41);
  EXPECT_EQ(exact.matched.at(9), 17);
  EXPECT_EQ(exact.far_gaussians, 0);
  // Ten floaters labelled 41 far from everything: class 3's IoU drops to 20 / 30.
  for (int i = 0; i < 10; ++i) {
    means.insert(means.end(), {0.f, 2.5f, 10.f + i});
    labels.push_back(41);
  }
  auto floaters = Miou3d(means, labels, gt_xyz, gt_labels, options);
  EXPECT_EQ(floaters.far_gaussians, 10);
  EXPECT_NEAR(floaters.class_iou.at(3), 20.0 / 30.0, 1e-12);
  EXPECT_NEAR(floaters.miou, (20.0 / 30.0 + 1.0) / 2, 1e-12);
}

TEST(FieldMetrics, ChamferOfShiftedCopy) {
  std::vector<float> gt;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) gt.insert(gt.end(), {1.f * i, 1.f * j, 0.f});
  std::vector<float> shifted = gt;
  for (std::size_t i = 2; i < shifted.size(); i += 3) shifted[i] += 0.25f;
  const auto c = Chamfer(shifted, gt);
  EXPECT_NEAR(c.field_to_gt, 0.25, 1e-6);
  EXPECT_NEAR(c.gt_to_field, 0.25, 1e-6);
  EXPECT_NEAR(c.chamfer, 0.25, 1e-6);
  EXPECT_NEAR(Chamfer(gt, gt).chamfer, 0.0, 1e-9);
}

// Two large Gaussians side by side, classes 5 and 6 through a 2-d identity and classifier.
sdk::GaussianField TwoBlobs() {
  sdk::GaussianField f;
  f.sh_degree = 0;
  f.identity_dim = 2;
  f.means = {-0.6f, 0, 3, 0.6f, 0, 3};
  f.log_scales.assign(6, std::log(0.4f));
  f.rotations = {1, 0, 0, 0, 1, 0, 0, 0};
  f.opacity_logits = {4, 4};
  f.sh = {1, -1, -1, -1, 1, -1};
  f.identity = {1, 0, 0, 1};
  f.labels = {5, 6};
  f.classifier_weights = {1, 0, 0, 1};
  f.classifier_bias = {0, 0};
  f.class_labels = {5, 6};
  return f;
}

// The 40 x 30 camera that sees TwoBlobs side by side.
sdk::Camera BlobsCamera() {
  sdk::Camera camera;
  camera.width = 40;
  camera.height = 30;
  camera.fx = camera.fy = 30;
  camera.cx = 19.5;
  camera.cy = 14.5;
  return camera;
}

// A render as the 8-bit image of a frame.
sdk::ImageRgb8 ToRgb8(const sdk::Image<float>& rgb) {
  sdk::ImageRgb8 out(rgb.width, rgb.height, 3);
  for (std::size_t i = 0; i < rgb.pixels.size(); ++i) out.pixels[i] = static_cast<std::uint8_t>(std::lround(rgb.pixels[i] * 255));
  return out;
}

TEST(FieldMetrics, RenderedFieldScoresPerfectlyAgainstItself) {
  const sdk::GaussianField field = TwoBlobs();
  sdk::Frame frame;
  frame.camera = BlobsCamera();
  sdk::Image<float> rgb;
  sdk::LabelImage labels;
  render::RenderField(field, frame.camera, &rgb, &labels);
  // Left half class 5, right half class 6, corners empty.
  EXPECT_EQ(labels.at(10, 15)[0], 5);
  EXPECT_EQ(labels.at(30, 15)[0], 6);
  EXPECT_EQ(labels.at(0, 0)[0], sdk::kNoObject);
  EXPECT_GT(rgb.at(10, 15)[0], rgb.at(10, 15)[1]);  // reddish left blob
  frame.rgb = ToRgb8(rgb);
  sdk::MaskSet gt;
  gt.labels = labels;
  for (auto& l : gt.labels.pixels) l = l == 0 ? 0 : l + 10;  // other names for the same objects
  sdk::SegmentedPointCloud cloud;
  cloud.xyz = field.means;
  cloud.labels = {1, 2};
  cloud.rgb.assign(6, 0);
  const std::vector<sdk::Frame> frames = {frame};
  const std::vector<sdk::MaskSet> masks = {gt};
  const FieldScores s = EvaluateField(field, frames, masks, &cloud);
  EXPECT_EQ(s.views, 1);
  EXPECT_GT(s.psnr, 45);  // only 8-bit quantisation
  EXPECT_NEAR(s.ssim, 1.0, 1e-3);
  EXPECT_NEAR(s.miou_s, 1.0, 1e-12);
  EXPECT_NEAR(s.miou_m, 1.0, 1e-12);
  EXPECT_NEAR(s.miou_3d, 1.0, 1e-12);
  EXPECT_NEAR(s.chamfer.chamfer, 0.0, 1e-9);
}

// A field trained over a background colour keeps it in its semi-transparent pixels: its views,
// rendered over that colour, score as well as over black for a field trained over black; rendered
// over black they lose the background's share of every pixel.
TEST(FieldMetrics, HeldOutViewsAreRenderedOverTheFieldsBackground) {
  const sdk::GaussianField field = TwoBlobs();
  sdk::Frame frame;
  frame.camera = BlobsCamera();
  const std::array<float, 3> magenta = {0.613f, 0.010f, 0.398f};
  sdk::Image<float> rgb;
  render::RenderField(field, frame.camera, &rgb, nullptr, 0.5f, magenta);
  EXPECT_NEAR(rgb.at(0, 0)[0], magenta[0], 1e-3);  // an empty corner shows the background
  EXPECT_NEAR(rgb.at(0, 0)[2], magenta[2], 1e-3);
  frame.rgb = ToRgb8(rgb);
  const std::vector<sdk::Frame> frames = {frame};
  FieldEvaluationOptions over_black, over_magenta;
  over_magenta.background = magenta;
  const FieldScores right = EvaluateField(field, frames, {}, nullptr, over_magenta);
  const FieldScores wrong = EvaluateField(field, frames, {}, nullptr, over_black);
  EXPECT_GT(right.psnr, 45);  // only 8-bit quantisation
  EXPECT_LT(wrong.psnr, 20);
  EXPECT_LT(wrong.ssim, right.ssim);
}

}  // namespace
}  // namespace ccgs::eval

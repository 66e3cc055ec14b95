#include "plugins/optimizer_lift/field_vote.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <memory>

#include "framework/core/check.h"
#include "framework/core/device.h"
#include "framework/core/parallel_for.h"
#include "framework/render/random_scene.h"
#include "framework/scene/field_ply.h"
#include "plugins/optimizer_lift/lift.h"

namespace ccgs::lift {
namespace {

constexpr int kSize = 64;

// A 64x64 camera at the origin looking along +z (world = camera axes).
sdk::Camera TestCamera() {
  sdk::Camera c;
  c.width = c.height = kSize;
  c.fx = c.fy = 64;
  c.cx = c.cy = 31.5;
  return c;
}

// Isotropic Gaussians at the given centres, scale sigma, opacity logit, SH degree 0.
sdk::GaussianField Field(const std::vector<std::array<float, 3>>& centres, float sigma, std::vector<float> logits) {
  sdk::GaussianField f;
  f.sh_degree = 0;
  f.identity_dim = 0;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    for (float x : centres[i]) f.means.push_back(x);
    for (int c = 0; c < 3; ++c) f.log_scales.push_back(std::log(sigma));
    f.rotations.insert(f.rotations.end(), {1, 0, 0, 0});
    f.opacity_logits.push_back(logits[i]);
    f.sh.insert(f.sh.end(), {0.5f, 0.5f, 0.5f});
    f.labels.push_back(sdk::kNoObject);
  }
  return f;
}

sdk::LabelImage Ids(sdk::label_t left, sdk::label_t right, int split = kSize / 2) {
  sdk::LabelImage ids(kSize, kSize, 1, left);
  for (int y = 0; y < kSize; ++y)
    for (int x = split; x < kSize; ++x) ids.at(x, y)[0] = right;
  return ids;
}

// The accumulated alpha image of the field in the test camera.
std::vector<float> AlphaImage(const sdk::GaussianField& field) {
  std::vector<float> alpha(kSize * kSize);
  render::RenderOutputs out;
  out.alpha = alpha.data();
  render::ForwardState state;
  render::Forward(core::Device{}, render::RenderCamera::FromSdk(TestCamera()), render::ViewOf(field),
                  render::RenderOptions{}, out, &state);
  return alpha;
}

// The Gaussians' summed alpha in one view, and the part of it left of column `split`.
double Alpha(const sdk::GaussianField& field, double* left = nullptr, int split = kSize / 2) {
  const std::vector<float> alpha = AlphaImage(field);
  double sum = 0, l = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      sum += alpha[y * kSize + x];
      if (x < split) l += alpha[y * kSize + x];
    }
  if (left) *left = l;
  return sum;
}

TEST(FieldVote, AGaussianSeenByTwoIdsTakesTheLargerShare) {
  // Left of centre: about two thirds of its footprint falls on id 1 in the first view.
  sdk::GaussianField field = Field({{-0.05f, 0.f, 2.f}}, 0.15f, {0.f});
  double left = 0;
  const double alpha = Alpha(field, &left);
  ASSERT_GT(alpha, 10);
  ASSERT_GT(left / alpha, 0.6);
  FieldVote vote(field, {});
  vote.AddView(TestCamera(), Ids(1, 2));
  double share = 0, total = 0;
  EXPECT_EQ(vote.Best(0, &share, &total), 1);
  // The weights of a pixel sum to its alpha: over the view, the Gaussian's weight is the image's alpha.
  EXPECT_NEAR(total, alpha, 1e-3 * alpha);
  EXPECT_NEAR(share, left / alpha, 1e-4);
  // A second view with id 2 everywhere: id 2 now holds (right + all) / (2 all).
  vote.AddView(TestCamera(), Ids(2, 2));
  EXPECT_EQ(vote.Best(0, &share, &total), 2);
  EXPECT_NEAR(total, 2 * alpha, 2e-3 * alpha);
  EXPECT_NEAR(share, (alpha - left + alpha) / (2 * alpha), 1e-4);

  // min_share above that share leaves it ambiguous, with an identity between the two codes.
  VoteOptions strict;
  strict.min_share = 0.9;
  FieldVote strict_vote(field, strict);
  strict_vote.AddView(TestCamera(), Ids(1, 2));
  strict_vote.AddView(TestCamera(), Ids(2, 2));
  strict_vote.AddView(TestCamera(), Ids(3, 3));  // id 3 so that a class exists besides nothing
  sdk::GaussianField out = field;
  const VoteSummary s = strict_vote.Finish(&out);
  EXPECT_EQ(s.seen, 1);
  EXPECT_EQ(s.ambiguous, 1);
  EXPECT_EQ(s.labelled, 0);
  EXPECT_EQ(out.labels[0], sdk::kNoObject);
}

TEST(FieldVote, PointCloudNeighboursWeighAgainstTheViews) {
  // Gaussian 0 is seen about two thirds on id 1 and one third on id 2, while the segmented point
  // cloud around it is all id 2; Gaussian 1 is seen on id 1 only, with no cloud point near; the
  // unseen Gaussian 2 sits among id 2 points behind the camera.
  sdk::GaussianField field =
      Field({{-0.05f, 0.f, 2.f}, {-0.5f, 0.f, 2.f}, {-0.05f, 0.f, -2.f}}, 0.15f, {0.f, 0.f, 0.f});
  sdk::SegmentedPointCloud cloud;
  for (const float z : {2.f, -2.f}) {
    for (int j = -3; j <= 4; ++j) {  // spacing 0.01: 8 points within 4 x 0.01 of the Gaussian
      cloud.xyz.insert(cloud.xyz.end(), {-0.05f + 0.01f * j, 0.f, z});
      cloud.labels.push_back(2);
    }
  }
  for (int j = 1; j <= 20; ++j) {  // unlabelled points right at Gaussian 0: they do not vote
    cloud.xyz.insert(cloud.xyz.end(), {-0.05f, 0.0001f * j, 2.f});
    cloud.labels.push_back(sdk::kNoObject);
  }
  FieldVote views_only(field, {});
  views_only.AddView(TestCamera(), Ids(1, 2));
  double share_1 = 0, total = 0;
  ASSERT_EQ(views_only.Best(0, &share_1, &total), 1);
  ASSERT_GT(share_1, 0.6);
  ASSERT_LT(share_1, 0.75);

  for (const double w : {0.0, 0.25, 1.0}) {
    SCOPED_TRACE(w);
    VoteOptions options;
    options.w_3d = w;
    FieldVote vote(field, options);
    vote.AddView(TestCamera(), Ids(1, 2));
    vote.AddPointCloud(cloud);
    sdk::GaussianField out = field;
    const VoteSummary s = vote.Finish(&out);
    // Combined share of id 2: ((1 - share_1) + w * 1) / (1 + w); it wins once that passes 1/2.
    const bool cloud_wins = ((1 - share_1) + w) / (1 + w) > 0.5;
    EXPECT_EQ(cloud_wins, w == 1.0);
    EXPECT_EQ(out.labels, (std::vector<sdk::label_t>{cloud_wins ? 2 : 1, 1, sdk::kNoObject}));
    EXPECT_EQ(s.unseen, 1);
    if (w == 0) {
      EXPECT_EQ(s.cloud_points, 0);  // not consulted at all
      EXPECT_EQ(s.cloud_supported, 0);
    } else {
      EXPECT_EQ(s.cloud_points, 16);  // the labelled ones
      EXPECT_NEAR(s.cloud_radius, 4 * 0.01, 1e-6);
      EXPECT_EQ(s.cloud_supported, 2);  // Gaussians 0 and 2
    }
  }

  // With count_unmasked the unlabelled points vote for "no object" (Gaussian 0's nearest points
  // are all unlabelled): at w_3d 2 "no object" holds two thirds of its share.
  VoteOptions counting;
  counting.count_unmasked = true;
  counting.w_3d = 2;
  FieldVote vote(field, counting);
  vote.AddView(TestCamera(), Ids(1, 2));
  vote.AddPointCloud(cloud);
  sdk::GaussianField out = field;
  const VoteSummary s = vote.Finish(&out);
  EXPECT_EQ(s.cloud_points, 36);
  EXPECT_EQ(out.labels[0], sdk::kNoObject);
  EXPECT_EQ(s.background, 1);
}

TEST(FieldVote, PointCloudOptionsAreChecked) {
  VoteOptions o;
  o.w_3d = -1;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.neighbours_3d = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.radius_3d = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  sdk::SegmentedPointCloud broken;
  broken.xyz = {0, 0, 0, 1, 1, 1};
  broken.labels = {1};
  sdk::GaussianField field = Field({{0.f, 0.f, 2.f}}, 0.1f, {0.f});
  FieldVote vote(field, {});
  EXPECT_THROW(vote.AddPointCloud(broken), InputError);
}

TEST(FieldVote, GaussiansNoCameraSeesStayUnlabelled) {
  // Behind the camera, far outside the view, and one in view on id 4.
  sdk::GaussianField field = Field({{0.f, 0.f, -2.f}, {50.f, 0.f, 2.f}, {0.f, 0.f, 2.f}}, 0.1f, {2.f, 2.f, 2.f});
  FieldVote vote(field, {});
  vote.AddView(TestCamera(), Ids(4, 4));
  sdk::GaussianField out = field;
  const VoteSummary s = vote.Finish(&out);
  EXPECT_EQ(s.gaussians, 3);
  EXPECT_EQ(s.unseen, 2);
  EXPECT_EQ(s.seen, 1);
  EXPECT_EQ(s.labelled, 1);
  EXPECT_EQ(s.classes, 1);
  EXPECT_EQ(out.labels, (std::vector<sdk::label_t>{0, 0, 4}));
  ASSERT_EQ(out.identity.size(), 3u * 16u);
  for (int d = 0; d < 32; ++d) EXPECT_EQ(out.identity[d], 0.f);  // the unseen ones
  // Geometry and colour are as they were.
  EXPECT_EQ(out.means, field.means);
  EXPECT_EQ(out.sh, field.sh);
  EXPECT_EQ(out.opacity_logits, field.opacity_logits);
}

TEST(FieldVote, AGaussianBehindAnOpaqueOneGetsAlmostNothing) {
  // Front: nearly opaque (alpha clamped at 0.99 over its core) and wide; back: small, behind its core.
  sdk::GaussianField field = Field({{0.f, 0.f, 2.f}, {0.f, 0.f, 4.f}}, 0.5f, {8.f, 8.f});
  for (int c = 3; c < 6; ++c) field.log_scales[c] = std::log(0.2f);
  const std::vector<float> front_alpha = AlphaImage(Field({{0.f, 0.f, 2.f}}, 0.5f, {8.f}));
  const std::vector<float> back_alpha = AlphaImage(Field({{0.f, 0.f, 4.f}}, 0.2f, {8.f}));
  double back_alone = 0, back_expected = 0;  // its weight behind the front one: alpha_back (1 - alpha_front)
  for (int p = 0; p < kSize * kSize; ++p) {
    back_alone += back_alpha[p];
    back_expected += back_alpha[p] * (1.0 - front_alpha[p]);
  }
  FieldVote vote(field, {});
  vote.AddView(TestCamera(), Ids(5, 5));
  double front = 0, back = 0;
  EXPECT_EQ(vote.Best(0, nullptr, &front), 5);
  EXPECT_EQ(vote.Best(1, nullptr, &back), 5);
  ASSERT_GT(front, 1000);
  // It keeps what the front one lets through: a few percent of what it gets alone.
  EXPECT_NEAR(back, back_expected, 0.02 * back_expected);
  EXPECT_LT(back, 0.05 * back_alone);
  // With a total-weight threshold between the two, the hidden one is weak and unlabelled.
  VoteOptions options;
  options.min_weight = 0.5 * front;
  FieldVote thresholded(field, options);
  thresholded.AddView(TestCamera(), Ids(5, 5));
  sdk::GaussianField out = field;
  const VoteSummary s = thresholded.Finish(&out);
  EXPECT_EQ(s.labelled, 1);
  EXPECT_EQ(s.weak, 1);
  EXPECT_EQ(out.labels, (std::vector<sdk::label_t>{5, 0}));
}

TEST(FieldVote, UnmaskedPixelsVoteForNoObjectUnlessToldNot) {
  // Centred: half on id 0 (no mask), half on id 7, slightly more on the unmasked side.
  sdk::GaussianField field = Field({{-0.02f, 0.f, 2.f}}, 0.15f, {0.f});
  VoteOptions counting_options;
  counting_options.count_unmasked = true;
  FieldVote counting(field, counting_options);
  counting.AddView(TestCamera(), Ids(sdk::kNoObject, 7));
  counting.AddView(TestCamera(), Ids(8, 8));  // a class to exist
  sdk::GaussianField out = field;
  counting.AddView(TestCamera(), Ids(sdk::kNoObject, sdk::kNoObject));
  VoteSummary s = counting.Finish(&out);
  EXPECT_EQ(s.background, 1);
  EXPECT_EQ(out.labels[0], sdk::kNoObject);
  VoteOptions options;
  options.count_unmasked = false;
  FieldVote ignoring(field, options);
  ignoring.AddView(TestCamera(), Ids(sdk::kNoObject, 7));
  double share = 0;
  EXPECT_EQ(ignoring.Best(0, &share), 7);
  EXPECT_DOUBLE_EQ(share, 1.0);
}

TEST(FieldVote, IdentityCodesClassifyBackToTheLabels) {
  // Ten Gaussians in a row, each on its own id column.
  std::vector<std::array<float, 3>> centres;
  // Centred on the 6-pixel id columns: pixel x = 5 + 6 i.
  for (int i = 0; i < 10; ++i) centres.push_back({(5.f + 6.f * i - 31.5f) / 32.f, 0.f, 2.f});
  sdk::GaussianField field = Field(centres, 0.01f, std::vector<float>(10, 3.f));
  sdk::LabelImage ids(kSize, kSize, 1, 0);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) ids.at(x, y)[0] = 10 + std::clamp((x - 2) / 6, 0, 9);
  VoteOptions options;
  options.identity_dim = 4;  // fewer dimensions than ids: codes beyond the fourth are random
  FieldVote vote(field, options);
  vote.AddView(TestCamera(), ids);
  sdk::GaussianField out = field;
  const VoteSummary s = vote.Finish(&out);
  ASSERT_EQ(s.labelled, 10);
  ASSERT_EQ(out.class_labels.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(out.labels[i], 10 + i);
    int best = 0;
    float best_logit = -1e30f;
    for (int k = 0; k < 10; ++k) {
      float logit = out.classifier_bias[k];
      for (int d = 0; d < 4; ++d) logit += out.classifier_weights[k * 4 + d] * out.identity[i * 4 + d];
      if (logit > best_logit) best_logit = logit, best = k;
    }
    EXPECT_EQ(out.class_labels[best], out.labels[i]) << "Gaussian " << i;
  }
}

TEST(FieldVote, TheResultDoesNotDependOnTheThreadCount) {
  std::vector<std::array<float, 3>> centres;
  std::vector<float> logits;
  for (int i = 0; i < 400; ++i) {
    centres.push_back({-0.6f + 0.003f * i, 0.3f * std::sin(0.1f * i), 2.f + 0.002f * i});
    logits.push_back(-1.f + 0.01f * i);
  }
  const sdk::GaussianField field = Field(centres, 0.04f, logits);
  auto run = [&](int threads) {
    core::SetThreadCount(threads);
    FieldVote vote(field, {});
    for (int split = 8; split < kSize; split += 12) vote.AddView(TestCamera(), Ids(1 + split % 5, 2 + split % 3, split));
    std::vector<double> totals;
    for (int i = 0; i < 400; ++i) {
      double total = 0;
      vote.Best(i, nullptr, &total);
      totals.push_back(total);
    }
    return totals;
  };
  const int threads = core::ThreadCount();
  const std::vector<double> one = run(1), two = run(2);
  core::SetThreadCount(threads);
  EXPECT_EQ(one, two);
}

// The CUDA vote against the CPU vote on a random field seen from six views with quadrant ids and
// an unmasked band: the same best id, share and total weight per Gaussian. Four ids fit every
// Gaussian's slots, so no sum depends on which ids arrived first (beyond kSlots ids, the CUDA
// vote keeps those that arrive first, the CPU vote those first in tile order).
TEST(FieldVoteParity, TheCudaVoteMatchesTheCpuVote) {
  if (core::CudaDeviceCount() == 0) GTEST_SKIP() << "no usable CUDA device (or a build without CUDA)";
  const int width = 200, height = 150;
  const double origin[3] = {0, 0, 0}, centre[3] = {0, 0, 3.5};
  const sdk::Camera reference = render::LookAtCamera(width, height, 0.9 * width, origin, centre);
  const auto scene = render::RandomScene<float>(render::RenderCamera::FromSdk(reference), 20000, 3, 0, 11, 1.0, 6.0, 2.0);
  const sdk::GaussianField field = scene.ToField();
  std::vector<sdk::Camera> cameras;
  std::vector<sdk::LabelImage> ids;
  for (int v = 0; v < 6; ++v) {
    const double t = 2 * M_PI * v / 6;
    const double eye[3] = {0.4 * std::cos(t), 0.3 * std::sin(t), 0.1 * v};
    cameras.push_back(render::LookAtCamera(width, height, 0.9 * width, eye, centre));
    sdk::LabelImage image(width, height, 1);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)  // a band of unmasked pixels down the middle
        image.at(x, y)[0] = x >= width / 2 - 3 && x < width / 2 + 3 ? sdk::kNoObject : 1 + (2 * x >= width) + 2 * (2 * y >= height);
    ids.push_back(std::move(image));
  }
  auto vote_on = [&](const std::string& device, sdk::GaussianField* out, VoteSummary* summary) {
    VoteOptions options;
    options.device = device;
    auto vote = std::make_unique<FieldVote>(field, options);
    for (int v = 0; v < 6; ++v) vote->AddView(cameras[v], ids[v]);
    *out = field;
    *summary = vote->Finish(out);
    return vote;
  };
  sdk::GaussianField cpu_field, cuda_field;
  VoteSummary cpu, cuda;
  const auto cpu_vote = vote_on("cpu", &cpu_field, &cpu);
  const auto cuda_vote = vote_on("cuda", &cuda_field, &cuda);
  EXPECT_EQ(cuda.device, "cuda:0");
  EXPECT_EQ(cpu.tile_entries, cuda.tile_entries);
  ASSERT_GT(cpu.labelled, 5000);
  // Per Gaussian, the totals agree up to float rounding and a few pixels whose walk stops one
  // Gaussian earlier or later on one back end (T crossing kMinTransmittance: at most 1e-4 each);
  // over the field, the differences are a small fraction of the weight.
  int label_differences = 0;
  double total_weight = 0, total_difference = 0;
  for (std::int64_t i = 0; i < 20000; ++i) {
    double cpu_share = 0, cpu_total = 0, cuda_share = 0, cuda_total = 0;
    const sdk::label_t a = cpu_vote->Best(i, &cpu_share, &cpu_total);
    const sdk::label_t b = cuda_vote->Best(i, &cuda_share, &cuda_total);
    ASSERT_NEAR(cuda_total, cpu_total, 1e-4 * cpu_total + 5 * 1e-4) << "Gaussian " << i;
    total_weight += cpu_total;
    total_difference += std::abs(cuda_total - cpu_total);
    if (a != b) {
      ++label_differences;  // a near tie between two ids, or an id that found no slot on one side
      continue;
    }
    if (cpu_total > 0.05) {
      ASSERT_NEAR(cuda_share, cpu_share, 5e-3) << "Gaussian " << i;
    }
  }
  EXPECT_LT(total_difference, 1e-4 * total_weight) << "of " << total_weight;
  EXPECT_LE(label_differences, 20) << "of 20000 Gaussians";
  EXPECT_NEAR(double(cuda.labelled), double(cpu.labelled), 0.002 * cpu.labelled);
  EXPECT_EQ(cuda.seen, cpu.seen);
  EXPECT_EQ(cuda.classes, cpu.classes);
}

TEST(RunLift, AFieldNoCameraSeesIsAnErrorNamingTheFile) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("ccgs_lift_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path ply = dir / "behind.ply";
  scene::WriteFieldPly(ply, Field({{0.f, 0.f, -3.f}, {0.f, 1.f, -3.f}}, 0.1f, {1.f, 1.f}));
  sdk::Frame frame;
  frame.index = 0;
  frame.name = "frame0";
  frame.camera = TestCamera();
  sdk::MaskSet masks;
  masks.frame = 0;
  masks.labels = Ids(1, 1);
  masks.masks = {{1, 1.f, kSize * kSize}};
  LiftOptions options;
  options.field = ply.string();
  sdk::GaussianField out;
  sdk::StageSummary summary;
  try {
    RunLift(options, {std::span(&frame, 1), std::span(&masks, 1), nullptr}, {}, &out, &summary);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(ply.string() + ": none of its 2 Gaussians is seen"), std::string::npos)
        << e.what();
  }
  // In front of the camera the same field is labelled, the summary says so.
  scene::WriteFieldPly(ply, Field({{0.f, 0.f, 3.f}, {0.f, 0.1f, 3.f}}, 0.1f, {1.f, 1.f}));
  RunLift(options, {std::span(&frame, 1), std::span(&masks, 1), nullptr}, {}, &out, &summary);
  EXPECT_EQ(out.labels, (std::vector<sdk::label_t>{1, 1}));
  auto figure = [&](const std::string& name) {
    for (const auto& [key, value] : summary.figures)
      if (key == name) return value;
    return -1.0;
  };
  EXPECT_EQ(figure("labelled"), 2);
  EXPECT_EQ(figure("views"), 1);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::lift

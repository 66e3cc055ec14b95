// The lift stage's refinement (`refine: true`): geometry and colour stay bit for bit, the labels
// agree with the masks at least as well as the vote's, L_2d falls, and the options are checked.
#include "plugins/optimizer_lift/identity_refine.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "framework/core/check.h"
#include "framework/core/device.h"
#include "framework/render/random_scene.h"
#include "framework/scene/field_ply.h"
#include "plugins/optimizer_ccgs/losses_impl.h"
#include "plugins/optimizer_ccgs/trainer.h"
#include "plugins/optimizer_lift/lift.h"
#include "tests/support/field_expectations.h"

namespace ccgs::lift {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 96, kHeight = 72, kViews = 8;

// The ground-truth object of a Gaussian: the quadrant of its centre (ids 1..4).
sdk::label_t Quadrant(const float* mean) { return 1 + (mean[0] > 0) + 2 * (mean[1] > 0); }

// A random field in front of a ring of cameras, and per view the id image its quadrants render
// to (a pixel takes the object with the largest blended weight where the alpha is above 0.3).
struct Scene {
  sdk::GaussianField field;
  std::vector<sdk::label_t> truth;  // [N]
  std::vector<sdk::Frame> frames;
  std::vector<sdk::MaskSet> masks;
  fs::path dir, ply;

  explicit Scene(const std::string& name) {
    const double centre[3] = {0, 0, 3.5}, origin[3] = {0, 0, 0};
    const sdk::Camera reference = render::LookAtCamera(kWidth, kHeight, 0.9 * kWidth, origin, centre);
    const auto buffers =
        render::RandomScene<float>(render::RenderCamera::FromSdk(reference), 3000, 1, 0, 5, 2.5, 4.5, 2.5);
    field = buffers.ToField();
    field.labels.assign(field.size(), sdk::kNoObject);
    for (std::size_t i = 0; i < field.size(); ++i) truth.push_back(Quadrant(field.means.data() + 3 * i));
    // One-hot features of the true object, to render the masks.
    sdk::GaussianField onehot = field;
    onehot.identity_dim = 4;
    onehot.identity.assign(field.size() * 4, 0.f);
    for (std::size_t i = 0; i < field.size(); ++i) onehot.identity[i * 4 + truth[i] - 1] = 1.f;
    for (int v = 0; v < kViews; ++v) {
      const double t = 2 * M_PI * v / kViews;
      const double eye[3] = {0.5 * std::cos(t), 0.4 * std::sin(t), 0.05 * v};
      sdk::Frame frame;
      frame.index = v;
      frame.name = "view" + std::to_string(v);
      frame.camera = render::LookAtCamera(kWidth, kHeight, 0.9 * kWidth, eye, centre);
      frame.rgb = sdk::ImageRgb8(kWidth, kHeight, 3, 128);
      std::vector<float> features(kWidth * kHeight * 4), alpha(kWidth * kHeight);
      render::RenderOutputs out;
      out.features = features.data();
      out.alpha = alpha.data();
      render::ForwardState state;
      render::Forward(core::Device{}, render::RenderCamera::FromSdk(frame.camera), render::ViewOf(onehot), {}, out,
                      &state);
      sdk::MaskSet mask;
      mask.frame = v;
      mask.labels = sdk::LabelImage(kWidth, kHeight, 1, sdk::kNoObject);
      for (int p = 0; p < kWidth * kHeight; ++p) {
        if (alpha[p] < 0.3f) continue;
        const float* f = features.data() + p * 4;
        mask.labels.pixels[p] = static_cast<sdk::label_t>(1 + (std::max_element(f, f + 4) - f));
      }
      for (sdk::label_t id = 1; id <= 4; ++id) mask.masks.push_back({id, 1.f, 1});
      frames.push_back(std::move(frame));
      masks.push_back(std::move(mask));
    }
    dir = fs::temp_directory_path() / ("ccgs_refine_test_" + name + "_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    ply = dir / "field.ply";
    scene::WriteFieldPly(ply, field);
    field = scene::ReadFieldPly(ply);  // what the stage reads, bit for bit
  }
  ~Scene() { fs::remove_all(dir); }

  sdk::OptimizationInput Input() const { return {frames, masks, nullptr}; }

  // Share of the Gaussians labelled with their true object.
  double LabelAgreement(const sdk::GaussianField& f) const {
    std::int64_t agree = 0;
    for (std::size_t i = 0; i < f.size(); ++i) agree += f.labels[i] == truth[i] ? 1 : 0;
    return double(agree) / double(f.size());
  }

  // Share of the masked pixels of every view where the classified rendered identity is the mask's id.
  double RenderedAgreement(const sdk::GaussianField& f) const {
    const int d = f.identity_dim, k = static_cast<int>(f.class_labels.size());
    std::int64_t agree = 0, counted = 0;
    std::vector<float> features(kWidth * kHeight * d), logits(k);
    for (int v = 0; v < kViews; ++v) {
      render::RenderOutputs out;
      out.features = features.data();
      render::ForwardState state;
      render::Forward(core::Device{}, render::RenderCamera::FromSdk(frames[v].camera), render::ViewOf(f), {}, out,
                      &state);
      for (int p = 0; p < kWidth * kHeight; ++p) {
        const sdk::label_t id = masks[v].labels.pixels[p];
        if (id == sdk::kNoObject) continue;
        optim::ClassifierLogits(f.classifier_weights.data(), f.classifier_bias.data(), features.data() + p * d, d, k,
                                logits.data());
        agree += f.class_labels[std::max_element(logits.begin(), logits.end()) - logits.begin()] == id ? 1 : 0;
        ++counted;
      }
    }
    return double(agree) / double(counted);
  }
};

double Figure(const sdk::StageSummary& summary, const std::string& name) {
  for (const auto& [key, value] : summary.figures)
    if (key == name) return value;
  ADD_FAILURE() << "no figure " << name;
  return -1;
}

LiftOptions Options(const Scene& scene, bool refine) {
  LiftOptions options;
  options.field = scene.ply.string();
  options.min_share = 0.8;  // leaves the Gaussians on object boundaries to the refinement
  options.refine = refine;
  options.refine_iterations = 200;
  return options;
}

TEST(Refine, GeometryAndColourStayBitForBitOnlyIdentityAndLabelsMove) {
  const Scene scene("frozen");
  sdk::GaussianField voted, refined;
  sdk::StageSummary vote_summary, summary;
  RunLift(Options(scene, false), scene.Input(), {}, &voted, &vote_summary);
  std::vector<std::string> steps;
  const sdk::ProgressCallback progress = [&](const sdk::ProgressEvent& e) {
    if (steps.empty() || steps.back() != e.step) steps.push_back(e.step);
    return true;
  };
  RunLift(Options(scene, true), scene.Input(), progress, &refined, &summary);
  EXPECT_EQ(steps, (std::vector<std::string>{"lift", "refine"}));
  test::ExpectSameGeometryAndColour(refined, scene.field);
  // The identities did train.
  ASSERT_EQ(refined.identity.size(), voted.identity.size());
  EXPECT_NE(refined.identity, voted.identity);
  EXPECT_NE(refined.classifier_weights, voted.classifier_weights);
  EXPECT_EQ(Figure(summary, "refine_iterations"), 200);
  EXPECT_GT(Figure(summary, "refine_seconds"), 0);
  std::int64_t changed = 0;
  for (std::size_t i = 0; i < refined.size(); ++i) changed += refined.labels[i] != voted.labels[i] ? 1 : 0;
  EXPECT_EQ(Figure(summary, "refine_changed"), double(changed));
  EXPECT_NE(summary.brief.find("refined over 200 iterations"), std::string::npos) << summary.brief;
  // Gaussians no camera sees keep the vote's "no object".
  const double unseen = Figure(summary, "unseen");
  std::int64_t unlabelled = 0;
  for (sdk::label_t l : refined.labels) unlabelled += l == sdk::kNoObject ? 1 : 0;
  EXPECT_GE(unlabelled, unseen);
}

TEST(Refine, AgreesWithTheMasksAtLeastAsWellAsTheVoteAndL2dFalls) {
  const Scene scene("agreement");
  sdk::GaussianField voted, refined;
  sdk::StageSummary vote_summary, summary;
  RunLift(Options(scene, false), scene.Input(), {}, &voted, &vote_summary);
  RunLift(Options(scene, true), scene.Input(), {}, &refined, &summary);
  const double vote_3d = scene.LabelAgreement(voted), refined_3d = scene.LabelAgreement(refined);
  const double vote_2d = scene.RenderedAgreement(voted), refined_2d = scene.RenderedAgreement(refined);
  std::printf("3D agreement %.4f -> %.4f, rendered %.4f -> %.4f, L_2d %.4f -> %.4f, L_3d %.4f -> %.4f, %g changed\n",
              vote_3d, refined_3d, vote_2d, refined_2d, Figure(summary, "refine_loss_l2d_start"),
              Figure(summary, "refine_loss_l2d"), Figure(summary, "refine_loss_l3d_start"),
              Figure(summary, "refine_loss_l3d"), Figure(summary, "refine_changed"));
  EXPECT_GT(Figure(vote_summary, "ambiguous"), 50);  // something for the refinement to decide
  EXPECT_GE(refined_3d, vote_3d);
  EXPECT_GT(refined_2d, vote_2d);
  EXPECT_LT(Figure(summary, "refine_loss_l2d"), 0.8 * Figure(summary, "refine_loss_l2d_start"));
}

TEST(Refine, WithCountUnmaskedTheUnmaskedPixelsTrainANoObjectClass) {
  Scene scene("unmasked");
  for (sdk::MaskSet& mask : scene.masks)  // a band no mask covers, besides the background
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < 12; ++x) mask.labels.at(x, y)[0] = sdk::kNoObject;
  LiftOptions options = Options(scene, true);
  options.count_unmasked = true;
  options.refine_iterations = 30;
  sdk::GaussianField refined;
  sdk::StageSummary summary;
  RunLift(options, scene.Input(), {}, &refined, &summary);
  // The vote has no class for "no object"; the refinement adds one and may label Gaussians with it.
  EXPECT_NE(std::find(refined.class_labels.begin(), refined.class_labels.end(), sdk::kNoObject),
            refined.class_labels.end());
  EXPECT_EQ(refined.classifier_weights.size(), refined.class_labels.size() * refined.identity_dim);
  EXPECT_EQ(refined.means, scene.field.means);
  EXPECT_GT(scene.LabelAgreement(refined), 0.5);
}

TEST(Refine, OptionsAreCheckedNamingTheKey) {
  auto message = [](const std::vector<std::pair<std::string, std::string>>& pairs) {
    try {
      LiftSchema().Parse(pairs);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({{"field", "f.ply"}, {"refine", "maybe"}}).find("'refine'"), std::string::npos)
      << message({{"field", "f.ply"}, {"refine", "maybe"}});
  EXPECT_NE(message({{"field", "f.ply"}, {"refine_iterations", "0"}}).find("'refine_iterations'"), std::string::npos);
  EXPECT_NE(message({{"field", "f.ply"}, {"refine_iterations", "1000000"}}).find("'refine_iterations'"),
            std::string::npos);
  const LiftOptions parsed = LiftSchema().Parse({{"field", "f.ply"}, {"refine", "true"}, {"refine_iterations", "25"}});
  EXPECT_TRUE(parsed.refine);
  EXPECT_EQ(parsed.refine_iterations, 25);
  const LiftOptions defaults = LiftSchema().Parse({{"field", "f.ply"}});
  EXPECT_FALSE(defaults.refine);
  EXPECT_EQ(defaults.refine_iterations, 300);
  LiftOptions in_code;
  in_code.field = "f.ply";
  in_code.refine_iterations = -3;
  try {
    in_code.Check();
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'refine_iterations'"), std::string::npos) << e.what();
  }
}

TEST(Refine, AStartFieldWithoutAClassifierIsRefused) {
  const Scene scene("no_classifier");
  sdk::GaussianField field = scene.field;  // an identity, but no classifier for it
  field.identity_dim = 16;
  field.identity.assign(field.size() * 16, 0.f);
  try {
    RefineIdentities({}, scene.Input(), std::vector<bool>(field.size(), true), {}, &field);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the start field has no classifier"), std::string::npos) << e.what();
  }
}

// The trainer's identity-only mode on CUDA: the same frozen geometry and about the same L_2d fall
// as on the CPU (the loop is one for both back ends).
TEST(RefineParity, TheCudaRefinementFreezesGeometryAndTrainsLikeTheCpuOne) {
  if (!core::CudaCompiledIn()) GTEST_SKIP() << "this build has no CUDA back end";
  if (core::CudaDeviceCount() == 0) GTEST_SKIP() << "no CUDA device on this machine";
  const Scene scene("cuda");
  LiftOptions cpu = Options(scene, true), cuda = cpu;
  cuda.device = "cuda";
  sdk::GaussianField cpu_field, cuda_field;
  sdk::StageSummary cpu_summary, cuda_summary;
  RunLift(cpu, scene.Input(), {}, &cpu_field, &cpu_summary);
  RunLift(cuda, scene.Input(), {}, &cuda_field, &cuda_summary);
  test::ExpectSameGeometryAndColour(cuda_field, scene.field);
  EXPECT_NE(cuda_summary.brief.find("on cuda"), std::string::npos) << cuda_summary.brief;
  const double cpu_l2d = Figure(cpu_summary, "refine_loss_l2d"), cuda_l2d = Figure(cuda_summary, "refine_loss_l2d");
  EXPECT_NEAR(cuda_l2d, cpu_l2d, 0.05 * cpu_l2d + 1e-3);
  EXPECT_NEAR(scene.LabelAgreement(cuda_field), scene.LabelAgreement(cpu_field), 0.01);
}

}  // namespace
}  // namespace ccgs::lift

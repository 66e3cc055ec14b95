// The loss terms: the refactored trainer reproduces the figures of the loop that hard-coded each
// term, the terms' own contract (names, weights, channels, option checks), and the depth loss.
#include "plugins/optimizer_ccgs/loss_terms.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "plugins/optimizer_ccgs/test_scene.h"
#include "plugins/optimizer_ccgs/trainer.h"

namespace ccgs::optim {
namespace {

using testing::InputOf;

// Per iteration: total, L_img, L1, SSIM, L_2d, L_3d, L_plane, written by the trainer before its
// terms moved behind LossTerm (each term computed inline in Trainer::Step), on one thread, on the
// scene and options of Terms.ReproduceThePreRefactorFigures. On one thread every sum runs in one
// order, so the figures repeat to the last bit; with more threads the order of the chunk sums
// varies and Adam (which divides by the gradient's size) carries that rounding into the state
// from iteration 3 on (~1e-5 relative by iteration 12).
constexpr double kReference[12][7] = {
    {0.31193071659684202, 0.095735111345148963, 0.066217075610281118, 0.78619274571537967, 0.069602953915321619, 0.0013682142430479871, 0.014522443709332341},
    {0.35110055232457371, 0.1416730738305616, 0.093236552535915201, 0.66458084099085279, 0.063195577883130974, 0.0013851179213088471, 0.014484678268957232},
    {0.28018306641075885, 0.09730118565752896, 0.067712786745008385, 0.78434521869238882, 0.037142581151005022, 0.0012405105574725894, 0.014449878904475227},
    {0.27141986193756251, 0.076970810217265456, 0.054252954573603344, 0.8321577672080861, 0.049080810806573817, 0.0011914157980936579, 0.014417682511562956},
    {0.30862619747654668, 0.1179773016646375, 0.077065271849714914, 0.71837457907567215, 0.045652406460744421, 0.0011178576013844577, 0.014387863174978031},
    {0.24733966350429756, 0.077116877281042343, 0.053463503218614886, 0.82826962646924784, 0.025574278676024364, 0.0010457917422445461, 0.014360271580498636},
    {0.23892996490944324, 0.071071738508387675, 0.048946780783282726, 0.84042843059119254, 0.023396767856859325, 0.0011138897196815377, 0.01433475688245147},
    {0.27724314204480771, 0.097878609805587768, 0.062625837433135725, 0.76111030070460406, 0.035278046467265463, 0.00097555838277912704, 0.014311092738917534},
    {0.22799431982128729, 0.051724329526277465, 0.036602015253221099, 0.88778641338149711, 0.032433936777563892, 0.00094439126344695982, 0.014289166225399897},
    {0.22112784678850242, 0.047728029893116197, 0.033715167148588486, 0.89622051912877299, 0.029839315163136756, 0.000871974090086951, 0.014268852764216251},
    {0.1297322225900874, 0.094553467877894759, 0.056075470275391129, 0.75153454171209078, 0.032506844422751945, 0.00087975642172750663, 0.00017921538677132082},
    {0.092329010681955828, 0.064202204434421026, 0.039614824568157521, 0.83744827610052497, 0.025374266221209568, 0.00087959936005972846, 0.00018729406662655078},
};

// One thread for the scope (the thread count the process had before comes back after).
struct OneThread {
  int before = core::ThreadCount();
  OneThread() { core::SetThreadCount(1); }
  ~OneThread() { core::SetThreadCount(before); }
};

TEST(Terms, ReproduceThePreRefactorFigures) {
  const OneThread serial;
  const auto scene = testing::MakeTestScene(40, 30, 3, 0.12f, 0.02f);
  OptimizerOptions o;
  o.iterations = 60;  // densifies at iteration 10
  o.l3d_samples = 200;
  Trainer t(o, InputOf(scene));
  for (int i = 0; i < 12; ++i) {
    t.Step();
    const IterationLosses& l = t.losses();
    const double* r = kReference[i];
    // Iterations 1 and 2 are the initial field and one update from it; later ones pass through
    // densification and a plane refit, where a compiler's other contractions could round differently.
    const double tol = i < 2 ? 1e-12 : 1e-9;
    const double got[7] = {l.total, l.image, l.l1, l.ssim, l.l2d, l.l3d, l.plane};
    const char* names[7] = {"total", "image", "l1", "ssim", "l2d", "l3d", "plane"};
    for (int k = 0; k < 7; ++k) EXPECT_NEAR(got[k], r[k], tol * std::abs(r[k])) << names[k] << " at iteration " << i + 1;
    // The same figures by term name, and the total as the weighted sum of the terms.
    EXPECT_EQ(l.Of("image"), l.image);
    EXPECT_EQ(l.Of("l2d"), l.l2d);
    EXPECT_EQ(l.Of("l3d"), l.l3d);
    EXPECT_EQ(l.Of("plane"), l.plane);
    EXPECT_EQ(l.Of("l1"), l.l1);
    EXPECT_DOUBLE_EQ(l.total, l.image + o.w_plane * l.plane + o.w_2d * l.l2d + o.w_3d * l.l3d);
  }
}

std::vector<std::string> Names(const std::vector<std::unique_ptr<LossTerm>>& terms) {
  std::vector<std::string> names;
  for (const auto& t : terms) names.push_back(t->name());
  return names;
}

TEST(Terms, TheListFollowsTheOptions) {
  const auto scene = testing::MakeTestScene(32, 24, 2, 0.15f, 0.0f);
  OptimizerOptions o;
  auto terms = BuildLossTerms(o, InputOf(scene), core::Device{});
  EXPECT_EQ(Names(terms), (std::vector<std::string>{"image", "plane", "l2d", "l3d"}));
  EXPECT_EQ(terms[0]->space(), GradientSpace::kImage);
  EXPECT_EQ(terms[1]->space(), GradientSpace::kGaussian);
  EXPECT_EQ(terms[1]->weight(), 10.0);
  EXPECT_EQ(terms[2]->space(), GradientSpace::kImage);
  EXPECT_TRUE(terms[2]->channels().features);
  EXPECT_EQ(terms[3]->space(), GradientSpace::kGaussian);
  o.plane_regularization = false;
  o.w_3d = 0;
  EXPECT_EQ(Names(BuildLossTerms(o, InputOf(scene), core::Device{})), (std::vector<std::string>{"image", "l2d"}));
  sdk::OptimizationInput no_masks = InputOf(scene);
  no_masks.masks = {};
  EXPECT_EQ(Names(BuildLossTerms(o, no_masks, core::Device{})), (std::vector<std::string>{"image"}));
}

TEST(Terms, TheSummaryNamesEveryTerm) {
  const auto scene = testing::MakeTestScene(32, 24, 2, 0.15f, 0.0f);
  OptimizerOptions o;
  o.iterations = 3;
  sdk::GaussianField field;
  sdk::StageSummary summary;
  RunOptimization(o, InputOf(scene), {}, &field, &summary);
  std::map<std::string, double> figures(summary.figures.begin(), summary.figures.end());
  for (const char* key : {"loss_total", "loss_image", "loss_l1", "loss_l2d", "loss_l3d", "loss_plane", "ssim_train"})
    EXPECT_TRUE(figures.count(key)) << key;
  EXPECT_GT(figures["loss_image"], 0);
  EXPECT_NEAR(figures["loss_total"],
              figures["loss_image"] + 10 * figures["loss_plane"] + figures["loss_l2d"] + figures["loss_l3d"], 1e-12);
}

}  // namespace
}  // namespace ccgs::optim

// Small but real stage plugins for the host and runner tests: a brightness-band segmenter, a
// depth back-projecting pointmap provider, a pass-through associator and a point-cloud optimiser.
// TEST_PLUGIN_KIND selects which one this library exports; TEST_PLUGIN_ID may rename it.
#include <cmath>

#include "ccgs/sdk/sdk.h"

using namespace ccgs::sdk;

#ifndef TEST_PLUGIN_ID_SUFFIX
#define TEST_PLUGIN_ID_SUFFIX ""
#endif

namespace {

struct BandOptions {
  int levels = 4;
};
[[maybe_unused]] const OptionSchema<BandOptions>& BandSchema() {
  static const OptionSchema<BandOptions> schema{Int("levels", &BandOptions::levels, 2, 64, "number of brightness bands")};
  return schema;
}

// Labels each pixel by its brightness band (levels bands, band 0 = no object).
class BandSegmenter : public Segmenter {
 public:
  explicit BandSegmenter(const BandOptions& options) : levels_(options.levels) {}
  Status Segment(const Frame& frame, MaskSet* out) override {
    return Guard([&] {
      if (frame.rgb.channels != 3) return Status::Error(frame.name + ": expected an RGB image");
      out->frame = frame.index;
      out->labels = LabelImage(frame.rgb.width, frame.rgb.height, 1);
      std::vector<std::int64_t> area(levels_, 0);
      for (int y = 0; y < frame.rgb.height; ++y) {
        for (int x = 0; x < frame.rgb.width; ++x) {
          const std::uint8_t* p = frame.rgb.at(x, y);
          const int band = (p[0] + p[1] + p[2]) * levels_ / (3 * 256);
          *out->labels.at(x, y) = band;
          area[band]++;
        }
      }
      out->masks.clear();
      for (int band = 1; band < levels_; ++band) {
        if (area[band]) out->masks.push_back({band, 1.0f, area[band]});
      }
      return Status::Ok();
    });
  }

 private:
  int levels_ = 4;
};

class DepthPointmap : public PointmapProvider {
 public:
  explicit DepthPointmap(const NoOptions&) {}
  Status Compute(std::span<const Frame> frames, const ProgressCallback& progress,
                 std::vector<Pointmap>* out) override {
    return Guard([&] {
      out->clear();
      for (const Frame& frame : frames) {
        if (frame.depth.empty()) return Status::Error(frame.name + ": has no depth");
        const Camera& c = frame.camera;
        Pointmap map{frame.index, c.width, c.height, {}, {}};
        map.xyz.resize(std::size_t(c.width) * c.height * 3);
        map.confidence.resize(std::size_t(c.width) * c.height);
        const auto& m = c.cam_to_world;
        for (int y = 0; y < c.height; ++y) {
          for (int x = 0; x < c.width; ++x) {
            const float z = *frame.depth.at(x, y);
            const double px = (x - c.cx) / c.fx * z, py = (y - c.cy) / c.fy * z;
            float* p = &map.xyz[(std::size_t(y) * c.width + x) * 3];
            for (int r = 0; r < 3; ++r) p[r] = float(m[r * 4] * px + m[r * 4 + 1] * py + m[r * 4 + 2] * z + m[r * 4 + 3]);
            map.confidence[std::size_t(y) * c.width + x] = z > 0 ? 1.0f : 0.0f;
          }
        }
        out->push_back(std::move(map));
        if (!ReportProgress(progress, {"pointmap", std::int64_t(out->size()), std::int64_t(frames.size()), {}}))
          break;
      }
      return Status::Ok();
    });
  }
};

struct StrideOptions {
  std::int64_t stride = 1;
};
[[maybe_unused]] const OptionSchema<StrideOptions>& StrideSchema() {
  static const OptionSchema<StrideOptions> schema{
      Int("stride", &StrideOptions::stride, 1, 1 << 20, "take every n-th pixel")};
  return schema;
}

// Keeps the segmenter's ids (consistent when the segmenter is) and gathers labelled points.
class PassThroughAssociator : public Associator {
 public:
  explicit PassThroughAssociator(const StrideOptions& options) : stride_(options.stride) {}
  Status Associate(const AssociationInput& input, const ProgressCallback& progress,
                   AssociationResult* out) override {
    return Guard([&] {
      if (input.pointmaps.size() != input.masks.size())
        return Status::Error("needs one pointmap per mask set");
      out->masks.assign(input.masks.begin(), input.masks.end());
      out->cloud = {};
      for (std::size_t f = 0; f < input.masks.size(); ++f) {
        const MaskSet& m = input.masks[f];
        const Pointmap& p = input.pointmaps[f];
        const Frame& frame = input.frames[f];
        for (std::size_t i = 0; i < m.labels.pixels.size(); i += stride_) {
          if (m.labels.pixels[i] == kNoObject || p.confidence[i] <= 0) continue;
          out->cloud.xyz.insert(out->cloud.xyz.end(), &p.xyz[i * 3], &p.xyz[i * 3] + 3);
          out->cloud.rgb.insert(out->cloud.rgb.end(), &frame.rgb.pixels[i * 3], &frame.rgb.pixels[i * 3] + 3);
          out->cloud.labels.push_back(m.labels.pixels[i]);
        }
        ReportProgress(progress, {"associate", std::int64_t(f + 1), std::int64_t(input.masks.size()), {}});
      }
      out->summary = {std::to_string(out->cloud.size()) + " points", {{"points", double(out->cloud.size())}}};
      return Status::Ok();
    });
  }

 private:
  std::int64_t stride_ = 1;
};

struct CloudOptions {
  std::int64_t iterations = 10;
  double scale = 0.01;
  std::vector<double> weights;  // a list option, as the host passes it
};
[[maybe_unused]] const OptionSchema<CloudOptions>& CloudSchema() {
  static const OptionSchema<CloudOptions> schema{
      Int("iterations", &CloudOptions::iterations, 0, 1'000'000, "progress steps"),
      Number("scale", &CloudOptions::scale, Above(0), "Gaussian scale"),
      List("weights", &CloudOptions::weights, "reported back as figures weight_<i>")};
  return schema;
}

// One isotropic Gaussian per point; "iterations" progress steps that a callback may stop.
class PointCloudOptimizer : public GaussianOptimizer {
 public:
  explicit PointCloudOptimizer(const CloudOptions& options)
      : iterations_(options.iterations), scale_(options.scale), weights_(options.weights) {}
  Status Optimize(const OptimizationInput& input, const ProgressCallback& progress, GaussianField* field,
                  StageSummary* summary) override {
    return Guard([&] {
      if (!input.cloud) return Status::Error("no point cloud");
      const std::size_t n = input.cloud->size();
      *field = {};
      field->means = input.cloud->xyz;
      field->log_scales.assign(n * 3, float(std::log(scale_)));
      field->rotations.resize(n * 4);
      for (std::size_t i = 0; i < n; ++i) field->rotations[i * 4] = 1;
      field->opacity_logits.assign(n, 2.0f);
      field->sh.resize(n * 3);
      for (std::size_t i = 0; i < n * 3; ++i) field->sh[i] = (input.cloud->rgb[i] / 255.0f - 0.5f) / 0.28209479f;
      field->identity.assign(n * field->identity_dim, 0.0f);
      field->labels = input.cloud->labels;
      std::int64_t done = 0;
      bool stopped = false;
      for (; done < iterations_; ++done) {
        if (!ReportProgress(progress, {"optimise", done + 1, iterations_, {{"gaussians", double(n)}}})) {
          stopped = true;
          ++done;
          break;
        }
      }
      *summary = {std::to_string(n) + " Gaussians", {{"iterations", double(done)}, {"gaussians", double(n)}},
                  stopped};
      for (std::size_t i = 0; i < weights_.size(); ++i) summary->figures.push_back({"weight_" + std::to_string(i), weights_[i]});
      return Status::Ok();
    });
  }

 private:
  std::int64_t iterations_ = 10;
  double scale_ = 0.01;
  std::vector<double> weights_;
};

struct ModelOptions {
  std::string model;
};
[[maybe_unused]] const OptionSchema<ModelOptions>& ModelSchema() {
  static const OptionSchema<ModelOptions> schema{Text("model", &ModelOptions::model, "weights file").Required()};
  return schema;
}

// A factory that fails unless given a model, and then fails to load it (there is no model).
class NeedsModelSegmenter : public Segmenter {
 public:
  explicit NeedsModelSegmenter(const ModelOptions& options) {
    throw std::invalid_argument("option 'model': cannot read '" + options.model + "'");
  }
  Status Segment(const Frame&, MaskSet*) override { return Status::Error("unreachable"); }
};

}  // namespace

#if TEST_PLUGIN_KIND == 1
CCGS_PLUGIN(Segmenter, BandSegmenter, "org.ccgs.test.segmenter" TEST_PLUGIN_ID_SUFFIX, "1.0.0",
            "Brightness-band segmenter (test)", BandSchema)
#elif TEST_PLUGIN_KIND == 2
CCGS_PLUGIN(PointmapProvider, DepthPointmap, "org.ccgs.test.pointmap", "1.0.0", "Depth back-projection (test)",
            ccgs::sdk::NoOptionSchema)
#elif TEST_PLUGIN_KIND == 3
CCGS_PLUGIN(Associator, PassThroughAssociator, "org.ccgs.test.associator", "1.0.0", "Pass-through (test)", StrideSchema)
#elif TEST_PLUGIN_KIND == 4
CCGS_PLUGIN(GaussianOptimizer, PointCloudOptimizer, "org.ccgs.test.optimizer", "1.0.0",
            "One Gaussian per point (test)", CloudSchema)
#elif TEST_PLUGIN_KIND == 5
CCGS_PLUGIN(Segmenter, NeedsModelSegmenter, "org.ccgs.test.needs_model", "1.0.0", "Fails without a model (test)",
            ModelSchema)
#endif

#include "framework/pipeline/stage_outputs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include "framework/core/check.h"
#include "tests/support/error_of.h"

using namespace ccgs;
using pipeline::StagePayload;
using pipeline::StageReader;
using pipeline::StageWriter;

namespace {

// Bit for bit, so that -0.0, NaN payloads and denormals count as the values they are.
template <typename T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

std::vector<sdk::MaskSet> SomeMasks() {
  std::vector<sdk::MaskSet> sets(2);
  for (int f = 0; f < 2; ++f) {
    sdk::MaskSet& s = sets[f];
    s.frame = 7 + f;
    s.labels = sdk::LabelImage(5, 3, 1);
    for (std::size_t i = 0; i < s.labels.pixels.size(); ++i) s.labels.pixels[i] = static_cast<sdk::label_t>((i * (f + 3)) % 4);
    s.masks = {{1, 0.25f, 4}, {2, 1.0f, 3}, {3, 0.5f + f, 2'000'000'000'000LL}};
  }
  sets[1].masks.clear();  // a frame with no masks
  return sets;
}

std::vector<sdk::Pointmap> SomePointmaps() {
  std::vector<sdk::Pointmap> maps(3);
  for (int f = 0; f < 3; ++f) {
    sdk::Pointmap& m = maps[f];
    m.frame = f * 2;
    m.width = 4 + f;
    m.height = 2;
    for (int i = 0; i < m.width * m.height; ++i) {
      m.confidence.push_back(i % 3 == 0 ? 0.0f : 0.125f * i);
      for (int c = 0; c < 3; ++c) m.xyz.push_back(1.5f * i - c + f * 1e-7f);
    }
  }
  maps[0].xyz[0] = -0.0f;
  maps[0].xyz[1] = std::numeric_limits<float>::quiet_NaN();  // where the confidence is 0
  maps[2] = {9, 0, 0, {}, {}};                                 // an empty one
  return maps;
}

sdk::GaussianField SomeField() {
  sdk::GaussianField f;
  f.sh_degree = 1;
  f.identity_dim = 3;
  const int n = 4, k = 2;
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      f.means.push_back(i + 0.1f * c);
      f.log_scales.push_back(-4.0f + c);
      f.identity.push_back(0.01f * i * c);
    }
    for (int c = 0; c < 4; ++c) f.rotations.push_back(c == 0 ? 1.0f : 0.001f * i);
    f.opacity_logits.push_back(2.0f - i);
    for (int c = 0; c < 4 * 3; ++c) f.sh.push_back(0.3f * c - i);
    f.labels.push_back(i % 3);
  }
  for (int j = 0; j < k * f.identity_dim; ++j) f.classifier_weights.push_back(0.5f - j);
  f.classifier_bias = {0.25f, -0.75f};
  f.class_labels = {1, 2};
  return f;
}

sdk::StageSummary SomeSummary() {
  return {"12 Gaussians, loss 0.031", {{"iterations", 300}, {"loss", 0.0312345678901234}, {"", -1e300}}, true};
}

void ExpectSame(const sdk::MaskSet& a, const sdk::MaskSet& b) {
  EXPECT_EQ(a.frame, b.frame);
  EXPECT_EQ(a.labels.width, b.labels.width);
  EXPECT_EQ(a.labels.height, b.labels.height);
  EXPECT_EQ(a.labels.channels, b.labels.channels);
  EXPECT_EQ(a.labels.pixels, b.labels.pixels);
  ASSERT_EQ(a.masks.size(), b.masks.size());
  for (std::size_t i = 0; i < a.masks.size(); ++i) {
    EXPECT_EQ(a.masks[i].id, b.masks[i].id);
    EXPECT_EQ(a.masks[i].score, b.masks[i].score);
    EXPECT_EQ(a.masks[i].area, b.masks[i].area);
  }
}

void ExpectSame(const sdk::StageSummary& a, const sdk::StageSummary& b) {
  EXPECT_EQ(a.brief, b.brief);
  EXPECT_EQ(a.figures, b.figures);
  EXPECT_EQ(a.stopped_early, b.stopped_early);
}

// Writes `value` as a stage's outputs file and reads it back.
template <typename T>
T RoundTrip(const T& value, std::size_t* file_bytes = nullptr) {
  StageWriter w;
  pipeline::Write(w, value);
  const std::string file = pipeline::EncodeStageFile("segment", StagePayload::kOutputs, w.bytes());
  if (file_bytes) *file_bytes = file.size();
  StagePayload kind{};
  StageReader r(pipeline::DecodeStageFile(file, "segment", &kind), "segment");
  EXPECT_EQ(kind, StagePayload::kOutputs);
  T back{};
  pipeline::Read(r, &back);
  r.ExpectEnd();
  return back;
}

using test::ErrorOf;

}  // namespace

TEST(StageOutputs, MaskSetsRoundTrip) {
  const auto masks = SomeMasks();
  const auto back = RoundTrip(masks);
  ASSERT_EQ(back.size(), 2u);
  for (std::size_t i = 0; i < masks.size(); ++i) ExpectSame(back[i], masks[i]);
  EXPECT_EQ(back[0].masks[2].area, 2'000'000'000'000LL);
  EXPECT_EQ(back[1].frame, 8);
  EXPECT_TRUE(back[1].masks.empty());
}

TEST(StageOutputs, PointmapsRoundTrip) {
  const auto maps = SomePointmaps();
  const auto back = RoundTrip(maps);
  ASSERT_EQ(back.size(), 3u);
  for (std::size_t i = 0; i < maps.size(); ++i) {
    EXPECT_EQ(back[i].frame, maps[i].frame);
    EXPECT_EQ(back[i].width, maps[i].width);
    EXPECT_EQ(back[i].height, maps[i].height);
    EXPECT_TRUE(SameBits(back[i].xyz, maps[i].xyz)) << i;
    EXPECT_TRUE(SameBits(back[i].confidence, maps[i].confidence)) << i;
  }
  EXPECT_EQ(back[1].xyz.size(), 5u * 2 * 3);
  EXPECT_TRUE(std::signbit(back[0].xyz[0]));
  EXPECT_TRUE(std::isnan(back[0].xyz[1]));
  EXPECT_EQ(back[2].frame, 9);
}

TEST(StageOutputs, AssociationRoundTrips) {
  sdk::AssociationResult a;
  a.masks = SomeMasks();
  a.cloud.xyz = {0.5f, -1.25f, 3.0f, 1e-30f, 2.0f, -0.0f};
  a.cloud.rgb = {255, 0, 17, 1, 2, 254};
  a.cloud.labels = {3, 0};
  a.summary = SomeSummary();
  const auto back = RoundTrip(a);
  ASSERT_EQ(back.masks.size(), a.masks.size());
  for (std::size_t i = 0; i < a.masks.size(); ++i) ExpectSame(back.masks[i], a.masks[i]);
  EXPECT_TRUE(SameBits(back.cloud.xyz, a.cloud.xyz));
  EXPECT_EQ(back.cloud.rgb, a.cloud.rgb);
  EXPECT_EQ(back.cloud.labels, a.cloud.labels);
  ExpectSame(back.summary, a.summary);
  EXPECT_EQ(back.summary.figures[1].second, 0.0312345678901234);  // doubles stay doubles
}

TEST(StageOutputs, FieldAndSummaryRoundTrip) {
  const sdk::GaussianField f = SomeField();
  const sdk::GaussianField back = RoundTrip(f);
  EXPECT_EQ(back.sh_degree, 1);
  EXPECT_EQ(back.identity_dim, 3);
  EXPECT_TRUE(SameBits(back.means, f.means));
  EXPECT_TRUE(SameBits(back.log_scales, f.log_scales));
  EXPECT_TRUE(SameBits(back.rotations, f.rotations));
  EXPECT_TRUE(SameBits(back.opacity_logits, f.opacity_logits));
  EXPECT_TRUE(SameBits(back.sh, f.sh));
  EXPECT_TRUE(SameBits(back.identity, f.identity));
  EXPECT_EQ(back.labels, f.labels);
  EXPECT_TRUE(SameBits(back.classifier_weights, f.classifier_weights));
  EXPECT_TRUE(SameBits(back.classifier_bias, f.classifier_bias));
  EXPECT_EQ(back.class_labels, f.class_labels);
  EXPECT_EQ(back.size(), 4u);
  EXPECT_EQ(back.sh.size(), 4u * 4 * 3);

  const sdk::StageSummary s = SomeSummary();
  ExpectSame(RoundTrip(s), s);
  ExpectSame(RoundTrip(sdk::StageSummary{}), sdk::StageSummary{});
}

TEST(StageOutputs, AShortOrCorruptFileIsAnErrorNamingTheStage) {
  StageWriter w;
  pipeline::Write(w, SomeMasks());
  const std::string file = pipeline::EncodeStageFile("segment", StagePayload::kOutputs, w.bytes());
  StagePayload kind{};
  // Cut short: the header's length no longer matches.
  EXPECT_EQ(ErrorOf([&] { pipeline::DecodeStageFile(std::string_view(file).substr(0, file.size() - 1), "segment", &kind); }),
            "segment stage: its outputs file is short or corrupt (a payload of " + std::to_string(w.bytes().size()) +
                " bytes, with " + std::to_string(w.bytes().size() - 1) + " in the file, at byte " +
                std::to_string(file.size() - w.bytes().size()) + " of " + std::to_string(file.size() - 1) + ")");
  EXPECT_EQ(ErrorOf([&] { pipeline::DecodeStageFile("CCGS", "pointmap", &kind); }),
            "pointmap stage: its outputs file is short or corrupt (needs 1 more bytes, at byte 4 of 4)");
  EXPECT_EQ(ErrorOf([&] { pipeline::DecodeStageFile("", "segment", &kind); }),
            "segment stage: its outputs file is short or corrupt (needs 1 more bytes, at byte 0 of 0)");
  std::string bad_magic = file;
  bad_magic[0] = 'X';
  EXPECT_EQ(ErrorOf([&] { pipeline::DecodeStageFile(bad_magic, "segment", &kind); }),
            "segment stage: its outputs file is short or corrupt (not a stage outputs file, at byte 8 of " +
                std::to_string(file.size()) + ")");
  std::string newer = file;
  newer[8] = 2;  // the version's low byte
  EXPECT_NE(ErrorOf([&] { pipeline::DecodeStageFile(newer, "segment", &kind); }).find("format version 2, expected 1"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { pipeline::DecodeStageFile(file, "associate", &kind); }).find("written by the segment stage"),
            std::string::npos);

  // A payload cut inside a mask set, and a count larger than the bytes left.
  const std::string payload = w.bytes();
  EXPECT_NE(ErrorOf([&] {
              StageReader r(std::string_view(payload).substr(0, payload.size() - 3), "segment");
              std::vector<sdk::MaskSet> masks;
              pipeline::Read(r, &masks);
            }).find("segment stage: its outputs file is short or corrupt (needs "),
            std::string::npos);
  std::string huge = payload;
  const std::uint64_t count = std::uint64_t(1) << 60;
  std::memcpy(huge.data(), &count, sizeof count);
  EXPECT_EQ(ErrorOf([&] {
              StageReader r(huge, "segment");
              std::vector<sdk::MaskSet> masks;
              pipeline::Read(r, &masks);
            }),
            "segment stage: its outputs file is short or corrupt (a count of " + std::to_string(count) + " for " +
                std::to_string(payload.size() - 8) + " bytes left, at byte 8 of " + std::to_string(payload.size()) + ")");
  // Bytes after the outputs.
  EXPECT_NE(ErrorOf([&] {
              const std::string longer = payload + "x";
              StageReader r(longer, "segment");
              std::vector<sdk::MaskSet> masks;
              pipeline::Read(r, &masks);
              r.ExpectEnd();
            }).find("1 bytes after the outputs"),
            std::string::npos);
}

// The files the host reads as a stage's isolated process writes them, one for each stage's outputs
// and for each kind of error: read back through LoadStageFile here, and written as the seed corpus
// of fuzz/fuzz_stage_outputs.cc with CCGS_WRITE_FUZZ_SEEDS=fuzz/corpus/fuzz_stage_outputs.
TEST(StageOutputs, EachStagesFileLoadsAsTheHostLoadsIt) {
  std::vector<std::pair<std::string, std::string>> files;  // name, bytes
  const auto outputs = [&](const std::string& name, const std::string& stage, const std::function<void(StageWriter&)>& save) {
    StageWriter w;
    save(w);
    files.emplace_back(name, pipeline::EncodeStageFile(stage, StagePayload::kOutputs, w.bytes()));
  };
  outputs("segment_masks", "segment", [](StageWriter& w) { pipeline::Write(w, SomeMasks()); });
  outputs("segment_none", "segment", [](StageWriter& w) { pipeline::Write(w, std::vector<sdk::MaskSet>{}); });
  outputs("pointmap_maps", "pointmap", [](StageWriter& w) { pipeline::Write(w, SomePointmaps()); });
  sdk::AssociationResult association;
  association.masks = SomeMasks();
  association.cloud.xyz = {0.5f, -1.25f, 3.0f, 1e-30f, 2.0f, -0.0f};
  association.cloud.rgb = {255, 0, 17, 1, 2, 254};
  association.cloud.labels = {3, 0};
  association.summary = SomeSummary();
  outputs("associate_result", "associate", [&](StageWriter& w) { pipeline::Write(w, association); });
  outputs("optimise_field", "optimise", [](StageWriter& w) {
    pipeline::Write(w, SomeField());
    pipeline::Write(w, SomeSummary());
  });
  const auto error = [&](const std::string& name, const std::string& stage, bool input_error, const std::string& message) {
    StageWriter w;
    w.Bool(input_error);
    w.String(message);
    files.emplace_back(name, pipeline::EncodeStageFile(stage, StagePayload::kError, w.bytes()));
  };
  error("segment_input_error", "segment", true, "frame 3: the mask image is 4x4, the frame 8x6");
  error("optimise_error", "optimise", false, "optimise stage (org.example.optimizer): out of memory");

  for (const auto& [name, bytes] : files) {
    const std::string stage = name.substr(0, name.find('_'));
    bool loaded = false;
    const std::string error = ErrorOf([&, bytes = bytes] {
      pipeline::LoadStageFile(bytes, stage, [&](StageReader& r) {
        if (stage == "segment") {
          std::vector<sdk::MaskSet> masks;
          pipeline::Read(r, &masks);
        } else if (stage == "pointmap") {
          std::vector<sdk::Pointmap> maps;
          pipeline::Read(r, &maps);
        } else if (stage == "associate") {
          sdk::AssociationResult a;
          pipeline::Read(r, &a);
        } else {
          sdk::GaussianField f;
          sdk::StageSummary summary;
          pipeline::Read(r, &f);
          pipeline::Read(r, &summary);
        }
        loaded = true;
      });
    });
    if (name.ends_with("error")) {
      EXPECT_FALSE(loaded) << name;
      EXPECT_NE(error, "") << name;
      EXPECT_EQ(error.find("short or corrupt"), std::string::npos) << name << ": " << error;
    } else {
      EXPECT_TRUE(loaded) << name << ": " << error;
    }
  }
  EXPECT_THROW(pipeline::LoadStageFile(files[0].second, "segment", [](StageReader&) {}), Error);  // not read to its end

  if (const char* dir = std::getenv("CCGS_WRITE_FUZZ_SEEDS")) {
    std::filesystem::create_directories(dir);
    for (const auto& [name, bytes] : files) {
      std::ofstream(std::filesystem::path(dir) / name, std::ios::binary) << bytes;
    }
  }
}

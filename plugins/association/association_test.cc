#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <string>

#include "ccgs/sdk/options.h"
#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/eval/mask_metrics.h"
#include "plugins/association/label_field.h"
#include "plugins/association/pointmap_association.h"
#include "plugins/association/video2d_association.h"
#include "plugins/common/mask_set.h"
#include "plugins/pointmap_depth/depth_pointmap.h"
#include "plugins/segmenter_noisy_gt/noisy_masks.h"
#include "tests/support/box_room.h"

namespace ccgs::association {
namespace {

using pointmap_depth::DepthToPointmap;
using segmenter_noisy_gt::MakeNoisyMasks;
using segmenter_noisy_gt::MaskNoiseOptions;
using test_support::BoxRoom;
using test_support::BoxRoomOptions;
using test_support::RenderBoxRoom;

struct Scene {
  BoxRoom room;
  std::vector<sdk::MaskSet> masks;
  std::vector<sdk::Pointmap> pointmaps;
};

// The room with per-frame masks from the noise model (noise off: only fresh ids per frame).
Scene MakeScene(const BoxRoomOptions& room_options, MaskNoiseOptions noise) {
  Scene s;
  s.room = RenderBoxRoom(room_options);
  for (const auto& frame : s.room.frames) {
    s.masks.push_back(plugins::MakeMaskSet(frame.index, MakeNoisyMasks(s.room.instances[frame.index], noise, frame.index)));
    s.pointmaps.push_back(DepthToPointmap(frame, {}));
  }
  return s;
}

MaskNoiseOptions NoNoise() {
  MaskNoiseOptions n;
  n.split_rate = n.part_rate = n.merge_rate = n.drop_rate = 0;
  n.boundary_px = 0;
  n.min_area = 0;
  return n;
}

eval::MaskScores Score(const sdk::AssociationResult& result, const std::vector<sdk::LabelImage>& gt) {
  std::vector<sdk::LabelImage> pred;
  for (const auto& m : result.masks) pred.push_back(m.labels);
  return eval::ScoreMasks(pred, gt);
}

std::set<sdk::label_t> Ids(const sdk::LabelImage& labels) {
  std::set<sdk::label_t> ids(labels.pixels.begin(), labels.pixels.end());
  ids.erase(sdk::kNoObject);
  return ids;
}

sdk::AssociationResult RunPointmap(const Scene& s, PointmapAssociationOptions options) {
  sdk::AssociationResult result;
  PointmapAssociation(options).Run({s.room.frames, s.masks, s.pointmaps}, {}, &result);
  return result;
}

TEST(NoisyMasks, WithoutNoiseOnlyIdsChange) {
  const BoxRoom room = RenderBoxRoom({});
  const sdk::LabelImage& gt = room.instances[3];
  const sdk::LabelImage noisy = MakeNoisyMasks(gt, NoNoise(), 3);
  // A bijection between ids, pixel by pixel.
  std::map<sdk::label_t, sdk::label_t> forward, backward;
  for (std::size_t p = 0; p < gt.pixels.size(); ++p) {
    ASSERT_EQ(gt.pixels[p] == 0, noisy.pixels[p] == 0);
    if (!gt.pixels[p]) continue;
    auto [f, ff] = forward.emplace(gt.pixels[p], noisy.pixels[p]);
    auto [b, bb] = backward.emplace(noisy.pixels[p], gt.pixels[p]);
    ASSERT_EQ(f->second, noisy.pixels[p]);
    ASSERT_EQ(b->second, gt.pixels[p]);
  }
  EXPECT_GE(forward.size(), 3u);
  // Another frame draws other ids for the same objects.
  const sdk::LabelImage other = MakeNoisyMasks(gt, NoNoise(), 4);
  EXPECT_NE(other.pixels, noisy.pixels);
  EXPECT_EQ(MakeNoisyMasks(gt, NoNoise(), 3).pixels, noisy.pixels) << "not deterministic";
}

TEST(NoisyMasks, RatesChangeTheMasksAsNamed) {
  const BoxRoom room = RenderBoxRoom({128, 96, 4});
  const sdk::LabelImage& gt = room.instances[1];
  const std::size_t gt_count = Ids(gt).size();
  MaskNoiseOptions split = NoNoise();
  split.split_rate = 1.0;
  EXPECT_EQ(Ids(MakeNoisyMasks(gt, split, 1)).size(), 2 * gt_count);
  MaskNoiseOptions drop = NoNoise();
  drop.drop_rate = 1.0;
  EXPECT_TRUE(Ids(MakeNoisyMasks(gt, drop, 1)).empty());
  MaskNoiseOptions merge = NoNoise();
  merge.merge_rate = 1.0;
  EXPECT_LT(Ids(MakeNoisyMasks(gt, merge, 1)).size(), gt_count);
  MaskNoiseOptions bad;
  bad.split_rate = 2;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
  // Default noise keeps per-view quality in a SAM-like range.
  MaskNoiseOptions defaults;
  const eval::MaskScores s = eval::ScoreMasks({MakeNoisyMasks(gt, defaults, 1)}, {gt});
  EXPECT_GT(s.miou_s, 0.4);
  EXPECT_LT(s.miou_s, 0.98);
}

TEST(DepthPointmap, BackProjectsOntoTheSceneGeometry) {
  const BoxRoom room = RenderBoxRoom({64, 48, 4});
  const sdk::Frame& frame = room.frames[1];
  const sdk::Pointmap pm = DepthToPointmap(frame, {});
  ASSERT_EQ(pm.width, 64);
  int floor_points = 0;
  for (std::size_t p = 0; p < pm.confidence.size(); ++p) {
    EXPECT_EQ(pm.confidence[p] > 0, frame.depth.pixels[p] > 0);
    if (room.instances[1].pixels[p] == 1) {  // floor: z = 0
      EXPECT_NEAR(pm.xyz[p * 3 + 2], 0.0, 1e-4);
      ++floor_points;
    }
  }
  EXPECT_GT(floor_points, 50);
  // Depth at half resolution gives the same points up to the coarser sampling.
  sdk::Frame half = frame;
  half.depth = sdk::DepthImage(32, 24, 1);
  for (int y = 0; y < 24; ++y) {
    for (int x = 0; x < 32; ++x) half.depth.pixels[y * 32 + x] = frame.depth.pixels[(2 * y) * 64 + 2 * x];
  }
  half.depth_camera = {};
  const sdk::Pointmap coarse = DepthToPointmap(half, {});
  ASSERT_EQ(coarse.width, 64);
  int close = 0, valid = 0;
  for (std::size_t p = 0; p < coarse.confidence.size(); ++p) {
    if (!(coarse.confidence[p] > 0) || !(pm.confidence[p] > 0)) continue;
    ++valid;
    const double d = std::hypot(coarse.xyz[p * 3] - pm.xyz[p * 3], coarse.xyz[p * 3 + 1] - pm.xyz[p * 3 + 1],
                                coarse.xyz[p * 3 + 2] - pm.xyz[p * 3 + 2]);
    if (d < 0.15) ++close;
  }
  EXPECT_GT(close, 0.9 * valid);
  sdk::Frame no_depth = frame;
  no_depth.depth = {};
  EXPECT_THROW(DepthToPointmap(no_depth, {}), ccgs::InputError);
}

TEST(PointmapAssociation, CleanMasksGetOneIdPerObjectInBothModes) {
  // Less than one lap: nothing comes back, so the adjacent mode can be consistent too.
  const Scene s = MakeScene({128, 96, 40, 0.9}, NoNoise());
  for (AssociationMode mode : {AssociationMode::kAdjacent, AssociationMode::kAccumulated}) {
    for (NeighbourSearch search : {NeighbourSearch::kKdTree, NeighbourSearch::kVoxelHash}) {
      PointmapAssociationOptions options;
      options.mode = mode;
      options.search = search;
      const sdk::AssociationResult result = RunPointmap(s, options);
      const eval::MaskScores scores = Score(result, s.room.instances);
      // Parts of a wall seen in frames without common 3D points may keep separate ids, and coarse
      // voxels at object boundaries move a few pixels: nearly, not exactly, perfect.
      EXPECT_GT(scores.miou_m, 0.9) << "mode " << int(mode) << " search " << int(search);
      EXPECT_GT(scores.miou_s, 0.97);
      if (mode == AssociationMode::kAccumulated) EXPECT_LE(scores.pred_objects, scores.gt_objects + 3);
      ASSERT_FALSE(result.cloud.labels.empty());
      ASSERT_EQ(result.cloud.xyz.size(), 3 * result.cloud.size());
    }
  }
}

TEST(PointmapAssociation, AccumulatedFieldGivesReturningObjectsTheirOldIds) {
  const Scene full = MakeScene({64, 48, 16, 1.0}, NoNoise());
  // Look at one side, turn away for good, come back.
  Scene s;
  s.room.objects = full.room.objects;
  for (int k : {0, 1, 2, 8, 9, 0, 1}) {
    sdk::Frame frame = full.room.frames[k];
    frame.index = static_cast<sdk::frame_t>(s.room.frames.size());
    s.masks.push_back(plugins::MakeMaskSet(frame.index, MakeNoisyMasks(full.room.instances[k], NoNoise(), frame.index)));
    s.pointmaps.push_back(full.pointmaps[k]);
    s.room.frames.push_back(std::move(frame));
    s.room.instances.push_back(full.room.instances[k]);
  }
  PointmapAssociationOptions adjacent;
  adjacent.mode = AssociationMode::kAdjacent;
  const sdk::AssociationResult a = RunPointmap(s, adjacent);
  const sdk::AssociationResult b = RunPointmap(s, {});
  EXPECT_NE(Ids(a.masks[5].labels), Ids(a.masks[0].labels)) << "adjacent mode cannot know frame 0's ids";
  EXPECT_EQ(Ids(b.masks[5].labels), Ids(b.masks[0].labels));
  EXPECT_LT(Score(a, s.room.instances).miou_m + 0.1, Score(b, s.room.instances).miou_m);
}

TEST(PointmapAssociation, BeatsTheTwoDimensionalBaselineUnderNoise) {
  const Scene s = MakeScene({128, 96, 40}, MaskNoiseOptions{});
  const eval::MaskScores ours = Score(RunPointmap(s, {}), s.room.instances);
  sdk::AssociationResult video;
  Video2dAssociation({}).Run({s.room.frames, s.masks, {}}, {}, &video);
  const eval::MaskScores baseline = Score(video, s.room.instances);
  EXPECT_GT(ours.miou_m, baseline.miou_m + 0.15) << ours.miou_m << " vs " << baseline.miou_m;
  // Merging fragments costs this small room a little consistency (drop 0.15 with, 0.09 without,
  // at 18 and 33 ids for 13 objects, mIoU_m 0.55 both); the generated room gains (bench_association).
  EXPECT_GT(ours.miou_m, 0.5);
  EXPECT_LT(ours.miou_s - ours.miou_m, 0.2);
  EXPECT_LE(ours.pred_objects, 1.5 * ours.gt_objects) << ours.pred_objects << " ids for " << ours.gt_objects;
}

TEST(PointmapAssociation, MergingJoinsFragmentsAndKeepsObjectsApart) {
  // The first frames come with every mask cut in two (two ids each, as a segmenter that splits
  // objects would give); every later frame sees whole objects, and every fifth merges touching
  // objects into one mask. Fragments are covered together in most frames that see both, distinct
  // objects only in the merged fifth. Measured: 20 ids (mIoU_m 0.89) with merging, 25 (0.84)
  // without, 13 objects.
  Scene s = MakeScene({128, 96, 30, 0.9}, NoNoise());
  MaskNoiseOptions split = NoNoise();
  split.split_rate = 1;
  MaskNoiseOptions merge = NoNoise();
  merge.merge_rate = 1;
  for (const auto& frame : s.room.frames) {
    const sdk::LabelImage& gt = s.room.instances[frame.index];
    const MaskNoiseOptions& noise = frame.index < 3 ? split : (frame.index % 5 == 0 ? merge : NoNoise());
    s.masks[frame.index] = plugins::MakeMaskSet(frame.index, MakeNoisyMasks(gt, noise, frame.index));
  }
  PointmapAssociationOptions no_merging;
  no_merging.merge_min_frames = 0;
  const eval::MaskScores without = Score(RunPointmap(s, no_merging), s.room.instances);
  const eval::MaskScores with = Score(RunPointmap(s, {}), s.room.instances);
  EXPECT_GE(without.pred_objects, with.pred_objects + 3) << without.pred_objects << " vs " << with.pred_objects;
  EXPECT_GT(with.miou_m, 0.85);
  EXPECT_GT(with.miou_m, without.miou_m) << with.miou_m << " vs " << without.miou_m;
}

// A flat wall seen head-on, 64x48 pixels 5 cm apart in the plane z = 0, with a box in front of
// it (z = -0.5, pixels 44..51 x 18..25) and a poster on it (z = -0.01, pixels 8..19 x 8..19).
// Every frame sees the same points; only the masks change, as `layout` draws them per pixel.
constexpr int kWallWidth = 64, kWallHeight = 48;
enum WallPart : sdk::label_t { kWall = 1, kBox = 2, kPoster = 3 };

WallPart TrueObject(int x, int y) {
  if (x >= 44 && x < 52 && y >= 18 && y < 26) return kBox;
  if (x >= 8 && x < 20 && y >= 8 && y < 20) return kPoster;
  return kWall;
}

struct WallScene {
  std::vector<sdk::Frame> frames;
  std::vector<sdk::MaskSet> masks;
  std::vector<sdk::Pointmap> pointmaps;
  std::vector<sdk::LabelImage> truth;
};

// `layout` gives each pixel's mask (0: none); pixels `seen` rejects have no point and no mask.
WallScene MakeWallScene(int frames, const std::function<sdk::label_t(int frame, int x, int y)>& layout,
                        const std::function<bool(int frame, int x, int y)>& seen = {}) {
  WallScene s;
  for (int t = 0; t < frames; ++t) {
    sdk::Frame frame;
    frame.index = t;
    frame.name = "wall_" + std::to_string(t);
    frame.camera.width = kWallWidth;
    frame.camera.height = kWallHeight;
    sdk::Pointmap pm;
    pm.frame = t;
    pm.width = kWallWidth;
    pm.height = kWallHeight;
    sdk::LabelImage masks(kWallWidth, kWallHeight, 1, sdk::kNoObject), truth = masks;
    for (int y = 0; y < kWallHeight; ++y) {
      for (int x = 0; x < kWallWidth; ++x) {
        const WallPart part = TrueObject(x, y);
        const float z = part == kBox ? -0.5f : part == kPoster ? -0.01f : 0.0f;
        const bool visible = !seen || seen(t, x, y);
        pm.xyz.insert(pm.xyz.end(), {0.05f * x, 0.05f * y, z});
        pm.confidence.push_back(visible ? 1.0f : 0.0f);
        if (!visible) continue;
        truth.pixels[y * kWallWidth + x] = part;
        // Fresh ids per frame, as a segmenter gives them.
        const sdk::label_t mask = layout(t, x, y);
        if (mask != sdk::kNoObject) masks.pixels[y * kWallWidth + x] = 100 * (t + 1) + mask;
      }
    }
    s.masks.push_back(plugins::MakeMaskSet(t, std::move(masks)));
    s.truth.push_back(std::move(truth));
    s.pointmaps.push_back(std::move(pm));
    s.frames.push_back(std::move(frame));
  }
  return s;
}

// The id each true object carries in each frame (kNoObject when its pixels carry more than one).
std::map<std::pair<int, WallPart>, sdk::label_t> IdsOfParts(const WallScene& s, const sdk::AssociationResult& r) {
  std::map<std::pair<int, WallPart>, sdk::label_t> ids;
  std::set<std::pair<int, WallPart>> mixed;
  for (int t = 0; t < static_cast<int>(s.frames.size()); ++t) {
    for (std::size_t p = 0; p < s.truth[t].pixels.size(); ++p) {
      if (s.truth[t].pixels[p] == sdk::kNoObject) continue;
      const auto key = std::make_pair(t, static_cast<WallPart>(s.truth[t].pixels[p]));
      const auto [it, fresh] = ids.emplace(key, r.masks[t].labels.pixels[p]);
      if (!fresh && it->second != r.masks[t].labels.pixels[p]) mixed.insert(key);
    }
  }
  for (const auto& key : mixed) ids[key] = sdk::kNoObject;
  return ids;
}

sdk::AssociationResult RunOn(const WallScene& s, PointmapAssociationOptions options) {
  sdk::AssociationResult result;
  PointmapAssociation(options).Run({s.frames, s.masks, s.pointmaps}, {}, &result);
  return result;
}

TEST(PointmapAssociation, AMaskMatchesWhatItLiesOnNotWhatItContains) {
  // Frames 0-2 see the wall and the box as two masks. From frame 3 on the segmenter cuts the wall
  // at x = 32 and gives the right half together with the whole box as one mask. The paper's
  // min-normalised cost scores that mask 0 against the box (the box lies wholly inside it) and
  // would hand the box's id to half the wall; the mask lies on the wall, so it is the wall.
  const WallScene s = MakeWallScene(8, [](int t, int x, int y) -> sdk::label_t {
    const WallPart part = TrueObject(x, y);
    if (t < 3) return part == kBox ? 2 : 1;
    return x < 32 ? 1 : 2;
  });
  const sdk::AssociationResult r = RunOn(s, {});
  const auto ids = IdsOfParts(s, r);
  const sdk::label_t wall = ids.at({0, kWall}), box = ids.at({0, kBox});
  ASSERT_NE(wall, sdk::kNoObject);
  ASSERT_NE(box, sdk::kNoObject);
  EXPECT_NE(wall, box);
  for (int t = 0; t < 8; ++t) {
    EXPECT_EQ(ids.at({t, kWall}), wall) << "frame " << t;
    EXPECT_EQ(ids.at({t, kPoster}), wall) << "frame " << t;  // no mask of its own: part of the wall mask
  }
  EXPECT_EQ(r.summary.figures.empty(), false);
  std::set<sdk::label_t> all;
  for (const auto& m : r.masks) all.merge(Ids(m.labels));
  EXPECT_EQ(all, (std::set<sdk::label_t>{wall, box}));
}

TEST(PointmapAssociation, FragmentsOfOneWallMergeAndATouchingPosterStaysApart) {
  // Frames 0-1 come with the wall cut in two at x = 32 (two ids for one wall); every later frame
  // sees the wall whole, and every fourth gives the poster on it merged into the wall mask.
  const int frames = 12;
  const WallScene s = MakeWallScene(frames, [](int t, int x, int y) -> sdk::label_t {
    const WallPart part = TrueObject(x, y);
    if (part == kBox) return 2;
    if (part == kPoster && t % 4 != 3) return 3;
    return t < 2 && x >= 32 ? 4 : 1;
  });
  PointmapAssociationOptions no_merging;
  no_merging.merge_min_frames = 0;
  for (const bool merging : {true, false}) {
    const auto ids = IdsOfParts(s, RunOn(s, merging ? PointmapAssociationOptions{} : no_merging));
    std::set<sdk::label_t> wall_ids;
    for (int t = 0; t < frames; ++t) wall_ids.insert(ids.at({t, kWall}));
    if (!merging) {
      EXPECT_EQ(wall_ids, std::set<sdk::label_t>{sdk::kNoObject}) << "without merging the halves keep two ids";
      continue;
    }
    ASSERT_EQ(wall_ids.size(), 1u) << "the wall's halves merge into one id";
    const sdk::label_t wall = *wall_ids.begin();
    EXPECT_NE(wall, sdk::kNoObject);
    for (int t = 0; t < frames; ++t) {
      EXPECT_NE(ids.at({t, kPoster}), wall) << "frame " << t;
      EXPECT_EQ(ids.at({t, kPoster}), ids.at({0, kPoster})) << "frame " << t;
      EXPECT_EQ(ids.at({t, kBox}), ids.at({0, kBox})) << "frame " << t;
    }
  }
}

TEST(PointmapAssociation, TwoPiecesOfOneFlatWallMergeOnLittleEvidence) {
  // Frames 0-3 see the left half of the wall (x < 30), frames 4-7 the right half (x >= 32): no
  // voxel in common (a mask reaching from known voxels into new space would keep the known id),
  // two ids. Only frame 8 sees the whole wall, as one mask: together in one frame, fewer than the
  // three the general rule asks for; the two ids lie on one plane and touch, so they merge. The
  // poster on the wall (1 cm in front, touching it) has its own mask in every frame and stays apart.
  const int frames = 9;
  const WallScene s = MakeWallScene(
      frames,
      [](int, int x, int y) -> sdk::label_t {
        const WallPart part = TrueObject(x, y);
        return part == kWall ? 1 : part;
      },
      [](int t, int x, int) { return t == 8 || (t < 4 ? x < 30 : x >= 32); });
  PointmapAssociationOptions general_rule;
  general_rule.merge_surfaces = false;
  const auto apart = IdsOfParts(s, RunOn(s, general_rule));
  EXPECT_NE(apart.at({0, kWall}), apart.at({4, kWall}));
  EXPECT_EQ(apart.at({8, kWall}), sdk::kNoObject) << "split between the two ids";
  const auto ids = IdsOfParts(s, RunOn(s, {}));
  const sdk::label_t wall = ids.at({0, kWall});
  ASSERT_NE(wall, sdk::kNoObject);
  for (int t = 0; t < frames; ++t) {
    EXPECT_EQ(ids.at({t, kWall}), wall) << "frame " << t;
    if (t < 4 || t == 8) EXPECT_NE(ids.at({t, kPoster}), wall) << "frame " << t;
  }
  EXPECT_EQ(ids.at({8, kPoster}), ids.at({0, kPoster}));
}

TEST(PointmapAssociation, AnIdTheFinishedFieldDoesNotHoldIsDropped) {
  // Frame 5 of 10 has one extra mask straddling the wall, the box and the poster in equal parts
  // (a segmenter's odd blob): it matches none of them, starts an id in the forward pass and votes
  // it into voxels that the other nine frames outvote. That id owns no voxel of the finished
  // field, so the relabelling pass gives the blob the id most of its points carry.
  const WallScene s = MakeWallScene(10, [](int t, int x, int y) -> sdk::label_t {
    const WallPart part = TrueObject(x, y);
    const bool blob = t == 5 && ((part == kBox && y < 22) || (part == kPoster && x >= 14 && y >= 14) ||
                                 (part == kWall && x >= 30 && x < 34 && y >= 20 && y < 28));
    return blob ? 9 : part;
  });
  PointmapAssociationOptions keep;
  keep.min_object_voxels = 0;
  std::set<sdk::label_t> kept, dropped;
  for (const auto& m : RunOn(s, keep).masks) kept.merge(Ids(m.labels));
  const sdk::AssociationResult r = RunOn(s, {});
  for (const auto& m : r.masks) dropped.merge(Ids(m.labels));
  EXPECT_EQ(kept.size(), 4u);
  EXPECT_EQ(dropped.size(), 3u);
  const auto figures = std::find_if(r.summary.figures.begin(), r.summary.figures.end(),
                                    [](const auto& f) { return f.first == "relabelled_unowned_masks"; });
  ASSERT_NE(figures, r.summary.figures.end());
  EXPECT_EQ(figures->second, 1.0);
}

TEST(PointmapAssociation, BadInputGivesClearMessages) {
  Scene s = MakeScene({32, 24, 3, 0.05}, NoNoise());
  auto message = [&](const Scene& scene, PointmapAssociationOptions options) {
    try {
      RunPointmap(scene, options);
    } catch (const ccgs::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  Scene wrong_size = s;
  wrong_size.masks[1].labels = sdk::LabelImage(16, 12, 1, 1);
  EXPECT_NE(message(wrong_size, {}).find("masks are 16x12 but the frame is 32x24"), std::string::npos)
      << message(wrong_size, {});
  Scene wrong_pointmap = s;
  wrong_pointmap.pointmaps[2].width = 8;
  EXPECT_NE(message(wrong_pointmap, {}).find("pointmap is 8x24"), std::string::npos);
  Scene missing = s;
  missing.pointmaps.pop_back();
  EXPECT_NE(message(missing, {}).find("one pointmap per frame"), std::string::npos);
  PointmapAssociationOptions few;
  few.max_objects = 2;
  EXPECT_NE(message(s, few).find("ran out of object ids"), std::string::npos);
  Scene negative = s;
  negative.masks[0].labels.pixels[5] = -4;
  EXPECT_NE(message(negative, {}).find("mask id -4 is negative"), std::string::npos);

  // Empty mask sets and NaN points: warnings, and the rest of the sequence is associated.
  std::vector<std::string> warnings;
  core::LogSink old = core::SetLogSink([&](core::LogLevel level, const std::string& m) {
    if (level == core::LogLevel::kWarning) warnings.push_back(m);
  });
  Scene odd = s;
  odd.masks[1] = sdk::MaskSet{};
  for (std::size_t i = 0; i < 60; ++i) odd.pointmaps[2].xyz[i] = std::nanf("");
  odd.pointmaps[2].xyz[300] = INFINITY;
  const sdk::AssociationResult r = RunPointmap(odd, {});
  core::SetLogSink(old);
  EXPECT_TRUE(Ids(r.masks[1].labels).empty());
  const std::set<sdk::label_t> first = Ids(r.masks[0].labels), third = Ids(r.masks[2].labels);
  EXPECT_FALSE(third.empty());
  EXPECT_TRUE(std::includes(first.begin(), first.end(), third.begin(), third.end()));
  bool saw_empty = false, saw_nan = false;
  for (const auto& w : warnings) {
    saw_empty |= w.find("frame 1 ('box_room_1') has no masks") != std::string::npos;
    saw_nan |= w.find("NaN or infinite") != std::string::npos;
  }
  EXPECT_TRUE(saw_empty);
  EXPECT_TRUE(saw_nan);
  PointmapAssociationOptions bad;
  bad.max_cost = 3;
  EXPECT_THROW(PointmapAssociation{bad}, std::invalid_argument);
}

TEST(Video2dAssociation, CarriesIdsBetweenOverlappingFramesOnly) {
  const Scene s = MakeScene({64, 48, 16}, NoNoise());
  sdk::AssociationResult r;
  Video2dAssociation({}).Run({s.room.frames, s.masks, {}}, {}, &r);
  // Consecutive frames 22.5 degrees apart share most of the image: the floor keeps its id.
  const auto floor_id = [&](int f) {
    std::map<sdk::label_t, int> votes;
    for (std::size_t p = 0; p < r.masks[f].labels.pixels.size(); ++p) {
      if (s.room.instances[f].pixels[p] == 1) ++votes[r.masks[f].labels.pixels[p]];
    }
    return std::max_element(votes.begin(), votes.end(), [](auto& a, auto& b) { return a.second < b.second; })->first;
  };
  EXPECT_EQ(floor_id(0), floor_id(1));
  EXPECT_NEAR(Score(r, s.room.instances).miou_s, 1.0, 1e-9);
  Video2dAssociationOptions few;
  few.max_objects = 2;
  EXPECT_THROW(Video2dAssociation(few).Run({s.room.frames, s.masks, {}}, {}, &r), ccgs::InputError);
}

TEST(PointmapAssociation, PluginOptionsAreReadAndChecked) {
  const auto& schema = PointmapAssociationSchema();
  const PointmapAssociationOptions o =
      schema.Parse({{"mode", "adjacent"}, {"search", "voxel"}, {"max_cost", "0.3"}, {"refine", "false"}});
  EXPECT_EQ(o.mode, AssociationMode::kAdjacent);
  EXPECT_EQ(o.search, NeighbourSearch::kVoxelHash);
  EXPECT_DOUBLE_EQ(o.max_cost, 0.3);
  EXPECT_FALSE(o.refine);
  const PointmapAssociationOptions d = schema.Parse({});
  EXPECT_EQ(d.mode, AssociationMode::kAccumulated);
  EXPECT_DOUBLE_EQ(d.max_cost, 0.5);
  EXPECT_EQ(d.merge_min_frames, 3);
  auto error = [&](std::vector<std::pair<std::string, std::string>> pairs) {
    try {
      schema.Parse(pairs);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error({{"mode", "sideways"}}), "option 'mode' must be one of accumulated, adjacent, got 'sideways'");
  EXPECT_EQ(error({{"max_cost", "2"}}), "option 'max_cost' must be a number in [0, 1], got '2'");
  EXPECT_EQ(error({{"sample_stride", "2147483648"}}), "option 'sample_stride' must be an integer in [0, 64], got '2147483648'");
  EXPECT_EQ(error({{"join_fraction", "0"}}), "option 'join_fraction' must be a number in (0, 1], got '0'");
  EXPECT_EQ(error({{"voxel", "0.1"}}).rfind("unknown option 'voxel' (known options: mode, search, voxel_size, tau,", 0), 0u)
      << error({{"voxel", "0.1"}});
  EXPECT_EQ(error({{"max_cost", "0.1"}, {"max_cost", "0.2"}}), "option 'max_cost' is given more than once");
  // The help lines show the defaults of the struct itself.
  EXPECT_EQ(schema.specs()[0].HelpLine().rfind("mode=accumulated: ", 0), 0u);
  EXPECT_EQ(schema.specs()[4].HelpLine().rfind("max_cost=0.5: ", 0), 0u);
}

TEST(LabelField, MajorityVotesAndMerges) {
  LabelField field(0.1f);
  const float a[3] = {0.05f, 0.05f, 0.05f}, b[3] = {0.55f, 0.05f, 0.05f};
  const std::uint8_t rgb[3] = {10, 20, 30};
  field.Add(a, rgb, 3);
  field.Add(a, rgb, 3);
  field.Add(a, rgb, 4);
  field.Add(b, rgb, 4);
  LabelUnion merges;
  merges.Grow(4);
  EXPECT_EQ(field.MajorityLabel(field.Find(a), merges), 3);
  EXPECT_EQ(field.Find(std::array<float, 3>{2, 2, 2}.data()), algorithms::VoxelMap::kMissing);
  merges.Union(4, 3);
  EXPECT_EQ(field.MajorityLabel(field.Find(b), merges), 3);
  const sdk::SegmentedPointCloud cloud = field.ToCloud(merges, {});
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.labels, (std::vector<sdk::label_t>{3, 3}));
  EXPECT_NEAR(cloud.xyz[0], 0.05f, 1e-6);
  EXPECT_EQ(cloud.rgb[2], 30);
}

}  // namespace
}  // namespace ccgs::association

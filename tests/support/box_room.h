// A tiny analytic scene for the association and segmenter tests: a room (floor, four walls) with boxes along the
// walls, ray-cast exactly from a camera that turns on the spot for a number of laps, so objects
// leave the view and come back. Gives RGB-D frames and ground-truth instance images with no files.
#pragma once

#include <cstdint>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::test_support {

struct BoxRoomOptions {
  int width = 64;
  int height = 48;
  int frames = 12;
  double laps = 1.25;  // turns of the camera over the sequence
  int boxes = 8;       // boxes along the walls (pairs of them touch)
  std::uint64_t seed = 1;
};

struct BoxRoom {
  std::vector<sdk::Frame> frames;          // RGB, depth (metres), camera (OpenCV axes)
  std::vector<sdk::LabelImage> instances;  // ground-truth ids: 1 floor, 2..5 walls, 6.. boxes
  int objects = 0;                         // number of ids in the scene
};

BoxRoom RenderBoxRoom(const BoxRoomOptions& options);

}  // namespace ccgs::test_support

#include "framework/scene/camera_list.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "framework/core/check.h"

namespace ccgs::scene {
namespace {
namespace fs = std::filesystem;

fs::path Write(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_camera_list_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

std::string ErrorOf(const fs::path& p) {
  try {
    ReadCameraList(p);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CameraList, WriteThenReadIsExact) {
  sdk::Camera a;
  a.width = 640;
  a.height = 480;
  a.fx = 525.5;
  a.fy = 524.25;
  a.cx = 319.5;
  a.cy = 239.75;
  // 90 degrees about z, then a translation.
  a.cam_to_world = {0, -1, 0, 1.5, 1, 0, 0, -2.25, 0, 0, 1, 0.125, 0, 0, 0, 1};
  sdk::Camera b = a;
  b.width = 33;
  b.cam_to_world[3] = 0.1;
  const fs::path p = Write("round.json", "");
  WriteCameraList(p, {a, b});
  const auto read = ReadCameraList(p);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].width, 640);
  EXPECT_EQ(read[0].height, 480);
  EXPECT_EQ(read[0].fx, 525.5);
  EXPECT_EQ(read[0].fy, 524.25);
  EXPECT_EQ(read[0].cx, 319.5);
  EXPECT_EQ(read[0].cy, 239.75);
  EXPECT_EQ(read[0].cam_to_world, a.cam_to_world);
  EXPECT_EQ(read[1].width, 33);
  EXPECT_EQ(read[1].cam_to_world[3], 0.1);
}

TEST(CameraList, ReadsThreeByFourPosesAndTheCamerasObject) {
  const fs::path p = Write("object.json", R"({"cameras": [{"width": 8, "height": 6, "fx": 4, "fy": 4, "cx": 3.5,
    "cy": 2.5, "camera_to_world": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 2]]}]})");
  const auto read = ReadCameraList(p);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].cam_to_world[11], 2.0);
  EXPECT_EQ(read[0].cam_to_world[15], 1.0);
}

TEST(CameraList, ReadsTheCamerasJsonOf3dgsTraining) {
  // As 3DGS's camera_to_JSON writes it: camera centre and camera-to-world rotation, no cx, cy.
  const fs::path p = Write("3dgs.json", R"([{"id": 0, "img_name": "frame_0001", "width": 640, "height": 480,
    "position": [1.5, -2.0, 0.25], "rotation": [[0, -1, 0], [1, 0, 0], [0, 0, 1]], "fy": 520.5, "fx": 521.25}])");
  const auto read = ReadCameraList(p);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].fx, 521.25);
  EXPECT_EQ(read[0].fy, 520.5);
  EXPECT_EQ(read[0].cx, 319.5);
  EXPECT_EQ(read[0].cy, 239.5);
  const std::array<double, 16> pose = {0, -1, 0, 1.5, 1, 0, 0, -2.0, 0, 0, 1, 0.25, 0, 0, 0, 1};
  EXPECT_EQ(read[0].cam_to_world, pose);
}

TEST(CameraList, ErrorsNameTheFileTheCameraAndTheField) {
  const std::string ok = R"("width": 8, "height": 6, "fx": 4, "fy": 4, "cx": 3.5, "cy": 2.5)";
  const std::string pose = R"("camera_to_world": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]])";
  fs::path p = Write("missing.json", "[{" + ok + "," + pose + "}, {\"width\": 8}]");
  EXPECT_EQ(ErrorOf(p), p.string() + ": camera 1: 'height' is missing");
  p = Write("size.json", R"([{"width": 0, "height": 6, "fx": 4, "fy": 4, "cx": 1, "cy": 1, )" + pose + "}]");
  EXPECT_EQ(ErrorOf(p), p.string() + ": camera 0: 'width' is 0, not a whole number of pixels in [1, 65536]");
  p = Write("text.json", R"([{"width": "wide", "height": 6, "fx": 4, "fy": 4, "cx": 1, "cy": 1, )" + pose + "}]");
  EXPECT_EQ(ErrorOf(p), p.string() + ": camera 0: 'width' is \"wide\", not a number");
  p = Write("focal.json", R"([{"width": 8, "height": 6, "fx": -4, "fy": 4, "cx": 1, "cy": 1, )" + pose + "}]");
  EXPECT_EQ(ErrorOf(p), p.string() + ": camera 0: focal lengths must be positive (fx -4, fy 4)");
  p = Write("mirror.json", "[{" + ok + R"(, "camera_to_world": [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]}])");
  EXPECT_EQ(ErrorOf(p), p.string() + ": camera 0: 'camera_to_world' rotation is not a proper rotation "
                                     "(|R^T R - I| = 0, det = -1)");
  p = Write("rows.json", "[{" + ok + R"(, "camera_to_world": [[1, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]}])");
  EXPECT_EQ(ErrorOf(p), p.string() + ": camera 0: 'camera_to_world' row 0 must be a list of 4 numbers");
  p = Write("nopose.json", "[{" + ok + "}]");
  EXPECT_EQ(ErrorOf(p), p.string() + ": camera 0: 'camera_to_world' is missing (or 'rotation' and 'position')");
  p = Write("empty.json", "[]");
  EXPECT_EQ(ErrorOf(p), p.string() + ": the camera list is empty");
  p = Write("broken.json", "[{");
  EXPECT_EQ(ErrorOf(p).rfind(p.string() + ": not valid JSON (", 0), 0u);
  EXPECT_EQ(ErrorOf("/nonexistent/cameras.json"), "/nonexistent/cameras.json: cannot open the camera list");
}

}  // namespace
}  // namespace ccgs::scene

#include "framework/scene/up_axis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "framework/core/check.h"
#include "framework/scene/field_from_point_cloud.h"
#include "framework/scene/field_ply.h"

namespace ccgs::scene {
namespace {
namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

Vec3d Apply(const Mat3d& r, const Vec3d& v) {
  return {r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
          r[6] * v[0] + r[7] * v[1] + r[8] * v[2]};
}
Vec3d Cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3d Unit(const Vec3d& v) {
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / n, v[1] / n, v[2] / n};
}
double Angle(const Vec3d& a, const Vec3d& b) {
  return std::acos(std::clamp(a[0] * b[0] + a[1] * b[1] + a[2] * b[2], -1.0, 1.0)) * 180 / kPi;
}

// An OpenCV camera at `position` looking along `forward` with `world_up` roughly up on screen.
sdk::Camera CameraLooking(const Vec3d& position, const Vec3d& forward_in, const Vec3d& world_up) {
  const Vec3d f = Unit(forward_in);
  const Vec3d right = Unit(Cross(f, world_up));  // x right = forward x up
  const Vec3d down = Cross(f, right);            // y = z x x
  sdk::Camera c;
  c.width = 320, c.height = 240, c.fx = c.fy = 160, c.cx = 160, c.cy = 120;
  c.cam_to_world = {right[0], down[0], f[0], position[0], right[1], down[1], f[1], position[1],
                    right[2], down[2], f[2], position[2], 0, 0, 0, 1};
  return c;
}

// A room in a world whose up is `up` (turned from z-up by `turn`): cameras circling at eye height,
// pitched up and down by a few degrees, and points on the floor, the walls and a table.
struct Room {
  std::vector<sdk::Camera> cameras;
  std::vector<float> points;
};

Room MakeRoom(const Mat3d& turn, double floor_share) {
  Room room;
  std::mt19937 random(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const Vec3d up = Apply(turn, {0, 0, 1});
  for (int i = 0; i < 60; ++i) {
    const double a = 2 * kPi * i / 60, pitch = 8 * u(random) * kPi / 180;
    const Vec3d forward = {-std::cos(a) * std::cos(pitch), -std::sin(a) * std::cos(pitch), std::sin(pitch) - 0.15};
    room.cameras.push_back(CameraLooking(Apply(turn, {2 * std::cos(a), 2 * std::sin(a), 1.5}), Apply(turn, forward), up));
  }
  auto add = [&](const Vec3d& p) {
    const Vec3d q = Apply(turn, p);
    room.points.insert(room.points.end(), {float(q[0]), float(q[1]), float(q[2])});
  };
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double pick = (u(random) + 1) / 2;
    if (pick < floor_share) {
      add({3 * u(random), 3 * u(random), 0.002 * u(random)});  // the floor
    } else if (pick < floor_share + 0.1) {
      add({0.5 * u(random), 0.4 * u(random), 0.75});  // a table top
    } else {
      const double wall = u(random), t = 3 * u(random), h = 1.25 + 1.25 * u(random);
      add(wall < 0 ? Vec3d{t, 3, h} : Vec3d{3, t, h});
    }
  }
  return room;
}

TEST(UpAxis, ParsesAxesAndVectors) {
  EXPECT_EQ(ParseUpAxis("+z", "--up"), (Vec3d{0, 0, 1}));
  EXPECT_EQ(ParseUpAxis("-Y", "--up"), (Vec3d{0, -1, 0}));
  EXPECT_EQ(ParseUpAxis("x", "--up"), (Vec3d{1, 0, 0}));
  const Vec3d v = ParseUpAxis("0,3,4", "--up");
  EXPECT_DOUBLE_EQ(v[1], 0.6);
  EXPECT_DOUBLE_EQ(v[2], 0.8);
  for (const char* bad : {"w", "+w", "", "0,0,0", "1,2", "1,2,3,4", "1,a,2", "up"}) {
    try {
      ParseUpAxis(bad, "--up");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--up: ", 0), 0u) << e.what();
    }
  }
  EXPECT_EQ((UpAxis{{0, 0, 1}, "config"}).Name(), "+z");
  EXPECT_EQ((UpAxis{{0, -1, 0}, "config"}).Name(), "-y");
  EXPECT_EQ((UpAxis{{0, 0.6, 0.8}, "config"}).Name(), "0.000000,0.600000,0.800000");
}

TEST(UpAxis, RotationTurnsUpToPlusY) {
  // z-up: (x, y, z) -> (x, z, -y), the conversion Blender's glTF reader undoes.
  EXPECT_EQ(RotationToYUp({0, 0, 1}), (Mat3d{1, 0, 0, 0, 0, 1, 0, -1, 0}));
  // OpenCV's -y: the half turn about x every earlier export made.
  EXPECT_EQ(RotationToYUp({0, -1, 0}), (Mat3d{1, 0, 0, 0, -1, 0, 0, 0, -1}));
  EXPECT_EQ(RotationToYUp({0, 1, 0}), (Mat3d{1, 0, 0, 0, 1, 0, 0, 0, 1}));
  for (const Vec3d& up : {Vec3d{0.3, -0.2, 0.9}, Vec3d{-1, 0, 0}, Vec3d{0.01, -1, 0.02}}) {
    const Mat3d r = RotationToYUp(up);
    const Vec3d y = Apply(r, Unit(up));
    EXPECT_NEAR(y[0], 0, 1e-9);
    EXPECT_NEAR(y[1], 1, 1e-9);
    EXPECT_NEAR(y[2], 0, 1e-9);
    const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                       r[2] * (r[3] * r[7] - r[4] * r[6]);
    EXPECT_NEAR(det, 1, 1e-9);
  }
}

TEST(UpAxis, EstimateFromCamerasAndFloorSnapsToTheWorldAxis) {
  const Room room = MakeRoom({1, 0, 0, 0, 1, 0, 0, 0, 1}, 0.35);
  const UpEstimate e = EstimateUpAxis(room.cameras, room.points);
  EXPECT_EQ(e.axis.up, (Vec3d{0, 0, 1}));
  EXPECT_EQ(e.axis.source, "cameras+plane");
  EXPECT_TRUE(e.plane_used);
  EXPECT_LT(Angle(e.plane_normal, {0, 0, 1}), 0.2);
  EXPECT_GT(e.plane_fraction, 0.3);
  // Each camera is pitched down by several degrees; around a circle the tilts cancel in the mean.
  EXPECT_GT(e.camera_spread_degrees, 3.0);
  EXPECT_LT(Angle(e.camera_up, {0, 0, 1}), 1.0);
}

TEST(UpAxis, EstimateInATiltedWorldFollowsTheFloorNotTheWalls) {
  // 20 degrees about (1, 1, 0): no axis is up; walls hold more points than the floor.
  const double a = 20 * kPi / 180, c = std::cos(a), s = std::sin(a), k = 1 / std::sqrt(2.0);
  const double x = k, y = k;
  const Mat3d turn = {c + x * x * (1 - c), x * y * (1 - c), y * s,  x * y * (1 - c), c + y * y * (1 - c), -x * s,
                      -y * s,              x * s,           c};
  const Room room = MakeRoom(turn, 0.2);
  const UpEstimate e = EstimateUpAxis(room.cameras, room.points);
  const Vec3d truth = Apply(turn, {0, 0, 1});
  EXPECT_EQ(e.axis.source, "cameras+plane");
  EXPECT_LT(Angle(e.axis.up, truth), 0.2);
}

TEST(UpAxis, WithoutPlaneOrCamerasTheFallbacksAreSaid) {
  const Room room = MakeRoom({1, 0, 0, 0, 1, 0, 0, 0, 1}, 0.35);
  const UpEstimate cameras_only = EstimateUpAxis(room.cameras, {});
  EXPECT_EQ(cameras_only.axis.source, "cameras");
  EXPECT_FALSE(cameras_only.plane_used);
  EXPECT_LT(Angle(cameras_only.axis.up, {0, 0, 1}), 15.0);
  const UpEstimate none = EstimateUpAxis({}, room.points);
  EXPECT_EQ(none.axis.source, "default");
  EXPECT_EQ(none.axis.up, (Vec3d{0, -1, 0}));
  // Cameras rolled half of them upside down cancel out: nothing to go on.
  std::vector<sdk::Camera> rolled = room.cameras;
  for (std::size_t i = 0; i < rolled.size(); i += 2) {
    for (int r = 0; r < 3; ++r) {
      rolled[i].cam_to_world[r * 4] *= -1, rolled[i].cam_to_world[r * 4 + 1] *= -1;
    }
  }
  EXPECT_EQ(EstimateUpAxis(rolled, room.points).axis.source, "default");
}

TEST(UpAxis, SidecarKeepsTheAxisAndItsSource) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_up_axis_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  RandomFieldOptions o;
  o.gaussians = 50;
  FieldMetadata meta;
  meta.up = UpAxis{{0, 0, 1}, "cameras+plane"};
  WriteFieldPly(dir / "field.ply", RandomField(o), {}, &meta);
  FieldMetadata back;
  ReadFieldPly(dir / "field.ply", &back);
  ASSERT_TRUE(back.up.has_value());
  EXPECT_EQ(back.up->up, (Vec3d{0, 0, 1}));
  EXPECT_EQ(back.up->source, "cameras+plane");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::scene

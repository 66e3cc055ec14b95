// Distorted COLMAP cameras and nerfstudio's transforms.json: images are synthesised from a known
// scene through a known lens (the distortion formulas are written out here, independently of
// OpenCV), loaded, and compared with what a pinhole camera of the loaded intrinsics sees.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "framework/core/check.h"
#include "framework/io/dataset.h"
#include "framework/io/dataset_test_helpers.h"
#include "framework/io/image_io.h"

namespace ccgs::io {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

using test::ErrorOf;
using test::TempDir;

// A lens in COLMAP's pixel convention (centre of the top-left pixel at 0.5, 0.5) with OpenCV's
// full model: radial (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6) and tangential p1 p2.
struct Lens {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0, k4 = 0, k5 = 0, k6 = 0;
  void Distort(double x, double y, double* xd, double* yd) const {
    const double r2 = x * x + y * y;
    const double radial = (1 + r2 * (k1 + r2 * (k2 + r2 * k3))) / (1 + r2 * (k4 + r2 * (k5 + r2 * k6)));
    *xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    *yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  }
  void Undistort(double xd, double yd, double* x, double* y) const {
    *x = xd, *y = yd;
    for (int it = 0; it < 200; ++it) {  // fixed point: x = xd - (distort(x) - x)
      double dx = 0, dy = 0;
      Distort(*x, *y, &dx, &dy);
      *x += xd - dx;
      *y += yd - dy;
    }
  }
};

// The scene: a smooth colour field over normalised (undistorted) image coordinates.
std::array<double, 3> Scene(double x, double y) {
  return {127.5 + 100 * std::sin(7 * x) * std::cos(5 * y), 127.5 + 90 * std::cos(6 * x + 1),
          127.5 + 95 * std::sin(8 * y + 0.5 + 3 * x)};
}
int Quadrant(double x, double y) { return 1 + (x > 0.05 ? 1 : 0) + (y > -0.04 ? 2 : 0); }

// What the lens records of the scene, and the quadrant labels of the same pixels.
sdk::ImageRgb8 DistortedImage(const Lens& lens, int w, int h) {
  sdk::ImageRgb8 image(w, h, 3);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      double x = 0, y = 0;
      lens.Undistort((u + 0.5 - lens.cx) / lens.fx, (v + 0.5 - lens.cy) / lens.fy, &x, &y);
      const auto c = Scene(x, y);
      for (int k = 0; k < 3; ++k) image.at(u, v)[k] = static_cast<std::uint8_t>(std::lround(c[k]));
    }
  }
  return image;
}
sdk::LabelImage DistortedLabels(const Lens& lens, int w, int h) {
  sdk::LabelImage labels(w, h, 1);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      double x = 0, y = 0;
      lens.Undistort((u + 0.5 - lens.cx) / lens.fx, (v + 0.5 - lens.cy) / lens.fy, &x, &y);
      labels.at(u, v)[0] = Quadrant(x, y);
    }
  }
  return labels;
}

// Mean absolute difference between an image and what a pinhole camera sees of the scene, over the
// pixels at least 2 from the border.
double PinholeError(const sdk::ImageRgb8& image, const sdk::Camera& c, double* max_error) {
  double sum = 0, n = 0;
  *max_error = 0;
  for (int v = 2; v < image.height - 2; ++v) {
    for (int u = 2; u < image.width - 2; ++u) {
      const auto expected = Scene((u - c.cx) / c.fx, (v - c.cy) / c.fy);
      for (int k = 0; k < 3; ++k) {
        const double e = std::abs(image.at(u, v)[k] - expected[k]);
        sum += e, n += 1;
        *max_error = std::max(*max_error, e);
      }
    }
  }
  return sum / n;
}

// World-to-camera rotation of a unit quaternion (w, x, y, z), row-major.
std::array<double, 9> Rotation(const std::array<double, 4>& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

struct Pose {
  std::string name;
  std::array<double, 4> q;  // world-to-camera, unit
  std::array<double, 3> t;
};

std::vector<Pose> Poses() {
  const auto unit = [](std::array<double, 4> q) {
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (double& v : q) v /= n;
    return q;
  };
  return {{"c.png", unit({0.9, 0.1, -0.3, 0.2}), {0.5, -0.2, 2.0}},
          {"a.png", unit({1, 0, 0, 0}), {0, 0, 3}},
          {"b.png", unit({0.7, -0.2, 0.5, 0.1}), {-1.0, 0.4, 2.5}}};
}

// A COLMAP text model of `poses` seen by camera 1 (`camera` is the rest of its line after the id).
void WriteColmapText(const fs::path& dir, const std::string& camera, const std::vector<Pose>& poses) {
  fs::create_directories(dir / "sparse" / "0");
  std::ofstream(dir / "sparse" / "0" / "cameras.txt") << "# CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]\n1 " << camera << "\n";
  std::ofstream images(dir / "sparse" / "0" / "images.txt");
  images.precision(17);
  int id = 1;
  for (const Pose& p : poses) {
    images << id++ << " " << p.q[0] << " " << p.q[1] << " " << p.q[2] << " " << p.q[3] << " " << p.t[0] << " "
           << p.t[1] << " " << p.t[2] << " 1 " << p.name << "\n\n";
  }
  std::ofstream(dir / "sparse" / "0" / "points3D.txt") << "# POINT3D_ID X Y Z R G B ERROR TRACK[]\n1 0.1 0.2 0.3 200 100 50 0.5\n";
}

std::string Full(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

std::string ColmapCameraLine(const std::string& model, const Lens& l, int w, int h) {
  std::string line = model + " " + std::to_string(w) + " " + std::to_string(h) + " ";
  const auto add = [&](std::initializer_list<double> values) {
    for (double v : values) line += Full(v) + " ";
  };
  if (model == "SIMPLE_RADIAL") add({l.fx, l.cx, l.cy, l.k1});
  if (model == "RADIAL") add({l.fx, l.cx, l.cy, l.k1, l.k2});
  if (model == "OPENCV") add({l.fx, l.fy, l.cx, l.cy, l.k1, l.k2, l.p1, l.p2});
  if (model == "FULL_OPENCV") add({l.fx, l.fy, l.cx, l.cy, l.k1, l.k2, l.p1, l.p2, l.k3, l.k4, l.k5, l.k6});
  return line;
}

// Pixel of a world point in a loaded pinhole camera.
std::array<double, 2> Project(const sdk::Camera& c, const std::array<double, 3>& X) {
  const auto& m = c.cam_to_world;
  const double d[3] = {X[0] - m[3], X[1] - m[7], X[2] - m[11]};
  double xc[3];
  for (int i = 0; i < 3; ++i) xc[i] = m[0 * 4 + i] * d[0] + m[1 * 4 + i] * d[1] + m[2 * 4 + i] * d[2];
  return {c.fx * xc[0] / xc[2] + c.cx, c.fy * xc[1] / xc[2] + c.cy};
}

constexpr int kW = 96, kH = 72;

Lens TestLens(const std::string& model) {
  Lens l;
  l.fx = 80, l.fy = model == "SIMPLE_RADIAL" || model == "RADIAL" ? 80 : 84, l.cx = 48.3, l.cy = 35.7;
  l.k1 = -0.15;
  if (model != "SIMPLE_RADIAL") l.k2 = 0.03;
  if (model == "OPENCV" || model == "FULL_OPENCV") l.p1 = 0.002, l.p2 = -0.0015;
  if (model == "FULL_OPENCV") l.k3 = 0.004, l.k4 = 0.02, l.k5 = -0.003, l.k6 = 0.001;
  return l;
}

// The same camera as cameras.bin (model ids as COLMAP numbers them).
void WriteColmapCamerasBin(const fs::path& dir, const std::string& model, const Lens& l) {
  std::ofstream out(dir / "sparse" / "0" / "cameras.bin", std::ios::binary);
  const auto put = [&](auto v) { out.write(reinterpret_cast<const char*>(&v), sizeof(v)); };
  const std::map<std::string, std::pair<std::int32_t, std::vector<double>>> models = {
      {"SIMPLE_RADIAL", {2, {l.fx, l.cx, l.cy, l.k1}}},
      {"RADIAL", {3, {l.fx, l.cx, l.cy, l.k1, l.k2}}},
      {"OPENCV", {4, {l.fx, l.fy, l.cx, l.cy, l.k1, l.k2, l.p1, l.p2}}},
      {"FULL_OPENCV", {6, {l.fx, l.fy, l.cx, l.cy, l.k1, l.k2, l.p1, l.p2, l.k3, l.k4, l.k5, l.k6}}}};
  const auto& [id, params] = models.at(model);
  put(std::uint64_t{1});
  put(std::uint32_t{1});
  put(id);
  put(std::uint64_t{kW});
  put(std::uint64_t{kH});
  for (double p : params) put(p);
}

void WriteImages(const fs::path& dir, const Lens& lens, const std::vector<Pose>& poses, bool masks) {
  fs::create_directories(dir / "images");
  for (const Pose& p : poses) WriteImagePng(dir / "images" / p.name, DistortedImage(lens, kW, kH));
  if (!masks) return;
  fs::create_directories(dir / "object_mask");
  for (const Pose& p : poses) WriteLabelPng(dir / "object_mask" / p.name, DistortedLabels(lens, kW, kH));
}

TEST(DistortedDataset, ColmapModelsAreUndistortedIntoPinholeFrames) {
  for (const std::string model : {"SIMPLE_RADIAL", "RADIAL", "OPENCV", "FULL_OPENCV"}) {
    SCOPED_TRACE(model);
    const Lens lens = TestLens(model);
    const fs::path dir = TempDir("colmap_" + model);
    WriteColmapText(dir, ColmapCameraLine(model, lens, kW, kH), Poses());
    WriteImages(dir, lens, Poses(), true);
    DatasetOptions options;
    options.path = dir.string();
    const auto ds = OpenDataset(options);
    ASSERT_EQ(ds->size(), 3);
    const sdk::Frame f = ds->LoadFrame(0);
    ASSERT_EQ(f.rgb.width, kW);
    ASSERT_EQ(f.rgb.height, kH);
    const sdk::Camera& c = f.camera;

    // No black border: every border pixel of the pinhole image maps inside the distorted one (pixel
    // centres 0..w-1), and the crop is tight (some lands within a twentieth of a pixel of its edge).
    double closest = 1e9;
    for (int k = 0; k < 2 * (kW + kH); ++k) {
      const int u = k < kW ? k : k < 2 * kW ? k - kW : k < 2 * kW + kH ? 0 : kW - 1;
      const int v = k < kW ? 0 : k < 2 * kW ? kH - 1 : k < 2 * kW + kH ? k - 2 * kW : k - 2 * kW - kH;
      double xd = 0, yd = 0;
      lens.Distort((u - c.cx) / c.fx, (v - c.cy) / c.fy, &xd, &yd);
      const double ud = lens.fx * xd + lens.cx - 0.5, vd = lens.fy * yd + lens.cy - 0.5;
      EXPECT_GE(ud, -0.05);
      EXPECT_LE(ud, kW - 1 + 0.05);
      EXPECT_GE(vd, -0.05);
      EXPECT_LE(vd, kH - 1 + 0.05);
      closest = std::min({closest, ud, vd, kW - 1 - ud, kH - 1 - vd});
    }
    EXPECT_LT(closest, 0.05);
    // Barrel distortion (k1 < 0) squeezes the periphery: even the crop inside the undistorted
    // border sees wider than the stored focal length says, so the pinhole focal length is shorter.
    EXPECT_LT(c.fx, lens.fx);

    // The undistorted image is what the pinhole camera sees; the stored one is not.
    double max_error = 0;
    const double error = PinholeError(f.rgb, c, &max_error);
    EXPECT_LT(error, 0.6);  // grey levels; bilinear resampling of a smooth scene and 8-bit rounding
    EXPECT_LT(max_error, 3);
    sdk::ImageRgb8 raw = ReadImageRgb8(dir / "images" / "a.png");
    double raw_max = 0;
    EXPECT_GT(PinholeError(raw, c, &raw_max), 4 * error);

    // Masks are undistorted by nearest neighbour: no ids but the four, wrong ones only along the
    // quadrants' boundaries.
    const sdk::MaskSet masks = ds->LoadInstanceMasks(0);
    ASSERT_EQ(masks.masks.size(), 4u);
    int wrong = 0;
    for (int v = 0; v < kH; ++v) {
      for (int u = 0; u < kW; ++u) wrong += masks.labels.at(u, v)[0] != Quadrant((u - c.cx) / c.fx, (v - c.cy) / c.fy);
    }
    EXPECT_LE(wrong, kW + kH);  // at most the pixels within half a pixel of the two boundary lines
    // A user's mask files, made from the images as stored, come into the frame the same way.
    const sdk::LabelImage stored = DistortedLabels(lens, kW, kH);
    const sdk::LabelImage undistorted = ds->LabelsOfStoredImage(0, stored);
    EXPECT_EQ(undistorted.pixels, masks.labels.pixels);
    // (Radial models keep the centred quadrants in place; the tangential terms move them.)
    if (model == std::string("OPENCV") || model == std::string("FULL_OPENCV")) {
      EXPECT_NE(undistorted.pixels, stored.pixels);
    }

    // `ccgs info --json`: the stored model, its parameters, and both sets of intrinsics.
    const json j = json::parse(DatasetInfoJson(ds->Info()));
    // The same model from cameras.bin loads to the same frame.
    fs::remove(dir / "sparse" / "0" / "cameras.txt");
    WriteColmapCamerasBin(dir, model, lens);
    const auto binary = OpenDataset(options);
    const sdk::Frame fb = binary->LoadFrame(0);
    EXPECT_DOUBLE_EQ(fb.camera.fx, c.fx);
    EXPECT_DOUBLE_EQ(fb.camera.cy, c.cy);
    EXPECT_EQ(fb.rgb.pixels, f.rgb.pixels);
    EXPECT_EQ(j["camera_model"], model);
    EXPECT_EQ(j["undistorted"], true);
    EXPECT_DOUBLE_EQ(j["distortion"][model == "SIMPLE_RADIAL" ? "k" : "k1"].get<double>(), lens.k1);
    EXPECT_DOUBLE_EQ(j["distorted_intrinsics"]["fx"].get<double>(), lens.fx);
    EXPECT_DOUBLE_EQ(j["distorted_intrinsics"]["cx"].get<double>(), lens.cx - 0.5);
    EXPECT_DOUBLE_EQ(j["intrinsics"]["fx"].get<double>(), c.fx);
    fs::remove_all(dir);
  }
}

TEST(DistortedDataset, ColmapCameraProblemsNameTheFileCameraAndModel) {
  const fs::path dir = TempDir("colmap_bad");
  WriteColmapText(dir, "SIMPLE_RADIAL 96 72 80 48 36", {Poses()[1]});
  WriteImages(dir, TestLens("SIMPLE_RADIAL"), {Poses()[1]}, false);
  DatasetOptions options;
  options.path = dir.string();
  EXPECT_MENTIONS(ErrorOf([&] { OpenDataset(options); }), "cameras.txt: camera 1 (SIMPLE_RADIAL) needs 4 parameters, has 3");
  std::ofstream(dir / "sparse" / "0" / "cameras.txt") << "1 OPENCV 96 72 80 80 48 36 0.1 0 0 0 0.5\n";
  EXPECT_MENTIONS(ErrorOf([&] { OpenDataset(options); }), "cameras.txt: camera 1 (OPENCV) needs 8 parameters, has 9");
  for (const char* fisheye : {"SIMPLE_RADIAL_FISHEYE", "RADIAL_FISHEYE", "OPENCV_FISHEYE", "THIN_PRISM_FISHEYE", "FOV"}) {
    // A second camera no image uses is checked too.
    std::ofstream(dir / "sparse" / "0" / "cameras.txt") << "1 PINHOLE 96 72 80 80 48 36\n7 " << fisheye
                                                         << " 96 72 80 48 36 0.1\n";
    const std::string m = ErrorOf([&] { OpenDataset(options); });
    EXPECT_MENTIONS(m, std::string("cameras.txt: camera 7 uses the ") + fisheye + " model, a fisheye model");
  }
  fs::remove_all(dir);
}

// nerfstudio's transforms.json for the poses: OpenGL axes, after ns-process-data's applied_transform.
json Transforms(const Lens& l, const std::vector<Pose>& poses) {
  const double applied[3][4] = {{1, 0, 0, 0}, {0, 0, 1, 0}, {0, -1, 0, 0}};
  json j = {{"camera_model", "OPENCV"}, {"fl_x", l.fx}, {"fl_y", l.fy}, {"cx", l.cx}, {"cy", l.cy},
            {"w", kW}, {"h", kH}, {"k1", l.k1}, {"k2", l.k2}, {"p1", l.p1}, {"p2", l.p2}};
  j["applied_transform"] = {{1, 0, 0, 0}, {0, 0, 1, 0}, {0, -1, 0, 0}};
  j["frames"] = json::array();
  for (auto it = poses.rbegin(); it != poses.rend(); ++it) {  // not sorted: the reader sorts
    const std::array<double, 9> r = Rotation(it->q);
    double c2w[4][4] = {{0}};
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) c2w[a][b] = r[b * 3 + a] * (b == 0 ? 1 : -1);  // OpenCV to OpenGL: y, z flip
      c2w[a][3] = -(r[0 * 3 + a] * it->t[0] + r[1 * 3 + a] * it->t[1] + r[2 * 3 + a] * it->t[2]);
    }
    c2w[3][3] = 1;
    json m = json::array();
    for (int a = 0; a < 4; ++a) {
      json row = json::array();
      for (int b = 0; b < 4; ++b) {
        double v = a == 3 ? c2w[3][b] : 0;
        if (a < 3) {
          for (int k = 0; k < 3; ++k) v += applied[a][k] * c2w[k][b];
          if (b == 3) v += applied[a][3];
        }
        row.push_back(v);
      }
      m.push_back(row);
    }
    // ns-process-data writes extensions; the Blender scenes do not.
    const std::string stem = fs::path(it->name).stem().string();
    j["frames"].push_back({{"file_path", "images/" + (stem == "b" ? stem : it->name)}, {"transform_matrix", m}});
  }
  return j;
}

TEST(DistortedDataset, NerfstudioTransformsLoadAsTheEquivalentColmapModel) {
  const Lens lens = TestLens("OPENCV");
  const fs::path colmap = TempDir("equivalent_colmap"), nerfstudio = TempDir("equivalent_nerfstudio");
  WriteColmapText(colmap, ColmapCameraLine("OPENCV", lens, kW, kH), Poses());
  WriteImages(colmap, lens, Poses(), false);
  WriteImages(nerfstudio, lens, Poses(), false);
  std::ofstream(nerfstudio / "transforms.json") << Transforms(lens, Poses()).dump(2);
  DatasetOptions a, b;
  a.path = colmap.string();
  b.path = nerfstudio.string();
  const auto from_colmap = OpenDataset(a), from_nerfstudio = OpenDataset(b);
  EXPECT_EQ(from_nerfstudio->layout(), "nerfstudio");
  ASSERT_EQ(from_nerfstudio->size(), 3);
  const std::vector<Pose> poses = Poses();
  for (int i = 0; i < 3; ++i) {
    const sdk::Frame fc = from_colmap->LoadFrame(i), fn = from_nerfstudio->LoadFrame(i);
    EXPECT_EQ(fn.name, fc.name);
    for (int k = 0; k < 16; ++k) EXPECT_NEAR(fn.camera.cam_to_world[k], fc.camera.cam_to_world[k], 1e-12) << k;
    EXPECT_DOUBLE_EQ(fn.camera.fx, fc.camera.fx);
    EXPECT_DOUBLE_EQ(fn.camera.cy, fc.camera.cy);
    EXPECT_EQ(fn.rgb.pixels, fc.rgb.pixels);
    // A world point lands on the same pixel in both, and where COLMAP's own world-to-camera pose puts it.
    const std::array<double, 3> X = {0.2, -0.1, 0.4};
    const Pose& p = *std::find_if(poses.begin(), poses.end(), [&](const Pose& q) { return fs::path(q.name).stem() == fn.name; });
    const std::array<double, 9> r = Rotation(p.q);
    double xc[3];
    for (int row = 0; row < 3; ++row) xc[row] = r[row * 3] * X[0] + r[row * 3 + 1] * X[1] + r[row * 3 + 2] * X[2] + p.t[row];
    const auto pc = Project(fc.camera, X), pn = Project(fn.camera, X);
    EXPECT_NEAR(pn[0], pc[0], 1e-9);
    EXPECT_NEAR(pn[1], pc[1], 1e-9);
    EXPECT_NEAR(pn[0], fc.camera.fx * xc[0] / xc[2] + fc.camera.cx, 1e-9);
    EXPECT_NEAR(pn[1], fc.camera.fy * xc[1] / xc[2] + fc.camera.cy, 1e-9);
  }
  const json j = json::parse(DatasetInfoJson(from_nerfstudio->Info()));
  EXPECT_EQ(j["layout"], "nerfstudio");
  EXPECT_EQ(j["camera_model"], "OPENCV");
  EXPECT_DOUBLE_EQ(j["distortion"]["p2"].get<double>(), lens.p2);
  EXPECT_EQ(j["depth"], false);
  fs::remove_all(colmap);
  fs::remove_all(nerfstudio);
}

TEST(DistortedDataset, NerfstudioBlenderFormPerFrameIntrinsicsDepthAndMasks) {
  const fs::path dir = TempDir("nerfstudio_blender");
  fs::create_directories(dir / "train");
  const double angle = 0.8;
  json j = {{"camera_angle_x", angle}};
  j["frames"] = json::array();
  for (int i = 0; i < 2; ++i) {
    const std::string n = std::to_string(i);
    WriteImagePng(dir / "train" / ("r_" + n + ".png"), sdk::ImageRgb8(8, 6, 3, static_cast<std::uint8_t>(40 * i)));
    WriteDepthPng(dir / "train" / ("d_" + n + ".png"), sdk::DepthImage(8, 6, 1, 1.25f + i));
    WriteLabelPng(dir / "train" / ("m_" + n + ".png"), sdk::LabelImage(8, 6, 1, 3 + i));
    json frame = {{"file_path", "./train/r_" + n},
                  {"depth_file_path", "train/d_" + n + ".png"},
                  {"mask_path", "train/m_" + n + ".png"},
                  {"transform_matrix", {{1, 0, 0, i}, {0, 1, 0, 2}, {0, 0, 1, 3}, {0, 0, 0, 1}}}};
    if (i == 1) frame["fl_x"] = 20.0;  // a frame's own intrinsics win over the global ones
    j["frames"].push_back(frame);
  }
  std::ofstream(dir / "transforms.json") << j.dump();
  DatasetOptions options;
  options.path = dir.string();
  const auto ds = OpenDataset(options);
  ASSERT_EQ(ds->size(), 2);
  const sdk::Frame f0 = ds->LoadFrame(0), f1 = ds->LoadFrame(1);
  EXPECT_EQ(f0.name, "r_0");
  EXPECT_EQ(f0.camera.width, 8);
  EXPECT_DOUBLE_EQ(f0.camera.fx, 4 / std::tan(angle / 2));
  EXPECT_DOUBLE_EQ(f0.camera.fy, f0.camera.fx);
  EXPECT_DOUBLE_EQ(f0.camera.cx, 3.5);
  EXPECT_DOUBLE_EQ(f0.camera.cy, 2.5);
  EXPECT_DOUBLE_EQ(f1.camera.fx, 20);
  // OpenGL identity rotation: the camera's y and z axes flip in OpenCV axes.
  EXPECT_DOUBLE_EQ(f1.camera.cam_to_world[0], 1);
  EXPECT_DOUBLE_EQ(f1.camera.cam_to_world[5], -1);
  EXPECT_DOUBLE_EQ(f1.camera.cam_to_world[10], -1);
  EXPECT_DOUBLE_EQ(f1.camera.cam_to_world[3], 1);
  EXPECT_DOUBLE_EQ(f1.camera.cam_to_world[11], 3);
  ASSERT_EQ(f1.depth.width, 8);
  EXPECT_NEAR(f1.depth.pixels[0], 2.25f, 1e-6);
  EXPECT_EQ(ds->LoadInstanceMasks(1).masks.at(0).id, 4);
  const json info = json::parse(DatasetInfoJson(ds->Info()));
  EXPECT_EQ(info["camera_model"], "PINHOLE");
  EXPECT_EQ(info["undistorted"], false);
  EXPECT_EQ(info["depth"], true);
  fs::remove_all(dir);
}

TEST(DistortedDataset, NerfstudioBadInputNamesTheFileAndFrame) {
  const fs::path dir = TempDir("nerfstudio_bad");
  fs::create_directories(dir / "images");
  WriteImagePng(dir / "images" / "a.png", sdk::ImageRgb8(8, 6, 3));
  const json identity = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  const auto write = [&](const json& frame, const json& extra = json::object()) {
    json j = {{"fl_x", 10}, {"w", 8}, {"h", 6}};
    j.update(extra);
    j["frames"] = {{{"file_path", "images/a.png"}, {"transform_matrix", identity}}, frame};
    std::ofstream(dir / "transforms.json") << j.dump();
  };
  DatasetOptions options;
  options.path = dir.string();
  const auto error = [&] { return ErrorOf([&] { OpenDataset(options); }); };
  write({{"file_path", "images/missing"}, {"transform_matrix", identity}});
  EXPECT_MENTIONS(error(), "transforms.json: frames[1] ('images/missing'): file_path 'images/missing': ");
  EXPECT_MENTIONS(error(), "images/missing not found (also tried .png, .jpg, .jpeg)");
  write({{"file_path", "images/a.png"}});
  EXPECT_MENTIONS(error(), "transforms.json: frames[1] ('images/a.png') has no transform_matrix");
  write({{"file_path", "images/a.png"}, {"transform_matrix", {{2, 0, 0, 0}, {0, 2, 0, 0}, {0, 0, 2, 0}, {0, 0, 0, 1}}}});
  EXPECT_MENTIONS(error(), "transforms.json: frames[1] ('images/a.png'): transform_matrix: the pose's rotation part is not orthonormal");
  write({{"file_path", "images/a.png"}, {"transform_matrix", {{1, 0, 0, nullptr}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}}});
  EXPECT_MENTIONS(error(), "frames[1] ('images/a.png'): transform_matrix: row 0 column 3 is not a number");
  write({{"file_path", "images/a.png"}, {"transform_matrix", {{1, 0, 0}, {0, 1, 0}}}});
  EXPECT_MENTIONS(error(), "frames[1] ('images/a.png'): transform_matrix must be a 4x4 matrix");
  write({{"file_path", "../a.png"}, {"transform_matrix", identity}});
  EXPECT_MENTIONS(error(), "frames[1] ('../a.png'): file_path '../a.png' leaves the dataset folder");
  write({{"file_path", "images/a.png"}, {"transform_matrix", identity}}, {{"camera_model", "OPENCV_FISHEYE"}});
  EXPECT_MENTIONS(error(), "transforms.json: camera_model OPENCV_FISHEYE is a fisheye model");
  write({{"file_path", "images/a.png"}, {"transform_matrix", identity}, {"k4", 0.1}});
  EXPECT_MENTIONS(error(), "frames[1] ('images/a.png'): k4 0.1 (an r^8 radial term) is not supported");
  write({{"file_path", "images/a.png"}, {"transform_matrix", identity}, {"depth_file_path", "images/a.png"}});
  EXPECT_MENTIONS(error(), "transforms.json: frames[0] ('images/a.png') has no depth_file_path (other frames have one)");
  std::ofstream(dir / "transforms.json") << "{\"frames\": [NaN]}";
  EXPECT_MENTIONS(error(), "transforms.json: not valid JSON");
  EXPECT_MENTIONS(error(), "(NaN and Infinity, as Python writes them, are not JSON numbers");
  std::ofstream(dir / "transforms.json") << "{\"frames\": [}";
  EXPECT_EQ(error().find("NaN"), std::string::npos);
  std::ofstream(dir / "transforms.json") << "{\"frames\": []}";
  EXPECT_MENTIONS(error(), "transforms.json: the \"frames\" list is empty");
  fs::remove_all(dir);
}

// Every file of a folder with its size and modification time.
std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> Snapshot(const fs::path& dir) {
  std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    out[e.path().string()] = {e.is_regular_file() ? e.file_size() : 0, e.last_write_time()};
  }
  return out;
}

TEST(DistortedDataset, LoadingWritesNothingIntoTheDatasetFolder) {
  const Lens lens = TestLens("FULL_OPENCV");
  const fs::path colmap = TempDir("untouched_colmap"), nerfstudio = TempDir("untouched_nerfstudio");
  WriteColmapText(colmap, ColmapCameraLine("FULL_OPENCV", lens, kW, kH), Poses());
  WriteImages(colmap, lens, Poses(), true);
  const Lens ns_lens = TestLens("OPENCV");
  WriteImages(nerfstudio, ns_lens, Poses(), false);
  std::ofstream(nerfstudio / "transforms.json") << Transforms(ns_lens, Poses()).dump(2);
  for (const fs::path& dir : {colmap, nerfstudio}) {
    SCOPED_TRACE(dir.string());
    const auto before = Snapshot(dir);
    ASSERT_GE(before.size(), 4u);
    DatasetOptions options;
    options.path = dir.string();
    options.width = 48, options.height = 36;
    const auto ds = OpenDataset(options);
    ds->CheckFrameFiles(true);
    EXPECT_EQ(ds->LoadFrames().size(), 3u);
    EXPECT_EQ(ds->LoadFrame(1).rgb.width, 48);
    if (ds->HasInstanceMasks()) {
      EXPECT_EQ(ds->LoadInstanceMasks(2).labels.width, 48);
    }
    EXPECT_TRUE(ds->Info().undistorted);
    EXPECT_EQ(Snapshot(dir), before);
  }
  fs::remove_all(colmap);
  fs::remove_all(nerfstudio);
}

}  // namespace
}  // namespace ccgs::io

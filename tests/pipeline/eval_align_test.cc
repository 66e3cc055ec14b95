// `ccgs eval field --align`: a field and camera poses in a frame of their own (scaled, turned and
// moved, as a DUSt3R or COLMAP reconstruction is) are brought back into the ground truth's frame
// before mIoU_3D and Chamfer, and the similarity is reported.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "framework/io/ply.h"
#include "framework/scene/field_from_point_cloud.h"
#include "framework/scene/field_ply.h"
#include "framework/synth/generate.h"

namespace fs = std::filesystem;
using namespace ccgs;

namespace {

struct Outcome {
  int exit_code = -1;
  std::string out, err;
};

Outcome RunTool(const std::string& arguments, const fs::path& dir) {
  const fs::path err_file = dir / "stderr.txt";
  FILE* pipe = popen((std::string(CCGS_TOOL) + " " + arguments + " 2>" + err_file.string()).c_str(), "r");
  Outcome o;
  char buffer[4096];
  while (std::size_t n = fread(buffer, 1, sizeof buffer, pipe)) o.out.append(buffer, n);
  const int status = pclose(pipe);
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream err(err_file);
  o.err.assign(std::istreambuf_iterator<char>(err), {});
  return o;
}

// x -> s R x + t with R about the axis (1, 2, 2) / 3 by 0.9 rad.
constexpr double kScale = 0.37;
constexpr std::array<double, 3> kTranslation = {2.5, -1.25, 0.75};
std::array<double, 9> Rotation() {
  const double x = 1.0 / 3, y = 2.0 / 3, z = 2.0 / 3, a = 0.9;
  const double c = std::cos(a), s = std::sin(a), k = 1 - c;
  return {c + x * x * k,     x * y * k - z * s, x * z * k + y * s, y * x * k + z * s, c + y * y * k,
          y * z * k - x * s, z * x * k - y * s, z * y * k + x * s, c + z * z * k};
}

// The inverse similarity: the reconstruction's frame from the ground truth's.
std::array<double, 3> ToReconstruction(const std::array<double, 3>& p) {
  const auto r = Rotation();
  std::array<double, 3> d = {p[0] - kTranslation[0], p[1] - kTranslation[1], p[2] - kTranslation[2]}, out{};
  for (int a = 0; a < 3; ++a) out[a] = (r[a] * d[0] + r[3 + a] * d[1] + r[6 + a] * d[2]) / kScale;  // R^T d / s
  return out;
}

}  // namespace

TEST(EvalAlign, RecoversAKnownSimilarityAndScoresTheFieldInTheGroundTruthFrame) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_eval_align_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  synth::GenerateOptions options;
  options.frames = 8;
  options.width = 64;
  options.height = 48;
  options.gt_point_density = 400;
  synth::GenerateRoom(options, (dir / "room").string());

  // The reconstruction: the same frames with poses in its own frame, and a field made from the
  // ground-truth points carried into that frame.
  fs::copy(dir / "room", dir / "reconstruction", fs::copy_options::recursive);
  std::ifstream traj(dir / "room" / "traj_w_c.txt");
  std::ofstream moved(dir / "reconstruction" / "traj_w_c.txt");
  const auto r = Rotation();
  for (std::string line; std::getline(traj, line);) {
    std::istringstream in(line);
    std::array<double, 16> m{};
    for (double& v : m) in >> v;
    const auto centre = ToReconstruction({m[3], m[7], m[11]});
    std::array<double, 16> out = m;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        out[a * 4 + b] = r[a] * m[b] + r[3 + a] * m[4 + b] + r[6 + a] * m[8 + b];  // R^T * rotation
      }
      out[a * 4 + 3] = centre[a];
    }
    for (int k = 0; k < 16; ++k) moved << (k ? " " : "") << std::setprecision(17) << out[k];
    moved << "\n";
  }
  moved.close();
  sdk::SegmentedPointCloud cloud = io::ReadSegmentedPointCloudPly(dir / "room" / "gt_point_cloud.ply");
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto p = ToReconstruction({cloud.xyz[i * 3], cloud.xyz[i * 3 + 1], cloud.xyz[i * 3 + 2]});
    for (int a = 0; a < 3; ++a) cloud.xyz[i * 3 + a] = static_cast<float>(p[a]);
  }
  scene::WriteFieldPly(dir / "field.ply", scene::FieldFromPointCloud(cloud, 0.01f));

  const std::string eval = "eval field --json " + (dir / "field.ply").string() + " --dataset " + (dir / "room").string();
  const Outcome plain = RunTool(eval, dir);
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  const Outcome aligned = RunTool(eval + " --align " + (dir / "reconstruction").string(), dir);
  ASSERT_EQ(aligned.exit_code, 0) << aligned.err;
  const auto a = nlohmann::json::parse(aligned.out);
  const auto& t = a["alignment"];
  EXPECT_EQ(t["pairs"], 8);
  EXPECT_NEAR(t["scale"].get<double>(), kScale, 1e-3);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(t["rotation"][k].get<double>(), r[k], 1e-3) << k;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(t["translation"][k].get<double>(), kTranslation[k], 1e-3) << k;
  EXPECT_LT(t["rms"].get<double>(), 1e-4);
  // Unaligned, the field lies metres away from the ground truth; aligned, on it.
  const auto p = nlohmann::json::parse(plain.out);
  EXPECT_GT(p["chamfer"].get<double>(), 0.5);
  EXPECT_LT(a["chamfer"].get<double>(), 1e-3);
  EXPECT_GT(a["miou_3d"].get<double>(), 99.0);
  EXPECT_LT(p["miou_3d"].get<double>(), 50.0);

  // Too few frames in common (a two-frame sequence): the error names both folders.
  options.frames = 2;
  synth::GenerateRoom(options, (dir / "short").string());
  const Outcome few = RunTool(eval + " --align " + (dir / "short").string(), dir);
  EXPECT_EQ(few.exit_code, 1);
  EXPECT_NE(few.err.find("--align " + (dir / "short").string() + ": only 2 of its 2 frames have a frame of the "
                         "same name in " + (dir / "room").string() + " (at least 3 are needed)"),
            std::string::npos)
      << few.err;
  fs::remove_all(dir);
}

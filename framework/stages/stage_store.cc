#include "framework/stages/stage_store.h"

#include <sys/stat.h>

#include <bit>
#include <cstring>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"

namespace ccgs::stages {
namespace fs = std::filesystem;
using nlohmann::json;

static_assert(std::endian::native == std::endian::little, "stage files are little-endian");

std::string Fnv1a64Hex(std::string_view bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  static const char* kHex = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i, h >>= 4) out[i] = kHex[h & 15];
  return out;
}

void Fingerprint::Add(std::string_view key, std::string_view value) {
  // Length-prefixed, so no choice of keys and values makes two different lists hash the same text.
  text_ += std::to_string(key.size()) + ":" + std::string(key) + "=" + std::to_string(value.size()) + ":" +
           std::string(value) + ";";
  parts_.emplace_back(std::string(key), std::string(value));
}

namespace {

constexpr std::string_view kFormat = "ccgs-stage-optimise-input";
constexpr std::string_view kDataFolder = "optimise_input";

template <typename T>
std::string_view BytesOf(const std::vector<T>& v) {
  return {reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T)};
}

// Writes one array into the data folder and returns its manifest entry.
template <typename T>
json WriteArray(const fs::path& dir, const std::string& name, const std::vector<T>& values) {
  const std::string_view bytes = BytesOf(values);
  const fs::path path = dir / kDataFolder / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  CCGS_CHECK(out.good(), "cannot write the stage file " << path.string());
  return json{{"file", std::string(kDataFolder) + "/" + name}, {"bytes", bytes.size()}, {"fnv1a64", Fnv1a64Hex(bytes)}};
}

json CameraJson(const sdk::Camera& c) {
  return json{{"width", c.width}, {"height", c.height}, {"fx", c.fx}, {"fy", c.fy},
              {"cx", c.cx},       {"cy", c.cy},         {"cam_to_world", c.cam_to_world}};
}

json PairsJson(const std::vector<std::pair<std::string, std::string>>& pairs) {
  json a = json::array();
  for (const auto& [k, v] : pairs) a.push_back(json::array({k, v}));
  return a;
}

json FrameJson(const fs::path& dir, const sdk::Frame& f, const std::string& stem, bool with_depth) {
  json j{{"index", f.index}, {"name", f.name}, {"camera", CameraJson(f.camera)}};
  CCGS_CHECK(f.rgb.channels == 3 && f.rgb.width == f.camera.width && f.rgb.height == f.camera.height,
             "stage store: frame '" << f.name << "' has a " << f.rgb.width << "x" << f.rgb.height << "x"
                                    << f.rgb.channels << " image for a " << f.camera.width << "x"
                                    << f.camera.height << " camera");
  j["rgb"] = WriteArray(dir, stem + ".rgb.u8", f.rgb.pixels);
  if (with_depth && !f.depth.empty()) {
    j["depth_camera"] = CameraJson(f.depth_camera);
    j["depth"] = WriteArray(dir, stem + ".depth.f32", f.depth.pixels);
  }
  return j;
}

// Reading: every failure names the manifest or the data file.
class Reader {
 public:
  explicit Reader(fs::path dir) : dir_(std::move(dir)), manifest_(dir_ / kOptimiserInputManifest) {}

  json Manifest() const {
    std::ifstream in(manifest_, std::ios::binary);
    CCGS_CHECK_INPUT(in, manifest_.string() << ": no stage manifest here (the run that wrote this folder stopped "
                                               "before its optimiser input was complete, or never wrote one)");
    json j;
    try {
      j = json::parse(in);
    } catch (const json::exception& e) {
      CCGS_CHECK_INPUT(false, manifest_.string() << ": not valid JSON (" << e.what() << ")");
    }
    CCGS_CHECK_INPUT(j.is_object() && j.value("format", "") == kFormat,
                     manifest_.string() << ": not a ccgs optimiser-input manifest (format '" << kFormat << "' expected)");
    const int version = j.value("version", 0);
    CCGS_CHECK_INPUT(version == kStageFormatVersion, manifest_.string() << ": stage format version " << version
                                                                        << "; this build reads version "
                                                                        << kStageFormatVersion << " (rerun the stages)");
    return j;
  }

  template <typename T>
  std::vector<T> Array(const json& entry, std::size_t expected_count, const std::string& what) const {
    const std::string file = entry.at("file").get<std::string>();
    CCGS_CHECK_INPUT(file.find("..") == std::string::npos && !file.empty() && file.front() != '/',
                     manifest_.string() << ": " << what << " names a file outside the stage folder: '" << file << "'");
    const fs::path path = dir_ / file;
    const std::uint64_t bytes = entry.at("bytes").get<std::uint64_t>();
    CCGS_CHECK_INPUT(bytes == expected_count * sizeof(T),
                     manifest_.string() << ": " << what << " (" << file << ") holds " << bytes << " bytes; its camera "
                                        << "needs " << expected_count * sizeof(T));
    struct stat st {};
    CCGS_CHECK_INPUT(::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode),
                     path.string() << ": missing, or not a regular file (" << what << " of the stage folder)");
    CCGS_CHECK_INPUT(static_cast<std::uint64_t>(st.st_size) == bytes,
                     path.string() << ": " << st.st_size << " bytes, the manifest says " << bytes << " (" << what << ")");
    std::vector<T> values(expected_count);
    std::ifstream in(path, std::ios::binary);
    in.read(reinterpret_cast<char*>(values.data()), static_cast<std::streamsize>(bytes));
    CCGS_CHECK_INPUT(in.gcount() == static_cast<std::streamsize>(bytes), path.string() << ": cannot read " << bytes << " bytes");
    const std::string sum = Fnv1a64Hex(BytesOf(values));
    CCGS_CHECK_INPUT(sum == entry.at("fnv1a64").get<std::string>(),
                     path.string() << ": checksum " << sum << " does not match the manifest's "
                                   << entry.at("fnv1a64").get<std::string>() << " (" << what << " changed or is damaged)");
    return values;
  }

  sdk::Camera Camera(const json& j, const std::string& what) const {
    sdk::Camera c;
    c.width = j.at("width").get<int>();
    c.height = j.at("height").get<int>();
    c.fx = j.at("fx").get<double>();
    c.fy = j.at("fy").get<double>();
    c.cx = j.at("cx").get<double>();
    c.cy = j.at("cy").get<double>();
    c.cam_to_world = j.at("cam_to_world").get<std::array<double, 16>>();
    CCGS_CHECK_INPUT(c.width > 0 && c.height > 0 && c.width <= 65536 && c.height <= 65536 && c.fx > 0 && c.fy > 0,
                     manifest_.string() << ": " << what << " has a bad camera (" << c.width << "x" << c.height
                                        << ", fx " << c.fx << ", fy " << c.fy << ")");
    return c;
  }

  sdk::Frame Frame(const json& j, bool with_depth) const {
    sdk::Frame f;
    f.index = j.at("index").get<sdk::frame_t>();
    f.name = j.at("name").get<std::string>();
    const std::string what = "frame '" + f.name + "'";
    f.camera = Camera(j.at("camera"), what);
    f.rgb.width = f.camera.width;
    f.rgb.height = f.camera.height;
    f.rgb.channels = 3;
    f.rgb.pixels = Array<std::uint8_t>(j.at("rgb"), f.rgb.pixel_count() * 3, what + " RGB");
    if (with_depth && j.contains("depth")) {
      f.depth_camera = Camera(j.at("depth_camera"), what + " depth");
      f.depth.width = f.depth_camera.width;
      f.depth.height = f.depth_camera.height;
      f.depth.channels = 1;
      f.depth.pixels = Array<float>(j.at("depth"), f.depth.pixel_count(), what + " depth");
    }
    return f;
  }

  const fs::path& manifest_path() const { return manifest_; }

 private:
  fs::path dir_;
  fs::path manifest_;
};

std::vector<std::pair<std::string, std::string>> PairsFrom(const json& a) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& p : a) out.emplace_back(p.at(0).get<std::string>(), p.at(1).get<std::string>());
  return out;
}

}  // namespace

void WriteOptimiserInput(const fs::path& stages_dir, const OptimiserInput& input) {
  CCGS_CHECK(input.masks.size() == input.frames.size(),
             "stage store: " << input.masks.size() << " mask sets for " << input.frames.size() << " frames");
  fs::create_directories(stages_dir / kDataFolder);
  // A manifest of an earlier run goes first, so the folder never pairs it with new data files.
  fs::remove(stages_dir / kOptimiserInputManifest);
  json m{{"format", kFormat}, {"version", kStageFormatVersion}, {"fingerprint", input.fingerprint},
         {"fingerprint_parts", PairsJson(input.fingerprint_parts)},
         {"optimiser", {{"plugin", input.optimiser_plugin}, {"options", PairsJson(input.optimiser_options)}}}};
  json frames = json::array();
  for (std::size_t i = 0; i < input.frames.size(); ++i) {
    const sdk::Frame& f = input.frames[i];
    const sdk::MaskSet& ms = input.masks[i];
    char stem[32];
    std::snprintf(stem, sizeof stem, "train_%05zu", i);
    json j = FrameJson(stages_dir, f, stem, true);
    CCGS_CHECK(ms.labels.width == f.camera.width && ms.labels.height == f.camera.height,
               "stage store: the masks of frame '" << f.name << "' are " << ms.labels.width << "x" << ms.labels.height);
    j["labels"] = WriteArray(stages_dir, std::string(stem) + ".labels.i32", ms.labels.pixels);
    json masks = json::array();
    for (const auto& mi : ms.masks) masks.push_back(json{{"id", mi.id}, {"score", mi.score}, {"area", mi.area}});
    j["masks"] = std::move(masks);
    frames.push_back(std::move(j));
  }
  m["frames"] = std::move(frames);
  json held_out = json::array();
  for (std::size_t i = 0; i < input.held_out.size(); ++i) {
    char stem[32];
    std::snprintf(stem, sizeof stem, "test_%05zu", i);
    held_out.push_back(FrameJson(stages_dir, input.held_out[i], stem, false));
  }
  m["held_out"] = std::move(held_out);
  const auto& c = input.cloud;
  CCGS_CHECK(c.xyz.size() == 3 * c.size() && c.rgb.size() == 3 * c.size(), "stage store: P^s arrays disagree in size");
  m["cloud"] = json{{"points", c.size()},
                    {"xyz", WriteArray(stages_dir, "cloud.xyz.f32", c.xyz)},
                    {"rgb", WriteArray(stages_dir, "cloud.rgb.u8", c.rgb)},
                    {"labels", WriteArray(stages_dir, "cloud.labels.i32", c.labels)}};
  core::WriteStreamAtomically(stages_dir / kOptimiserInputManifest, [&](std::ostream& out) { out << m.dump(1); },
                              false);
}

OptimiserInput ReadOptimiserInput(const fs::path& stages_dir) {
  const Reader r(stages_dir);
  const json m = r.Manifest();
  OptimiserInput in;
  try {
    in.fingerprint = m.at("fingerprint").get<std::string>();
    in.fingerprint_parts = PairsFrom(m.at("fingerprint_parts"));
    in.optimiser_plugin = m.at("optimiser").at("plugin").get<std::string>();
    in.optimiser_options = PairsFrom(m.at("optimiser").at("options"));
    for (const auto& j : m.at("frames")) {
      sdk::Frame f = r.Frame(j, true);
      sdk::MaskSet ms;
      ms.frame = f.index;
      ms.labels = sdk::LabelImage(f.camera.width, f.camera.height, 1);
      ms.labels.pixels = r.Array<sdk::label_t>(j.at("labels"), f.rgb.pixel_count(), "frame '" + f.name + "' masks");
      for (const auto& mi : j.at("masks")) {
        ms.masks.push_back(sdk::MaskInfo{mi.at("id").get<sdk::label_t>(), mi.at("score").get<float>(),
                                         mi.at("area").get<std::int64_t>()});
      }
      in.frames.push_back(std::move(f));
      in.masks.push_back(std::move(ms));
    }
    for (const auto& j : m.at("held_out")) in.held_out.push_back(r.Frame(j, false));
    const json& c = m.at("cloud");
    const std::size_t n = c.at("points").get<std::size_t>();
    CCGS_CHECK_INPUT(n <= (std::size_t{1} << 31), r.manifest_path().string() << ": P^s of " << n << " points");
    in.cloud.xyz = r.Array<float>(c.at("xyz"), 3 * n, "P^s positions");
    in.cloud.rgb = r.Array<std::uint8_t>(c.at("rgb"), 3 * n, "P^s colours");
    in.cloud.labels = r.Array<sdk::label_t>(c.at("labels"), n, "P^s labels");
  } catch (const json::exception& e) {
    CCGS_CHECK_INPUT(false, r.manifest_path().string() << ": a field is missing or of the wrong type (" << e.what() << ")");
  }
  CCGS_CHECK_INPUT(!in.frames.empty(), r.manifest_path().string() << ": no training frames");
  return in;
}

std::string StoredFingerprint(const fs::path& stages_dir) {
  std::error_code ec;
  if (!fs::is_regular_file(stages_dir / kOptimiserInputManifest, ec)) return "";
  try {
    return Reader(stages_dir).Manifest().value("fingerprint", "");
  } catch (const InputError&) {
    return "";
  }
}

}  // namespace ccgs::stages

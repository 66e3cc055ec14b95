#include "framework/pipeline/scene_config.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include "framework/core/check.h"
#include "framework/core/spelling.h"
#include "framework/io/input_file.h"
#include "framework/io/limits.h"
#include "framework/pipeline/presets.h"

namespace ccgs::pipeline {
namespace fs = std::filesystem;
namespace {

// Walks the YAML tree with the key path in hand, so every message says exactly where it is.
class ConfigReader {
 public:
  explicit ConfigReader(fs::path source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& key, const std::string& problem) const {
    std::ostringstream message;
    message << source_.string();
    if (node.IsDefined() && node.Mark().line >= 0) message << ":" << node.Mark().line + 1;
    message << ": " << (key.empty() ? "" : "'" + key + "' ") << problem;
    throw InputError(message.str());
  }

  void ExpectMap(const YAML::Node& node, const std::string& key, const std::set<std::string>& allowed) const {
    if (!node.IsMap()) Fail(node, key, "must be a mapping of keys to values");
    for (const auto& item : node) {
      const std::string name = item.first.Scalar();
      if (!allowed.count(name)) {
        std::string expected;
        for (const auto& a : allowed) expected += (expected.empty() ? "" : ", ") + a;
        Fail(item.first, Join(key, name),
             "is not a known key (expected one of: " + expected + ")" +
                 core::DidYouMean(name, std::vector<std::string>(allowed.begin(), allowed.end())));
      }
    }
  }

  std::string String(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) Fail(node, key, "must be a single value");
    return node.Scalar();
  }

  int Int(const YAML::Node& node, const std::string& key, int lo, int hi) const {
    const std::string raw = String(node, key);
    std::size_t used = 0;
    long value = 0;
    try {
      value = std::stol(raw, &used);
    } catch (...) {
      used = 0;
    }
    if (used == 0 || used != raw.size()) Fail(node, key, "must be an integer, got '" + raw + "'");
    if (value < lo || value > hi) {
      Fail(node, key, "must be between " + std::to_string(lo) + " and " + std::to_string(hi) + ", got " + raw);
    }
    return static_cast<int>(value);
  }

  bool Bool(const YAML::Node& node, const std::string& key) const {
    const std::string raw = String(node, key);
    if (raw == "true" || raw == "yes" || raw == "on") return true;
    if (raw == "false" || raw == "no" || raw == "off") return false;
    Fail(node, key, "must be true or false, got '" + raw + "'");
  }

  StageConfig Stage(const YAML::Node& node, const std::string& key) const {
    // Only the segmenter's masks can be of the images as stored.
    if (key == "segmenter") {
      ExpectMap(node, key, {"plugin", "options", "isolate", "undistort_masks"});
    } else {
      ExpectMap(node, key, {"plugin", "options", "isolate"});
    }
    StageConfig stage;
    if (!node["plugin"]) Fail(node, key, "needs a 'plugin' id");
    stage.plugin = String(node["plugin"], Join(key, "plugin"));
    stage.line = node["plugin"].Mark().line + 1;
    if (const YAML::Node isolate = node["isolate"]) stage.isolate = Bool(isolate, Join(key, "isolate"));
    if (key == "segmenter" && node["undistort_masks"]) {
      stage.undistort_masks = Bool(node["undistort_masks"], Join(key, "undistort_masks"));
    }
    if (const YAML::Node options = node["options"]) {
      if (options.IsNull()) return stage;
      if (!options.IsMap()) Fail(options, Join(key, "options"), "must be a mapping of option names to values");
      for (const auto& item : options) {
        const std::string name = item.first.Scalar();
        stage.options[name] = ScalarOrList(item.second, Join(Join(key, "options"), name));
        stage.option_lines[name] = item.first.Mark().line + 1;
      }
    }
    return stage;
  }

  // Option values stay text (the plugin's table types them); a list keeps its elements apart.
  plugin::OptionValue ScalarOrList(const YAML::Node& node, const std::string& key) const {
    if (node.IsScalar()) return node.Scalar();
    if (node.IsSequence()) {
      std::vector<std::string> elements;
      for (const auto& element : node) elements.push_back(String(element, key));
      return plugin::OptionValue::List(std::move(elements));
    }
    Fail(node, key, "must be a value or a list of values");
  }

  static std::string Join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

 private:
  fs::path source_;
};

// YAML readers disagree on which of two equal keys wins (yaml-cpp keeps the first and drops the
// other before a node tree exists), so repeated keys are found in the parser's event stream and
// are an error naming both lines.
//
// The same pass bounds what the text can make the tree grow to, before the tree is built: the
// nesting depth, and the size of the config with every alias expanded (an alias copies its
// anchor's nodes, so a few lines can stand for gigabytes). An alias as a key is refused: after
// expansion it could repeat a key no duplicate check saw.
class DuplicateKeyFinder : public YAML::EventHandler {
 public:
  explicit DuplicateKeyFinder(fs::path source) : source_(std::move(source)) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    Value(mark, "", false);
    Leaf(mark, anchor, 1);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    Value(mark, "", true);
    const auto it = anchor_bytes_.find(anchor);
    Grow(mark, it == anchor_bytes_.end() ? 1 : it->second);
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor, const std::string& value) override {
    Value(mark, value, false);
    Leaf(mark, anchor, value.size() + 1);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    Value(mark, "", false);
    Open(mark, anchor).is_map = false;
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor, YAML::EmitterStyle::value) override {
    Value(mark, "", false);
    Open(mark, anchor).is_map = true;
  }
  void OnMapEnd() override { Close(); }

 private:
  struct Frame {
    bool is_map = false;
    bool expecting_key = true;
    std::string key;                        // the key whose value comes next
    std::map<std::string, int> first_line;  // keys seen, with the line of the first
    YAML::anchor_t anchor = YAML::NullAnchor;
    std::uint64_t bytes_at_start = 0;       // expanded_ when the node began
  };

  Frame& Open(const YAML::Mark& mark, YAML::anchor_t anchor) {
    const std::uint64_t depth_limit = io::Limits().max_config_depth;
    if (frames_.size() + 1 > depth_limit) {
      throw InputError(source_.string() + ":" + std::to_string(mark.line + 1) + ": maps and lists are nested more than " +
                       std::to_string(depth_limit) + " deep, above the limit (raise it with CCGS_MAX_CONFIG_DEPTH)");
    }
    Grow(mark, 1);
    Frame& frame = frames_.emplace_back();
    frame.anchor = anchor;
    frame.bytes_at_start = expanded_ - 1;
    return frame;
  }
  void Close() {
    const Frame frame = std::move(frames_.back());
    frames_.pop_back();
    if (frame.anchor != YAML::NullAnchor) anchor_bytes_[frame.anchor] = expanded_ - frame.bytes_at_start;
  }
  void Leaf(const YAML::Mark& mark, YAML::anchor_t anchor, std::uint64_t bytes) {
    Grow(mark, bytes);
    if (anchor != YAML::NullAnchor) anchor_bytes_[anchor] = bytes;
  }
  // The tree's size so far, counting each node and scalar byte, aliases expanded.
  void Grow(const YAML::Mark& mark, std::uint64_t bytes) {
    expanded_ += bytes;
    const std::uint64_t limit = io::Limits().max_config_bytes;
    if (expanded_ > limit) {
      throw InputError(source_.string() + ":" + std::to_string(mark.line + 1) +
                       ": the config with its aliases expanded is larger than " + std::to_string(limit) +
                       " bytes, above the limit (raise it with CCGS_MAX_CONFIG_BYTES)");
    }
  }

  // A node starts: in a map it is a key or a value, alternately.
  void Value(const YAML::Mark& mark, const std::string& scalar, bool alias) {
    if (frames_.empty() || !frames_.back().is_map) return;
    Frame& frame = frames_.back();
    if (!frame.expecting_key) {
      frame.expecting_key = true;
      return;
    }
    if (alias) {
      throw InputError(source_.string() + ":" + std::to_string(mark.line + 1) +
                       ": an alias (*name) as a key is not supported in a config; write the key itself");
    }
    frame.expecting_key = false;
    frame.key = scalar;
    const int line = mark.line + 1;
    const auto [it, inserted] = frame.first_line.emplace(scalar, line);
    if (inserted) return;
    std::string path;
    for (std::size_t i = 0; i + 1 < frames_.size(); ++i) {
      if (frames_[i].is_map) path += frames_[i].key + ".";
    }
    throw InputError(source_.string() + ":" + std::to_string(line) + ": '" + path + scalar +
                     "' is given twice, on lines " + std::to_string(it->second) + " and " + std::to_string(line) +
                     "; keep one");
  }

  fs::path source_;
  std::vector<Frame> frames_;
  std::map<YAML::anchor_t, std::uint64_t> anchor_bytes_;  // expanded size of each anchored node
  std::uint64_t expanded_ = 0;
};

std::string Resolve(const fs::path& base, const std::string& path) {
  if (path.empty()) return path;
  const fs::path p(path);
  return (p.is_absolute() ? p : base / p).lexically_normal().string();
}

}  // namespace

SceneConfig ParseSceneConfig(const std::string& text, const fs::path& source, const fs::path& base_dir,
                             std::optional<Preset> preset_override) {
  ConfigReader reader(source);
  YAML::Node root;
  bool another_document = false;
  try {
    std::istringstream stream(text);
    YAML::Parser parser(stream);
    DuplicateKeyFinder finder(source);
    // The first document only, as YAML::Load reads (yaml-cpp 0.7 can report "another document"
    // forever on some malformed input, which a loop over documents turned into a hang).
    parser.HandleNextDocument(finder);
    // One document: a second one ('---') would be ignored without a word.
    DuplicateKeyFinder second(source);
    another_document = parser.HandleNextDocument(second);
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source.string() + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) throw InputError(source.string() + ": the config is empty");
  if (another_document) {
    throw InputError(source.string() + ": holds more than one YAML document ('---'); a config is one document");
  }
  reader.ExpectMap(root, "",
                   {"preset", "dataset", "output", "field", "segmenter", "pointmap", "associator", "optimizer", "export", "up", "clean"});
  SceneConfig config;
  config.source = source;
  if (const YAML::Node preset = root["preset"]) {
    try {
      config.preset = ParsePreset(reader.String(preset, "preset"));
    } catch (const std::invalid_argument& e) {
      reader.Fail(preset, "preset", e.what());
    }
  }

  const YAML::Node dataset = root["dataset"];
  if (!dataset) reader.Fail(root, "dataset", "is required (the folder of the input sequence)");
  if (dataset.IsScalar()) {
    config.dataset.path = Resolve(base_dir, dataset.Scalar());
  } else {
    reader.ExpectMap(dataset, "dataset", {"path", "stride", "max_frames", "width", "height", "test_every",
                                              "instance_ground_truth"});
    if (!dataset["path"]) reader.Fail(dataset, "dataset.path", "is required");
    config.dataset.path = Resolve(base_dir, reader.String(dataset["path"], "dataset.path"));
    if (dataset["stride"]) config.dataset.stride = reader.Int(dataset["stride"], "dataset.stride", 1, 1 << 20);
    if (dataset["max_frames"])
      config.dataset.max_frames = reader.Int(dataset["max_frames"], "dataset.max_frames", 0, 1 << 24);
    if (dataset["width"]) config.dataset.width = reader.Int(dataset["width"], "dataset.width", 0, 1 << 15);
    if (dataset["height"]) config.dataset.height = reader.Int(dataset["height"], "dataset.height", 0, 1 << 15);
    if (dataset["test_every"])
      config.dataset.test_every = reader.Int(dataset["test_every"], "dataset.test_every", 0, 1 << 20);
    if (dataset["instance_ground_truth"]) {
      config.dataset.instance_ground_truth =
          Resolve(base_dir, reader.String(dataset["instance_ground_truth"], "dataset.instance_ground_truth"));
    }
  }
  if (!root["output"]) reader.Fail(root, "output", "is required (the folder outputs are written to)");
  config.output = Resolve(base_dir, reader.String(root["output"], "output"));

  if (const YAML::Node field = root["field"]) {
    config.field = Resolve(base_dir, reader.String(field, "field"));
    config.field_line = field.Mark().line + 1;
    if (config.field.empty()) reader.Fail(field, "field", "is empty (a 3DGS PLY file)");
  }

  if (root["segmenter"]) config.segmenter = reader.Stage(root["segmenter"], "segmenter");
  if (root["pointmap"]) config.pointmap = reader.Stage(root["pointmap"], "pointmap");
  if (root["associator"]) config.associator = reader.Stage(root["associator"], "associator");
  if (root["optimizer"]) config.optimizer = reader.Stage(root["optimizer"], "optimizer");
  if (const YAML::Node exports = root["export"]) {
    reader.ExpectMap(exports, "export", {"formats", "per_object"});
    ExportConfig e;
    if (const YAML::Node formats = exports["formats"]) {
      if (formats.IsScalar()) {
        std::stringstream list(formats.Scalar());
        for (std::string f; std::getline(list, f, ',');) e.formats.push_back(f);
      } else if (formats.IsSequence()) {
        for (const auto& f : formats) e.formats.push_back(reader.String(f, "export.formats"));
      } else {
        reader.Fail(formats, "export.formats", "must be a list of format names");
      }
    }
    if (exports["per_object"]) e.per_object = reader.Bool(exports["per_object"], "export.per_object");
    config.exports = e;
  }
  if (const YAML::Node up = root["up"]) {
    const std::string text = reader.String(up, "up");
    if (text != "auto") {
      try {
        config.up = scene::ParseUpAxis(text, "up");
      } catch (const InputError&) {
        reader.Fail(up, "up", "must be +x, -x, +y, -y, +z, -z, three components x,y,z or auto, got '" + text + "'");
      }
    }
  }
  if (root["clean"]) config.clean = reader.Bool(root["clean"], "clean");
  if (preset_override) config.preset = *preset_override;
  ApplyPreset(config.preset, &config);
  config.Check();
  return config;
}

SceneConfig LoadSceneConfig(const fs::path& file, std::optional<Preset> preset) {
  // By stat before opening: a FIFO would block the open, a device would read forever.
  io::CheckRegularFile(file);
  const std::uint64_t bytes = io::RegularFileSize(file);
  io::CheckLimit(file, "the config's size in bytes", bytes, io::Limits().max_config_bytes, "CCGS_MAX_CONFIG_BYTES");
  std::ifstream in(file);
  CCGS_CHECK_INPUT(in, file.string() << ": cannot open the config file");
  std::stringstream text;
  text << in.rdbuf();
  return ParseSceneConfig(text.str(), file, file.parent_path(), preset);
}

void SceneConfig::Check() const {
  const std::string where = source.string() + ": ";
  CCGS_CHECK_INPUT(!dataset.path.empty(), where << "'dataset.path' is empty");
  CCGS_CHECK_INPUT(!output.empty(), where << "'output' is empty");
  CCGS_CHECK_INPUT((dataset.width == 0) == (dataset.height == 0),
                   where << "'dataset.width' and 'dataset.height' must be given together");
  // Every frame is held at this size, with several images per frame: bounded before anything loads.
  const std::uint64_t pixels = std::uint64_t(dataset.width) * std::uint64_t(dataset.height);
  CCGS_CHECK_INPUT(pixels <= io::Limits().max_working_pixels,
                   where << "'dataset.width' x 'dataset.height' is " << dataset.width << "x" << dataset.height << " = "
                         << pixels << " pixels, above the limit of " << io::Limits().max_working_pixels
                         << " (raise it with CCGS_MAX_WORKING_PIXELS)");
  CCGS_CHECK_INPUT(!associator || segmenter,
                   where << "'associator' needs masks: configure a 'segmenter' stage");
  CCGS_CHECK_INPUT(!optimizer || associator,
                   where << "'optimizer' needs consistent masks and a point cloud: configure an 'associator' stage");
  CCGS_CHECK_INPUT(!exports || optimizer, where << "'export' needs a Gaussian field: configure an 'optimizer' stage");
  if (exports) CCGS_CHECK_INPUT(!exports->formats.empty(), where << "'export.formats' is empty");
  for (const auto* stage : {&segmenter, &pointmap, &associator, &optimizer}) {
    if (*stage) CCGS_CHECK_INPUT(!(*stage)->plugin.empty(), where << "a stage has an empty 'plugin' id");
  }
}

}  // namespace ccgs::pipeline

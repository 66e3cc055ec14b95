// The bad-input catalogue: every case builds a bad file or command line in its own folder, runs
// the `ccgs` tool there as a user would, and checks the exit code and the exact message. The same
// table generates docs/BAD_INPUTS.md, and the test fails when that file differs from what the
// table says, so the documentation cannot drift from the tool. After changing a case, regenerate
// it with
//   CCGS_WRITE_CATALOGUE=docs/BAD_INPUTS.md build/bin/bad_input_catalogue_test
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "framework/io/image_io.h"
#include "framework/synth/generate.h"

namespace fs = std::filesystem;
using namespace ccgs;

namespace {

struct Case {
  std::string group;    // heading in the document
  std::string problem;  // what is wrong, in words
  std::function<void(const fs::path& dir)> setup;
  std::string command;  // arguments to ccgs, run in the case's folder
  int exit_code;
  std::string message;  // the whole of stderr
};

void Text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

void Bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                static_cast<std::streamsize>(bytes.size()));
}

template <typename T>
void Put(std::vector<std::uint8_t>& out, T value) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&value);
  out.insert(out.end(), p, p + sizeof(T));
}

fs::path SharedScene() { return fs::temp_directory_path() / ("ccgs_catalogue_scene_" + std::to_string(::getpid())); }
// A 40x30 colour image, for a frame of the wrong size.
fs::path BigImage() { return SharedScene().string() + "_big.png"; }

// A copy of the small generated room as ./scene (cases that damage it), or a link (cases that only read).
void CopyScene(const fs::path& dir) { fs::copy(SharedScene(), dir / "scene", fs::copy_options::recursive); }
void LinkScene(const fs::path& dir) { fs::create_directory_symlink(SharedScene(), dir / "scene"); }

// An ASCII 3DGS field with two labelled Gaussians; `row2` replaces the second row.
std::string FieldPly(const std::string& label_type = "int", const std::string& row2 = "1 0 0 0 0 0 0 -3 -3 -3 1 0 0 0 2") {
  return "ply\nformat ascii 1.0\nelement vertex 2\n"
         "property float x\nproperty float y\nproperty float z\n"
         "property float f_dc_0\nproperty float f_dc_1\nproperty float f_dc_2\nproperty float opacity\n"
         "property float scale_0\nproperty float scale_1\nproperty float scale_2\n"
         "property float rot_0\nproperty float rot_1\nproperty float rot_2\nproperty float rot_3\n"
         "property " + label_type + " label\nend_header\n"
         "0 0 0 0 0 0 0 -3 -3 -3 1 0 0 0 1\n" + row2 + "\n";
}

// A binary little-endian PLY header with one float property per name and `rows` declared rows.
std::string BinaryHeader(std::uint64_t rows, const std::vector<std::string>& properties) {
  std::string h = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(rows) + "\n";
  for (const auto& p : properties) h += "property float " + p + "\n";
  return h + "end_header\n";
}

std::string Npy(const std::string& shape, std::size_t data_bytes) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': " + shape + ", }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(header.size() & 0xFF);
  out += static_cast<char>(header.size() >> 8);
  return out + header + std::string(data_bytes, '\0');
}

// A scene config running one stage on ./scene.
std::string StageConfig(const std::string& stages) { return "dataset: scene\noutput: out\n" + stages; }

const std::string kMaskStage = "segmenter: {plugin: org.ccgs.segmenter.maskfiles, options: {dir: masks}}\n";
const std::string kPointmapStage = "pointmap: {plugin: org.ccgs.pointmap.files, options: {dir: pm}}\n";

std::vector<std::uint8_t> ColmapCamerasBin(std::uint64_t count, std::uint64_t width) {
  std::vector<std::uint8_t> b;
  Put<std::uint64_t>(b, count);
  Put<std::uint32_t>(b, 1);   // camera id
  Put<std::int32_t>(b, 1);    // PINHOLE
  Put<std::uint64_t>(b, width);
  Put<std::uint64_t>(b, 24);
  for (double v : {30.0, 30.0, 16.0, 12.0}) Put<double>(b, v);
  return b;
}

void ColmapModel(const fs::path& dir, const std::string& images_txt) {
  Text(dir / "colmap" / "sparse" / "0" / "cameras.txt", "1 PINHOLE 32 24 30 30 16 12\n");
  Text(dir / "colmap" / "sparse" / "0" / "images.txt", images_txt);
  fs::create_directories(dir / "colmap" / "images");
}

// A nerfstudio folder: transforms.json with `frames` (JSON text) and images/a.png (a stand-in file:
// the cases fail before any image is decoded).
void NerfstudioModel(const fs::path& dir, const std::string& frames, const std::string& camera_model = "OPENCV") {
  Text(dir / "ns" / "transforms.json", "{\"camera_model\": \"" + camera_model +
                                           "\", \"fl_x\": 30, \"fl_y\": 30, \"cx\": 16, \"cy\": 12, \"w\": 32, "
                                           "\"h\": 24, \"frames\": " + frames + "}\n");
  Text(dir / "ns" / "images" / "a.png", "x");
}
const std::string kIdentityPose = "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]";

std::vector<Case> Cases() {
  const auto none = [](const fs::path&) {};
  std::vector<Case> c;
  // ---- command lines: exit 2, naming the option as typed
  const std::string usage = "Command-line values (exit 2)";
  c.push_back({usage, "image size of zero", none, "generate --out g --size 0x0", 2,
               "error: --size '0x0': expected WxH with both sides between 8 and 8192, e.g. 320x240\n"});
  c.push_back({usage, "image size too large", none, "generate --out g --size 100000x100", 2,
               "error: --size '100000x100': expected WxH with both sides between 8 and 8192, e.g. 320x240\n"});
  c.push_back({usage, "image size not WxH", none, "info scene --size 320", 2,
               "error: --size '320': expected WxH with both sides between 1 and 16384, e.g. 320x240\n"});
  c.push_back({usage, "frame count of zero", none, "generate --out g --frames 0", 2,
               "--frames: Value 0 not in range 1 to 100000\nRun with --help for more information.\n"});
  c.push_back({usage, "a move with a non-number", none, "edit f.ply --out g.ply --move 2:abc", 2,
               "error: --move '2:abc': expected ID:dx,dy,dz with a positive ID and finite numbers (at most 1e30 in size)\n"});
  c.push_back({usage, "a move of object 0", none, "edit f.ply --out g.ply --move 0:1,2,3", 2,
               "error: --move '0:1,2,3': expected ID:dx,dy,dz with a positive ID and finite numbers (at most 1e30 in size)\n"});
  c.push_back({usage, "a move by NaN", none, "edit f.ply --out g.ply --move 1:nan,0,0", 2,
               "error: --move '1:nan,0,0': expected ID:dx,dy,dz with a positive ID and finite numbers (at most 1e30 in size)\n"});
  c.push_back({usage, "a move beyond a float's range", none, "edit f.ply --out g.ply --move 1:1e39,0,0", 2,
               "error: --move '1:1e39,0,0': expected ID:dx,dy,dz with a positive ID and finite numbers (at most 1e30 in "
               "size)\n"});
  c.push_back({usage, "a move of object '1abc'", none, "edit f.ply --out g.ply --move 1abc:1,0,0", 2,
               "error: --move '1abc:1,0,0': expected ID:dx,dy,dz with a positive ID and finite numbers (at most 1e30 "
               "in size)\n"});
  c.push_back({usage, "a viewer port beyond 65535", none, "view f.ply --port 65536", 2,
               "--port: Value 65536 not in range 0 to 65535\nRun with --help for more information.\n"});
  c.push_back({usage, "a rotation about a zero axis", [](const fs::path& d) { Text(d / "f.ply", FieldPly()); },
               "edit f.ply --out g.ply --rotate 1:0,0,0,90", 2, "error: --rotate 1: the axis is zero\n"});
  c.push_back({usage, "render width beyond the limit", none, "edit f.ply --out g.ply --remove 1 --render r --render-width 100000", 2,
               "--render-width: Value 100000 not in range 16 to 8192\nRun with --help for more information.\n"});
  c.push_back({usage, "an edit with nothing to do", none, "edit f.ply --out g.ply", 2,
               "error: edit: nothing to do (give --clean, --merge, --split, --rename, --remove, --move, --rotate or --extract)\n"});
  c.push_back({usage, "an unknown export format", none, "export f.ply --out e --format glb,nope", 2,
               "error: --format: unknown export format 'nope'; the formats are:"});
  c.push_back({usage, "a point scale of NaN", none, "export f.ply --out e --point-scale nan", 2,
               "--point-scale: expected a finite number above 0, got nan\nRun with --help for more information.\n"});
  c.push_back({usage, "a stride of zero", none, "info scene --stride 0", 2,
               "--stride: Value 0 not in range 1 to 1048576\nRun with --help for more information.\n"});
  c.push_back({usage, "demo iterations below zero", none, "demo --iterations -1", 2,
               "--iterations: Value -1 not in range 0 to 100000000\nRun with --help for more information.\n"});
  c.push_back({usage, "an unknown command", none, "frobnicate", 2,
               "The following argument was not expected: frobnicate\nRun with --help for more information.\n"});

  // ---- scene configs
  const std::string config = "Scene configs (exit 1, file:line)";
  c.push_back({config, "a key given twice", [](const fs::path& d) { Text(d / "s.yaml", "dataset: scene\noutput: a\noutput: b\n"); },
               "run s.yaml", 1, "error: s.yaml:3: 'output' is given twice, on lines 2 and 3; keep one\n"});
  c.push_back({config, "a plugin option given twice",
               [](const fs::path& d) {
                 Text(d / "s.yaml", "dataset: scene\noutput: o\noptimizer:\n  plugin: x\n  options:\n    iterations: 5\n"
                                    "    iterations: 9\n");
               },
               "run s.yaml", 1,
               "error: s.yaml:7: 'optimizer.options.iterations' is given twice, on lines 6 and 7; keep one\n"});
  c.push_back({config, "an unknown key", [](const fs::path& d) { Text(d / "s.yaml", "dataset: {path: scene, strid: 2}\noutput: o\n"); },
               "run s.yaml", 1,
               "error: s.yaml:1: 'dataset.strid' is not a known key (expected one of: height, instance_ground_truth, "
               "max_frames, path, stride, test_every, width); did you mean 'stride'?\n"});
  c.push_back({config, "an integer too large for its key",
               [](const fs::path& d) { Text(d / "s.yaml", "dataset: {path: scene, stride: 99999999999}\noutput: o\n"); },
               "run s.yaml", 1, "error: s.yaml:1: 'dataset.stride' must be between 1 and 1048576, got 99999999999\n"});
  c.push_back({config, "a non-number", [](const fs::path& d) { Text(d / "s.yaml", "dataset: {path: scene, stride: two}\noutput: o\n"); },
               "run s.yaml", 1, "error: s.yaml:1: 'dataset.stride' must be an integer, got 'two'\n"});
  c.push_back({config, "not YAML", [](const fs::path& d) { Text(d / "s.yaml", "dataset: [unclosed\n"); }, "run s.yaml", 1,
               "error: s.yaml:2: not valid YAML: end of sequence flow not found\n"});
  c.push_back({config, "an empty file", [](const fs::path& d) { Text(d / "s.yaml", ""); }, "run s.yaml", 1,
               "error: s.yaml: the config is empty\n"});
  c.push_back({config, "an unknown export format (found before any stage runs)",
               [](const fs::path& d) {
                 LinkScene(d);
                 Text(d / "s.yaml", StageConfig("segmenter: {plugin: org.ccgs.segmenter.rgbd}\n"
                                                "associator: {plugin: org.ccgs.associator.pointmap}\n"
                                                "pointmap: {plugin: org.ccgs.pointmap.depth}\n"
                                                "optimizer: {plugin: org.ccgs.optimizer.ccgs}\nexport: {formats: [nope]}\n"));
               },
               "run --quiet s.yaml", 1, "error: s.yaml: 'export.formats': unknown export format 'nope'; the formats are:"});
  c.push_back({config, "an export without an optimiser", [](const fs::path& d) { Text(d / "s.yaml", "dataset: scene\noutput: o\nexport: {formats: [ply]}\n"); },
               "run s.yaml", 1, "error: s.yaml: 'export' needs a Gaussian field: configure an 'optimizer' stage\n"});
  c.push_back({config, "a missing dataset", [](const fs::path& d) { Text(d / "s.yaml", "dataset: nowhere\noutput: o\n"); },
               "run --quiet s.yaml", 1, "error: nowhere: dataset folder not found\n"});

  c.push_back({config, "a config that is a FIFO", [](const fs::path& d) { ::mkfifo((d / "s.yaml").c_str(), 0644); },
               "run s.yaml", 1, "error: s.yaml: is a FIFO, not a regular file\n"});
  c.push_back({config, "a device as the config", none, "run /dev/zero", 1,
               "error: /dev/zero: is a character device, not a regular file\n"});
  c.push_back({config, "a config of 2 MiB",
               [](const fs::path& d) { Text(d / "s.yaml", "dataset: scene\noutput: o\n#" + std::string(2 << 20, 'x') + "\n"); },
               "run s.yaml", 1,
               "error: s.yaml: the config's size in bytes is 2097179, above the limit of 1048576 (raise it with "
               "CCGS_MAX_CONFIG_BYTES)\n"});
  c.push_back({config, "an alias list expanding a 200 kB string to 1.4 MB",
               [](const fs::path& d) {
                 Text(d / "s.yaml", "dataset: scene\noutput: o\nsegmenter:\n  plugin: org.ccgs.segmenter.rgbd\n  options:\n"
                                    "    a: &big \"" + std::string(200000, 'x') + "\"\n"
                                    "    b: [*big, *big, *big, *big, *big, *big]\n");
               },
               "run s.yaml", 1,
               "error: s.yaml:7: the config with its aliases expanded is larger than 1048576 bytes, above the limit "
               "(raise it with CCGS_MAX_CONFIG_BYTES)\n"});
  c.push_back({config, "lists nested 1000 deep",
               [](const fs::path& d) {
                 Text(d / "s.yaml", "dataset: scene\noutput: o\nx: " + std::string(1000, '[') + std::string(1000, ']') + "\n");
               },
               "run s.yaml", 1,
               "error: s.yaml:3: maps and lists are nested more than 64 deep, above the limit (raise it with "
               "CCGS_MAX_CONFIG_DEPTH)\n"});
  c.push_back({config, "a second YAML document",
               [](const fs::path& d) { Text(d / "s.yaml", "dataset: scene\noutput: o\n---\noutput: other\n"); }, "run s.yaml", 1,
               "error: s.yaml: holds more than one YAML document ('---'); a config is one document\n"});
  c.push_back({config, "an alias as a key (a duplicate once expanded)",
               [](const fs::path& d) { Text(d / "s.yaml", "dataset: scene\noutput: &o o\n*o : x\n"); }, "run s.yaml", 1,
               "error: s.yaml:3: an alias (*name) as a key is not supported in a config; write the key itself\n"});
  c.push_back({config, "a working resolution of 32768x32768",
               [](const fs::path& d) { Text(d / "s.yaml", "dataset: {path: scene, width: 32768, height: 32768}\noutput: o\n"); },
               "run s.yaml", 1,
               "error: s.yaml: 'dataset.width' x 'dataset.height' is 32768x32768 = 1073741824 pixels, above the limit of "
               "16777216 (raise it with CCGS_MAX_WORKING_PIXELS)\n"});
  c.push_back({config, "a working resolution of 8192x8192",
               [](const fs::path& d) { Text(d / "s.yaml", "dataset: {path: scene, width: 8192, height: 8192}\noutput: o\n"); },
               "run s.yaml", 1,
               "error: s.yaml: 'dataset.width' x 'dataset.height' is 8192x8192 = 67108864 pixels, above the limit of "
               "16777216 (raise it with CCGS_MAX_WORKING_PIXELS)\n"});

  // ---- outputs
  const std::string output = "Output folders (exit 1, nothing replaced)";
  c.push_back({output, "the output folder holds files ccgs did not write",
               [](const fs::path& d) {
                 LinkScene(d);
                 Text(d / "out" / "notes.txt", "mine");
                 Text(d / "s.yaml", StageConfig("segmenter: {plugin: org.ccgs.segmenter.rgbd}\n"));
               },
               "run --quiet s.yaml", 1,
               "error: out: the folder exists, is not empty and was not written by ccgs (it has no .ccgs-output); "
               "choose another output folder or remove it\n"});
  c.push_back({output, "the output is a file",
               [](const fs::path& d) {
                 LinkScene(d);
                 Text(d / "out", "a file");
                 Text(d / "s.yaml", StageConfig("segmenter: {plugin: org.ccgs.segmenter.rgbd}\n"));
               },
               "run --quiet s.yaml", 1, "error: out: exists and is not a folder; choose another output folder\n"});

  // ---- outputs that would replace inputs: refused before any work, nothing changed
  const std::string apart = "Outputs that would replace inputs (exit 1, nothing changed)";
  // A dataset that `ccgs generate` wrote before datasets had their own marker: it carries the
  // result marker, so only the input check stands between a run and the dataset.
  const auto generated_scene = [](const fs::path& d) {
    CopyScene(d);
    Text(d / "scene" / ".ccgs-output", "written by ccgs generate\n");
  };
  const std::string rgbd = "segmenter: {plugin: org.ccgs.segmenter.rgbd}\n";
  c.push_back({apart, "a run's output that is its dataset",
               [=](const fs::path& d) {
                 generated_scene(d);
                 Text(d / "s.yaml", "dataset: scene\noutput: scene\n" + rgbd);
               },
               "run --quiet s.yaml", 1,
               "error: scene: the output folder is the dataset (scene); choose another output folder\n"});
  c.push_back({apart, "a run's output that is its dataset through a symbolic link",
               [=](const fs::path& d) {
                 generated_scene(d);
                 fs::create_directory_symlink("scene", d / "link");
                 Text(d / "s.yaml", "dataset: scene\noutput: link\n" + rgbd);
               },
               "run --quiet s.yaml", 1,
               "error: link: the output folder is the dataset (scene); choose another output folder\n"});
  c.push_back({apart, "a run's output inside its dataset",
               [=](const fs::path& d) {
                 generated_scene(d);
                 Text(d / "s.yaml", "dataset: scene\noutput: scene/result\n" + rgbd);
               },
               "run --quiet s.yaml", 1,
               "error: scene/result: the output folder lies inside the dataset (scene); choose another output "
               "folder\n"});
  c.push_back({apart, "a run's output holding its dataset",
               [=](const fs::path& d) {
                 fs::create_directories(d / "work");
                 fs::copy(SharedScene(), d / "work" / "scene", fs::copy_options::recursive);
                 Text(d / "work" / ".ccgs-output", "written by ccgs run\n");
                 Text(d / "s.yaml", "dataset: work/scene\noutput: work\n" + rgbd);
               },
               "run --quiet s.yaml", 1,
               "error: work: the output folder holds the dataset (work/scene), which writing it would replace; "
               "choose another output folder\n"});
  c.push_back({apart, "a run's output holding its config",
               [=](const fs::path& d) {
                 LinkScene(d);
                 Text(d / "s.yaml", "dataset: scene\noutput: .\n" + rgbd);
               },
               "run --quiet s.yaml", 1,
               "error: .: the output folder holds the config (s.yaml), which writing it would replace; choose "
               "another output folder\n"});
  c.push_back({apart, "a run's output that is its mask folder",
               [](const fs::path& d) {
                 LinkScene(d);
                 Text(d / "masks" / ".ccgs-output", "written by ccgs run\n");
                 Text(d / "masks" / "rgb_0" / "metadata.csv", "id,area\n0,10\n");
                 Text(d / "s.yaml", "dataset: scene\noutput: masks\n" + kMaskStage);
               },
               "run --quiet s.yaml", 1,
               "error: masks: the output folder is the segmenter option 'dir' (masks); choose another output "
               "folder\n"});
  c.push_back({apart, "a run's output inside its pointmap folder",
               [](const fs::path& d) {
                 LinkScene(d);
                 Text(d / "pm" / "rgb_0.npy", Npy("(24, 32, 3)", 24 * 32 * 3 * 4));
                 Text(d / "s.yaml", "dataset: scene\noutput: pm/out\n" + kPointmapStage);
               },
               "run --quiet s.yaml", 1,
               "error: pm/out: the output folder lies inside the pointmap option 'dir' (pm); choose another "
               "output folder\n"});
  c.push_back({apart, "a run's output that is a dataset ccgs generated",
               [=](const fs::path& d) {
                 LinkScene(d);
                 Text(d / "other" / ".ccgs-dataset", "written by ccgs generate\n");
                 Text(d / "other" / "rgb" / "rgb_0.png", "frame");
                 Text(d / "s.yaml", "dataset: scene\noutput: other\n" + rgbd);
               },
               "run --quiet s.yaml", 1,
               "error: other: the folder is a dataset written by ccgs generate, not a result a run may replace; "
               "choose another output folder\n"});
  c.push_back({apart, "a dataset generated over a run's result",
               [](const fs::path& d) {
                 Text(d / "out" / ".ccgs-output", "written by ccgs run\n");
                 Text(d / "out" / "field.ply", "field");
               },
               "generate --out out --frames 2 --size 32x24", 1,
               "error: out: the folder holds a result ccgs wrote, not a dataset generate may replace; choose "
               "another output folder\n"});
  const auto result_folder = [](const fs::path& d) {
    Text(d / "out" / ".ccgs-output", "written by ccgs run\n");
    Text(d / "out" / "field.ply", FieldPly());
    Text(d / "out" / "report.html", "<html></html>");
  };
  c.push_back({apart, "an export over the run folder holding its field", result_folder, "export out/field.ply --out out", 1,
               "error: out: the output folder holds the field (out/field.ply), which writing it would replace; "
               "choose another output folder\n"});
  c.push_back({apart, "an export over the run folder through a symbolic link",
               [=](const fs::path& d) {
                 result_folder(d);
                 fs::create_directory_symlink("out", d / "link");
               },
               "export out/field.ply --out link", 1,
               "error: link: the output folder holds the field (out/field.ply), which writing it would replace; "
               "choose another output folder\n"});
  c.push_back({apart, "an export whose output is the field", [](const fs::path& d) { Text(d / "f.ply", FieldPly()); },
               "export f.ply --out f.ply", 1,
               "error: f.ply: the output folder is the field (f.ply); choose another output folder\n"});
  const auto field_and_sidecar = [](const fs::path& d) {
    Text(d / "f.ply", FieldPly());
    Text(d / "f.field.json", R"({"format": "ccgs-field", "version": 1, "identity_dim": 0, "class_names": {"1": "chair"}})");
  };
  c.push_back({apart, "an edit written over its input", field_and_sidecar, "edit f.ply --out f.ply --remove 1", 1,
               "error: f.ply: the output is the field (f.ply); choose another output\n"});
  c.push_back({apart, "an edit written over its input's sidecar", field_and_sidecar,
               "edit f.ply --out f.field.json --remove 1", 1,
               "error: f.field.json: the output is the field's sidecar (f.field.json); choose another output\n"});
  c.push_back({apart, "an edit whose sidecar would replace the input",
               [](const fs::path& d) { Text(d / "f.field.json", FieldPly()); },
               "edit f.field.json --out f.ply --remove 1", 1,
               "error: f.field.json: the output's sidecar is the field (f.field.json); choose another output\n"});
  c.push_back({apart, "an edit written over a hard link to its input",
               [=](const fs::path& d) {
                 field_and_sidecar(d);
                 fs::create_hard_link(d / "f.ply", d / "h.ply");
               },
               "edit f.ply --out h.ply --remove 1", 1,
               "error: h.ply: the output is the field (f.ply); choose another output\n"});
  c.push_back({apart, "an edit whose render replaces its input",
               [](const fs::path& d) { Text(d / "r" / "before.png", FieldPly()); },
               "edit r/before.png --out g.ply --remove 1 --render r", 1,
               "error: r/before.png: the render is the field (r/before.png); choose another render\n"});
  c.push_back({apart, "an edit output name with a newline", field_and_sidecar, "edit f.ply --out 'new\nname.ply' --remove 1", 1,
               "error: new\\x0aname.ply: the output name has a control character (a newline, tab or escape); choose "
               "a plain name\n"});
  c.push_back({apart, "an edit output name with a newline and a tab (naming another file)",
               [=](const fs::path& d) {
                 field_and_sidecar(d);
                 Text(d / "keep.ply", "keep");
               },
               "edit f.ply --out 'x\nremove\tkeep.ply' --remove 1", 1,
               "error: x\\x0aremove\\x09keep.ply: the output name has a control character (a newline, tab or "
               "escape); choose a plain name\n"});
  c.push_back({apart, "an output name that is not UTF-8",
               [](const fs::path& d) {
                 LinkScene(d);
                 Text(d / "s.yaml", std::string("dataset: scene\noutput: out") + '\xff' +
                                        "\nsegmenter: {plugin: org.ccgs.segmenter.rgbd}\n");
               },
               "run --quiet s.yaml", 1,
               "error: out\\xff: the output folder name is not valid UTF-8; choose another name\n"});
  c.push_back({apart, "a viewer save file that is the field viewed", field_and_sidecar, "view f.ply --save f.ply --port 0", 1,
               "error: f.ply: the save file is the field (f.ply); choose another save file\n"});
  c.push_back({apart, "an ablation whose rows would lie inside its dataset",
               [=](const fs::path& d) {
                 generated_scene(d);
                 Text(d / "s.yaml", "dataset: scene\noutput: scene\nsegmenter: {plugin: org.ccgs.segmenter.rgbd}\n"
                                    "associator: {plugin: org.ccgs.associator.pointmap}\n"
                                        "pointmap: {plugin: org.ccgs.pointmap.depth}\n"
                                        "optimizer: {plugin: org.ccgs.optimizer.ccgs}\n");
               },
               "ablate --quiet s.yaml", 1,
               "error: scene/ablate: the output folder lies inside the dataset (scene); choose another output "
               "folder\n"});

  // ---- plugins
  const std::string plugins = "Plugins (named when they fail)";
  c.push_back({plugins, "a segmenter that dereferences null on frame 2",
               [](const fs::path& d) {
                 LinkScene(d);
                 fs::create_directory_symlink(CCGS_TEST_CRASHING_PLUGINS, d / "plugins");
                 Text(d / "s.yaml", StageConfig("segmenter: {plugin: org.ccgs.test.crashing}\n"));
               },
               "--plugin-dir plugins run --quiet s.yaml", 139,
               "error: segment stage (org.ccgs.test.crashing) crashed (SIGSEGV) on frame 2 (rgb_2)\n"});
  // Isolated, the crash ends only the stage's own process (which still prints its line): the run
  // fails as for any stage error, the previous result stays as it was and no staging is left.
  c.push_back({plugins, "a segmenter that dereferences null on frame 2, isolated (`isolate: true`)",
               [](const fs::path& d) {
                 LinkScene(d);
                 fs::create_directory_symlink(CCGS_TEST_CRASHING_PLUGINS, d / "plugins");
                 Text(d / "out" / ".ccgs-output", "written by ccgs run\n");
                 Text(d / "out" / "field.ply", FieldPly());
                 Text(d / "s.yaml", StageConfig("segmenter: {plugin: org.ccgs.test.crashing, isolate: true}\n"));
               },
               "--plugin-dir plugins run --quiet s.yaml", 1,
               "error: segment stage (org.ccgs.test.crashing) crashed (SIGSEGV) on frame 2 (rgb_2)\n"
               "error: segment stage (org.ccgs.test.crashing) crashed (SIGSEGV) in its isolated process\n"});
  c.push_back({plugins, "a misspelt plugin option",
               [](const fs::path& d) {
                 LinkScene(d);
                 Text(d / "s.yaml", StageConfig("segmenter: {plugin: org.ccgs.segmenter.maskfiles, options: {dri: masks}}\n"));
               },
               "run --quiet s.yaml", 1,
               "error: s.yaml:3: 'segmenter.options.dri' is not an option of org.ccgs.segmenter.maskfiles (its options: "
               "dir); did you mean 'dir'? (plugin org.ccgs.segmenter.maskfiles)\n"
               "s.yaml:3: 'segmenter.options.dir' is required: folder holding <frame>/metadata.csv folders or <frame>.png "
               "id images (plugin org.ccgs.segmenter.maskfiles)\n"});

  // ---- dataset folders
  const std::string dataset = "Dataset folders (exit 1, naming the file)";
  c.push_back({dataset, "a frame that is a folder", [](const fs::path& d) { CopyScene(d); fs::remove(d / "scene/rgb/rgb_3.png"); fs::create_directory(d / "scene/rgb/rgb_3.png"); },
               "info scene", 1, "error: scene/rgb/rgb_3.png: is a folder, not a regular file\n"});
  c.push_back({dataset, "a frame that is a FIFO", [](const fs::path& d) { CopyScene(d); fs::remove(d / "scene/rgb/rgb_3.png"); ::mkfifo((d / "scene/rgb/rgb_3.png").c_str(), 0644); },
               "info scene", 1, "error: scene/rgb/rgb_3.png: is a FIFO, not a regular file\n"});
  c.push_back({dataset, "a frame linked to /dev/null", [](const fs::path& d) { CopyScene(d); fs::remove(d / "scene/rgb/rgb_3.png"); fs::create_symlink("/dev/null", d / "scene/rgb/rgb_3.png"); },
               "info scene", 1, "error: scene/rgb/rgb_3.png: is a character device, not a regular file\n"});
  c.push_back({dataset, "a dangling link as a frame", [](const fs::path& d) { CopyScene(d); fs::remove(d / "scene/rgb/rgb_3.png"); fs::create_symlink("gone.png", d / "scene/rgb/rgb_3.png"); },
               "info scene", 1, "error: scene/rgb/rgb_3.png: is a dangling symbolic link, not a regular file\n"});
  c.push_back({dataset, "a frame number beyond 64 bits", [](const fs::path& d) { CopyScene(d); fs::copy(d / "scene/rgb/rgb_3.png", d / "scene/rgb/rgb_123456789012345678901.png"); },
               "info scene", 1, "error: scene/rgb/rgb_123456789012345678901.png: frame number 123456789012345678901 is too large\n"});
  c.push_back({dataset, "two files for one frame (rgb_1.png and rgb_01.png)",
               [](const fs::path& d) { CopyScene(d); fs::copy(d / "scene/rgb/rgb_1.png", d / "scene/rgb/rgb_01.png"); },
               "info scene", 1, "error: scene/rgb/rgb_01.png and rgb_1.png are both frame 1; keep one\n"});
  const auto pose_line = [](const std::string& line) {
    return [line](const fs::path& d) {
      CopyScene(d);
      std::ifstream in(d / "scene/traj_w_c.txt");
      std::string text, l;
      int n = 0;
      while (std::getline(in, l)) text += (n++ == 1 ? line : l) + "\n";
      in.close();
      Text(d / "scene/traj_w_c.txt", text);
    };
  };
  c.push_back({dataset, "a pose that mirrors (determinant -1)", pose_line("-1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"), "info scene", 1,
               "error: scene/traj_w_c.txt: line 2: the pose's rotation part has determinant -1 (a reflection, not a rotation; it must be +1)\n"});
  c.push_back({dataset, "a pose that is not a rotation", pose_line("2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"), "info scene", 1,
               "error: scene/traj_w_c.txt: line 2: the pose's rotation part is not orthonormal\n"});
  c.push_back({dataset, "a pose with NaN", pose_line("nan 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"), "info scene", 1,
               "error: scene/traj_w_c.txt: line 2: pose has non-finite values\n"});
  c.push_back({dataset, "a pose with 15 numbers", pose_line("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0"), "info scene", 1,
               "error: scene/traj_w_c.txt: line 2: expected 16 values (a 4x4 matrix), found 15\n"});
  c.push_back({dataset, "a truncated frame (found by --check)",
               [](const fs::path& d) { CopyScene(d); fs::resize_file(d / "scene/rgb/rgb_4.png", 100); },
               "info scene --check", 1, "error: scene/rgb/rgb_4.png: truncated PNG (no IEND chunk at the end)\n"});
  c.push_back({dataset, "a frame in a format not read (DICOM bytes that abort OpenCV's DICOM reader)",
               [](const fs::path& d) {
                 CopyScene(d);
                 Text(d / "scene/rgb/rgb_3.png", std::string(120, 'c') + std::string("\x89PNG\r\n\x1a\nDICMND\x1a", 16));
               },
               "info scene --check", 1,
               "error: scene/rgb/rgb_3.png: not an image of a format read here (PNG, JPEG, TIFF, BMP, WebP or PNM)\n"});
  c.push_back({dataset, "an empty frame file (found by --check)",
               [](const fs::path& d) { CopyScene(d); fs::resize_file(d / "scene/depth/depth_2.png", 0); },
               "info scene --check", 1, "error: scene/depth/depth_2.png: depth file is empty\n"});
  c.push_back({dataset, "a frame of another size (found by --check)",
               [](const fs::path& d) { CopyScene(d); fs::copy(BigImage(), d / "scene/rgb/rgb_5.png", fs::copy_options::overwrite_existing); },
               "info scene --check", 1, "error: scene/rgb/rgb_5.png: colour image is 40x30 but its camera says 32x24\n"});
  c.push_back({dataset, "an 8-bit depth image (a visualisation, not metric depth)",
               [](const fs::path& d) {
                 CopyScene(d);
                 sdk::ImageRgb8 grey(32, 24, 1);
                 std::fill(grey.pixels.begin(), grey.pixels.end(), std::uint8_t{120});
                 io::WriteImagePng(d / "scene/depth/depth_2.png", grey);
               },
               "info scene --check", 1,
               "error: scene/depth/depth_2.png: depth image is 8-bit; depth must be a 16-bit PNG of 1 mm per unit "
               "(8 bits end at 0.255 m)\n"});
  c.push_back({dataset, "frames of 1x1 pixels",
               [](const fs::path& d) {
                 CopyScene(d);
                 io::WriteImagePng(d / "scene/rgb/rgb_0.png", sdk::ImageRgb8(1, 1, 3));
               },
               "info scene", 1, "error: scene/rgb/rgb_0.png: the frames are 1x1 pixels; a frame must be at least 2x2\n"});
  c.push_back({dataset, "a working size of 1x1 pixels",
               [](const fs::path& d) {
                 LinkScene(d);
                 Text(d / "s.yaml", "dataset: {path: scene, width: 1, height: 1}\noutput: out\n");
               },
               "run --quiet s.yaml", 1, "error: dataset working size 1x1 is below the smallest frame of 2x2 pixels\n"});
  c.push_back({dataset, "depth that is 0 (no reading) everywhere",
               [](const fs::path& d) {
                 CopyScene(d);
                 for (int i = 0; i < 6; ++i) {
                   io::WriteDepthPng(d / ("scene/depth/depth_" + std::to_string(i) + ".png"), sdk::DepthImage(32, 24, 1));
                 }
                 Text(d / "s.yaml", StageConfig("pointmap: {plugin: org.ccgs.pointmap.depth}\n"));
               },
               "run --quiet s.yaml", 1,
               "error: pointmap stage (org.ccgs.pointmap.depth) found no valid 3D point in any of the 6 frames: every "
               "depth reading is missing or out of range (check the dataset's depth images and depth scale)\n"});
  c.push_back({dataset, "a COLMAP camera with focal length 0",
               [](const fs::path& d) {
                 ColmapModel(d, "1 1 0 0 0 0 0 0 1 a.png\n\n");
                 Text(d / "colmap/sparse/0/cameras.txt", "1 PINHOLE 32 24 0 30 16 12\n");
                 io::WriteImagePng(d / "colmap/images/a.png", sdk::ImageRgb8(32, 24, 3));
               },
               "info colmap", 1,
               "error: colmap/sparse/0/cameras.txt: the camera of frame 'a' has fx 0, fy 30, cx 15.5, cy 11.5 (focal "
               "lengths must be positive and finite)\n"});
  c.push_back({dataset, "an image header declaring 100000x100000 pixels",
               [](const fs::path& d) {
                 CopyScene(d);
                 std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 13, 'I', 'H', 'D', 'R',
                                                  0, 1, 0x86, 0xA0, 0, 1, 0x86, 0xA0, 8, 2, 0, 0, 0, 0, 0, 0, 0,
                                                  0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
                 Bytes(d / "scene/rgb/rgb_1.png", png);
               },
               "info scene --check", 1,
               "error: scene/rgb/rgb_1.png: the image size 100000x100000 in pixels is 10000000000, above the limit of "
               "268435456 (raise it with CCGS_MAX_IMAGE_PIXELS)\n"});
  c.push_back({dataset, "a folder of no known layout", [](const fs::path& d) { fs::create_directories(d / "empty"); }, "info empty", 1,
               "error: empty: no known dataset layout found (expected Replica rgb/ + traj_w_c.txt, ScanNet color/ + "
               "pose/ + intrinsic/, a COLMAP sparse/0/ model with images/, or a nerfstudio transforms.json)\n"});
  c.push_back({dataset, "COLMAP cameras.bin with width 2^63",
               [](const fs::path& d) {
                 ColmapModel(d, "");
                 fs::remove(d / "colmap/sparse/0/cameras.txt");
                 Bytes(d / "colmap/sparse/0/cameras.bin", ColmapCamerasBin(1, std::uint64_t{1} << 63));
               },
               "info colmap", 1, "error: colmap/sparse/0/cameras.bin (camera 1): image size 9223372036854775808x24 is too large\n"});
  c.push_back({dataset, "COLMAP cameras.bin declaring 2^40 cameras",
               [](const fs::path& d) {
                 ColmapModel(d, "");
                 fs::remove(d / "colmap/sparse/0/cameras.txt");
                 Bytes(d / "colmap/sparse/0/cameras.bin", ColmapCamerasBin(std::uint64_t{1} << 40, 32));
               },
               "info colmap", 1,
               "error: colmap/sparse/0/cameras.bin: truncated: the camera count needs 1099511627776 × 48 bytes, but only 56 "
               "bytes follow\n"});
  c.push_back({dataset, "COLMAP images.bin declaring 2^61 2D points",
               [](const fs::path& d) {
                 ColmapModel(d, "");
                 fs::remove(d / "colmap/sparse/0/images.txt");
                 std::vector<std::uint8_t> b;
                 Put<std::uint64_t>(b, 1);
                 Put<std::uint32_t>(b, 1);
                 for (double v : {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0}) Put<double>(b, v);
                 Put<std::uint32_t>(b, 1);
                 for (char ch : std::string("a.png")) b.push_back(static_cast<std::uint8_t>(ch));
                 b.push_back(0);
                 Put<std::uint64_t>(b, std::uint64_t{1} << 61);
                 Bytes(d / "colmap/sparse/0/images.bin", b);
               },
               "info colmap", 1,
               "error: colmap/sparse/0/images.bin: truncated: the 2D point count of image 'a.png' needs 2305843009213693952 "
               "× 24 bytes, but only 0 bytes follow\n"});
  c.push_back({dataset, "a COLMAP image name leaving images/",
               [](const fs::path& d) { ColmapModel(d, "1 1 0 0 0 0 0 0 1 ../../etc/passwd\n\n"); }, "info colmap", 1,
               "error: colmap/sparse/0/images.txt: image name '../../etc/passwd' leaves the images folder\n"});
  c.push_back({dataset, "a COLMAP camera with a fisheye model",
               [](const fs::path& d) {
                 ColmapModel(d, "1 1 0 0 0 0 0 0 1 a.png\n\n");
                 Text(d / "colmap/sparse/0/cameras.txt", "1 PINHOLE 32 24 30 30 16 12\n3 OPENCV_FISHEYE 32 24 30 30 16 12 0 0 0 0\n");
                 Text(d / "colmap/images/a.png", "x");
               },
               "info colmap", 1,
               "error: colmap/sparse/0/cameras.txt: camera 3 uses the OPENCV_FISHEYE model, a fisheye model, which ccgs "
               "does not undistort; supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV "
               "(undistort the images first, e.g. colmap image_undistorter)\n"});
  c.push_back({dataset, "a COLMAP camera with fewer distortion parameters than its model has",
               [](const fs::path& d) {
                 ColmapModel(d, "1 1 0 0 0 0 0 0 1 a.png\n\n");
                 Text(d / "colmap/sparse/0/cameras.txt", "1 OPENCV 32 24 30 30 16 12 -0.1 0.01 0\n");
                 Text(d / "colmap/images/a.png", "x");
               },
               "info colmap", 1, "error: colmap/sparse/0/cameras.txt: camera 1 (OPENCV) needs 8 parameters, has 7\n"});
  c.push_back({dataset, "a nerfstudio frame whose image does not exist",
               [](const fs::path& d) {
                 NerfstudioModel(d, "[{\"file_path\": \"images/a.png\", \"transform_matrix\": " + kIdentityPose +
                                        "}, {\"file_path\": \"images/b\", \"transform_matrix\": " + kIdentityPose + "}]");
               },
               "info ns", 1,
               "error: ns/transforms.json: frames[1] ('images/b'): file_path 'images/b': ns/images/b not found (also "
               "tried .png, .jpg, .jpeg)\n"});
  c.push_back({dataset, "a nerfstudio transforms.json that is not JSON",
               [](const fs::path& d) { NerfstudioModel(d, "[{\"file_path\": \"images/a.png\",]"); }, "info ns", 1,
               "error: ns/transforms.json: not valid JSON: [json.exception.parse_error.101] parse error at line 1, column "
               "130: syntax error while parsing object key - unexpected ']'; expected string literal\n"});
  c.push_back({dataset, "a nerfstudio frame without transform_matrix",
               [](const fs::path& d) { NerfstudioModel(d, "[{\"file_path\": \"images/a.png\"}]"); }, "info ns", 1,
               "error: ns/transforms.json: frames[0] ('images/a.png') has no transform_matrix\n"});
  c.push_back({dataset, "a nerfstudio frame whose transform_matrix is not rigid",
               [](const fs::path& d) {
                 NerfstudioModel(d, "[{\"file_path\": \"images/a.png\", \"transform_matrix\": "
                                    "[[2,0,0,0],[0,2,0,0],[0,0,2,0],[0,0,0,1]]}]");
               },
               "info ns", 1,
               "error: ns/transforms.json: frames[0] ('images/a.png'): transform_matrix: the pose's rotation part is not "
               "orthonormal\n"});
  c.push_back({dataset, "a nerfstudio transform_matrix holding null (what JavaScript's JSON.stringify writes for NaN)",
               [](const fs::path& d) {
                 NerfstudioModel(d, "[{\"file_path\": \"images/a.png\", \"transform_matrix\": "
                                    "[[1,0,0,null],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]");
               },
               "info ns", 1,
               "error: ns/transforms.json: frames[0] ('images/a.png'): transform_matrix: row 0 column 3 is not a number\n"});
  c.push_back({dataset, "a nerfstudio transform_matrix holding NaN (as Python's json writes it)",
               [](const fs::path& d) {
                 NerfstudioModel(d, "[{\"file_path\": \"images/a.png\", \"transform_matrix\": "
                                    "[[1,0,0,NaN],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]");
               },
               "info ns", 1,
               "error: ns/transforms.json: not valid JSON: [json.exception.parse_error.101] parse error at line 1, column "
               "159: syntax error while parsing value - invalid literal; last read: '0,N' (NaN and Infinity, as Python "
               "writes them, are not JSON numbers: a frame with a non-finite pose must be left out)\n"});
  c.push_back({dataset, "a nerfstudio fisheye camera",
               [](const fs::path& d) {
                 NerfstudioModel(d, "[{\"file_path\": \"images/a.png\", \"transform_matrix\": " + kIdentityPose + "}]",
                                 "OPENCV_FISHEYE");
               },
               "info ns", 1,
               "error: ns/transforms.json: camera_model OPENCV_FISHEYE is a fisheye model, which ccgs does not undistort; "
               "supported: OPENCV, PINHOLE, SIMPLE_PINHOLE\n"});

  // ---- field and point cloud files
  const std::string field = "Field and point cloud PLY files (exit 1, naming the file)";
  c.push_back({field, "2^31 vertices declared", [](const fs::path& d) { Text(d / "f.ply", BinaryHeader(std::uint64_t{1} << 31, {"x", "y", "z"})); },
               "export f.ply --out e", 1,
               "error: f.ply: the row count of element 'vertex' is 2147483648, above the limit of 268435456 (raise it "
               "with CCGS_MAX_TABLE_ROWS)\n"});
  c.push_back({field, "10M vertices declared in 97 kB",
               [](const fs::path& d) { Text(d / "f.ply", BinaryHeader(10000000, {"x", "y", "z", "label"}) + std::string(97000, '\0')); },
               "export f.ply --out e", 1,
               "error: f.ply: truncated PLY data: element 'vertex' declares 10000000 rows (at least 16 bytes each), but "
               "only 97000 bytes follow the header\n"});
  c.push_back({field, "a property given twice", [](const fs::path& d) { Text(d / "f.ply", BinaryHeader(1, {"x", "y", "x"})); },
               "export f.ply --out e", 1, "error: f.ply: line 6: property 'x' appears twice in element 'vertex'\n"});
  c.push_back({field, "binary data after the last row",
               [](const fs::path& d) { Text(d / "f.ply", BinaryHeader(1, {"x", "y", "z", "label"}) + std::string(16 + 5, '\0')); },
               "export f.ply --out e", 1, "error: f.ply: 5 bytes of unexpected data after the last element's rows\n"});
  c.push_back({field, "text after the last row", [](const fs::path& d) { Text(d / "f.ply", FieldPly() + "7 7 7\n"); },
               "export f.ply --out e", 1, "error: f.ply: unexpected data after the last element's rows\n"});
  c.push_back({field, "a float label of 2.7", [](const fs::path& d) { Text(d / "f.ply", FieldPly("float", "1 0 0 0 0 0 0 -3 -3 -3 1 0 0 0 2.7")); },
               "export f.ply --out e", 1, "error: f.ply: element 'vertex': property 'label' row 1: 2.7 is not an integer that fits int\n"});
  c.push_back({field, "a float label of NaN", [](const fs::path& d) { Text(d / "f.ply", FieldPly("float", "1 0 0 0 0 0 0 -3 -3 -3 1 0 0 0 nan")); },
               "export f.ply --out e", 1, "error: f.ply: element 'vertex': property 'label' row 1: nan is not an integer that fits int\n"});
  c.push_back({field, "a float label of 1e20", [](const fs::path& d) { Text(d / "f.ply", FieldPly("float", "1 0 0 0 0 0 0 -3 -3 -3 1 0 0 0 1e20")); },
               "export f.ply --out e", 1, "error: f.ply: element 'vertex': property 'label' row 1: 1e+20 is not an integer that fits int\n"});
  c.push_back({field, "an int label written as 2.5 in text", [](const fs::path& d) { Text(d / "f.ply", FieldPly("int", "1 0 0 0 0 0 0 -3 -3 -3 1 0 0 0 2.5")); },
               "export f.ply --out e", 1, "error: f.ply: row 1 of element 'vertex': 2.5 is not a valid int for property 'label'\n"});
  c.push_back({field, "a NaN position", [](const fs::path& d) { Text(d / "f.ply", FieldPly("int", "nan 0 0 0 0 0 0 -3 -3 -3 1 0 0 0 2")); },
               "export f.ply --out e", 1,
               "error: f.ply: 1 of 2 Gaussians have a NaN or infinite parameter (first in row 1); pass --drop-non-finite to "
               "leave them out\n"});
  c.push_back({field, "an infinite scale", [](const fs::path& d) { Text(d / "f.ply", FieldPly("int", "1 0 0 0 0 0 0 inf -3 -3 1 0 0 0 2")); },
               "export f.ply --out e", 1,
               "error: f.ply: 1 of 2 Gaussians have a NaN or infinite parameter (first in row 1); pass --drop-non-finite to "
               "leave them out\n"});
  c.push_back({field, "a scale whose exp overflows", [](const fs::path& d) { Text(d / "f.ply", FieldPly("int", "1 0 0 0 0 0 0 100 -3 -3 1 0 0 0 2")); },
               "export f.ply --out e", 1,
               "error: f.ply: 1 of 2 Gaussians have a NaN or infinite parameter (first in row 1); pass --drop-non-finite to "
               "leave them out\n"});
  c.push_back({field, "a NaN point in a labelled point cloud",
               [](const fs::path& d) {
                 Text(d / "c.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                                   "property float z\nproperty int label\nend_header\n0 0 0 1\n0 nan 0 1\n");
               },
               "export c.ply --out e", 1,
               "error: c.ply: 1 of 2 points have a NaN or infinite coordinate (first in row 1); pass --drop-non-finite to "
               "leave them out\n"});
  c.push_back({field, "not a PLY file", [](const fs::path& d) { Text(d / "f.ply", "hello\n"); }, "export f.ply --out e", 1,
               "error: f.ply: not a PLY file (first line is not 'ply')\n"});
  c.push_back({field, "a PLY that is a folder", [](const fs::path& d) { fs::create_directories(d / "f.ply"); }, "export f.ply --out e", 1,
               "error: f.ply: is a folder, not a regular file\n"});
  c.push_back({field, "a sidecar naming class id 'x'",
               [](const fs::path& d) {
                 Text(d / "f.ply", FieldPly());
                 Text(d / "f.field.json", R"({"format": "ccgs-field", "version": 1, "identity_dim": 0, "class_names": {"x": "chair"}})");
               },
               "export f.ply --out e", 1, "error: f.field.json: 'class_names' key 'x' is not an object id\n"});
  c.push_back({field, "a sidecar that is not JSON",
               [](const fs::path& d) {
                 Text(d / "f.ply", FieldPly());
                 Text(d / "f.field.json", "{not json");
               },
               "export f.ply --out e", 1,
               "error: f.field.json: parse error at line 1, column 3: syntax error while parsing object key - invalid "
               "literal; last read: '{no'; expected string literal\n"});

  c.push_back({field, "identity columns with a gap (obj_dc_0, obj_dc_2)",
               [](const fs::path& d) {
                 std::string ply = FieldPly();
                 ply.replace(ply.find("end_header"), 10, "property float obj_dc_0\nproperty float obj_dc_2\nend_header");
                 ply.replace(ply.find(" 1\n"), 3, " 1 0 0\n");
                 ply.replace(ply.rfind(" 2\n"), 3, " 2 0 0\n");
                 Text(d / "f.ply", ply);
               },
               "export f.ply --out e", 1,
               "error: f.ply: column 'obj_dc_2' follows a gap ('obj_dc_1' is missing); the obj_dc_* columns are "
               "numbered 0, 1, 2, … without a gap\n"});
  c.push_back({field, "a sidecar written for another version of the PLY",
               [](const fs::path& d) {
                 Text(d / "f.ply", FieldPly());
                 Text(d / "f.field.json", R"({"format": "ccgs-field", "version": 1, "identity_dim": 0, )"
                                          R"("ply": {"bytes": 12, "checksum": "0123456789abcdef"}})");
               },
               "export f.ply --out e", 1,
               "error: f.field.json: was written for another version of f.ply (its recorded size and checksum differ); "
               "restore the pair the two were written as, or remove the sidecar\n"});

  // ---- pointmap files
  const std::string npy = "Pointmap .npy files (exit 1, naming the file)";
  const auto pointmap = [](const std::string& content) {
    return [content](const fs::path& d) {
      LinkScene(d);
      Text(d / "pm" / "rgb_0.npy", content);
      Text(d / "s.yaml", StageConfig(kPointmapStage));
    };
  };
  c.push_back({npy, "shape (4294967296, 4294967296, 3)", pointmap(Npy("(4294967296, 4294967296, 3)", 12)), "run --quiet s.yaml", 1,
               "error: pointmap stage (org.ccgs.pointmap.files) failed: pm/rgb_0.npy: shape (4294967296, 4294967296, 3) "
               "declares more elements than fit in 64 bits\n"});
  c.push_back({npy, "shape (100000, 100000, 3) in a small file", pointmap(Npy("(100000, 100000, 3)", 12)), "run --quiet s.yaml", 1,
               "error: pointmap stage (org.ccgs.pointmap.files) failed: pm/rgb_0.npy: truncated: shape (100000, 100000, 3) "
               "needs 30000000000 × 4 bytes, but only 12 bytes follow\n"});
  c.push_back({npy, "a negative dimension", pointmap(Npy("(-2, 3, 3)", 12)), "run --quiet s.yaml", 1,
               "error: pointmap stage (org.ccgs.pointmap.files) failed: pm/rgb_0.npy: bad dimension '-2' in shape (-2, 3, 3)\n"});
  c.push_back({npy, "7 bytes after the array", pointmap(Npy("(24, 32, 3)", 24 * 32 * 3 * 4 + 7)), "run --quiet s.yaml", 1,
               "error: pointmap stage (org.ccgs.pointmap.files) failed: pm/rgb_0.npy: 7 bytes of unexpected data after the "
               "array (shape (24, 32, 3) needs 9216)\n"});
  c.push_back({npy, "not an npy file", pointmap("hello"), "run --quiet s.yaml", 1,
               "error: pointmap stage (org.ccgs.pointmap.files) failed: pm/rgb_0.npy: not an npy file (bad magic)\n"});
  c.push_back({npy, "the wrong shape", pointmap(Npy("(4, 3)", 48)), "run --quiet s.yaml", 1,
               "error: pointmap stage (org.ccgs.pointmap.files) failed: pm/rgb_0.npy: expected shape (H, W, 3), got 2 "
               "dimensions\n"});

  // ---- segmenter mask folders
  const std::string masks = "Mask folders (exit 1, naming the file)";
  const auto sam = [](const std::string& csv) {
    return [csv](const fs::path& d) {
      LinkScene(d);
      Text(d / "masks" / "rgb_0" / "metadata.csv", csv);
      Text(d / "s.yaml", StageConfig(kMaskStage));
    };
  };
  c.push_back({masks, "a SAM mask id that leaves the folder", sam("id,area\n../../x,10\n"), "run --quiet s.yaml", 1,
               "error: segment stage (org.ccgs.segmenter.maskfiles) failed: masks/rgb_0/metadata.csv: row 2: mask id "
               "'../../x' is not a file name in the mask folder (no '/', '\\' or '..')\n"});
  c.push_back({masks, "a SAM area that is not a number", sam("id,area\n0,big\n"), "run --quiet s.yaml", 1,
               "error: segment stage (org.ccgs.segmenter.maskfiles) failed: masks/rgb_0/metadata.csv: row 2: area 'big' is "
               "not a finite number\n"});
  std::string many = "id,area\n";
  for (int i = 0; i < 5000; ++i) many += std::to_string(i) + ",1\n";
  c.push_back({masks, "5000 SAM masks for one frame", sam(many), "run --quiet s.yaml", 1,
               "error: segment stage (org.ccgs.segmenter.maskfiles) failed: masks/rgb_0/metadata.csv: the mask count is "
               "1537, above the limit of 1536 (raise it with CCGS_MAX_MASKS_PER_FRAME)\n"});
  c.push_back({masks, "an id image with 5000 ids",
               [](const fs::path& d) {
                 LinkScene(d);
                 sdk::LabelImage ids(100, 50, 1);
                 for (std::size_t p = 0; p < ids.pixels.size(); ++p) ids.pixels[p] = static_cast<sdk::label_t>(p + 1);
                 fs::create_directories(d / "masks");
                 io::WriteLabelPng(d / "masks" / "rgb_0.png", ids);
                 Text(d / "s.yaml", StageConfig(kMaskStage));
               },
               "run --quiet s.yaml", 1,
               "error: segment stage (org.ccgs.segmenter.maskfiles) failed: masks/rgb_0.png: the number of mask ids is "
               "5000, above the limit of 1536 (raise it with CCGS_MAX_MASKS_PER_FRAME)\n"});
  // ---- existing fields given to ccgs segment
  const std::string existing = "Existing fields (ccgs segment)";
  c.push_back({existing, "a PLY without the 3DGS columns",
               [](const fs::path& d) {
                 LinkScene(d);
                 Text(d / "f.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                   "property float z\nend_header\n0 0 0\n");
               },
               "segment --quiet f.ply --dataset scene --segmenter rgbd --out o", 1,
               "error: f.ply: column 'f_dc_0' is missing, not a 3DGS splat PLY\n"});
  // Two Gaussians a kilometre away from the room the cameras look at.
  const auto far_field = [](const fs::path& d) {
    LinkScene(d);
    std::string text = FieldPly("int", "1000 1000 1001 0 0 0 0 -3 -3 -3 1 0 0 0 2");
    const std::string near_row = "\n0 0 0 0 0 0 0 -3 -3 -3 1 0 0 0 1\n";
    text.replace(text.find(near_row), near_row.size(), "\n1000 1000 1000 0 0 0 0 -3 -3 -3 1 0 0 0 1\n");
    Text(d / "f.ply", text);
  };
  c.push_back({existing, "a field no camera sees, pointmaps from the field", far_field,
               "segment --quiet f.ply --dataset scene --segmenter noisy_gt --segmenter-option gt_dir=scene --pointmap "
               "field --out o",
               1,
               "error: pointmap stage (org.ccgs.pointmap.field_depth) failed: f.ply: no camera of the 6 frames sees the "
               "field (every rendered depth is empty): the field and the dataset's poses are not in the same frame\n"});
  c.push_back({existing, "a field no camera sees, pointmaps from depth", far_field,
               "segment --quiet f.ply --dataset scene --segmenter noisy_gt --segmenter-option gt_dir=scene --out o", 1,
               "error: optimise stage (org.ccgs.optimizer.lift) failed: f.ply: none of its 2 Gaussians is seen by any of "
               "the 6 training cameras (all behind or outside every view): the field and the dataset's poses are not in "
               "the same frame\n"});
  return c;
}

// Every file, folder and link under `dir` (through linked folders, so a linked shared scene counts)
// with its content, to show that a refused command changed nothing.
std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, fs::directory_options::follow_directory_symlink, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const fs::path& p = it->path();
    const std::string name = p.lexically_relative(dir).string();
    if (name == "err.txt") continue;
    const fs::file_status link = fs::symlink_status(p, ec);
    if (fs::is_symlink(link)) {
      files[name] = "link to " + fs::read_symlink(p, ec).string();
    } else if (fs::is_regular_file(link)) {
      std::ifstream in(p, std::ios::binary);
      files[name] = std::string(std::istreambuf_iterator<char>(in), {});
    } else {
      files[name] = fs::is_directory(link) ? "folder" : "special";
    }
  }
  return files;
}

struct Outcome {
  int exit_code = -1;
  std::string err;
};

Outcome RunIn(const fs::path& dir, const std::string& arguments) {
  const std::string command = "cd '" + dir.string() + "' && " + CCGS_TOOL + " " + arguments + " >/dev/null 2>err.txt";
  const int status = std::system(command.c_str());
  Outcome o;
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(dir / "err.txt");
  o.err.assign(std::istreambuf_iterator<char>(in), {});
  return o;
}

std::string Markdown(const std::vector<Case>& cases) {
  std::ostringstream md;
  md << "# Bad inputs and what ccgs says\n\n"
     << "Every row is a case of `tests/catalogue/bad_input_catalogue_test.cc`, which builds the bad file or\n"
     << "command line, runs `ccgs` on it and checks the exit code and the message; the test also checks that\n"
     << "this file is what its table generates. Regenerate it after changing a case with\n\n"
     << "    CCGS_WRITE_CATALOGUE=docs/BAD_INPUTS.md build/bin/bad_input_catalogue_test\n\n"
     << "Exit codes: 1 for a bad file or value found at run time, 2 for command-line misuse, 130 for Ctrl-C,\n"
     << "128 + the signal's number for a plugin that crashes (139 for SIGSEGV), 1 for one that crashes in its\n"
     << "isolated process (`isolate: true`, the first line then being the child's). A refused command changes\n"
     << "nothing: the test compares every file of the case's folder (and the dataset it links) before and after.\n"
     << "A message ending in `…` continues with a list (of formats, for instance). " << cases.size() << " cases.\n";
  std::string group;
  for (const Case& c : cases) {
    if (c.group != group) {
      group = c.group;
      md << "\n## " << group << "\n\n| problem | command | exit | message |\n|---|---|---|---|\n";
    }
    std::string message = c.message;
    while (!message.empty() && message.back() == '\n') message.pop_back();
    if (c.message.back() != '\n') message += " …";
    std::string cell;
    for (char ch : message) {
      if (ch == '\n') cell += "<br>";
      else if (ch == '|') cell += "\\|";
      else cell += ch;
    }
    std::string command;
    for (char ch : c.command) {
      if (ch == '\n') command += "\\n";
      else if (ch == '\t') command += "\\t";
      else if (ch == '|') command += "\\|";
      else command += ch;
    }
    md << "| " << c.problem << " | `ccgs " << command << "` | " << c.exit_code << " | `" << cell << "` |\n";
  }
  return md.str();
}

class BadInputCatalogue : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(SharedScene());
    synth::GenerateOptions options;
    options.frames = 6;
    options.width = 32;
    options.height = 24;
    options.gt_point_density = 50;
    synth::GenerateRoom(options, SharedScene().string());
    // An image of another size, for the size-mismatch case.
    synth::GenerateOptions big = options;
    big.frames = 1;
    big.width = 40;
    big.height = 30;
    const fs::path other = SharedScene().string() + "_big";
    synth::GenerateRoom(big, other.string());
    fs::copy(other / "rgb" / "rgb_0.png", BigImage(), fs::copy_options::overwrite_existing);
    fs::remove_all(other);
  }
  static void TearDownTestSuite() {
    fs::remove_all(SharedScene());
    fs::remove(BigImage());
  }
};

TEST_F(BadInputCatalogue, EveryCaseGivesItsExitCodeAndMessage) {
  const std::vector<Case> cases = Cases();
  EXPECT_GE(cases.size(), 60u);
  const fs::path root = fs::temp_directory_path() / ("ccgs_catalogue_" + std::to_string(::getpid()));
  fs::remove_all(root);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const fs::path dir = root / std::to_string(i);
    fs::create_directories(dir);
    c.setup(dir);
    const auto before = Snapshot(dir);
    const Outcome o = RunIn(dir, c.command);
    EXPECT_EQ(o.exit_code, c.exit_code) << c.problem << ": ccgs " << c.command << "\n" << o.err;
    // A message given without its final newline is a prefix (the rest is a list).
    if (!c.message.empty() && c.message.back() != '\n') {
      EXPECT_EQ(o.err.substr(0, c.message.size()), c.message) << c.problem << ": ccgs " << c.command;
    } else {
      EXPECT_EQ(o.err, c.message) << c.problem << ": ccgs " << c.command;
    }
    // Nothing changed: a refused command leaves every file it was given (and everything beside
    // them) as it was, and writes no output.
    const auto after = Snapshot(dir);
    for (const auto& [name, content] : before) {
      const auto it = after.find(name);
      EXPECT_TRUE(it != after.end() && it->second == content) << c.problem << ": " << name << " was changed or removed";
    }
    for (const auto& [name, content] : after) {
      EXPECT_TRUE(before.count(name)) << c.problem << ": " << name << " was written";
    }
    // Nothing half-written: no output folder or staging folder is left by a failed command.
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      EXPECT_EQ(name.find(".staging-"), std::string::npos) << c.problem << ": left " << name;
    }
  }
  fs::remove_all(root);
}

TEST_F(BadInputCatalogue, TheDocumentIsWhatTheTableGenerates) {
  const std::string generated = Markdown(Cases());
  if (const char* out = std::getenv("CCGS_WRITE_CATALOGUE")) {
    std::ofstream(out) << generated;
    GTEST_SKIP() << "wrote " << out;
  }
  std::ifstream in(CCGS_CATALOGUE_DOC);
  const std::string committed(std::istreambuf_iterator<char>(in), {});
  EXPECT_EQ(committed, generated) << CCGS_CATALOGUE_DOC
                                  << " is out of date; regenerate it with CCGS_WRITE_CATALOGUE=" << CCGS_CATALOGUE_DOC
                                  << " " << ::testing::internal::GetArgvs()[0];
}

}  // namespace

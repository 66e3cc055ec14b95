#include "framework/cli/object_edits.h"

#include <limits>

#include "framework/cli/arguments.h"
#include "framework/core/check.h"

namespace ccgs::cli {
namespace {

sdk::label_t ParseId(const std::string& text, const std::string& option, const std::string& spec) {
  std::size_t used = 0;
  long id = -1;
  try {
    id = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || id <= 0 || id > std::numeric_limits<sdk::label_t>::max()) {
    throw UsageError(option + " '" + spec + "': '" + text + "' is not a positive object id");
  }
  return static_cast<sdk::label_t>(id);
}

std::pair<sdk::label_t, sdk::label_t> ParseMerge(const std::string& spec) {
  const auto comma = spec.find(',');
  if (comma == std::string::npos) throw UsageError("--merge '" + spec + "': expected A,B (two object ids)");
  const sdk::label_t a = ParseId(spec.substr(0, comma), "--merge", spec), b = ParseId(spec.substr(comma + 1), "--merge", spec);
  if (a == b) throw UsageError("--merge '" + spec + "': an object cannot be merged with itself");
  return {a, b};
}

std::pair<sdk::label_t, std::string> ParseRename(const std::string& spec) {
  const auto colon = spec.find(':');
  if (colon == std::string::npos) throw UsageError("--rename '" + spec + "': expected ID:NAME");
  const sdk::label_t id = ParseId(spec.substr(0, colon), "--rename", spec);
  const std::string name = spec.substr(colon + 1);
  try {
    scene::CheckObjectName(id, name);
  } catch (const InputError& e) {
    throw UsageError("--rename '" + spec + "': " + e.what());
  }
  return {id, name};
}

}  // namespace

void ObjectEditArgs::Check() const {
  for (const auto& spec : merge) ParseMerge(spec);
  for (const auto& spec : rename) ParseRename(spec);
  if (!(split_radius >= 0)) throw UsageError("--split-radius must be >= 0");
}

void AddObjectEditOptions(CLI::App& command, ObjectEditArgs& args) {
  command.add_flag("--clean", args.clean,
                   "Relabel each object's stray clusters (small and far from its main body) to the object around "
                   "them, or unlabelled; prints how many Gaussians moved per object");
  command.add_option("--merge", args.merge, "Merge object B into object A: A,B (repeatable)");
  command.add_option("--split", args.split,
                     "Split an object into its spatial clusters: the largest keeps the id, the others get new ids (repeatable)");
  command.add_option("--split-radius", args.split_radius,
                     "Linking radius of --split's clusters (field units; 0: 3x the field's spacing)")
      ->capture_default_str();
  command.add_option("--rename", args.rename, "Name an object: ID:NAME (repeatable); exports carry the name");
}

void ApplyObjectEdits(scene::SceneGraph& graph, const ObjectEditArgs& args, nlohmann::json& done) {
  if (args.clean) {
    const scene::CleanSummary summary = graph.CleanObjects();
    nlohmann::json objects = nlohmann::json::array();
    for (const auto& o : summary.objects) {
      if (o.moved == 0) continue;
      nlohmann::json to = nlohmann::json::object();
      for (const auto& [label, count] : o.moved_to) to[label == sdk::kNoObject ? "unlabelled" : std::to_string(label)] = count;
      objects.push_back({{"id", o.id}, {"gaussians", o.gaussians}, {"clusters", o.clusters}, {"moved", o.moved}, {"to", to}});
    }
    done.push_back({{"edit", "clean"}, {"moved", summary.moved}, {"radius", summary.radius},
                    {"min_distance", summary.min_distance}, {"objects", objects}});
  }
  for (const auto& spec : args.merge) {
    const auto [kept, absorbed] = ParseMerge(spec);
    const std::size_t moved = graph.MergeObjects(kept, absorbed);
    done.push_back({{"edit", "merge"}, {"id", kept}, {"merged", absorbed}, {"gaussians", moved}});
  }
  for (const sdk::label_t id : args.split) {
    const std::vector<sdk::label_t> created = graph.SplitObject(id, args.split_radius);
    nlohmann::json parts = nlohmann::json::array();
    for (const sdk::label_t part : created) parts.push_back({{"id", part}, {"gaussians", graph.Object(part).count()}});
    done.push_back({{"edit", "split"}, {"id", id}, {"kept", graph.Object(id).count()}, {"new", parts}});
  }
  for (const auto& spec : args.rename) {
    const auto [id, name] = ParseRename(spec);
    graph.RenameObject(id, name);
    done.push_back({{"edit", "rename"}, {"id", id}, {"name", name}});
  }
}

}  // namespace ccgs::cli

// The synthetic scene model: objects as triangle meshes with an id, a class name and a procedural
// solid texture, in a z-up world (metres). Built either as the built-in room (BuildRoomScene) or
// from any mesh file assimp reads, one object per mesh node (LoadMeshScene). Standard library only;
// ray casting lives in raycaster.h.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::synth {

// A solid (3D, UV-free) texture: a pattern mixing two colours, plus fine value noise so that every
// surface has photometric detail to fit.
struct Material {
  enum class Pattern { kPlain, kChecker, kStripes, kNoise, kWood, kDots };
  Pattern pattern = Pattern::kNoise;
  std::array<float, 3> base = {0.6f, 0.6f, 0.6f};   // linear-ish RGB in [0, 1]
  std::array<float, 3> accent = {0.3f, 0.3f, 0.3f};
  float scale = 0.2f;       // pattern period, metres
  float noise = 0.08f;      // amplitude of the fine noise
  std::uint32_t seed = 1;   // noise lattice seed
};

struct SceneObject {
  sdk::label_t id = sdk::kNoObject;
  std::string class_name;
  Material material;
  std::vector<float> vertices;         // [V * 3] world positions
  std::vector<std::uint32_t> triangles;  // [T * 3] vertex indices, counter-clockwise seen from outside
  bool structure = false;              // floor, wall or ceiling (not a "thing")
};

struct Scene {
  std::vector<SceneObject> objects;  // ids are 1..N in order
  std::array<float, 3> bounds_min = {0, 0, 0}, bounds_max = {0, 0, 0};
  std::array<float, 3> light = {0, 0, 2.5f};  // point light position for shading
  bool camera_inside = true;  // the built-in room: the camera moves inside; a mesh: it orbits outside

  void UpdateBounds();
};

// The built-in room (6 x 5 x 2.8 m): floor, ceiling and four walls, and 14 objects — a table with a
// mug on it, two identical chairs side by side, a thin floor lamp, a poster on a wall, a cabinet
// with a crate touching it, a sofa, a bookshelf, a ball, a plant, a bin and a rug. The seed moves
// the furniture a little and varies colours and texture phases; the same seed gives the same room.
Scene BuildRoomScene(std::uint64_t seed);

// Any mesh scene assimp can read; one object per node that holds meshes (class name = node name,
// colour = the first mesh's diffuse colour). `y_up` converts a +Y-up file (glTF, most OBJ/FBX)
// to the z-up world. Throws ccgs::InputError naming the file when it cannot be read or is empty.
Scene LoadMeshScene(const std::string& path, std::uint64_t seed, bool y_up = true);

// Colour of an object's surface at a world point (before shading), each channel in [0, 1].
std::array<float, 3> SurfaceColour(const Material& material, const float point[3]);

}  // namespace ccgs::synth

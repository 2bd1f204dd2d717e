// The JSON scene file: strict, typed reading with a JSON pointer in every error.
#include "gimbal/io/scene_file.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>

#include "gimbal/core/error.hpp"
#include "gimbal/io/image.hpp"
#include "gimbal/io/load_scene.hpp"

namespace gimbal {
namespace {

using nlohmann::json;
using Ptr = json::json_pointer;

constexpr size_t kMaxFileBytes = size_t{64} << 20;
constexpr int kMaxNesting = 8;
thread_local int gNesting = 0;  // scene files that include scene files: bounded, no cycles

class Parser {
 public:
  Parser(std::string name, std::string baseDir)
      : name_(std::move(name)), baseDir_(std::move(baseDir)) {}

  Scene Parse(const json& root) {
    const Ptr top;
    CheckObject(root, top, {"ambient", "materials", "objects", "lights", "cameras"});
    if (root.contains("ambient")) scene_.ambient = Color(root["ambient"], top / "ambient");
    if (root.contains("materials")) {
      const Ptr p = top / "materials";
      for (size_t i = 0; i < Array(root["materials"], p).size(); ++i)
        ReadMaterial(root["materials"][i], p / i);
    }
    if (root.contains("lights")) {
      const Ptr p = top / "lights";
      for (size_t i = 0; i < Array(root["lights"], p).size(); ++i)
        ReadLight(root["lights"][i], p / i);
    }
    if (root.contains("cameras")) {
      const Ptr p = top / "cameras";
      for (size_t i = 0; i < Array(root["cameras"], p).size(); ++i)
        ReadCamera(root["cameras"][i], p / i);
    }
    // After the file's own lights and cameras, so that its first camera is the default view.
    if (root.contains("objects")) {
      const Ptr p = top / "objects";
      for (size_t i = 0; i < Array(root["objects"], p).size(); ++i)
        ReadObject(root["objects"][i], p / i);
    }
    return std::move(scene_);
  }

 private:
  [[noreturn]] void Fail(const Ptr& where, const std::string& what) const {
    throw LoadError(name_, (where.empty() ? std::string("/") : where.to_string()) + ": " + what);
  }

  void CheckObject(const json& j, const Ptr& where,
                   std::initializer_list<const char*> allowed) const {
    if (!j.is_object()) Fail(where, "expected an object");
    for (const auto& [key, value] : j.items()) {
      bool known = false;
      for (const char* a : allowed) known |= key == a;
      if (!known) Fail(where / key, "unknown field");
    }
  }
  const json& Array(const json& j, const Ptr& where) const {
    if (!j.is_array()) Fail(where, "expected an array");
    return j;
  }
  float Number(const json& j, const Ptr& where) const {
    if (!j.is_number()) Fail(where, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v) || std::fabs(v) > 1e30) Fail(where, "number out of range");
    return float(v);
  }
  float Positive(const json& j, const Ptr& where) const {
    const float v = Number(j, where);
    if (!(v > 0.0f)) Fail(where, "expected a positive number");
    return v;
  }
  bool Bool(const json& j, const Ptr& where) const {
    if (!j.is_boolean()) Fail(where, "expected true or false");
    return j.get<bool>();
  }
  std::string String(const json& j, const Ptr& where) const {
    if (!j.is_string()) Fail(where, "expected a string");
    return j.get<std::string>();
  }
  point3 Vec3(const json& j, const Ptr& where) const {
    if (!j.is_array() || j.size() != 3) Fail(where, "expected an array of 3 numbers");
    return {Number(j[0], where / 0), Number(j[1], where / 1), Number(j[2], where / 2)};
  }
  // [r, g, b] or [r, g, b, a]
  color4 Color(const json& j, const Ptr& where) const {
    if (!j.is_array() || (j.size() != 3 && j.size() != 4))
      Fail(where, "expected an array of 3 or 4 numbers");
    return {Number(j[0], where / 0), Number(j[1], where / 1), Number(j[2], where / 2),
            j.size() == 4 ? Number(j[3], where / 3) : 1.0f};
  }
  std::string Resolve(const std::string& path) const {
    if (path.rfind("builtin:", 0) == 0 || std::filesystem::path(path).is_absolute()) return path;
    return (std::filesystem::path(baseDir_) / path).lexically_normal().string();
  }

  void ReadMaterial(const json& j, const Ptr& p) {
    CheckObject(j, p,
                {"name", "diffuse", "ambient", "specular", "emissive", "power", "texture", "mirror",
                 "reflectivity", "transparent", "ior"});
    if (!j.contains("name")) Fail(p, "a material needs a \"name\"");
    Material m;
    m.name = String(j["name"], p / "name");
    if (materialsByName_.count(m.name))
      Fail(p / "name", "duplicate material name \"" + m.name + "\"");
    if (j.contains("diffuse")) m.diffuse = m.ambient = Color(j["diffuse"], p / "diffuse");
    if (j.contains("ambient")) m.ambient = Color(j["ambient"], p / "ambient");
    if (j.contains("specular")) m.specular = Color(j["specular"], p / "specular");
    if (j.contains("emissive")) m.emissive = Color(j["emissive"], p / "emissive");
    if (j.contains("power")) m.power = Number(j["power"], p / "power");
    if (j.contains("mirror")) m.mirror = Bool(j["mirror"], p / "mirror");
    if (j.contains("reflectivity")) m.reflectivity = Number(j["reflectivity"], p / "reflectivity");
    if (j.contains("transparent")) m.transparent = Bool(j["transparent"], p / "transparent");
    if (j.contains("ior")) m.ior = Positive(j["ior"], p / "ior");
    if (j.contains("texture")) {
      const std::string file = Resolve(String(j["texture"], p / "texture"));
      Texture t;
      t.name = file;
      try {
        Image image = ReadImage(file);
        t.levels.push_back({image.width, image.height, std::move(image.pixels)});
      } catch (const LoadError& e) {
        Fail(p / "texture", e.what());
      }
      t.BuildMips();
      m.diffuseTexture = int(scene_.textures.size());
      scene_.textures.push_back(std::move(t));
    }
    materialsByName_[m.name] = int(scene_.materials.size());
    scene_.materials.push_back(std::move(m));
  }

  void ReadObject(const json& j, const Ptr& p) {
    CheckObject(j, p, {"scene", "material", "translate", "rotate", "scale"});
    if (!j.contains("scene"))
      Fail(p, "an object needs a \"scene\" (a mesh file, level or builtin:NAME)");
    const std::string spec = Resolve(String(j["scene"], p / "scene"));
    matrix4 world;
    if (j.contains("scale")) {
      const json& s = j["scale"];
      world = s.is_number() ? matrix4::Scale(Positive(s, p / "scale"))
                            : matrix4::Scale(Vec3(s, p / "scale"));
    }
    if (j.contains("rotate")) {
      // Degrees, applied roll (z), then pitch (x), then yaw (y): matrix4::YawPitchRollZXY.
      const point3 r = Vec3(j["rotate"], p / "rotate");
      world *= matrix4::YawPitchRollZXY(DegToRad(r.x), DegToRad(r.y), DegToRad(r.z));
    }
    if (j.contains("translate"))
      world *= matrix4::Translation(Vec3(j["translate"], p / "translate"));
    int material = -1;
    if (j.contains("material")) {
      const std::string name = String(j["material"], p / "material");
      const auto it = materialsByName_.find(name);
      if (it == materialsByName_.end()) Fail(p / "material", "no material named \"" + name + "\"");
      material = it->second;
    }
    Scene part;
    try {
      part = LoadScene(spec);
    } catch (const LoadError& e) {
      Fail(p / "scene", e.what());
    }
    if (material >= 0) {
      // The override names one of this file's materials, which stay at their indices.
      for (Mesh& m : part.meshes)
        for (MeshRange& r : m.ranges) r.material = -1;
      part.materials.clear();
      part.textures.clear();
    }
    const size_t firstMesh = scene_.meshes.size();
    scene_.Append(std::move(part), world);
    if (material >= 0)
      for (size_t i = firstMesh; i < scene_.meshes.size(); ++i)
        for (MeshRange& r : scene_.meshes[i].ranges) r.material = material;
  }

  void ReadLight(const json& j, const Ptr& p) {
    CheckObject(j, p,
                {"type", "diffuse", "specular", "ambient", "position", "direction", "range",
                 "attenuation", "theta", "phi", "falloff"});
    Light l;
    const std::string type = j.contains("type") ? String(j["type"], p / "type") : "";
    if (type == "directional")
      l.type = LightType::Directional;
    else if (type == "point")
      l.type = LightType::Point;
    else if (type == "spot")
      l.type = LightType::Spot;
    else
      Fail(p / "type", "expected \"directional\", \"point\" or \"spot\"");
    if (j.contains("diffuse")) l.diffuse = l.specular = Color(j["diffuse"], p / "diffuse");
    if (j.contains("specular")) l.specular = Color(j["specular"], p / "specular");
    if (j.contains("ambient")) l.ambient = Color(j["ambient"], p / "ambient");
    if (l.type != LightType::Directional) {
      if (!j.contains("position")) Fail(p, "a " + type + " light needs a \"position\"");
      l.position = Vec3(j["position"], p / "position");
    }
    if (l.type != LightType::Point) {
      if (!j.contains("direction")) Fail(p, "a " + type + " light needs a \"direction\"");
      l.direction = Vec3(j["direction"], p / "direction").Normalized();
      if (!(l.direction.MagSquared() > 0.5f)) Fail(p / "direction", "direction must not be zero");
    }
    if (j.contains("range")) l.range = Positive(j["range"], p / "range");
    if (j.contains("attenuation")) {
      const point3 a = Vec3(j["attenuation"], p / "attenuation");
      if (a.x < 0 || a.y < 0 || a.z < 0 || !(a.x + a.y + a.z > 0))
        Fail(p / "attenuation", "expected three non-negative numbers, not all zero");
      l.attenuation0 = a.x;
      l.attenuation1 = a.y;
      l.attenuation2 = a.z;
    }
    if (j.contains("theta")) l.theta = DegToRad(Number(j["theta"], p / "theta"));
    if (j.contains("phi")) l.phi = DegToRad(Number(j["phi"], p / "phi"));
    if (j.contains("falloff")) l.falloff = Number(j["falloff"], p / "falloff");
    if (l.type == LightType::Spot && !(0.0f <= l.theta && l.theta <= l.phi && l.phi <= kPi))
      Fail(p, "a spot light needs 0 <= theta <= phi <= 180 degrees");
    scene_.lights.push_back(l);
  }

  void ReadCamera(const json& j, const Ptr& p) {
    CheckObject(j, p, {"name", "eye", "target", "up", "fov", "near", "far"});
    Camera c;
    if (j.contains("name")) c.name = String(j["name"], p / "name");
    if (j.contains("eye")) c.eye = Vec3(j["eye"], p / "eye");
    if (j.contains("target")) c.target = Vec3(j["target"], p / "target");
    if (j.contains("up")) c.up = Vec3(j["up"], p / "up");
    if (j.contains("fov")) {
      const float fov = Number(j["fov"], p / "fov");
      if (!(fov > 0.0f && fov < 180.0f)) Fail(p / "fov", "expected degrees in (0, 180)");
      c.fovX = DegToRad(fov);
    }
    if (j.contains("near")) c.zNear = Positive(j["near"], p / "near");
    if (j.contains("far")) c.zFar = Positive(j["far"], p / "far");
    if (!(c.zFar > c.zNear)) Fail(p, "\"far\" must be greater than \"near\"");
    if (c.eye == c.target) Fail(p, "\"eye\" and \"target\" are the same point");
    scene_.cameras.push_back(c);
  }

  std::string name_, baseDir_;
  Scene scene_;
  std::map<std::string, int> materialsByName_;
};

// nlohmann's message without its "[json.exception.parse_error.101] " prefix.
std::string Message(const json::exception& e) {
  std::string what = e.what();
  if (const size_t colon = what.find("] "); colon != std::string::npos)
    what = what.substr(colon + 2);
  return what;
}

}  // namespace

Scene ParseSceneFile(const std::string& name, const std::string& text, const std::string& baseDir) {
  if (gNesting >= kMaxNesting)
    throw LoadError(
        name, "scene files nest more than " + std::to_string(kMaxNesting) + " deep (a cycle?)");
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw LoadError::AtOffset(name, "invalid JSON: " + Message(e),
                              e.byte ? e.byte - 1 : 0);  // 1-based
  } catch (const json::exception& e) {  // e.g. out_of_range for a number too large to store
    throw LoadError(name, "invalid JSON: " + Message(e));
  }
  struct Depth {
    Depth() { ++gNesting; }
    ~Depth() { --gNesting; }
  } depth;
  return Parser(name, baseDir).Parse(root);
}

Scene LoadSceneFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LoadError(path, "cannot open");
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size < 0 || uint64_t(size) > kMaxFileBytes)
    throw LoadError(path, "scene file is larger than 64 MiB");
  in.seekg(0);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return ParseSceneFile(path, text, std::filesystem::path(path).parent_path().string());
}

}  // namespace gimbal

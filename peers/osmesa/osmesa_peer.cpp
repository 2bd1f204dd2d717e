#include "osmesa/osmesa_peer.hpp"

// glBindBuffer, glActiveTexture ... are exported by libOSMesa itself.
#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>

namespace gimbal::peers {

namespace {

constexpr int kMaxLights = 8;
constexpr float kMaxShininess = 128.0f;  // GL's limit for GL_SHININESS and GL_SPOT_EXPONENT
constexpr float kRadToDeg = 57.29577951308232f;

// llvmpipe reads LP_NUM_THREADS once, when OSMesa creates its one screen for the process.
struct ThreadSetting {
  std::mutex mutex;
  bool fixed = false;
  int threads = 0;  // in effect once fixed; 0: llvmpipe's default (unknown here)
};
ThreadSetting& Threads() {
  static ThreadSetting setting;
  return setting;
}

void FixThreads(int threads) {
  ThreadSetting& s = Threads();
  const std::lock_guard<std::mutex> lock(s.mutex);
  if (!s.fixed) {
    if (threads > 0) {
      setenv("LP_NUM_THREADS", std::to_string(threads).c_str(), 1);
      s.threads = threads;
    } else if (const char* env = std::getenv("LP_NUM_THREADS")) {
      s.threads = std::max(0, std::atoi(env));
    }
    s.fixed = true;
    return;
  }
  if (threads > 0 && threads != s.threads)
    throw std::logic_error("OsmesaRenderer: LP_NUM_THREADS is process-wide and was fixed at " +
                           (s.threads > 0 ? std::to_string(s.threads) : "llvmpipe's default") +
                           " by the first context; cannot use " + std::to_string(threads));
}

// z' = 2z - w: gimbal's clip depth [0, w] becomes GL's [-w, w].
constexpr matrix4 kDepthRemap{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 2, 0, 0, 0, -1, 1};
// Mirrors z between gimbal's view space (looking down +z) and GL's eye space (looking down -z).
constexpr matrix4 kFlipZ{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1};

// Interleaved vertex: position, normal, uv0, uv1.
struct Vertex {
  float p[3];
  float n[3];
  float uv0[2];
  float uv1[2];
};
constexpr GLsizei kStride = GLsizei(sizeof(Vertex));

const void* BufferOffset(size_t bytes) { return reinterpret_cast<const void*>(bytes); }

void Rgba(const color4& c, float out[4]) {
  out[0] = c.r;
  out[1] = c.g;
  out[2] = c.b;
  out[3] = c.a;
}

GLint GlWrap(WrapMode mode) {
  switch (mode) {
    case WrapMode::Clamp:
      return GL_CLAMP_TO_EDGE;
    case WrapMode::Mirror:
      return GL_MIRRORED_REPEAT;
    case WrapMode::Repeat:
      break;
  }
  return GL_REPEAT;
}

void CheckGl(const char* what) {
  const GLenum error = glGetError();
  if (error == GL_NO_ERROR) return;
  throw std::runtime_error(std::string("OsmesaRenderer: ") + what + ": GL error 0x" + [&] {
    char hex[16];
    std::snprintf(hex, sizeof hex, "%04x", unsigned(error));
    return std::string(hex);
  }());
}

}  // namespace

struct OsmesaRenderer::Impl {
  struct Range {
    GLsizei count = 0;
    size_t offsetBytes = 0;
    size_t material = 0;  // index into materials (the last one is the default material)
  };
  struct GpuMesh {
    GLuint vbo = 0, ibo = 0;
    bool normals = false, uv0 = false, uv1 = false;
    std::vector<Range> ranges;
  };
  struct GpuMaterial {
    float ambient[4], diffuse[4], specular[4], emission[4];
    float shininess = 0.0f;
    bool lit = true;
    bool alphaTest = false;             // GL_ALPHA_TEST, GL_GEQUAL 0.5 (Material::alphaTest)
    GLuint texture0 = 0, texture1 = 0;  // 0: unit off
  };
  struct GpuInstance {
    size_t mesh = 0;  // index into meshes
    matrix4 world;
  };

  int width = 0, height = 0;
  OSMesaContext context = nullptr;
  std::vector<uint32_t> colorBuffer;  // OSMesa's RGBA buffer, bottom row first

  std::vector<GpuMesh> meshes;
  std::vector<GpuMaterial> materials;
  std::vector<GLuint> textures;
  std::vector<GpuInstance> instances;
  std::vector<Light> lights;

  // Texture units' current state, to skip redundant changes within a frame.
  bool lightingOn = true;
  bool alphaTestOn = false;
  GLuint bound0 = 0, bound1 = 0;

  void MakeCurrent() const {
    if (OSMesaGetCurrentContext() == context) return;
    if (!OSMesaMakeCurrent(context, const_cast<uint32_t*>(colorBuffer.data()), GL_UNSIGNED_BYTE,
                           width, height))
      throw std::runtime_error("OsmesaRenderer: OSMesaMakeCurrent failed");
  }

  void ReleaseScene() {
    for (GpuMesh& m : meshes) {
      glDeleteBuffers(1, &m.vbo);
      glDeleteBuffers(1, &m.ibo);
    }
    if (!textures.empty()) glDeleteTextures(GLsizei(textures.size()), textures.data());
    for (GLenum unit : {GL_TEXTURE0, GL_TEXTURE1}) {
      glActiveTexture(unit);
      glBindTexture(GL_TEXTURE_2D, 0);
      glDisable(GL_TEXTURE_2D);
    }
    glActiveTexture(GL_TEXTURE0);
    bound0 = bound1 = 0;
    meshes.clear();
    materials.clear();
    textures.clear();
    instances.clear();
  }

  void InitState() {
    glViewport(0, 0, width, height);
    glAlphaFunc(GL_GEQUAL, 0.5f);
    glDisable(GL_DITHER);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    glClearDepth(1.0);
    glFrontFace(GL_CW);  // see the header: the picture, hence its winding, is the same
    glProvokingVertex(GL_FIRST_VERTEX_CONVENTION);
    glEnable(GL_LIGHTING);
    glEnable(GL_NORMALIZE);
    glLightModeli(GL_LIGHT_MODEL_COLOR_CONTROL, GL_SEPARATE_SPECULAR_COLOR);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_FALSE);
    const float black[4] = {0.0f, 0.0f, 0.0f, 1.0f};
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, black);
    for (int i = 0; i < kMaxLights; ++i) glDisable(GLenum(GL_LIGHT0 + i));
    for (GLenum unit : {GL_TEXTURE0, GL_TEXTURE1}) {
      glActiveTexture(unit);
      glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
      glDisable(GL_TEXTURE_2D);
    }
    glActiveTexture(GL_TEXTURE0);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glEnableClientState(GL_VERTEX_ARRAY);
    CheckGl("initial state");
  }

  GLuint UploadTexture(const Texture& t) {
    if (t.levels.empty() || t.Width() < 1 || t.Height() < 1) return 0;
    GLuint id = 0;
    glGenTextures(1, &id);
    glBindTexture(GL_TEXTURE_2D, id);
    // Only a chain of consistent sizes is usable; GL_TEXTURE_MAX_LEVEL stops GL there.
    int levels = 0;
    for (const Texture::Level& level : t.levels) {
      const int w = std::max(1, t.Width() >> levels), h = std::max(1, t.Height() >> levels);
      if (level.width != w || level.height != h || level.texels.size() != size_t(w) * size_t(h))
        break;
      glTexImage2D(GL_TEXTURE_2D, levels, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                   level.texels.data());
      ++levels;
      if (w == 1 && h == 1) break;
    }
    if (levels == 0) {
      glDeleteTextures(1, &id);
      return 0;
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_BASE_LEVEL, 0);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, levels - 1);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GlWrap(t.wrapU));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GlWrap(t.wrapV));
    return id;
  }

  GpuMaterial MakeMaterial(const Material& m, const Scene& scene, size_t index) const {
    auto texture = [&](int t, const char* what) -> GLuint {
      if (t < 0) return 0;
      if (size_t(t) >= scene.textures.size())
        throw std::invalid_argument("OsmesaRenderer: material " + std::to_string(index) + " " +
                                    what + " " + std::to_string(t) + " is out of range");
      return textures[size_t(t)];
    };
    GpuMaterial g;
    Rgba(m.ambient, g.ambient);
    Rgba(m.diffuse, g.diffuse);
    Rgba(m.specular, g.specular);
    Rgba(m.emissive, g.emission);
    g.shininess = std::clamp(m.power, 0.0f, kMaxShininess);
    g.texture0 = texture(m.diffuseTexture, "diffuseTexture");
    g.texture1 = texture(m.lightmap, "lightmap");
    g.lit = m.lightmap < 0;
    g.alphaTest = m.alphaTest && m.diffuseTexture >= 0;
    return g;
  }

  GpuMesh UploadMesh(const Mesh& mesh, size_t meshIndex, size_t materialCount) {
    const size_t n = mesh.positions.size();
    auto has = [&](size_t size) { return size != 0 && size == n; };
    GpuMesh g;
    g.normals = has(mesh.normals.size());
    g.uv0 = has(mesh.uv0.size());
    g.uv1 = has(mesh.uv1.size());
    std::vector<Vertex> vertices(n);
    for (size_t i = 0; i < n; ++i) {
      Vertex& v = vertices[i];
      v.p[0] = mesh.positions[i].x;
      v.p[1] = mesh.positions[i].y;
      v.p[2] = mesh.positions[i].z;
      const point3 normal = g.normals ? mesh.normals[i] : point3(0.0f, 0.0f, 0.0f);
      v.n[0] = normal.x;
      v.n[1] = normal.y;
      v.n[2] = normal.z;
      v.uv0[0] = g.uv0 ? mesh.uv0[i].u : 0.0f;
      v.uv0[1] = g.uv0 ? mesh.uv0[i].v : 0.0f;
      v.uv1[0] = g.uv1 ? mesh.uv1[i].u : 0.0f;
      v.uv1[1] = g.uv1 ? mesh.uv1[i].v : 0.0f;
    }
    const std::string name = "OsmesaRenderer: mesh " + std::to_string(meshIndex) + " ";
    for (uint32_t index : mesh.indices)
      if (index >= n) throw std::invalid_argument(name + "has an index past its vertices");
    auto addRange = [&](uint32_t first, uint32_t count, int material) {
      if (size_t(first) + count > mesh.indices.size())
        throw std::invalid_argument(name + "has a range past its indices");
      if (material >= 0 && size_t(material) >= materialCount - 1)
        throw std::invalid_argument(name + "names material " + std::to_string(material) +
                                    ", out of range");
      if (count == 0) return;
      g.ranges.push_back({GLsizei(count), size_t(first) * sizeof(uint32_t),
                          material < 0 ? materialCount - 1 : size_t(material)});
    };
    if (mesh.ranges.empty()) {
      addRange(0, uint32_t(mesh.indices.size()), -1);
    } else {
      for (const MeshRange& r : mesh.ranges) addRange(r.firstIndex, r.indexCount, r.material);
    }
    glGenBuffers(1, &g.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(Vertex)), vertices.data(),
                 GL_STATIC_DRAW);
    glGenBuffers(1, &g.ibo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.indices.size() * sizeof(uint32_t)),
                 mesh.indices.data(), GL_STATIC_DRAW);
    return g;
  }

  void BindMesh(const GpuMesh& m) {
    glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.ibo);
    glVertexPointer(3, GL_FLOAT, kStride, BufferOffset(offsetof(Vertex, p)));
    glEnableClientState(GL_NORMAL_ARRAY);
    glNormalPointer(GL_FLOAT, kStride, BufferOffset(offsetof(Vertex, n)));
    glClientActiveTexture(GL_TEXTURE0);
    glTexCoordPointer(2, GL_FLOAT, kStride, BufferOffset(offsetof(Vertex, uv0)));
    if (m.uv0) {
      glEnableClientState(GL_TEXTURE_COORD_ARRAY);
    } else {
      glDisableClientState(GL_TEXTURE_COORD_ARRAY);
      glMultiTexCoord2f(GL_TEXTURE0, 0.0f, 0.0f);
    }
    glClientActiveTexture(GL_TEXTURE1);
    glTexCoordPointer(2, GL_FLOAT, kStride, BufferOffset(offsetof(Vertex, uv1)));
    if (m.uv1) {
      glEnableClientState(GL_TEXTURE_COORD_ARRAY);
    } else {
      glDisableClientState(GL_TEXTURE_COORD_ARRAY);
      glMultiTexCoord2f(GL_TEXTURE1, 0.0f, 0.0f);
    }
  }

  void BindUnit(GLenum unit, GLuint texture, GLuint& bound) {
    if (texture == bound) return;
    glActiveTexture(unit);
    if (texture == 0) {
      glDisable(GL_TEXTURE_2D);
    } else {
      if (bound == 0) glEnable(GL_TEXTURE_2D);
      glBindTexture(GL_TEXTURE_2D, texture);
    }
    bound = texture;
  }

  void ApplyMaterial(const GpuMaterial& m) {
    if (m.lit) {
      if (!lightingOn) glEnable(GL_LIGHTING);
      glMaterialfv(GL_FRONT, GL_AMBIENT, m.ambient);
      glMaterialfv(GL_FRONT, GL_DIFFUSE, m.diffuse);
      glMaterialfv(GL_FRONT, GL_SPECULAR, m.specular);
      glMaterialfv(GL_FRONT, GL_EMISSION, m.emission);
      glMaterialf(GL_FRONT, GL_SHININESS, m.shininess);
    } else {
      if (lightingOn) glDisable(GL_LIGHTING);
      glColor4f(1.0f, 1.0f, 1.0f, 1.0f);
    }
    lightingOn = m.lit;
    if (m.alphaTest != alphaTestOn) {
      if (m.alphaTest) {
        glEnable(GL_ALPHA_TEST);
      } else {
        glDisable(GL_ALPHA_TEST);
      }
      alphaTestOn = m.alphaTest;
    }
    BindUnit(GL_TEXTURE0, m.texture0, bound0);
    BindUnit(GL_TEXTURE1, m.texture1, bound1);
  }
};

OsmesaRenderer::OsmesaRenderer(int width, int height, int threads) : impl_(new Impl) {
  if (width < 1 || height < 1)
    throw std::invalid_argument("OsmesaRenderer: size " + std::to_string(width) + "x" +
                                std::to_string(height) + " is not positive");
  FixThreads(threads);
  Impl& s = *impl_;
  s.width = width;
  s.height = height;
  s.colorBuffer.assign(size_t(width) * size_t(height), 0u);
  s.context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (!s.context) throw std::runtime_error("OsmesaRenderer: OSMesaCreateContextExt failed");
  try {
    s.MakeCurrent();
    s.InitState();
  } catch (...) {
    OSMesaDestroyContext(s.context);
    throw;
  }
}

OsmesaRenderer::~OsmesaRenderer() {
  if (!impl_ || !impl_->context) return;
  try {
    impl_->MakeCurrent();
    impl_->ReleaseScene();
  } catch (...) {
    // Destroying the context frees its objects anyway.
  }
  if (OSMesaGetCurrentContext() == impl_->context) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  OSMesaDestroyContext(impl_->context);
}

OsmesaRenderer::OsmesaRenderer(OsmesaRenderer&&) noexcept = default;
OsmesaRenderer& OsmesaRenderer::operator=(OsmesaRenderer&& other) noexcept {
  if (this != &other) {
    OsmesaRenderer dying(std::move(*this));
    impl_ = std::move(other.impl_);
  }
  return *this;
}

int OsmesaRenderer::Width() const { return impl_->width; }
int OsmesaRenderer::Height() const { return impl_->height; }

void OsmesaRenderer::Upload(const Scene& scene) {
  Impl& s = *impl_;
  s.MakeCurrent();
  s.ReleaseScene();
  glActiveTexture(GL_TEXTURE0);
  for (const Texture& t : scene.textures) s.textures.push_back(s.UploadTexture(t));
  for (size_t i = 0; i < scene.materials.size(); ++i)
    s.materials.push_back(s.MakeMaterial(scene.materials[i], scene, i));
  s.materials.push_back(s.MakeMaterial(Material{}, scene, scene.materials.size()));

  std::vector<size_t> gpuIndex(scene.meshes.size(), SIZE_MAX);
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& instance = scene.instances[i];
    if (instance.mesh < 0 || size_t(instance.mesh) >= scene.meshes.size())
      throw std::invalid_argument("OsmesaRenderer: instance " + std::to_string(i) + " names mesh " +
                                  std::to_string(instance.mesh) + ", out of range");
    size_t& g = gpuIndex[size_t(instance.mesh)];
    if (g == SIZE_MAX) {
      g = s.meshes.size();
      s.meshes.push_back(s.UploadMesh(scene.meshes[size_t(instance.mesh)], size_t(instance.mesh),
                                      s.materials.size()));
    }
    s.instances.push_back({g, instance.world});
  }
  glFinish();
  CheckGl("Upload");
}

void OsmesaRenderer::SetLights(const std::vector<Light>& lights, color4 globalAmbient) {
  if (lights.size() > size_t(kMaxLights))
    throw std::invalid_argument("OsmesaRenderer: " + std::to_string(lights.size()) +
                                " lights, at most 8");
  Impl& s = *impl_;
  s.MakeCurrent();
  s.lights = lights;
  float c[4];
  Rgba(globalAmbient, c);
  glLightModelfv(GL_LIGHT_MODEL_AMBIENT, c);
  for (int i = 0; i < kMaxLights; ++i) {
    const GLenum id = GLenum(GL_LIGHT0 + i);
    if (size_t(i) >= lights.size()) {
      glDisable(id);
      continue;
    }
    const Light& l = lights[size_t(i)];
    glEnable(id);
    Rgba(l.ambient, c);
    glLightfv(id, GL_AMBIENT, c);
    Rgba(l.diffuse, c);
    glLightfv(id, GL_DIFFUSE, c);
    Rgba(l.specular, c);
    glLightfv(id, GL_SPECULAR, c);
    const bool directional = l.type == LightType::Directional;
    glLightf(id, GL_CONSTANT_ATTENUATION, directional ? 1.0f : l.attenuation0);
    glLightf(id, GL_LINEAR_ATTENUATION, directional ? 0.0f : l.attenuation1);
    glLightf(id, GL_QUADRATIC_ATTENUATION, directional ? 0.0f : l.attenuation2);
    if (l.type == LightType::Spot) {
      glLightf(id, GL_SPOT_CUTOFF, std::clamp(0.5f * l.phi * kRadToDeg, 0.0f, 90.0f));
      glLightf(id, GL_SPOT_EXPONENT, std::clamp(l.falloff, 0.0f, kMaxShininess));
    } else {
      glLightf(id, GL_SPOT_CUTOFF, 180.0f);
      glLightf(id, GL_SPOT_EXPONENT, 0.0f);
    }
  }
  CheckGl("SetLights");
}

void OsmesaRenderer::Draw(const MesaView& v) {
  Impl& s = *impl_;
  s.MakeCurrent();
  glClearColor(v.background.r, v.background.g, v.background.b, v.background.a);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

  switch (v.cull) {
    case MesaView::Cull::None:
      glDisable(GL_CULL_FACE);
      break;
    case MesaView::Cull::CW:
      glEnable(GL_CULL_FACE);
      glCullFace(GL_FRONT);
      break;
    case MesaView::Cull::CCW:
      glEnable(GL_CULL_FACE);
      glCullFace(GL_BACK);
      break;
  }
  glShadeModel(v.flat ? GL_FLAT : GL_SMOOTH);
  glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, v.localViewer ? GL_TRUE : GL_FALSE);

  glMatrixMode(GL_PROJECTION);
  const matrix4 projection = kFlipZ * v.projection * kDepthRemap;
  glLoadMatrixf(&projection._11);
  glMatrixMode(GL_MODELVIEW);
  const matrix4 eye = v.view * kFlipZ;  // world to GL eye space
  glLoadMatrixf(&eye._11);
  for (size_t i = 0; i < s.lights.size(); ++i) {
    const Light& l = s.lights[i];
    const GLenum id = GLenum(GL_LIGHT0 + int(i));
    if (l.type == LightType::Directional) {
      const float position[4] = {-l.direction.x, -l.direction.y, -l.direction.z, 0.0f};
      glLightfv(id, GL_POSITION, position);
    } else {
      const float position[4] = {l.position.x, l.position.y, l.position.z, 1.0f};
      glLightfv(id, GL_POSITION, position);
      const float direction[3] = {l.direction.x, l.direction.y, l.direction.z};
      glLightfv(id, GL_SPOT_DIRECTION, direction);
    }
  }

  // The material state is only set where it changes.
  size_t currentMesh = SIZE_MAX, currentMaterial = SIZE_MAX;
  for (const Impl::GpuInstance& instance : s.instances) {
    const matrix4 modelview = instance.world * eye;
    glLoadMatrixf(&modelview._11);
    const Impl::GpuMesh& mesh = s.meshes[instance.mesh];
    if (instance.mesh != currentMesh) {
      s.BindMesh(mesh);
      currentMesh = instance.mesh;
    }
    for (const Impl::Range& r : mesh.ranges) {
      if (r.material != currentMaterial) {
        s.ApplyMaterial(s.materials[r.material]);
        currentMaterial = r.material;
      }
      glDrawElements(GL_TRIANGLES, r.count, GL_UNSIGNED_INT, BufferOffset(r.offsetBytes));
    }
  }
  glFinish();
}

Image OsmesaRenderer::Read() const {
  const Impl& s = *impl_;
  s.MakeCurrent();
  std::vector<uint32_t> rows(size_t(s.width) * size_t(s.height));
  glReadPixels(0, 0, s.width, s.height, GL_RGBA, GL_UNSIGNED_BYTE, rows.data());
  Image image(s.width, s.height);
  const size_t w = size_t(s.width);
  for (int y = 0; y < s.height; ++y)  // GL's rows are bottom first
    std::memcpy(&image.pixels[size_t(y) * w], &rows[size_t(s.height - 1 - y) * w],
                w * sizeof(uint32_t));
  return image;
}

std::string OsmesaRenderer::RendererName() const {
  impl_->MakeCurrent();
  const GLubyte* name = glGetString(GL_RENDERER);
  return name ? reinterpret_cast<const char*>(name) : "";
}

double Psnr(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument("Psnr: image sizes differ (" + std::to_string(a.width) + "x" +
                                std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                                std::to_string(b.height) + ")");
  uint64_t sum = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    const uint32_t p = a.pixels[i], q = b.pixels[i];
    for (int shift = 0; shift < 24; shift += 8) {
      const int d = int((p >> shift) & 0xFFu) - int((q >> shift) & 0xFFu);
      sum += uint64_t(d * d);
    }
  }
  if (sum == 0) return std::numeric_limits<double>::infinity();
  const double mse = double(sum) / (3.0 * double(a.pixels.size()));
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

}  // namespace gimbal::peers

// OSMesa renderer; the pipeline and its equations are described in osmesa_renderer.hpp.
#define GL_GLEXT_PROTOTYPES 1
#include "evlink/render/osmesa_renderer.hpp"

#include <GL/osmesa.h>
// clang-format off
#include <GL/gl.h>
#include <GL/glext.h>
// clang-format on

#include <algorithm>
#include <array>
#include <cmath>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/render/footprint.hpp"

// LeakSanitizer hook: Mesa's OSMesa front end never frees some state that OSMesaMakeCurrent
// allocates (≈ 0.3 kB per context with Mesa 22.3, also when the context is unbound before
// OSMesaDestroyContext). It is not ours to free; without this every sanitizer run of a program
// that renders would fail at exit. Only LeakSanitizer calls this function.
extern "C" __attribute__((visibility("default"), used)) const char* __lsan_default_suppressions() {
  return "leak:libOSMesa.so\n";
}

namespace evlink::render {
namespace {

constexpr int kMaxDisks = 8;
constexpr int kMaxBlurTaps = 96;
constexpr double kPlaneLensMinPx = 1.0;

const char* const kQuadVs = R"(#version 330 core
layout(location = 0) in vec2 a_pos;
uniform vec2 u_origin;
uniform vec2 u_extent;
void main() { gl_Position = vec4(2.0 * (a_pos - u_origin) / u_extent - 1.0, 0.0, 1.0); }
)";

const char* const kPlaneVs = R"(#version 330 core
layout(location = 0) in vec3 a_world;
layout(location = 1) in vec2 a_uv;
uniform mat4 u_clip;
out vec2 v_uv;
void main() { v_uv = a_uv; gl_Position = u_clip * vec4(a_world, 1.0); }
)";

const char* const kPlaneFs = R"(#version 330 core
in vec2 v_uv;
uniform sampler2D u_tex;
uniform float u_gain;
uniform float u_backdrop;
uniform float u_scale;
out vec4 o;
void main() { o = vec4(u_scale * (texture(u_tex, v_uv).r * u_gain - u_backdrop), 0.0, 0.0, 1.0); }
)";

const char* const kEmitterFs = R"(#version 330 core
uniform vec2 u_origin;
uniform float u_inv_ss;
uniform vec2 u_centre;
uniform vec2 u_axis;
uniform float u_sigma;
uniform int u_ndisks;
uniform vec2 u_ab[8];
uniform float u_w[8];
out vec4 o;
const float X[8] = float[8](0.0950125098, 0.2816035508, 0.4580167777, 0.6178762444,
                            0.7554044084, 0.8656312024, 0.9445750231, 0.9894009350);
const float W[8] = float[8](0.1894506105, 0.1826034150, 0.1691565194, 0.1495959888,
                            0.1246289713, 0.0951585117, 0.0622535239, 0.0271524594);
// Standard normal CDF through erf (Abramowitz & Stegun 7.1.26, |error| < 1.5e-7).
float ncdf(float x) {
  float z = abs(x) * 0.70710678;
  float t = 1.0 / (1.0 + 0.3275911 * z);
  float e = 1.0 - t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 +
            t * 1.061405429)))) * exp(-z * z);
  return x >= 0.0 ? 0.5 + 0.5 * e : 0.5 - 0.5 * e;
}
// (uniform ellipse a×b ⊛ Gaussian σ) at local point l (u along a, v along b): with v = b sin θ,
// ∫ φ((l.y − v)/σ)/σ [Φ((l.x + a cos θ)/σ) − Φ((l.x − a cos θ)/σ)] b cos θ dθ.
float ellipse_blur(vec2 l, vec2 ab, float s) {
  float lo = asin(clamp((l.y - 7.0 * s) / ab.y, -1.0, 1.0));
  float hi = asin(clamp((l.y + 7.0 * s) / ab.y, -1.0, 1.0));
  if (lo >= hi) return 0.0;
  float h = 0.5 * (hi - lo);
  float m = 0.5 * (hi + lo);
  float acc = 0.0;
  for (int i = 0; i < 16; ++i) {
    float th = m + h * (i < 8 ? X[i] : -X[i - 8]);
    float c = cos(th);
    float dv = (l.y - ab.y * sin(th)) / s;
    float g = exp(-0.5 * dv * dv) * 0.39894228 / s;
    float band = ncdf((l.x + ab.x * c) / s) - ncdf((l.x - ab.x * c) / s);
    acc += W[i < 8 ? i : i - 8] * g * band * ab.y * c;
  }
  return acc * h;
}
void main() {
  vec2 p = u_origin + gl_FragCoord.xy * u_inv_ss;
  vec2 dp = p - u_centre;
  vec2 l = vec2(u_axis.x * dp.x + u_axis.y * dp.y, -u_axis.y * dp.x + u_axis.x * dp.y);
  float v = 0.0;
  for (int k = 0; k < u_ndisks; ++k) v += u_w[k] * ellipse_blur(l, u_ab[k], u_sigma);
  o = vec4(v, 0.0, 0.0, 1.0);
}
)";

const char* const kBlurFs = R"(#version 330 core
uniform sampler2D u_src;
uniform ivec2 u_dir;
uniform int u_radius;
uniform float u_w[97];
out vec4 o;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  ivec2 sz = textureSize(u_src, 0) - 1;
  float acc = 0.0;
  for (int k = -u_radius; k <= u_radius; ++k) {
    acc += u_w[abs(k)] * texelFetch(u_src, clamp(p + k * u_dir, ivec2(0), sz), 0).r;
  }
  o = vec4(acc, 0.0, 0.0, 1.0);
}
)";

const char* const kDownFs = R"(#version 330 core
uniform sampler2D u_src;
uniform int u_ss;
uniform ivec2 u_offset;
out vec4 o;
void main() {
  ivec2 base = u_offset + ivec2(gl_FragCoord.xy) * u_ss;
  float acc = 0.0;
  for (int j = 0; j < u_ss; ++j)
    for (int i = 0; i < u_ss; ++i) acc += texelFetch(u_src, base + ivec2(i, j), 0).r;
  o = vec4(acc / float(u_ss * u_ss), 0.0, 0.0, 1.0);
}
)";

// OSMesa context creation is not guaranteed to be thread-safe.
std::mutex& context_mutex() {
  static std::mutex m;
  return m;
}

GLuint compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (ok == 0) {
    std::array<char, 4096> log{};
    glGetShaderInfoLog(s, static_cast<GLsizei>(log.size()), nullptr, log.data());
    glDeleteShader(s);
    throw Error(std::string("OSMesa renderer: shader compilation failed: ") + log.data());
  }
  return s;
}

GLuint link(const char* vs, const char* fs) {
  const GLuint v = compile(GL_VERTEX_SHADER, vs);
  const GLuint f = compile(GL_FRAGMENT_SHADER, fs);
  const GLuint p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (ok == 0) {
    std::array<char, 4096> log{};
    glGetProgramInfoLog(p, static_cast<GLsizei>(log.size()), nullptr, log.data());
    throw Error(std::string("OSMesa renderer: program link failed: ") + log.data());
  }
  return p;
}

struct Target {
  GLuint tex = 0;
  GLuint fbo = 0;
  int w = 0;
  int h = 0;
};

void make_target(Target& t, int w, int h) {
  if (t.w == w && t.h == h && t.fbo != 0) return;
  if (t.fbo != 0) {
    glDeleteFramebuffers(1, &t.fbo);
    glDeleteTextures(1, &t.tex);
  }
  glGenTextures(1, &t.tex);
  glBindTexture(GL_TEXTURE_2D, t.tex);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, w, h, 0, GL_RED, GL_FLOAT, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glGenFramebuffers(1, &t.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.tex, 0);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw Error("OSMesa renderer: float framebuffer " + std::to_string(w) + "×" + std::to_string(h) +
                " is incomplete");
  }
  t.w = w;
  t.h = h;
}

// Lens points on the unit disk: Vogel spiral of n/2 points and their negatives.
std::vector<Eigen::Vector2d> lens_samples(int n) {
  if (n <= 1) return {Eigen::Vector2d::Zero()};
  const int half = n / 2;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  std::vector<Eigen::Vector2d> s;
  s.reserve(static_cast<std::size_t>(2 * half));
  for (int k = 0; k < half; ++k) {
    const double r = std::sqrt((k + 0.5) / half);
    const double a = k * golden;
    const Eigen::Vector2d p(r * std::cos(a), r * std::sin(a));
    s.push_back(p);
    s.push_back(-p);
  }
  return s;
}

enum class Mode { kBackground, kFootprint, kAll };

}  // namespace

struct OsMesaRenderer::Impl {
  OSMesaContext ctx = nullptr;
  std::vector<unsigned char> dummy = std::vector<unsigned char>(16 * 16 * 4);
  GLuint vao = 0;
  GLuint vbo = 0;
  GLuint prog_plane = 0;
  GLuint prog_emitter = 0;
  GLuint prog_blur = 0;
  GLuint prog_down = 0;
  GLint max_tex = 4096;
  Target plane;       // backdrop + textured plane, native resolution with margin
  Target plane_tmp;   // horizontal blur pass
  Target emit;        // emitters, s×s sub-samples per pixel
  Target result;      // plane (blurred) + box-integrated emitters, native with margin
  GLuint texture = 0;
  const Texture* texture_src = nullptr;
  std::shared_ptr<const Texture> texture_keep;
  int last_samples = 1;
  int last_ss = 1;

  void make_current() {
    if (OSMesaMakeCurrent(ctx, dummy.data(), GL_UNSIGNED_BYTE, 16, 16) == 0) {
      throw Error("OSMesa renderer: OSMesaMakeCurrent failed");
    }
  }

  void upload_texture(const std::shared_ptr<const Texture>& tex) {
    if (tex.get() == texture_src) return;
    if (texture == 0) glGenTextures(1, &texture);
    glBindTexture(GL_TEXTURE_2D, texture);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, tex->width, tex->height, 0, GL_RED, GL_FLOAT, tex->reflectance.data());
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    texture_src = tex.get();
    texture_keep = tex;
  }

  void draw_quad_px(double x0, double y0, double x1, double y1) {
    const std::array<float, 12> v{static_cast<float>(x0), static_cast<float>(y0), static_cast<float>(x1),
                                  static_cast<float>(y0), static_cast<float>(x1), static_cast<float>(y1),
                                  static_cast<float>(x0), static_cast<float>(y0), static_cast<float>(x1),
                                  static_cast<float>(y1), static_cast<float>(x0), static_cast<float>(y1)};
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, sizeof(v), v.data(), GL_STREAM_DRAW);
    glEnableVertexAttribArray(0);
    glDisableVertexAttribArray(1);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
    glDrawArrays(GL_TRIANGLES, 0, 6);
  }

  void render(const Config& cfg, const SceneInstant& scene, PixelRect rect, std::span<float> out, Mode mode,
              std::size_t only);
};

OsMesaRenderer::OsMesaRenderer() : OsMesaRenderer(Config{}) {}

OsMesaRenderer::OsMesaRenderer(const Config& config) : config_(config), impl_(std::make_unique<Impl>()) {
  require(config.supersample >= 1 && config.supersample <= 16, "render.supersample", "must be in [1, 16] (samples per pixel side)");
  require(config.max_aperture_samples >= 2 && config.max_aperture_samples <= 4096, "render.max_aperture_samples",
          "must be in [2, 4096] (lens samples)");
  require(config.min_defocus_px >= 0.0, "render.min_defocus_px", "must be >= 0 px");
  require(config.max_supersampled_mpx >= 0.1, "render.max_supersampled_mpx", "must be >= 0.1 (million samples)");
  const std::lock_guard lock(context_mutex());
  const std::array<int, 11> attrs{OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0,
                                  OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                                  OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  impl_->ctx = OSMesaCreateContextAttribs(attrs.data(), nullptr);
  if (impl_->ctx == nullptr) throw Error("OSMesa renderer: cannot create an OpenGL 3.3 core context");
  impl_->make_current();
  impl_->prog_plane = link(kPlaneVs, kPlaneFs);
  impl_->prog_emitter = link(kQuadVs, kEmitterFs);
  impl_->prog_blur = link(kQuadVs, kBlurFs);
  impl_->prog_down = link(kQuadVs, kDownFs);
  glGenVertexArrays(1, &impl_->vao);
  glBindVertexArray(impl_->vao);
  glGenBuffers(1, &impl_->vbo);
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &impl_->max_tex);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
}

OsMesaRenderer::~OsMesaRenderer() {
  if (impl_ && impl_->ctx != nullptr) {
    const std::lock_guard lock(context_mutex());
    OSMesaDestroyContext(impl_->ctx);
  }
}

int OsMesaRenderer::last_aperture_samples() const noexcept { return impl_->last_samples; }
int OsMesaRenderer::last_supersample() const noexcept { return impl_->last_ss; }

void OsMesaRenderer::render_background(const SceneInstant& scene, PixelRect rect, std::span<float> out) {
  check_output(rect, out);
  impl_->render(config_, scene, rect, out, Mode::kBackground, 0);
}

void OsMesaRenderer::render_footprint(const SceneInstant& scene, std::size_t transmitter, PixelRect rect,
                                      std::span<float> out) {
  check_output(rect, out);
  if (transmitter >= scene.transmitters.size()) throw std::out_of_range("render_footprint: no such transmitter");
  impl_->render(config_, scene, rect, out, Mode::kFootprint, transmitter);
}

void OsMesaRenderer::render_tile(const SceneInstant& scene, PixelRect rect, std::span<float> out) {
  check_output(rect, out);
  impl_->render(config_, scene, rect, out, Mode::kAll, 0);
}

void OsMesaRenderer::Impl::render(const Config& cfg, const SceneInstant& scene, PixelRect rect,
                                  std::span<float> out, Mode mode, std::size_t only) {
  validate(scene.camera);
  make_current();
  const Camera& cam = scene.camera;
  const double sigma = std::max(psf_sigma_px(cam), 1e-3);
  const int margin = static_cast<int>(std::ceil(5.0 * sigma)) + 2;
  const int wp = rect.width + 2 * margin;
  const int hp = rect.height + 2 * margin;
  if (wp > max_tex || hp > max_tex) throw Error("OSMesa renderer: rect larger than the GL texture limit");
  int ss = cfg.supersample;
  const double cap = cfg.max_supersampled_mpx * 1e6;
  while (ss > 1 && (static_cast<double>(wp) * hp * ss * ss > cap || wp * ss > max_tex || hp * ss > max_tex)) --ss;
  last_ss = ss;
  // Continuous coordinates of the grown rect's left/top edge (pixel i covers [i − ½, i + ½)).
  const double x0 = rect.x - margin - 0.5;
  const double y0 = rect.y - margin - 0.5;

  // What is drawn.
  const bool draw_background = mode != Mode::kFootprint;
  const Background& bg = scene.background;
  const bool draw_plane = draw_background && bg.texture != nullptr;
  struct Item {
    const Emitter* e;
    double scale;
  };
  std::vector<Item> items;
  if (draw_background) {
    for (const Emitter& d : scene.distractors) items.push_back({&d, 1.0});
  }
  if (mode == Mode::kFootprint) {
    items.push_back({&scene.transmitters[only], 1.0});
  } else if (mode == Mode::kAll) {
    for (std::size_t j = 0; j < scene.transmitters.size(); ++j) {
      const double m = j < scene.modulation.size() ? scene.modulation[j] : 1.0;
      if (m > 0.0) items.push_back({&scene.transmitters[j], m});
    }
  }
  std::vector<FootprintShape> shapes;
  shapes.reserve(items.size());
  double rd_max = 0.0;
  for (const Item& it : items) {
    FootprintShape sh = footprint_shape(cam, scene.pose, *it.e, it.scale);
    if (!sh.visible || sh.flux_lux_px2 <= 0.0) continue;
    // Skip emitters whose blurred image cannot reach the rect.
    const double reach = sh.support_radius_px() + sh.defocus_radius_px + 1.0;
    if (sh.centre_px.x() + reach < x0 || sh.centre_px.x() - reach > x0 + wp || sh.centre_px.y() + reach < y0 ||
        sh.centre_px.y() - reach > y0 + hp) {
      continue;
    }
    rd_max = std::max(rd_max, sh.defocus_radius_px);
    shapes.push_back(std::move(sh));
  }
  std::array<Eigen::Vector3d, 4> corners;
  double rd_plane = 0.0;
  if (draw_plane) {
    const Eigen::Vector3d right = bg.plane_axes_w.col(0) * (0.5 * bg.plane_width_m);
    const Eigen::Vector3d down_v = bg.plane_axes_w.col(1) * (0.5 * bg.plane_height_m);
    corners = {bg.plane_centre_w - right - down_v, bg.plane_centre_w + right - down_v,
               bg.plane_centre_w + right + down_v, bg.plane_centre_w - right + down_v};
    for (const Eigen::Vector3d& c : corners) {
      const double z = to_camera(scene.pose, c).z();
      if (z > 0.01) rd_plane = std::max(rd_plane, defocus_radius_px(cam, z));
    }
    upload_texture(bg.texture);
  }
  const auto lens_count = [&](double rd) {
    if (rd < cfg.min_defocus_px) return 1;
    const int n = static_cast<int>(std::ceil(2.0 * std::numbers::pi * rd * rd));
    return std::clamp(n + (n % 2), 4, cfg.max_aperture_samples - cfg.max_aperture_samples % 2);
  };
  // The plane is lens-sampled only when its defocus is at least kPlaneLensMinPx; a smaller
  // pillbox is folded into its Gaussian blur with the same variance R²/4 (one pass instead of N).
  const bool plane_lens = rd_plane >= kPlaneLensMinPx;
  const std::vector<Eigen::Vector2d> lens = lens_samples(lens_count(rd_max));
  const std::vector<Eigen::Vector2d> lens_plane = lens_samples(plane_lens ? lens_count(rd_plane) : 1);
  last_samples = static_cast<int>(std::max(lens.size(), lens_plane.size()));
  const double inv_n = 1.0 / static_cast<double>(lens.size());
  const double inv_n_plane = 1.0 / static_cast<double>(lens_plane.size());
  const double sigma_plane = plane_lens ? sigma : std::sqrt(sigma * sigma + 0.25 * rd_plane * rd_plane);

  const double f = focal_px(cam);
  const double k_focus = focus_factor(cam);
  const double inv_zf = std::isinf(cam.focus_distance_m) ? 0.0 : 1.0 / cam.focus_distance_m;
  const double a_m = aperture_radius_m(cam);
  const double backdrop = draw_background ? sensor_lux_lambertian(cam, bg.scene_lux, bg.reflectance) : 0.0;
  glBindVertexArray(vao);
  glActiveTexture(GL_TEXTURE0);
  make_target(result, wp, hp);

  // 1. Backdrop and textured plane at native resolution, defocused by lens sampling, then blurred.
  if (draw_plane) {
    make_target(plane, wp, hp);
    make_target(plane_tmp, wp, hp);
    glBindFramebuffer(GL_FRAMEBUFFER, plane.fbo);
    glViewport(0, 0, wp, hp);
    glClearColor(static_cast<float>(backdrop), 0.0f, 0.0f, 0.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
    glBlendEquation(GL_FUNC_ADD);
    glUseProgram(prog_plane);
    glBindTexture(GL_TEXTURE_2D, texture);
    glUniform1i(glGetUniformLocation(prog_plane, "u_tex"), 0);
    glUniform1f(glGetUniformLocation(prog_plane, "u_gain"), static_cast<float>(bg.texture_gain));
    glUniform1f(glGetUniformLocation(prog_plane, "u_backdrop"), static_cast<float>(bg.reflectance));
    glUniform1f(glGetUniformLocation(prog_plane, "u_scale"),
                static_cast<float>(sensor_lux_lambertian(cam, bg.scene_lux, 1.0) * inv_n_plane));
    const std::array<std::array<float, 2>, 4> uv{{{0.0f, 0.0f}, {1.0f, 0.0f}, {1.0f, 1.0f}, {0.0f, 1.0f}}};
    std::vector<float> v;
    for (const int idx : {0, 1, 2, 0, 2, 3}) {
      const Eigen::Vector3d& c = corners[static_cast<std::size_t>(idx)];
      v.insert(v.end(), {static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z()),
                         uv[static_cast<std::size_t>(idx)][0], uv[static_cast<std::size_t>(idx)][1]});
    }
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(), GL_STREAM_DRAW);
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 5 * sizeof(float), nullptr);
    glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, 5 * sizeof(float),
                          reinterpret_cast<const void*>(3 * sizeof(float)));  // NOLINT: GL offset idiom
    const Eigen::Matrix3d r_cw = scene.pose.rotation_wc.transpose();
    Eigen::Matrix4d world_to_cam = Eigen::Matrix4d::Identity();
    world_to_cam.topLeftCorner<3, 3>() = r_cw;
    world_to_cam.topRightCorner<3, 1>() = -(r_cw * scene.pose.position_w);
    for (const Eigen::Vector2d& a_unit : lens_plane) {
      const Eigen::Vector2d a = a_unit * a_m;  // lens point (m)
      // Camera frame → clip: x_clip = (2/Wp)[f x + (f k a_x/Z_f + c_x − X0) z − f k a_x] − z (same for y),
      // w = z, z_clip = z − 0.02 (near plane at 1 cm).
      Eigen::Matrix4d clip = Eigen::Matrix4d::Zero();
      clip(0, 0) = 2.0 * f / wp;
      clip(0, 2) = 2.0 * (f * k_focus * a.x() * inv_zf + cam.principal_x_px - x0) / wp - 1.0;
      clip(0, 3) = -2.0 * f * k_focus * a.x() / wp;
      clip(1, 1) = 2.0 * f / hp;
      clip(1, 2) = 2.0 * (f * k_focus * a.y() * inv_zf + cam.principal_y_px - y0) / hp - 1.0;
      clip(1, 3) = -2.0 * f * k_focus * a.y() / hp;
      clip(2, 2) = 1.0;
      clip(2, 3) = -0.02;
      clip(3, 2) = 1.0;
      const Eigen::Matrix4f m = (clip * world_to_cam).cast<float>();
      glUniformMatrix4fv(glGetUniformLocation(prog_plane, "u_clip"), 1, GL_FALSE, m.data());
      glDrawArrays(GL_TRIANGLES, 0, 6);
    }
    glDisable(GL_BLEND);
    // Gaussian lens blur at native resolution with pixel-integrated weights
    // w_k = Φ((k + ½)/σ) − Φ((k − ½)/σ), normalised; horizontal plane → plane_tmp, vertical → result.
    const int radius = std::min(kMaxBlurTaps, static_cast<int>(std::ceil(4.5 * sigma_plane)));
    std::array<float, kMaxBlurTaps + 1> wts{};
    double sum = 0.0;
    for (int k = 0; k <= radius; ++k) {
      const double w = 0.5 * (std::erfc(-(k + 0.5) / (sigma_plane * std::numbers::sqrt2)) -
                              std::erfc(-(k - 0.5) / (sigma_plane * std::numbers::sqrt2)));
      wts[static_cast<std::size_t>(k)] = static_cast<float>(w);
      sum += k == 0 ? w : 2.0 * w;
    }
    for (int k = 0; k <= radius; ++k) {
      wts[static_cast<std::size_t>(k)] = static_cast<float>(wts[static_cast<std::size_t>(k)] / sum);
    }
    glUseProgram(prog_blur);
    glUniform2f(glGetUniformLocation(prog_blur, "u_origin"), -1.0f, -1.0f);
    glUniform2f(glGetUniformLocation(prog_blur, "u_extent"), 2.0f, 2.0f);
    glUniform1i(glGetUniformLocation(prog_blur, "u_radius"), radius);
    glUniform1fv(glGetUniformLocation(prog_blur, "u_w"), radius + 1, wts.data());
    glUniform1i(glGetUniformLocation(prog_blur, "u_src"), 0);
    glBindFramebuffer(GL_FRAMEBUFFER, plane_tmp.fbo);
    glViewport(0, 0, wp, hp);
    glBindTexture(GL_TEXTURE_2D, plane.tex);
    glUniform2i(glGetUniformLocation(prog_blur, "u_dir"), 1, 0);
    draw_quad_px(-1.0, -1.0, 1.0, 1.0);
    glBindFramebuffer(GL_FRAMEBUFFER, result.fbo);
    glViewport(0, 0, wp, hp);
    glBindTexture(GL_TEXTURE_2D, plane_tmp.tex);
    glUniform2i(glGetUniformLocation(prog_blur, "u_dir"), 0, 1);
    draw_quad_px(-1.0, -1.0, 1.0, 1.0);
  } else {
    glBindFramebuffer(GL_FRAMEBUFFER, result.fbo);
    glViewport(0, 0, wp, hp);
    glClearColor(static_cast<float>(backdrop), 0.0f, 0.0f, 0.0f);
    glClear(GL_COLOR_BUFFER_BIT);
  }

  // 2. Emitters at s×s sub-samples, each lens sample shifting its image by δ(a, z).
  if (!shapes.empty()) {
    // Work only inside the emitters' bounding box (native px, relative to the grown rect).
    double bx0 = wp;
    double by0 = hp;
    double bx1 = 0.0;
    double by1 = 0.0;
    for (const FootprintShape& s : shapes) {
      double amax = 0.0;
      for (const FootprintDisk& d : s.emitter_disks) amax = std::max(amax, d.semi_major_px);
      const double reach = amax + 7.0 * sigma + s.defocus_radius_px + 2.0;
      bx0 = std::min(bx0, s.centre_px.x() - x0 - reach);
      by0 = std::min(by0, s.centre_px.y() - y0 - reach);
      bx1 = std::max(bx1, s.centre_px.x() - x0 + reach);
      by1 = std::max(by1, s.centre_px.y() - y0 + reach);
    }
    const int ix0 = std::clamp(static_cast<int>(std::floor(bx0)), 0, wp);
    const int iy0 = std::clamp(static_cast<int>(std::floor(by0)), 0, hp);
    const int ix1 = std::clamp(static_cast<int>(std::ceil(bx1)), 0, wp);
    const int iy1 = std::clamp(static_cast<int>(std::ceil(by1)), 0, hp);
    make_target(emit, wp * ss, hp * ss);
    glBindFramebuffer(GL_FRAMEBUFFER, emit.fbo);
    glViewport(0, 0, emit.w, emit.h);
    glEnable(GL_SCISSOR_TEST);
    glScissor(ix0 * ss, iy0 * ss, std::max(0, ix1 - ix0) * ss, std::max(0, iy1 - iy0) * ss);
    glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
    glUseProgram(prog_emitter);
    glUniform2f(glGetUniformLocation(prog_emitter, "u_origin"), static_cast<float>(x0), static_cast<float>(y0));
    glUniform2f(glGetUniformLocation(prog_emitter, "u_extent"), static_cast<float>(wp), static_cast<float>(hp));
    glUniform1f(glGetUniformLocation(prog_emitter, "u_inv_ss"), 1.0f / static_cast<float>(ss));
    glUniform1f(glGetUniformLocation(prog_emitter, "u_sigma"), static_cast<float>(sigma));
    for (const FootprintShape& s : shapes) {
      const double co = std::cos(s.orientation_rad);
      const double si = std::sin(s.orientation_rad);
      std::array<float, 2 * kMaxDisks> ab{};
      std::array<float, kMaxDisks> w{};
      const int nd = std::min<int>(kMaxDisks, static_cast<int>(s.emitter_disks.size()));
      double amax = 0.0;
      for (int k = 0; k < nd; ++k) {
        const FootprintDisk& d = s.emitter_disks[static_cast<std::size_t>(k)];
        const double aa = std::max(d.semi_major_px, 1e-4);
        const double bb = std::max(d.semi_minor_px, 1e-4);
        ab[static_cast<std::size_t>(2 * k)] = static_cast<float>(aa);
        ab[static_cast<std::size_t>(2 * k + 1)] = static_cast<float>(bb);
        w[static_cast<std::size_t>(k)] =
            static_cast<float>(d.flux_fraction * s.flux_lux_px2 * inv_n / (std::numbers::pi * aa * bb));
        amax = std::max(amax, aa);
      }
      glUniform2f(glGetUniformLocation(prog_emitter, "u_axis"), static_cast<float>(co), static_cast<float>(si));
      glUniform1i(glGetUniformLocation(prog_emitter, "u_ndisks"), nd);
      glUniform2fv(glGetUniformLocation(prog_emitter, "u_ab"), nd, ab.data());
      glUniform1fv(glGetUniformLocation(prog_emitter, "u_w"), nd, w.data());
      const double half = amax + 7.0 * sigma + 1.0 / ss;
      for (const Eigen::Vector2d& a_unit : lens) {
        const Eigen::Vector2d c = s.centre_px + aperture_shift_px(cam, s.depth_m, a_unit);
        glUniform2f(glGetUniformLocation(prog_emitter, "u_centre"), static_cast<float>(c.x()),
                    static_cast<float>(c.y()));
        draw_quad_px(c.x() - half, c.y() - half, c.x() + half, c.y() + half);
      }
    }
    // 3. Pixel-area integration of the emitters (box over s×s), added onto the background.
    glUseProgram(prog_down);
    glBindFramebuffer(GL_FRAMEBUFFER, result.fbo);
    glViewport(0, 0, wp, hp);
    glBindTexture(GL_TEXTURE_2D, emit.tex);
    glUniform2f(glGetUniformLocation(prog_down, "u_origin"), 0.0f, 0.0f);
    glUniform2f(glGetUniformLocation(prog_down, "u_extent"), static_cast<float>(wp), static_cast<float>(hp));
    glUniform1i(glGetUniformLocation(prog_down, "u_src"), 0);
    glUniform1i(glGetUniformLocation(prog_down, "u_ss"), ss);
    glUniform2i(glGetUniformLocation(prog_down, "u_offset"), 0, 0);
    glScissor(ix0, iy0, std::max(0, ix1 - ix0), std::max(0, iy1 - iy0));
    draw_quad_px(ix0, iy0, ix1, iy1);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_BLEND);
  }

  glBindFramebuffer(GL_FRAMEBUFFER, result.fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(margin, margin, rect.width, rect.height, GL_RED, GL_FLOAT, out.data());
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) throw Error("OSMesa renderer: GL error " + std::to_string(err));
}

}  // namespace evlink::render

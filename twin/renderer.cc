#include "twin/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>

#include <opencv2/core.hpp>

#include "twin/egl_context.h"

namespace vfas::twin {
namespace {

// Lighting: a surface seen head-on shows ambient + diffuse = 1 times its colour.
constexpr float kAmbient = 0.35f;
constexpr float kDiffuse = 0.65f;

// Positions and normals in the mesh frame, normals out in the camera's optical frame. The
// fragment shader rebuilds the camera-frame point from the window position and 1 / w_clip
// (= 1 / depth along the optical axis), so that only the normal needs interpolating: less
// per-triangle data for the rasteriser to bin. Outputs: the headlight-lit surface colour,
// and (depth along the optical axis in metres, |cos| of the angle between the normal and the
// view ray).
constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 p_mesh;
layout(location = 1) in vec3 n_mesh;
uniform mat4 X_camera_mesh;
uniform mat4 projection;
out vec3 n_camera;
out vec3 p_pattern;
void main() {
  n_camera = mat3(X_camera_mesh) * n_mesh;
  p_pattern = p_mesh;
  gl_Position = projection * (X_camera_mesh * vec4(p_mesh, 1.0));
}
)";

// window_to_ray maps window coordinates (x, y) to the view ray's (x / z, y / z):
// ((x - 1/2 - cx) / fx, (y - 1/2 - cy) / fy), see Projection().
// The printed pattern (DrawItem::texture): smooth, aperiodic-looking bands of about a
// centimetre, a function of the surface point in the mesh frame, so that it moves with the body.
constexpr const char* kFragmentShader = R"(#version 330 core
in vec3 n_camera;
in vec3 p_pattern;
uniform vec3 color;
uniform float texture_contrast;
uniform vec4 window_to_ray;
uniform float ambient;
uniform float diffuse;
layout(location = 0) out vec4 out_color;
layout(location = 1) out vec2 out_depth_cos;
void main() {
  vec3 ray = vec3(gl_FragCoord.xy * window_to_ray.xy + window_to_ray.zw, 1.0);
  float cos_incidence = abs(dot(normalize(n_camera), ray)) * inversesqrt(dot(ray, ray));
  float print = 1.0;
  if (texture_contrast > 0.0) {
    vec3 q = p_pattern * 180.0;
    float a = sin(q.x + 1.7 * sin(0.77 * q.y + 0.31 * q.z));
    float b = sin(0.83 * q.y + 1.9 * sin(0.61 * q.z + 0.43 * q.x));
    float c = sin(0.71 * q.z + 1.3 * sin(0.93 * q.x + 0.52 * q.y));
    print = 1.0 - texture_contrast * (0.5 - 0.25 * (a * b + c));
  }
  out_color = vec4(color * print * (ambient + diffuse * cos_incidence), 1.0);
  out_depth_cos = vec2(1.0 / gl_FragCoord.w, cos_incidence);
}
)";

std::string GlErrorHex(GLenum error) {
  char code[16];
  std::snprintf(code, sizeof(code), "0x%04X", static_cast<unsigned>(error));
  return code;
}

/// Throws naming `where` and the GL error code if the GL has recorded an error.
void ThrowIfGlError(const char* where) {
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) {
    throw std::runtime_error(std::string("OpenGL error ") + GlErrorHex(error) + " in " + where);
  }
}

GLuint CompileShader(GLenum stage, const char* source) {
  const GLuint shader = glCreateShader(stage);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLchar log[2048] = {};
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    glDeleteShader(shader);
    throw std::runtime_error(std::string("glCompileShader(") +
                             (stage == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                             ") failed: " + log);
  }
  return shader;
}

GLuint LinkProgram() {
  const GLuint vertex = CompileShader(GL_VERTEX_SHADER, kVertexShader);
  GLuint fragment = 0;
  try {
    fragment = CompileShader(GL_FRAGMENT_SHADER, kFragmentShader);
  } catch (...) {
    glDeleteShader(vertex);
    throw;
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, vertex);
  glAttachShader(program, fragment);
  glLinkProgram(program);
  glDeleteShader(vertex);
  glDeleteShader(fragment);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLchar log[2048] = {};
    glGetProgramInfoLog(program, sizeof(log), nullptr, log);
    glDeleteProgram(program);
    throw std::runtime_error(std::string("glLinkProgram failed: ") + log);
  }
  return program;
}

GLint UniformLocation(GLuint program, const char* name) {
  const GLint location = glGetUniformLocation(program, name);
  if (location < 0) {
    throw std::runtime_error(std::string("glGetUniformLocation: no uniform ") + name);
  }
  return location;
}

/// OpenGL clip coordinates from camera-frame points (optical frame: z forward, x right,
/// y down), column-major. Image pixel (u, v), whose centre is at continuous image
/// coordinates (u, v) as in core::CameraIntrinsics, covers window coordinates
/// [u, u + 1) x [v, v + 1): window y grows with the image row, so GL's bottom row is the
/// image's top row and glReadPixels returns rows top first. Depth [near, far] maps to
/// NDC z [-1, 1]; clipping removes what lies outside.
Eigen::Matrix4f Projection(const core::CameraIntrinsics& k, double near_m, double far_m) {
  const double w = k.width;
  const double h = k.height;
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  // x_window = fx X / Z + cx + 1/2, x_ndc = 2 x_window / w - 1, and likewise for y.
  p(0, 0) = 2.0 * k.fx / w;
  p(0, 2) = (2.0 * k.cx + 1.0) / w - 1.0;
  p(1, 1) = 2.0 * k.fy / h;
  p(1, 2) = (2.0 * k.cy + 1.0) / h - 1.0;
  p(2, 2) = (far_m + near_m) / (far_m - near_m);
  p(2, 3) = -2.0 * far_m * near_m / (far_m - near_m);
  p(3, 2) = 1.0;
  return p.cast<float>();
}

void CheckView(const CameraView& view) {
  view.intrinsics.Validate();
  if (!(std::isfinite(view.near_m) && std::isfinite(view.far_m) && view.near_m > 0.0 &&
        view.far_m > view.near_m)) {
    std::ostringstream s;
    s << "Renderer::Render: need 0 < near_m < far_m (finite), got near_m=" << view.near_m
      << " far_m=" << view.far_m;
    throw std::invalid_argument(s.str());
  }
}

/// Sets the pack row length so glReadPixels fills `mat` row by row, padding included.
void SetPackRowLength(const cv::Mat& mat) {
  glPixelStorei(GL_PACK_ROW_LENGTH, static_cast<GLint>(mat.step[0] / mat.elemSize()));
}

/// One uploaded mesh: interleaved (position, normal) floats and triangle indices.
struct GpuMesh {
  GLuint vertex_buffer = 0;
  GLuint index_buffer = 0;
  GLsizei num_indices = 0;
};

}  // namespace

DrawItem ShapeItem(MeshId mesh, const Shape& shape, const Eigen::Isometry3d& T_world_mesh) {
  return DrawItem{mesh, T_world_mesh, shape.color, shape.texture};
}

EglPlatform ParseEglPlatform(const std::string& name) {
  if (name == "auto") return EglPlatform::kAuto;
  if (name == "surfaceless") return EglPlatform::kSurfaceless;
  if (name == "device") return EglPlatform::kDevice;
  throw std::invalid_argument("ParseEglPlatform: unknown EGL platform \"" + name +
                              "\"; expected \"auto\", \"surfaceless\" or \"device\"");
}

// The GL objects below belong to `egl`'s context, which shares them with no other, and are
// freed with it.
struct Renderer::Impl {
  explicit Impl(const RendererOptions& options);

  // Reallocates the framebuffer's attachments when the image size changes.
  void ResizeFramebuffer(int width, int height);

  internal::EglContext egl;
  Rgba background;
  std::string description;
  GLuint program = 0;
  GLint projection_location = -1;
  GLint camera_mesh_location = -1;
  GLint color_location = -1;
  GLint texture_location = -1;
  GLint window_to_ray_location = -1;
  GLuint vertex_array = 0;
  GLuint framebuffer = 0;
  GLuint color_buffer = 0;      // GL_RGBA8
  GLuint depth_cos_buffer = 0;  // GL_RG32F: (depth along the optical axis, m; |cos incidence|)
  GLuint depth_buffer = 0;      // GL_DEPTH_COMPONENT24, for hidden-surface removal only
  int width = 0;
  int height = 0;
  std::vector<GpuMesh> meshes;
  std::vector<std::pair<double, std::size_t>> draw_order;  // (origin depth m, item index)
  cv::Mat depth_cos;  // CV_32FC2 readback of depth_cos_buffer, split into the outputs
};

Renderer::Impl::Impl(const RendererOptions& options)
    : egl(options.platform, options.device_index), background(options.background) {
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  if (renderer == nullptr) {
    throw std::runtime_error("glGetString(GL_RENDERER) returned null: OpenGL error " +
                             GlErrorHex(glGetError()));
  }
  description = std::string(renderer) + " [" + egl.platform_label() + "]";

  program = LinkProgram();
  projection_location = UniformLocation(program, "projection");
  camera_mesh_location = UniformLocation(program, "X_camera_mesh");
  color_location = UniformLocation(program, "color");
  texture_location = UniformLocation(program, "texture_contrast");
  window_to_ray_location = UniformLocation(program, "window_to_ray");
  glUseProgram(program);
  glUniform1f(UniformLocation(program, "ambient"), kAmbient);
  glUniform1f(UniformLocation(program, "diffuse"), kDiffuse);

  glGenVertexArrays(1, &vertex_array);
  glBindVertexArray(vertex_array);
  glEnableVertexAttribArray(0);
  glEnableVertexAttribArray(1);
  glGenFramebuffers(1, &framebuffer);

  // Meshes are drawn from both sides (|cos| shading): file meshes need not be closed.
  glDisable(GL_CULL_FACE);
  glDisable(GL_DITHER);
  glDisable(GL_BLEND);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  ThrowIfGlError("Renderer setup");
}

void Renderer::Impl::ResizeFramebuffer(int new_width, int new_height) {
  if (new_width == width && new_height == height) return;
  if (color_buffer == 0) {
    GLuint renderbuffers[3];
    glGenRenderbuffers(3, renderbuffers);
    color_buffer = renderbuffers[0];
    depth_cos_buffer = renderbuffers[1];
    depth_buffer = renderbuffers[2];
  }
  glBindRenderbuffer(GL_RENDERBUFFER, color_buffer);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, new_width, new_height);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_cos_buffer);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RG32F, new_width, new_height);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_buffer);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, new_width, new_height);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_buffer);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER,
                            depth_cos_buffer);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_buffer);
  const GLenum draw_buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glDrawBuffers(2, draw_buffers);
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    throw std::runtime_error("glCheckFramebufferStatus: framebuffer of " +
                             std::to_string(new_width) + " x " + std::to_string(new_height) +
                             " is incomplete, status " + GlErrorHex(status));
  }
  ThrowIfGlError("Renderer framebuffer allocation");
  width = new_width;
  height = new_height;
  depth_cos.create(height, width, CV_32FC2);
}

Renderer::Renderer(const RendererOptions& options) : impl_(std::make_unique<Impl>(options)) {}

Renderer::~Renderer() = default;

MeshId Renderer::AddMesh(const TriangleMesh& mesh) {
  if (mesh.normals.size() != mesh.vertices.size()) {
    throw std::invalid_argument("Renderer::AddMesh: " + std::to_string(mesh.normals.size()) +
                                " normals for " + std::to_string(mesh.vertices.size()) +
                                " vertices");
  }
  if (mesh.indices.size() % 3 != 0) {
    throw std::invalid_argument("Renderer::AddMesh: " + std::to_string(mesh.indices.size()) +
                                " indices is not a multiple of 3");
  }
  for (std::size_t i = 0; i < mesh.indices.size(); ++i) {
    if (mesh.indices[i] >= mesh.vertices.size()) {
      throw std::invalid_argument("Renderer::AddMesh: index " + std::to_string(i) + " is " +
                                  std::to_string(mesh.indices[i]) + ", but there are only " +
                                  std::to_string(mesh.vertices.size()) + " vertices");
    }
  }
  if (mesh.indices.size() > static_cast<std::size_t>(std::numeric_limits<GLsizei>::max())) {
    throw std::invalid_argument("Renderer::AddMesh: too many indices (" +
                                std::to_string(mesh.indices.size()) + ")");
  }
  impl_->egl.MakeCurrent();

  // (vertices, normals) -> interleaved px py pz nx ny nz
  std::vector<float> interleaved;
  interleaved.reserve(6 * mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    interleaved.insert(interleaved.end(), mesh.vertices[i].data(), mesh.vertices[i].data() + 3);
    interleaved.insert(interleaved.end(), mesh.normals[i].data(), mesh.normals[i].data() + 3);
  }
  GpuMesh gpu;
  gpu.num_indices = static_cast<GLsizei>(mesh.indices.size());
  glGenBuffers(1, &gpu.vertex_buffer);
  glGenBuffers(1, &gpu.index_buffer);
  glBindBuffer(GL_ARRAY_BUFFER, gpu.vertex_buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * sizeof(float)),
               interleaved.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gpu.index_buffer);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(std::uint32_t)),
               mesh.indices.data(), GL_STATIC_DRAW);
  impl_->meshes.push_back(gpu);
  ThrowIfGlError("Renderer::AddMesh");
  return static_cast<MeshId>(impl_->meshes.size() - 1);
}

void Renderer::Render(const std::vector<DrawItem>& items, const CameraView& view,
                      RenderOutput* out) {
  if (out == nullptr) throw std::invalid_argument("Renderer::Render: out is null");
  CheckView(view);
  for (const DrawItem& item : items) {
    if (item.mesh >= impl_->meshes.size()) {
      throw std::invalid_argument("Renderer::Render: mesh id " + std::to_string(item.mesh) +
                                  " was never added (" + std::to_string(impl_->meshes.size()) +
                                  " meshes)");
    }
  }
  Impl& r = *impl_;
  const core::CameraIntrinsics& k = view.intrinsics;
  r.egl.MakeCurrent();
  r.ResizeFramebuffer(k.width, k.height);

  // clear: background colour, no depth and no incidence
  glBindFramebuffer(GL_FRAMEBUFFER, r.framebuffer);
  glViewport(0, 0, k.width, k.height);
  const GLfloat background[] = {r.background.r, r.background.g, r.background.b, 1.0f};
  const GLfloat no_hit[] = {0.0f, 0.0f, 0.0f, 0.0f};
  const GLfloat far_depth = 1.0f;
  glClearBufferfv(GL_COLOR, 0, background);
  glClearBufferfv(GL_COLOR, 1, no_hit);
  glClearBufferfv(GL_DEPTH, 0, &far_depth);

  // (items, view) -> framebuffer
  glUseProgram(r.program);
  glBindVertexArray(r.vertex_array);
  const Eigen::Matrix4f projection = Projection(k, view.near_m, view.far_m);
  glUniformMatrix4fv(r.projection_location, 1, GL_FALSE, projection.data());
  glUniform4f(r.window_to_ray_location, static_cast<float>(1.0 / k.fx),
              static_cast<float>(1.0 / k.fy), static_cast<float>(-(k.cx + 0.5) / k.fx),
              static_cast<float>(-(k.cy + 0.5) / k.fy));
  const Eigen::Isometry3d T_camera_world = view.T_world_camera.inverse();
  // Front to back by the depth of each item's origin, so that the depth test rejects hidden
  // fragments before they are shaded (on llvmpipe this saves about a tenth of the frame).
  r.draw_order.clear();
  for (std::size_t i = 0; i < items.size(); ++i) {
    r.draw_order.emplace_back((T_camera_world * items[i].T_world_mesh.translation()).z(), i);
  }
  std::sort(r.draw_order.begin(), r.draw_order.end());
  for (const auto& [origin_depth_m, index] : r.draw_order) {
    const DrawItem& item = items[index];
    const GpuMesh& mesh = r.meshes[item.mesh];
    if (mesh.num_indices == 0) continue;
    // Composed in double so that large world coordinates keep their precision.
    const Eigen::Matrix4f X_camera_mesh =
        (T_camera_world * item.T_world_mesh).matrix().cast<float>();
    glUniformMatrix4fv(r.camera_mesh_location, 1, GL_FALSE, X_camera_mesh.data());
    glUniform3f(r.color_location, item.color.r, item.color.g, item.color.b);
    glUniform1f(r.texture_location, std::clamp(item.texture, 0.0f, 1.0f));
    glBindBuffer(GL_ARRAY_BUFFER, mesh.vertex_buffer);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<const void*>(3 * sizeof(float)));
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, mesh.index_buffer);
    glDrawElements(GL_TRIANGLES, mesh.num_indices, GL_UNSIGNED_INT, nullptr);
  }

  // framebuffer -> (color, depth, cos_incidence); GL rows come top row first (see Projection)
  out->color.create(k.height, k.width, CV_8UC3);
  out->depth.create(k.height, k.width, CV_32FC1);
  out->cos_incidence.create(k.height, k.width, CV_32FC1);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  SetPackRowLength(out->color);
  glReadPixels(0, 0, k.width, k.height, GL_RGB, GL_UNSIGNED_BYTE, out->color.data);
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  SetPackRowLength(r.depth_cos);
  glReadPixels(0, 0, k.width, k.height, GL_RG, GL_FLOAT, r.depth_cos.data);
  ThrowIfGlError("Renderer::Render");
  cv::Mat planes[] = {out->depth, out->cos_incidence};
  cv::split(r.depth_cos, planes);
}

const std::string& Renderer::description() const { return impl_->description; }

}  // namespace vfas::twin

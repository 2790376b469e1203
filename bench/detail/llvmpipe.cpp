// The llvmpipe peer: EGL surfaceless + OpenGL 3.3 core into an FBO. The
// projection is tessera's own for DepthFormat::kF32, moved to OpenGL's clip
// convention (z in [-w, w]), so both renderers see the same frustum.
#include "detail/llvmpipe.h"

#include <cstdlib>
#include <vector>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <glm/gtc/type_ptr.hpp>

namespace tessera::bench {

namespace {

constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position;
uniform mat4 clip_from_object;
uniform mat4 view_from_object;
out vec3 view_position;
void main() {
  view_position = (view_from_object * vec4(position, 1.0)).xyz;
  gl_Position = clip_from_object * vec4(position, 1.0);
})";

constexpr const char* kDepthOnlyFragmentShader = R"(#version 330 core
void main() {})";

// tessera's flat shading (shade.h): colour · (0.15 + 0.85·max(0, N·L)), N the
// face normal turned towards the eye, L fixed to the camera. The face normal
// comes from the derivatives of the view position, constant over a triangle.
constexpr const char* kFlatFragmentShader = R"(#version 330 core
in vec3 view_position;
out vec4 colour;
void main() {
  vec3 n = normalize(cross(dFdx(view_position), dFdy(view_position)));
  if (dot(n, -view_position) < 0.0) n = -n;
  vec3 l = normalize(vec3(-0.4, 0.6, 1.0));
  colour = vec4(vec3(0.8) * (0.15 + 0.85 * max(0.0, dot(n, l))), 1.0);
})";

[[noreturn]] void FailGl(const std::string& what) { Fail("llvmpipe peer", what); }

GLuint Compile(GLenum kind, const char* source) {
  const GLuint shader = glCreateShader(kind);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {};
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    FailGl(std::string("shader does not compile: ") + log);
  }
  return shader;
}

GLuint Link(const char* fragment_source) {
  const GLuint program = glCreateProgram();
  const GLuint vs = Compile(GL_VERTEX_SHADER, kVertexShader);
  const GLuint fs = Compile(GL_FRAGMENT_SHADER, fragment_source);
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) FailGl("program does not link");
  return program;
}

}  // namespace

struct LlvmpipeContext::Impl {
  int width = 0;
  int height = 0;
  int threads = 0;
  std::string renderer;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  GLuint fbo = 0, colour_rb = 0, depth_rb = 0;
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLuint depth_program = 0, flat_program = 0;
  GLsizei num_indices = 0;
  glm::mat4 clip_from_object{1.0f};
  glm::mat4 view_from_object{1.0f};

  void CreateContext();
  void CreateFramebuffer();
};

void LlvmpipeContext::Impl::CreateContext() {
  display = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY) FailGl("no EGL surfaceless display (Mesa's libegl-mesa0)");
  if (!eglInitialize(display, nullptr, nullptr)) FailGl("eglInitialize failed");
  if (!eglBindAPI(EGL_OPENGL_API)) FailGl("eglBindAPI(EGL_OPENGL_API) failed");
  // EGL_SURFACE_TYPE defaults to EGL_WINDOW_BIT, which a surfaceless display has none of.
  const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                   EGL_PBUFFER_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint num_configs = 0;
  if (!eglChooseConfig(display, config_attribs, &config, 1, &num_configs) || num_configs < 1) {
    FailGl("no EGL config renders OpenGL");
  }
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
  if (context == EGL_NO_CONTEXT) FailGl("no OpenGL 3.3 core context");
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    FailGl("eglMakeCurrent without a surface failed");
  }
  renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  if (renderer.find("llvmpipe") == std::string::npos) {
    FailGl("the renderer is '" + renderer + "', not llvmpipe");
  }
}

void LlvmpipeContext::Impl::CreateFramebuffer() {
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glGenRenderbuffers(1, &colour_rb);
  glBindRenderbuffer(GL_RENDERBUFFER, colour_rb);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_rb);
  glGenRenderbuffers(1, &depth_rb);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_rb);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    FailGl("the framebuffer object is incomplete");
  }
  glViewport(0, 0, width, height);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);  // ties keep the earlier triangle, as tessera's reference
  glClearDepth(1.0);
  glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
  depth_program = Link(kDepthOnlyFragmentShader);
  flat_program = Link(kFlatFragmentShader);
}

LlvmpipeContext::LlvmpipeContext(int width, int height, int threads)
    : impl_(std::make_unique<Impl>()) {
  impl_->width = width;
  impl_->height = height;
  impl_->threads = threads;
  // Read by Mesa when the display initialises its screen (lp_screen.c).
  setenv("LP_NUM_THREADS", std::to_string(threads).c_str(), 1);
  setenv("LIBGL_ALWAYS_SOFTWARE", "1", 1);
  setenv("GALLIUM_DRIVER", "llvmpipe", 1);
  impl_->CreateContext();
  impl_->CreateFramebuffer();
}

LlvmpipeContext::~LlvmpipeContext() {
  Impl& g = *impl_;
  if (g.context != EGL_NO_CONTEXT) {
    glDeleteBuffers(1, &g.vbo);
    glDeleteBuffers(1, &g.ibo);
    glDeleteVertexArrays(1, &g.vao);
    glDeleteProgram(g.depth_program);
    glDeleteProgram(g.flat_program);
    glDeleteRenderbuffers(1, &g.colour_rb);
    glDeleteRenderbuffers(1, &g.depth_rb);
    glDeleteFramebuffers(1, &g.fbo);
    eglMakeCurrent(g.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(g.display, g.context);
  }
  if (g.display != EGL_NO_DISPLAY) eglTerminate(g.display);
  eglReleaseThread();
}

void LlvmpipeContext::Upload(const scene::Scene& scene) {
  Impl& g = *impl_;
  if (scene.instances.empty()) FailGl("the scene has no instance to upload");
  const scene::Instance& instance = scene.instances[0];
  const scene::Mesh& mesh = scene.meshes.at(instance.mesh);
  std::vector<float> xyz(mesh.num_vertices() * 3);
  for (std::size_t i = 0; i < mesh.num_vertices(); ++i) {
    xyz[3 * i] = mesh.x[i];
    xyz[3 * i + 1] = mesh.y[i];
    xyz[3 * i + 2] = mesh.z[i];
  }
  if (g.vao == 0) {
    glGenVertexArrays(1, &g.vao);
    glGenBuffers(1, &g.vbo);
    glGenBuffers(1, &g.ibo);
  }
  glBindVertexArray(g.vao);
  glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(xyz.size() * sizeof(float)), xyz.data(),
               GL_STATIC_DRAW);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
  glEnableVertexAttribArray(0);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(std::uint32_t)),
               mesh.indices.data(), GL_STATIC_DRAW);
  g.num_indices = static_cast<GLsizei>(mesh.indices.size());

  // OpenGL clip z is 2·z_tessera − w when tessera's z/w is window depth in [0,1]
  // (kF32: near→0, far→1), so OpenGL's window depth equals tessera's.
  const double aspect = static_cast<double>(scene.width) / scene.height;
  glm::dmat4 projection = scene::ProjectionMatrix(scene.camera, aspect, DepthFormat::kF32);
  glm::dmat4 to_gl(1.0);
  to_gl[2][2] = 2.0;   // column 2 (z), row 2
  to_gl[3][2] = -1.0;  // column 3 (w), row 2
  const glm::dmat4 view_from_object = scene::ViewMatrix(scene.camera) * instance.model;
  g.clip_from_object = glm::mat4(to_gl * projection * view_from_object);
  g.view_from_object = glm::mat4(view_from_object);
  glFinish();
}

void LlvmpipeContext::DrawFrame(GlShading shading, bool cull_back_faces) {
  Impl& g = *impl_;
  // Counter-clockwise front faces in window space (GL's default), as
  // tessera's default front face.
  if (cull_back_faces) {
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
  } else {
    glDisable(GL_CULL_FACE);
  }
  const bool flat = shading == GlShading::kFlat;
  const GLuint program = flat ? g.flat_program : g.depth_program;
  glUseProgram(program);
  glUniformMatrix4fv(glGetUniformLocation(program, "clip_from_object"), 1, GL_FALSE,
                     glm::value_ptr(g.clip_from_object));
  glUniformMatrix4fv(glGetUniformLocation(program, "view_from_object"), 1, GL_FALSE,
                     glm::value_ptr(g.view_from_object));
  glColorMask(flat, flat, flat, flat);
  glClear(flat ? (GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT) : GL_DEPTH_BUFFER_BIT);
  glDrawElements(GL_TRIANGLES, g.num_indices, GL_UNSIGNED_INT, nullptr);
  glFinish();
}

std::int64_t LlvmpipeContext::CountCoveredPixels() {
  Impl& g = *impl_;
  std::vector<float> depth(static_cast<std::size_t>(g.width) * g.height);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, g.width, g.height, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
  if (glGetError() != GL_NO_ERROR) FailGl("reading the depth buffer back failed");
  std::int64_t covered = 0;
  for (const float d : depth) covered += d < 1.0f ? 1 : 0;
  return covered;
}

const std::string& LlvmpipeContext::renderer() const { return impl_->renderer; }
int LlvmpipeContext::threads() const { return impl_->threads; }

}  // namespace tessera::bench

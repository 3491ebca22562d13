#include "sim/mujoco_renderer.h"

#include <EGL/eglext.h>

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

#include "core/error.h"

namespace craft::sim {
namespace {

std::mutex& egl_mutex() {
  static std::mutex m;
  return m;
}

// One display for the process: eglInitialize is reference-free in EGL 1.5, so terminating it from
// one renderer would pull it from under the others.
EGLDisplay shared_display() {
  static EGLDisplay display = EGL_NO_DISPLAY;
  if (display != EGL_NO_DISPLAY) return display;
  // Mesa picks the surfaceless platform from EGL_PLATFORM; the explicit platform display is the
  // same thing without depending on the environment.
  if (!std::getenv("EGL_PLATFORM")) setenv("EGL_PLATFORM", "surfaceless", 0);
  EGLDisplay d = EGL_NO_DISPLAY;
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display) {
    d = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  }
  if (d == EGL_NO_DISPLAY) d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  EGLint major = 0, minor = 0;
  if (d == EGL_NO_DISPLAY || !eglInitialize(d, &major, &minor)) {
    throw Error(
        "EGL: cannot initialise a surfaceless display (EGL error 0x" +
        std::to_string(eglGetError()) +
        "); install libegl-mesa0 and libgl1-mesa-dri, or record without images (render: false)");
  }
  display = d;
  return display;
}

}  // namespace

MujocoRenderer::MujocoRenderer(mjModel* model, int width, int height)
    : width_(width), height_(height), flipped_(static_cast<size_t>(width * height * 3)) {
  // Two workers' contexts on the one surfaceless display are not safe together in Debian's
  // Mesa 22.3 (swrast_dri.so): a rollout once segfaulted in it while the workers set up their
  // contexts, and a generation run later segfaulted in it while both were rendering. So
  // everything that touches GL, setup, render() and teardown, holds the EGL mutex.
  std::lock_guard<std::mutex> lock(egl_mutex());
  display_ = shared_display();
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE,
                                   EGL_PBUFFER_BIT,
                                   EGL_RED_SIZE,
                                   8,
                                   EGL_GREEN_SIZE,
                                   8,
                                   EGL_BLUE_SIZE,
                                   8,
                                   EGL_DEPTH_SIZE,
                                   24,
                                   EGL_RENDERABLE_TYPE,
                                   EGL_OPENGL_BIT,
                                   EGL_NONE};
  EGLConfig config;
  EGLint num = 0;
  if (!eglChooseConfig(display_, config_attribs, &config, 1, &num) || num < 1) {
    throw Error("EGL: no RGB8/depth24 OpenGL config on the surfaceless display");
  }
  if (!eglBindAPI(EGL_OPENGL_API)) throw Error("EGL: cannot bind the desktop OpenGL API");
  context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, nullptr);
  if (context_ == EGL_NO_CONTEXT) throw Error("EGL: cannot create an OpenGL context");
  make_current();
  model->vis.global.offwidth = std::max(model->vis.global.offwidth, width);
  model->vis.global.offheight = std::max(model->vis.global.offheight, height);
  mjv_defaultScene(&scene_);
  mjv_defaultOption(&option_);
  mjv_defaultCamera(&camera_);
  mjr_defaultContext(&context_mj_);
  mjv_makeScene(model, &scene_, 500);
  mjr_makeContext(model, &context_mj_, mjFONTSCALE_50);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_mj_);
  if (context_mj_.currentBuffer != mjFB_OFFSCREEN) {
    throw Error("MuJoCo: the offscreen framebuffer is not available in this OpenGL context");
  }
  camera_.type = mjCAMERA_FIXED;
}

MujocoRenderer::~MujocoRenderer() {
  std::lock_guard<std::mutex> lock(egl_mutex());
  // Not make_current(): a destructor must not throw. Should this fail, the GL objects go with
  // eglDestroyContext below.
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_);
  mjr_freeContext(&context_mj_);
  mjv_freeScene(&scene_);
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(display_, context_);
}

void MujocoRenderer::make_current() {
  if (eglGetCurrentContext() == context_) return;
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
    throw Error(
        "EGL: cannot make the context current (surfaceless contexts need "
        "EGL_KHR_surfaceless_context)");
  }
}

void MujocoRenderer::render(const mjModel* model, mjData* data, int camera_id, uint8_t* rgb) {
  std::lock_guard<std::mutex> lock(egl_mutex());
  make_current();
  camera_.fixedcamid = camera_id;
  mjv_updateScene(model, data, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  const mjrRect viewport = {0, 0, width_, height_};
  mjr_render(viewport, &scene_, &context_mj_);
  mjr_readPixels(flipped_.data(), nullptr, viewport, &context_mj_);
  // OpenGL rows run bottom-up.
  const size_t row = static_cast<size_t>(width_) * 3;
  for (int y = 0; y < height_; ++y) {
    std::memcpy(rgb + static_cast<size_t>(y) * row,
                flipped_.data() + static_cast<size_t>(height_ - 1 - y) * row, row);
  }
}

}  // namespace craft::sim

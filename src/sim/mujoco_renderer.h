#pragma once
// Internal to src/sim (not part of the public API): offscreen MuJoCo rendering through EGL on the
// CPU (Mesa llvmpipe). Each renderer owns its own EGL context and makes it current on the calling
// thread before drawing, so every worker thread can hold one. Their GL calls take turns (one
// mutex), since Debian's Mesa crashed with two contexts drawing at once.

#include <EGL/egl.h>
#include <mujoco/mujoco.h>

#include <cstdint>
#include <vector>

namespace craft::sim {

class MujocoRenderer {
 public:
  /// `model` must outlive the renderer; its offscreen buffer is enlarged to width x height.
  MujocoRenderer(mjModel* model, int width, int height);
  ~MujocoRenderer();
  MujocoRenderer(const MujocoRenderer&) = delete;
  MujocoRenderer& operator=(const MujocoRenderer&) = delete;

  /// Renders fixed camera `camera_id` into `rgb` ([height, width, 3], top row first).
  void render(const mjModel* model, mjData* data, int camera_id, uint8_t* rgb);

 private:
  void make_current();

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  int width_;
  int height_;
  mjvScene scene_;
  mjrContext context_mj_;
  mjvOption option_;
  mjvCamera camera_;
  std::vector<uint8_t> flipped_;
};

}  // namespace craft::sim

#pragma once

/// @file
/// Internal to the renderer: an EGL display and a surfaceless OpenGL context on it.

#include <EGL/egl.h>

#include <string>

#include "twin/renderer.h"

namespace vfas::twin::internal {

/// "EGL_BAD_ALLOC (0x3003)" and the like.
std::string EglErrorString(EGLint error);

/// An OpenGL (core profile >= 3.3) context with no surface, on a display of the chosen EGL
/// platform; rendering goes to framebuffer objects. The context is current on the
/// constructing thread when the constructor returns. Not thread-safe.
class EglContext final {
 public:
  /// Opens the display (see EglPlatform for how kAuto chooses) and creates the context.
  /// `device_index` is used by kDevice only. Throws std::runtime_error naming the failing
  /// EGL call and its error code.
  EglContext(EglPlatform platform, int device_index);
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  /// Makes this context current on the calling thread, unless it already is.
  void MakeCurrent() const;

  /// Which platform the display is on: "surfaceless" or "device N".
  const std::string& platform_label() const { return platform_label_; }

 private:
  // Opens `display` (already obtained from eglGetPlatformDisplay*) and creates the context;
  // on failure releases what it made and throws.
  void Open(EGLDisplay display, bool tracks_references, std::string label);
  void Release() noexcept;

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  // With EGL_KHR_display_reference, eglInitialize/eglTerminate are reference counted, so
  // this object may terminate the display it initialised. Without it, EGL displays are
  // process-wide singletons shared with other contexts and are left initialised.
  bool tracks_references_ = false;
  bool initialized_ = false;
  std::string platform_label_;
};

}  // namespace vfas::twin::internal

#include "twin/egl_context.h"

#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <EGL/eglext.h>

namespace vfas::twin::internal {
namespace {

/// True when the space-separated `extensions` list contains `name` as a whole word.
bool HasExtension(const char* extensions, const std::string& name) {
  if (extensions == nullptr) return false;
  std::istringstream words(extensions);
  std::string word;
  while (words >> word) {
    if (word == name) return true;
  }
  return false;
}

[[noreturn]] void ThrowEglError(const std::string& call) {
  throw std::runtime_error(call + " failed: " + EglErrorString(eglGetError()));
}

template <typename Function>
Function GetProc(const char* name) {
  auto* proc = reinterpret_cast<Function>(eglGetProcAddress(name));
  if (proc == nullptr) {
    throw std::runtime_error(std::string("eglGetProcAddress(\"") + name +
                             "\") returned null: " + EglErrorString(eglGetError()));
  }
  return proc;
}

/// The client extensions (those of EGL_NO_DISPLAY), or "" where EGL has none.
const char* ClientExtensions() {
  const char* extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (extensions == nullptr) {
    eglGetError();  // EGL_BAD_DISPLAY: no EGL_EXT_client_extensions; clear it.
    return "";
  }
  return extensions;
}

void RequireClientExtension(const char* extensions, const std::string& name) {
  if (!HasExtension(extensions, name)) {
    throw std::runtime_error("EGL client extension " + name +
                             " is not available; client extensions: \"" + extensions + "\"");
  }
}

/// The EGL devices, via EGL_EXT_device_enumeration.
std::vector<EGLDeviceEXT> QueryDevices() {
  const auto query_devices = GetProc<PFNEGLQUERYDEVICESEXTPROC>("eglQueryDevicesEXT");
  EGLint count = 0;
  if (!query_devices(0, nullptr, &count)) ThrowEglError("eglQueryDevicesEXT");
  std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(count));
  if (count > 0 && !query_devices(count, devices.data(), &count)) {
    ThrowEglError("eglQueryDevicesEXT");
  }
  devices.resize(static_cast<std::size_t>(count));
  return devices;
}

/// True for devices backed by real hardware: a DRM node or CUDA, and not Mesa's software
/// (llvmpipe) device.
bool IsHardwareDevice(EGLDeviceEXT device) {
  const auto query_string = GetProc<PFNEGLQUERYDEVICESTRINGEXTPROC>("eglQueryDeviceStringEXT");
  const char* extensions = query_string(device, EGL_EXTENSIONS);
  if (extensions == nullptr) {
    eglGetError();
    return false;
  }
  if (HasExtension(extensions, "EGL_MESA_device_software")) return false;
  return HasExtension(extensions, "EGL_EXT_device_drm") ||
         HasExtension(extensions, "EGL_EXT_device_drm_render_node") ||
         HasExtension(extensions, "EGL_NV_device_cuda");
}

}  // namespace

std::string EglErrorString(EGLint error) {
  struct Named {
    EGLint code;
    const char* name;
  };
  static constexpr Named kErrors[] = {
      {EGL_SUCCESS, "EGL_SUCCESS"},
      {EGL_NOT_INITIALIZED, "EGL_NOT_INITIALIZED"},
      {EGL_BAD_ACCESS, "EGL_BAD_ACCESS"},
      {EGL_BAD_ALLOC, "EGL_BAD_ALLOC"},
      {EGL_BAD_ATTRIBUTE, "EGL_BAD_ATTRIBUTE"},
      {EGL_BAD_CONFIG, "EGL_BAD_CONFIG"},
      {EGL_BAD_CONTEXT, "EGL_BAD_CONTEXT"},
      {EGL_BAD_CURRENT_SURFACE, "EGL_BAD_CURRENT_SURFACE"},
      {EGL_BAD_DISPLAY, "EGL_BAD_DISPLAY"},
      {EGL_BAD_MATCH, "EGL_BAD_MATCH"},
      {EGL_BAD_NATIVE_PIXMAP, "EGL_BAD_NATIVE_PIXMAP"},
      {EGL_BAD_NATIVE_WINDOW, "EGL_BAD_NATIVE_WINDOW"},
      {EGL_BAD_PARAMETER, "EGL_BAD_PARAMETER"},
      {EGL_BAD_SURFACE, "EGL_BAD_SURFACE"},
      {EGL_CONTEXT_LOST, "EGL_CONTEXT_LOST"},
  };
  const char* name = "unknown EGL error";
  for (const Named& e : kErrors) {
    if (e.code == error) name = e.name;
  }
  char code[16];
  std::snprintf(code, sizeof(code), "0x%04X", static_cast<unsigned>(error));
  return std::string(name) + " (" + code + ")";
}

EglContext::EglContext(EglPlatform platform, int device_index) {
  const char* client_extensions = ClientExtensions();
  const bool tracks_references = HasExtension(client_extensions, "EGL_KHR_display_reference");

  // (platform) -> display on the surfaceless Mesa platform.
  const auto open_surfaceless = [&] {
    RequireClientExtension(client_extensions, "EGL_MESA_platform_surfaceless");
    const EGLAttrib attributes[] = {EGL_TRACK_REFERENCES_KHR, EGL_TRUE, EGL_NONE};
    const EGLDisplay display =
        eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY,
                              tracks_references ? attributes : nullptr);
    if (display == EGL_NO_DISPLAY) {
      ThrowEglError("eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA)");
    }
    Open(display, tracks_references, "surfaceless");
  };
  // (device) -> display on the EGL device platform.
  const auto open_device = [&](EGLDeviceEXT device, int index) {
    const auto get_platform_display =
        GetProc<PFNEGLGETPLATFORMDISPLAYEXTPROC>("eglGetPlatformDisplayEXT");
    const EGLint attributes[] = {EGL_TRACK_REFERENCES_KHR, EGL_TRUE, EGL_NONE};
    const EGLDisplay display = get_platform_display(EGL_PLATFORM_DEVICE_EXT, device,
                                                    tracks_references ? attributes : nullptr);
    if (display == EGL_NO_DISPLAY) {
      ThrowEglError("eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, device " +
                    std::to_string(index) + ")");
    }
    Open(display, tracks_references, "device " + std::to_string(index));
  };
  const bool has_device_platform = HasExtension(client_extensions, "EGL_EXT_device_enumeration") &&
                                   HasExtension(client_extensions, "EGL_EXT_platform_device");

  switch (platform) {
    case EglPlatform::kSurfaceless:
      open_surfaceless();
      return;
    case EglPlatform::kDevice: {
      RequireClientExtension(client_extensions, "EGL_EXT_device_enumeration");
      RequireClientExtension(client_extensions, "EGL_EXT_platform_device");
      const std::vector<EGLDeviceEXT> devices = QueryDevices();
      if (device_index < 0 || device_index >= static_cast<int>(devices.size())) {
        throw std::runtime_error("EGL device index " + std::to_string(device_index) +
                                 " is out of range: eglQueryDevicesEXT found " +
                                 std::to_string(devices.size()) + " device(s)");
      }
      open_device(devices[static_cast<std::size_t>(device_index)], device_index);
      return;
    }
    case EglPlatform::kAuto: {
      // The first hardware device that gives a context; else surfaceless Mesa. What failed
      // on the way is kept for the error message should surfaceless fail too.
      std::string device_failures;
      if (has_device_platform) {
        const std::vector<EGLDeviceEXT> devices = QueryDevices();
        for (std::size_t i = 0; i < devices.size(); ++i) {
          if (!IsHardwareDevice(devices[i])) continue;
          try {
            open_device(devices[i], static_cast<int>(i));
            return;
          } catch (const std::runtime_error& e) {
            device_failures += std::string("; ") + e.what();
          }
        }
      }
      try {
        open_surfaceless();
      } catch (const std::runtime_error& e) {
        throw std::runtime_error(std::string(e.what()) + device_failures);
      }
      return;
    }
  }
  throw std::invalid_argument("EglContext: unknown EglPlatform " +
                              std::to_string(static_cast<int>(platform)));
}

EglContext::~EglContext() { Release(); }

void EglContext::Open(EGLDisplay display, bool tracks_references, std::string label) {
  display_ = display;
  tracks_references_ = tracks_references;
  platform_label_ = std::move(label);
  try {
    EGLint major = 0;
    EGLint minor = 0;
    if (!eglInitialize(display_, &major, &minor)) {
      ThrowEglError("eglInitialize [" + platform_label_ + "]");
    }
    initialized_ = true;
    if (!HasExtension(eglQueryString(display_, EGL_EXTENSIONS), "EGL_KHR_surfaceless_context")) {
      throw std::runtime_error("EGL display [" + platform_label_ +
                               "] lacks EGL_KHR_surfaceless_context");
    }
    if (!eglBindAPI(EGL_OPENGL_API)) ThrowEglError("eglBindAPI(EGL_OPENGL_API)");
    const EGLint config_attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                        EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint num_configs = 0;
    if (!eglChooseConfig(display_, config_attributes, &config, 1, &num_configs)) {
      ThrowEglError("eglChooseConfig");
    }
    if (num_configs < 1) {
      throw std::runtime_error("eglChooseConfig [" + platform_label_ + "] found no OpenGL config");
    }
    const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                         3,
                                         EGL_CONTEXT_MINOR_VERSION,
                                         3,
                                         EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                         EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                         EGL_NONE};
    context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, context_attributes);
    if (context_ == EGL_NO_CONTEXT) ThrowEglError("eglCreateContext(OpenGL 3.3 core)");
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
      ThrowEglError("eglMakeCurrent");
    }
  } catch (...) {
    Release();
    throw;
  }
}

void EglContext::MakeCurrent() const {
  if (eglGetCurrentContext() == context_) return;
  if (!eglBindAPI(EGL_OPENGL_API)) ThrowEglError("eglBindAPI(EGL_OPENGL_API)");
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
    ThrowEglError("eglMakeCurrent");
  }
}

void EglContext::Release() noexcept {
  if (context_ != EGL_NO_CONTEXT) {
    if (eglGetCurrentContext() == context_) {
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }
    eglDestroyContext(display_, context_);
    context_ = EGL_NO_CONTEXT;
  }
  if (initialized_ && tracks_references_) eglTerminate(display_);
  initialized_ = false;
  display_ = EGL_NO_DISPLAY;
}

}  // namespace vfas::twin::internal

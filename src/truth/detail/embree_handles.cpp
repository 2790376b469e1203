// Embree device ownership and error translation (see embree_handles.h).
#include "truth/detail/embree_handles.h"

#include "core/core.h"

namespace tessera::truth::detail {

std::string_view ErrorCodeName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "RTC_ERROR_NONE";
    case RTC_ERROR_UNKNOWN:
      return "RTC_ERROR_UNKNOWN";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "RTC_ERROR_INVALID_ARGUMENT";
    case RTC_ERROR_INVALID_OPERATION:
      return "RTC_ERROR_INVALID_OPERATION";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "RTC_ERROR_OUT_OF_MEMORY";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "RTC_ERROR_UNSUPPORTED_CPU";
    case RTC_ERROR_CANCELLED:
      return "RTC_ERROR_CANCELLED";
  }
  return "RTC_ERROR_?";
}

Device::Device(const char* config) : device_(rtcNewDevice(config)) {
  if (!device_) {
    // No device, so no callback yet: Embree keeps this error thread-locally.
    const RTCError code = rtcGetDeviceError(nullptr);
    throw Error("embree: " + std::string(ErrorCodeName(code)) +
                ": cannot create a device (config \"" + config + "\")");
  }
  rtcSetDeviceErrorFunction(device_.get(), &Device::OnError, this);
}

void Device::OnError(void* user, RTCError code, const char* message) {
  // Runs inside Embree's C frames: record only, never throw from here.
  auto* self = static_cast<Device*>(user);
  std::lock_guard<std::mutex> lock(self->mutex_);
  if (self->code_ != RTC_ERROR_NONE) return;
  self->code_ = code;
  self->message_ = message != nullptr ? message : "";
}

void Device::Check(std::string_view what) {
  RTCError code = RTC_ERROR_NONE;
  std::string message;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    std::swap(code, code_);
    std::swap(message, message_);
  }
  if (code == RTC_ERROR_NONE) return;
  throw Error("embree: " + std::string(ErrorCodeName(code)) + ": " + message + " (" +
              std::string(what) + ")");
}

SceneHandle Device::NewScene() {
  SceneHandle scene(rtcNewScene(device_.get()));
  Check("creating a scene");
  if (!scene) throw Error("embree: cannot create a scene");
  return scene;
}

GeometryHandle Device::NewGeometry(RTCGeometryType type) {
  GeometryHandle geometry(rtcNewGeometry(device_.get(), type));
  Check("creating a geometry");
  if (!geometry) throw Error("embree: cannot create a geometry");
  return geometry;
}

}  // namespace tessera::truth::detail

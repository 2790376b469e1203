// RAII ownership of Embree objects and the bridge from Embree's error callback
// to tessera::Error. Embree reports errors through a C callback that must not
// throw, so the callback only records the first error and Check(), called
// after every Embree call that can fail, turns it into an exception.
#pragma once

#include <embree3/rtcore.h>

#include <memory>
#include <mutex>
#include <string>
#include <string_view>

namespace tessera::truth::detail {

struct DeviceDeleter {
  void operator()(RTCDevice device) const { rtcReleaseDevice(device); }
};
struct SceneDeleter {
  void operator()(RTCScene scene) const { rtcReleaseScene(scene); }
};
struct GeometryDeleter {
  void operator()(RTCGeometry geometry) const { rtcReleaseGeometry(geometry); }
};
using SceneHandle = std::unique_ptr<RTCSceneTy, SceneDeleter>;
using GeometryHandle = std::unique_ptr<RTCGeometryTy, GeometryDeleter>;

/// Name of an Embree error code ("RTC_ERROR_INVALID_OPERATION").
std::string_view ErrorCodeName(RTCError code);

/// An Embree device whose errors become tessera::Error. The first error since
/// the last Check() is kept (later ones are usually consequences of it); the
/// callback may run on any Embree or TBB thread, hence the mutex.
class Device {
 public:
  /// Creates the device with `config` (rtcNewDevice's string) and installs the
  /// error callback. Throws Error when Embree cannot create a device.
  explicit Device(const char* config);
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  RTCDevice get() const { return device_.get(); }
  /// Throws Error("embree: <code>: <message> (<what>)") if Embree reported an
  /// error since the last call, and forgets it.
  void Check(std::string_view what);

  SceneHandle NewScene();
  GeometryHandle NewGeometry(RTCGeometryType type);

 private:
  static void OnError(void* user, RTCError code, const char* message);

  std::mutex mutex_;
  RTCError code_ = RTC_ERROR_NONE;
  std::string message_;
  // Declared last so that it is released first, while the members the
  // callback writes to still exist.
  std::unique_ptr<RTCDeviceTy, DeviceDeleter> device_;
};

}  // namespace tessera::truth::detail

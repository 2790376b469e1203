// io: files out. PNG, multi-channel OpenEXR, JSON. Every writer goes through
// core's WriteFileAtomically, so a failure never leaves a partial file. This
// is the only module that includes OpenEXR.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/core.h"

namespace tessera::io {

/// 8-bit sRGB RGBA PNG of a linear image.
void WritePng(const std::filesystem::path& path, const Image& image);

/// OpenEXR with R,G,B,A (half) from `color` and, from sample 0 of each pixel
/// of `buffer`, Z (float, stored depth), primId and meshId (uint; kNoHit
/// where empty). `color` and `buffer` have the same size.
void WriteExr(const std::filesystem::path& path, const Image& color,
              const VisibilityBuffer& buffer);

/// Stats as nested JSON: dotted keys become nested objects.
nlohmann::json StatsToJson(const Stats& stats);
/// Pretty-printed JSON, atomically.
void WriteJson(const std::filesystem::path& path, const nlohmann::json& json);

}  // namespace tessera::io

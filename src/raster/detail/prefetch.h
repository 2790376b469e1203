// A cache-line prefetch that the optimizer keeps.
#pragma once

namespace tessera::raster::detail {

/// Starts loading the cache line holding `p` (no fault for any address).
/// GCC 12's dead-code elimination removes __builtin_prefetch, and with it
/// Highway's Prefetch, where the prefetch sits under a branch: every
/// prefetch of the tile stage's replay loop vanished once its record
/// prefetch branched on the record kind. A volatile asm statement is never
/// removed.
inline void PrefetchLine(const void* p) {
#if defined(__x86_64__) || defined(__i386__)
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(p)));
#else
  __builtin_prefetch(p);
#endif
}

}  // namespace tessera::raster::detail

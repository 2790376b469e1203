// The random-scene sweep shared by the object-space methods (method_check.h):
// each method's test file instantiates it with its options and expectations.
#include <gtest/gtest.h>

#include "visibility/method_check.h"

namespace tessera::test {
namespace {

TEST_P(RandomScenes, OverlappingTrianglesAreExplained) { RunRandomScenes(GetParam()); }

}  // namespace
}  // namespace tessera::test

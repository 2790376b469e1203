// ResolveFragments (classes of samples, fragments shaded in place) against
// its plain oracle detail::ResolveFragmentsReference, bit for bit: random
// fragment buffers (opaque, transparent, alpha 0 and 1, partial, empty and
// stray masks, transmittance that underflows, 1..64 samples) for every
// shading model and thread count, real A-buffer frames, and Errors naming
// the first bad fragment whatever the thread count.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "raster/raster.h"
#include "shade/detail/resolve.h"
#include "shade/shade.h"

namespace tessera::shade {
namespace {

constexpr Shading kModes[] = {Shading::kNone, Shading::kAmbient, Shading::kFlat,
                              Shading::kGouraud, Shading::kPhong};

// Two meshes (one without normals, one with) under six instances with
// different materials and transforms, lit by the default light and a point
// light.
scene::Scene Materials() {
  scene::Scene s;
  s.width = 64;
  s.height = 48;
  s.meshes.push_back(scene::Generate({"sphere", 400, 1}));
  s.meshes.back().nx.clear();  // normals computed by shade
  s.meshes.back().ny.clear();
  s.meshes.back().nz.clear();
  scene::Mesh soft = scene::Generate({"sphere", 200, 2});
  soft.nx = soft.x;  // a sphere's normals are its positions
  soft.ny = soft.y;
  soft.nz = soft.z;
  s.meshes.push_back(soft);
  for (int i = 0; i < 5; ++i) {
    scene::Instance instance;
    instance.mesh = static_cast<std::uint32_t>(i % 2);
    instance.model = glm::dmat4(0.4 + 0.3 * i);
    instance.model[3] = glm::dvec4(0.3 * i - 0.6, 0.1 * i, -0.2 * i, 1.0);
    instance.material.color = glm::vec3(0.2f + 0.15f * i, 0.9f - 0.1f * i, 0.37f);
    instance.material.opacity = i % 2 ? 0.3f : 1.0f;
    instance.material.ks = 0.25f * i;
    instance.material.shininess = 4.0f + 7.0f * i;
    s.instances.push_back(instance);
  }
  // A colour whose channels span 2^40: sums of it and the others round.
  s.instances.push_back({0, glm::dmat4(1.0), {glm::vec3(3e-13f, 0.5f, 0.9f)}});
  scene::Light point;
  point.kind = scene::Light::Kind::kPoint;
  point.position = {1.5, 2.0, 2.5};
  point.intensity = 0.6;
  s.lights.push_back(point);
  return s;
}

// A pattern of n samples; the resolve only counts them.
SamplePattern Pattern(int n) {
  if (auto standard = SamplePattern::Standard(n)) return *standard;
  SamplePattern p;
  for (int i = 0; i < n; ++i) p.offsets.push_back({(i % 16) / 16.0, (i / 16) / 16.0});
  return p;
}

// Coverage of the kinds the A-buffer makes and some it never does.
std::uint64_t RandomMask(std::mt19937_64& rng, std::uint64_t full) {
  switch (rng() % 6) {
    case 0: return full;
    case 1: return rng() & full;
    case 2: return std::uint64_t{1} << (rng() % std::popcount(full));
    case 3: return (rng() & rng()) & full;                   // sparse
    case 4: return rng() % 8 == 0 ? 0 : (rng() | rng()) & full;  // dense, or empty
    default: return rng();                                  // bits beyond the pattern too
  }
}

float RandomAlpha(std::mt19937_64& rng) {
  switch (rng() % 7) {
    case 0: return 0.0f;
    case 1: case 2: return 1.0f;
    case 3: return 0.3f;
    case 4: return std::nextafter(1.0f, 0.0f);  // T shrinks by 2^-24 per layer
    default: return std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);
  }
}

// Random lists: empty pixels, single full opaque fragments, short and long
// lists (up to 60 layers, so that T underflows to 0 at nextafter(1, 0)).
FragmentBuffer RandomBuffer(std::uint64_t seed, int samples, const scene::Scene& s) {
  std::mt19937_64 rng(seed);
  FragmentBuffer b;
  b.width = s.width;
  b.height = s.height;
  b.pattern = Pattern(samples);
  b.first.push_back(0);
  const std::uint64_t full = b.FullMask();
  for (std::size_t p = 0; p < b.num_pixels(); ++p) {
    const int kind = static_cast<int>(rng() % 10);
    const int length = kind < 3 ? 0 : kind < 5 ? 1 : kind < 9 ? 1 + rng() % 8 : 1 + rng() % 60;
    for (int i = 0; i < length; ++i) {
      Fragment f;
      f.mesh_id = static_cast<std::uint32_t>(rng() % s.instances.size());
      const scene::Mesh& m = s.meshes[s.instances[f.mesh_id].mesh];
      f.prim_id = static_cast<std::uint32_t>(rng() % m.num_triangles());
      f.depth = f.depth_far = static_cast<float>(i) / 64.0f;
      const bool single = kind < 5;
      f.coverage = single ? full : RandomMask(rng, full);
      f.alpha = single ? 1.0f : RandomAlpha(rng);
      std::uniform_real_distribution<float> u(0.0f, 1.0f);
      f.b1 = u(rng);
      f.b2 = (1.0f - f.b1) * u(rng);
      b.fragments.push_back(f);
    }
    b.first.push_back(static_cast<std::uint32_t>(b.fragments.size()));
  }
  b.approximated.assign(b.num_pixels(), 0);
  return b;
}

// Bit patterns, so that -0 against +0 or NaN payloads would show.
void ExpectSameImage(const Image& a, const Image& b, const std::string& what) {
  ASSERT_EQ(a.width, b.width) << what;
  ASSERT_EQ(a.height, b.height) << what;
  ASSERT_EQ(a.pixels.size(), b.pixels.size()) << what;
  for (std::size_t p = 0; p < a.pixels.size(); ++p) {
    for (int c = 0; c < 4; ++c) {
      ASSERT_EQ(std::bit_cast<std::uint32_t>(a.pixels[p][c]),
                std::bit_cast<std::uint32_t>(b.pixels[p][c]))
          << what << ": pixel " << p << " channel " << c << ": " << a.pixels[p][c] << " vs "
          << b.pixels[p][c];
    }
  }
}

std::string ErrorOf(const FragmentBuffer& b, const scene::Scene& s, const ShadeOptions& o,
                    bool reference) {
  try {
    if (reference) {
      detail::ResolveFragmentsReference(b, s, o);
    } else {
      ResolveFragments(b, s, o);
    }
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(ResolveOracle, RandomFragmentBuffersResolveAsTheOracle) {
  const scene::Scene s = Materials();
  for (int samples : {1, 2, 3, 4, 7, 8, 16, 31, 32, 33, 63, 64}) {
    const FragmentBuffer b = RandomBuffer(1000 + samples, samples, s);
    for (Shading mode : kModes) {
      ShadeOptions o;
      o.shading = mode;
      o.threads = 1;
      const Image expected = detail::ResolveFragmentsReference(b, s, o);
      for (int threads : {1, 2, 3}) {
        o.threads = threads;
        ExpectSameImage(ResolveFragments(b, s, o), expected,
                        std::to_string(samples) + " samples, " + std::string(ToString(mode)) +
                            ", " + std::to_string(threads) + " threads");
      }
    }
  }
}

// RandomBuffer with every other pixel of two fragments or more made a
// crossing pixel, its per-sample depths random (ties included): each
// sample then composites in its own order (FragmentBuffer::SampleOrder),
// and the resolve must still give the oracle's bits.
TEST(ResolveOracle, CrossingPixelsResolveAsTheOracle) {
  const scene::Scene s = Materials();
  for (int samples : {2, 4, 16, 33, 64}) {
    FragmentBuffer b = RandomBuffer(2000 + samples, samples, s);
    std::mt19937_64 rng(samples);
    b.crossing_first = {0};
    for (std::size_t p = 0; p < b.num_pixels(); ++p) {
      const std::size_t n = b.first[p + 1] - b.first[p];
      if (n < 2 || p % 2 == 0) continue;
      b.crossing_pixels.push_back(static_cast<std::uint32_t>(p));
      for (std::size_t k = 0; k < n * static_cast<std::size_t>(samples); ++k) {
        b.crossing_depth.push_back(static_cast<float>(rng() % 8) / 8.0f);
      }
      b.crossing_first.push_back(static_cast<std::uint32_t>(b.crossing_depth.size()));
    }
    ASSERT_GT(b.crossing_pixels.size(), 10u);
    for (Shading mode : kModes) {
      ShadeOptions o;
      o.shading = mode;
      o.threads = 1;
      const Image expected = detail::ResolveFragmentsReference(b, s, o);
      for (int threads : {1, 3}) {
        o.threads = threads;
        ExpectSameImage(ResolveFragments(b, s, o), expected,
                        std::to_string(samples) + " samples, " + std::string(ToString(mode)) +
                            ", " + std::to_string(threads) + " threads");
      }
    }
    // The order matters: the same buffer without its crossing pixels
    // resolves differently somewhere.
    FragmentBuffer plain = b;
    plain.crossing_pixels.clear();
    plain.crossing_first = {0};
    plain.crossing_depth.clear();
    ShadeOptions o;
    EXPECT_NE(ResolveFragments(plain, s, o).pixels, ResolveFragments(b, s, o).pixels);
  }
}

TEST(ResolveOracle, MalformedCrossingArraysAreAnError) {
  const scene::Scene s = Materials();
  FragmentBuffer b = RandomBuffer(77, 4, s);
  b.crossing_pixels = {static_cast<std::uint32_t>(b.num_pixels())};
  b.crossing_first = {0, 0};
  for (const bool reference : {false, true}) {
    EXPECT_NE(ErrorOf(b, s, ShadeOptions{}, reference).find("out of order or range"),
              std::string::npos);
  }
}

TEST(ResolveOracle, UnderflowingTransmittanceEndsTheCompositeAsInTheOracle) {
  // 60 full layers of alpha 1 − 2^-24 over half the samples: T reaches 0
  // by underflow (2^-24·60 < 2^-1074), not by an opaque fragment; the other
  // half sees two layers of 0.3 and then the same layers at 0.5.
  const scene::Scene s = Materials();
  FragmentBuffer b;
  b.width = b.height = 1;
  b.pattern = Pattern(16);
  for (int i = 0; i < 60; ++i) {
    Fragment f;
    f.mesh_id = static_cast<std::uint32_t>(i % 6);
    f.prim_id = static_cast<std::uint32_t>(i);
    f.coverage = i < 2 ? 0xFF00 : 0x00FF;
    f.alpha = i < 2 ? 0.3f : std::nextafter(1.0f, 0.0f);
    b.fragments.push_back(f);
  }
  for (int i = 0; i < 4; ++i) {
    Fragment f = b.fragments[i];
    f.coverage = 0xFFFF;
    f.alpha = 0.5f;
    b.fragments.push_back(f);
  }
  b.first = {0, static_cast<std::uint32_t>(b.fragments.size())};
  b.approximated = {0};
  for (Shading mode : kModes) {
    const ShadeOptions o{mode, NormalWeighting::kAverage, 1};
    ExpectSameImage(ResolveFragments(b, s, o), detail::ResolveFragmentsReference(b, s, o),
                    std::string(ToString(mode)));
  }
}

TEST(ResolveOracle, SumsInAnotherOrderOnlyWhereTheyAreExact) {
  // Opaque colours 1, z = 5·2^-54 and y = 2^-23 on samples [1, z, 1, y]:
  // in sample order z is lost (1 + z rounds to 1 + 2^-52, + 1 ties to 2),
  // the sum is 2 + 2^-23 and its mean 0.5 + 2^-25 a float tie that rounds
  // to 0.5; per colour, 2·1 + z keeps 2^-51 and the mean rounds up. The
  // resolve must see that these colours do not sum exactly (their exponents
  // span 53) and add them in sample order.
  scene::Scene s = Materials();
  s.instances.resize(3);
  s.instances[0].material.color = glm::vec3(1.0f);
  s.instances[1].material.color = glm::vec3(std::ldexp(5.0f, -54));
  s.instances[2].material.color = glm::vec3(std::ldexp(1.0f, -23));
  for (bool behind : {false, true}) {
    FragmentBuffer b;
    b.width = b.height = 1;
    b.pattern = Pattern(4);
    const std::uint64_t masks[] = {0b0101, 0b0010, 0b1000};
    for (std::uint32_t i = 0; i < 3; ++i) {
      Fragment f;
      f.mesh_id = f.prim_id = i;
      f.coverage = masks[i];
      b.fragments.push_back(f);
    }
    // A transparent fragment behind the others covers no open sample: the
    // same image through the path for lists that are not all opaque.
    if (behind) {
      b.fragments.push_back(b.fragments[0]);
      b.fragments.back().alpha = 0.5f;
      b.fragments.back().coverage = 0b1111;
    }
    b.first = {0, static_cast<std::uint32_t>(b.fragments.size())};
    b.approximated = {0};
    const ShadeOptions o{Shading::kAmbient, NormalWeighting::kAverage, 1};
    const Image image = ResolveFragments(b, s, o);
    EXPECT_EQ(image.pixels[0].r, 0.5f);
    ExpectSameImage(image, detail::ResolveFragmentsReference(b, s, o), "behind " +
                                                                           std::to_string(behind));
  }
}

// An opaque sphere inside two transparent shells, and three interpenetrating
// spheres, as A-buffer frames (glass and spheres_overlap in small).
std::vector<scene::Scene> FrameScenes() {
  std::vector<scene::Scene> scenes(2);
  scene::Scene& glass = scenes[0];
  glass.width = 96;
  glass.height = 54;
  glass.meshes.push_back(scene::Generate({"sphere", 3000, 1}));
  for (double scale : {1.0, 1.2, 1.4}) {
    scene::Instance instance;
    instance.model = glm::dmat4(scale);
    instance.model[3][3] = 1.0;
    instance.material.opacity = scale == 1.0 ? 1.0f : 0.3f;
    instance.material.color = scale == 1.0 ? glm::vec3(0.9f, 0.6f, 0.3f) : glm::vec3(0.5f);
    glass.instances.push_back(instance);
  }
  scene::Scene& overlap = scenes[1];
  overlap.width = 80;
  overlap.height = 60;
  overlap.meshes.push_back(scene::Generate({"sphere", 1500, 3}));
  for (int i = 0; i < 3; ++i) {
    scene::Instance instance;
    instance.model = glm::dmat4(0.7);
    instance.model[3] = glm::dvec4(0.4 * i - 0.4, 0.2 * (i % 2), 0.0, 1.0);
    instance.material.opacity = i == 1 ? 0.5f : 1.0f;
    instance.material.ks = 0.4f;
    overlap.instances.push_back(instance);
  }
  return scenes;
}

TEST(ResolveOracle, ABufferFramesResolveAsTheOracle) {
  for (const scene::Scene& s : FrameScenes()) {
    for (int samples : {1, 4, 8, 16, 32, 64}) {
      RenderOptions ro;
      ro.method = Method::kABuffer;
      ro.samples = samples;
      ro.abuffer_budget = 4;  // some pixels overflow and merge fragments
      FragmentBuffer f;
      Stats stats;
      raster::RasterizeABuffer(s, ro, *SamplePattern::Standard(samples), {&f, nullptr}, stats);
      ASSERT_GT(f.fragments.size(), f.num_pixels() / 4);
      for (Shading mode : kModes) {
        const ShadeOptions o{mode, NormalWeighting::kArea, 2};
        ExpectSameImage(ResolveFragments(f, s, o), detail::ResolveFragmentsReference(f, s, o),
                        std::to_string(samples) + " samples, " + std::string(ToString(mode)));
      }
    }
  }
}

TEST(ResolveOracle, ErrorsNameTheFirstBadFragmentForAnyThreadCount) {
  const scene::Scene s = Materials();
  const FragmentBuffer good = RandomBuffer(7, 16, s);
  // A bad fragment late in the buffer and one early, in different tiles.
  const std::size_t late = good.fragments.size() - 1, early = good.first[40 * 64 + 10];
  ASSERT_LT(early, good.first[40 * 64 + 11]);  // pixel (10, 40) has a fragment
  struct Case {
    std::string expected;
    void (*spoil)(Fragment&);
  };
  const Case cases[] = {
      {"fragment 0 of pixel (10, 40) shows mesh 9 but the scene has 6 meshes",
       [](Fragment& f) { f.mesh_id = 9; }},
      {"fragment 0 of pixel (10, 40) shows triangle 4000000", [](Fragment& f) {
         f.prim_id = 4000000;
       }},
      {"fragment 0 of pixel (10, 40) has alpha -0.5", [](Fragment& f) { f.alpha = -0.5f; }},
      {"fragment 0 of pixel (10, 40) has non-finite barycentrics",
       [](Fragment& f) { f.b2 = NAN; }},
  };
  for (const Case& c : cases) {
    FragmentBuffer b = good;
    c.spoil(b.fragments[early]);
    c.spoil(b.fragments[late]);
    for (int threads : {1, 2, 3}) {
      const ShadeOptions o{Shading::kPhong, NormalWeighting::kAverage, threads};
      const std::string message = ErrorOf(b, s, o, false);
      EXPECT_NE(message.find(c.expected), std::string::npos) << message;
      EXPECT_NE(ErrorOf(b, s, o, true), "no error");  // the oracle refuses it too
    }
  }
  // Malformed lists and patterns are refused before any pixel is resolved.
  FragmentBuffer b = good;
  b.first[100] = b.first[101] + 1;
  EXPECT_NE(ErrorOf(b, s, {}, false).find("fragment list of pixel 100 ends before it begins"),
            std::string::npos);
  b = good;
  b.pattern.offsets.resize(65, {0.5, 0.5});
  EXPECT_NE(ErrorOf(b, s, {}, false).find("(1..64 samples)"), std::string::npos);
}

}  // namespace
}  // namespace tessera::shade

// Key times held once (shared_array.hpp): copies share until written and a write is never seen
// through another copy; the loader gives every channel of the same times one array, whether
// the file shares the input accessor or repeats it.
#include <gtest/gtest.h>

#include <vector>

#include "gltf_builder.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/shared_array.hpp"

namespace rotclean {
namespace {

TEST(SharedArray, CopiesShareUntilOneIsWritten) {
  SharedArray<float> a = std::vector<float>{0.0f, 0.5f, 1.0f};
  SharedArray<float> b = a;
  EXPECT_TRUE(a.shares(b));
  b.set(1, 0.25f);
  EXPECT_FALSE(a.shares(b));
  EXPECT_EQ(a.vec(), (std::vector<float>{0.0f, 0.5f, 1.0f}));
  EXPECT_EQ(b.vec(), (std::vector<float>{0.0f, 0.25f, 1.0f}));
  SharedArray<float> c = a;
  c.push_back(2.0f);
  EXPECT_EQ(a.size(), 3u);
  EXPECT_EQ(c.size(), 4u);
  EXPECT_EQ(c.back(), 2.0f);
}

TEST(SharedArray, SoleOwnerWritesInPlaceAndReleasesWithoutCopy) {
  SharedArray<float> a = std::vector<float>{1.0f, 2.0f};
  const float* before = a.data();
  a.mut()[0] = 3.0f;  // nobody else holds it: no copy
  EXPECT_EQ(a.data(), before);
  std::vector<float> v = std::move(a).release();
  EXPECT_EQ(v.data(), before);
  EXPECT_EQ(v, (std::vector<float>{3.0f, 2.0f}));
  EXPECT_TRUE(a.empty());

  SharedArray<float> x = std::vector<float>{4.0f};
  SharedArray<float> y = x;
  std::vector<float> w = std::move(y).release();  // x still holds it: a copy
  EXPECT_NE(w.data(), x.data());
  EXPECT_EQ(x.vec(), w);
}

TEST(SharedArray, EmptyReadsAsAnEmptyVector) {
  const SharedArray<float> e;
  EXPECT_TRUE(e.empty());
  EXPECT_EQ(e.begin(), e.end());
  const std::vector<float>& v = e;
  EXPECT_TRUE(v.empty());
  EXPECT_TRUE(e == std::vector<float>{});
}

// Three rotation channels: two read one input accessor, the third its own accessor of the same
// times, and a fourth channel different times.
test::Rig rig_with_inputs() {
  test::Rig rig;
  rig.nodes = {{.name = "root"},
               {.name = "a", .parent = 0},
               {.name = "b", .parent = 1},
               {.name = "c", .parent = 2}};
  std::vector<test::ChannelSpec> channels;
  for (int node = 0; node < 4; ++node) {
    test::ChannelSpec ch;
    ch.node = node;
    ch.times = node == 3 ? std::vector<float>{0.0f, 2.0f} : std::vector<float>{0.0f, 1.0f};
    ch.values = test::flat({test::rot_xyzw({0, 0, 1}, 0), test::rot_xyzw({0, 0, 1}, 30.0 * node)});
    if (node == 1) ch.shared_input = 0;
    channels.push_back(ch);
  }
  rig.animations = {{.name = "clip", .channels = channels}};
  return rig;
}

TEST(SharedTimes, LoaderHoldsEachDistinctTimesOnce) {
  const test::Built b = test::build(rig_with_inputs());
  const Document doc = load_from_memory(test::to_glb(b), "inputs.glb", ".");
  ASSERT_EQ(doc.animations.size(), 1u);
  const auto& r = doc.animations[0].rotations;
  ASSERT_EQ(r.size(), 4u);
  EXPECT_NE(r[0].input_accessor, r[2].input_accessor);  // the file repeats the times
  EXPECT_TRUE(r[0].track.times.shares(r[1].track.times));
  EXPECT_TRUE(r[0].track.times.shares(r[2].track.times));
  EXPECT_FALSE(r[0].track.times.shares(r[3].track.times));
  EXPECT_EQ(r[3].track.times.vec(), (std::vector<float>{0.0f, 2.0f}));
}

}  // namespace
}  // namespace rotclean

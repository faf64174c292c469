// A candidate's WrittenTrack (src/clean_tracks.hpp): a track shared read-only between the
// candidates of several passes must read the same through every holder, never change under one
// holder when another edits or takes it, and be moved out (not copied) by its last holder.
#include <gtest/gtest.h>

#include <memory>

#include "clean_tracks.hpp"

namespace rotclean::detail {
namespace {

RotationTrack track_of(int keys) {
  RotationTrack t;
  for (int k = 0; k < keys; ++k) {
    t.times.push_back(0.1f * float(k));
    t.values.push_back(glm::quat(1.0f, 0.0f, 0.0f, 0.01f * float(k)));
  }
  return t;
}

TEST(WrittenTrack, SharedReadsAlikeEditAndTakeLeaveTheOtherHolderIntact) {
  auto shared = std::make_shared<RotationTrack>(track_of(5));
  const glm::quat* storage = shared->values.data();
  WrittenTrack a, b;
  a.share(shared);
  b.share(shared);
  shared.reset();
  EXPECT_EQ(a->values.data(), storage);  // read through, not copied
  EXPECT_EQ(b->values.data(), storage);
  a.edit().values[0] = glm::quat(0.0f, 1.0f, 0.0f, 0.0f);  // a copies first
  EXPECT_NE(a->values.data(), storage);
  EXPECT_EQ(b->values[0], glm::quat(1.0f, 0.0f, 0.0f, 0.0f));
  WrittenTrack c;
  c.share(std::make_shared<RotationTrack>(*b));
  const RotationTrack taken_b = b.take();  // b was the last holder of its track: moved out
  EXPECT_EQ(taken_b.values.data(), storage);
  EXPECT_EQ(c->values, taken_b.values);
  RotationTrack own = track_of(3);
  c = own;  // an own track again
  EXPECT_EQ(c.take().values, own.values);
}

TEST(WrittenTrack, TakeCopiesWhileAnotherHolds) {
  auto shared = std::make_shared<RotationTrack>(track_of(4));
  WrittenTrack a, b;
  a.share(shared);
  b.share(shared);
  shared.reset();
  const RotationTrack from_a = a.take();
  EXPECT_EQ(from_a.values.size(), 4u);
  EXPECT_EQ(b->values, from_a.values);  // b still reads the whole track
  EXPECT_NE(b->values.data(), from_a.values.data());
}

}  // namespace
}  // namespace rotclean::detail

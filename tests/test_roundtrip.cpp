// Round-trip invariants on every testdata rig, judged by an independent reader (robust_gltf.hpp,
// nlohmann JSON; not rotclean's io module):
// - clean(clean(x)) equals clean(x): same key times and rotation values within float noise (1e-6),
//   and the same everything else;
// - everything outside the rotation tracks is semantically identical to the input: scenes, nodes,
//   meshes, materials, textures, samplers, images' bytes, skins, cameras, names, extras and
//   extensions, and every non-rotation channel's keys. Accessors are compared by content (type,
//   component type, count, decoded bytes) after mapping indices, since the writer renumbers them
//   (gltf_canon.hpp);
// - that holds for every conversion between the containers (.glb, .gltf with data: URIs, .gltf
//   with external .bin and images) in both output forms (.glb, .gltf), and every image a .glb
//   stores in a bufferView is tagged with the MIME type its bytes are.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>

#include "gltf_canon.hpp"
#include "malformed_cases.hpp"
#include "robust_gltf.hpp"
#include "rotclean/clean.hpp"
#include "rotclean/gltf_io.hpp"
#include "test_util.hpp"

namespace rotclean::test {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

Bytes clean_to_glb(const Bytes& input, const std::string& name, const fs::path& base) {
  Document doc = load_from_memory(input, name, base);
  clean_document(doc, CleanOptions{});
  return write_glb_to_memory(doc);
}

class RoundTrip : public ::testing::TestWithParam<fs::path> {};

TEST_P(RoundTrip, EverythingOutsideRotationsIsPreserved) {
  const fs::path rig = GetParam();
  const Bytes input = read_bytes(rig);
  const Bytes once = clean_to_glb(input, rig.filename().string(), rig.parent_path());
  const json want = canonical(from_bytes(input, rig.parent_path()));
  const json got = canonical(from_bytes(once, rig.parent_path()));
  EXPECT_EQ(first_difference(want, got), "") << rig.filename();
}

TEST_P(RoundTrip, CleaningTwiceChangesNothing) {
  const fs::path rig = GetParam();
  const Bytes input = read_bytes(rig);
  const Bytes once = clean_to_glb(input, rig.filename().string(), rig.parent_path());
  const Bytes twice = clean_to_glb(once, "once.glb", rig.parent_path());
  EXPECT_EQ(first_difference(canonical(from_bytes(once, rig.parent_path())),
                             canonical(from_bytes(twice, rig.parent_path()))),
            "")
      << rig.filename();
  Document a = load_from_memory(once, "once.glb", rig.parent_path());
  Document b = load_from_memory(twice, "twice.glb", rig.parent_path());
  ASSERT_EQ(a.animations.size(), b.animations.size());
  std::size_t keys = 0;
  for (std::size_t i = 0; i < a.animations.size(); ++i) {
    const auto& ra = a.animations[i].rotations;
    const auto& rb = b.animations[i].rotations;
    ASSERT_EQ(ra.size(), rb.size()) << "animation " << i;
    for (std::size_t k = 0; k < ra.size(); ++k) {
      const RotationTrack& ta = ra[k].track;
      const RotationTrack& tb = rb[k].track;
      const std::string where = "animation " + std::to_string(i) + " rotation " + std::to_string(k);
      EXPECT_EQ(ra[k].node, rb[k].node) << where;
      EXPECT_EQ(ta.interpolation, tb.interpolation) << where;
      ASSERT_EQ(ta.times.size(), tb.times.size()) << where;
      ASSERT_EQ(ta.values.size(), tb.values.size()) << where;
      for (std::size_t t = 0; t < ta.times.size(); ++t)
        EXPECT_NEAR(ta.times[t], tb.times[t], 1e-6) << where << " key " << t;
      for (std::size_t v = 0; v < ta.values.size(); ++v) {
        for (int c = 0; c < 4; ++c)
          EXPECT_NEAR(ta.values[v][c], tb.values[v][c], 1e-6) << where << " key " << v;
        ++keys;
      }
      ASSERT_EQ(ta.in_tangents.size(), tb.in_tangents.size()) << where;
      for (std::size_t v = 0; v < ta.in_tangents.size(); ++v)
        for (int c = 0; c < 4; ++c) {
          EXPECT_NEAR(ta.in_tangents[v][c], tb.in_tangents[v][c], 1e-6) << where;
          EXPECT_NEAR(ta.out_tangents[v][c], tb.out_tangents[v][c], 1e-6) << where;
        }
    }
  }
  RecordProperty("rotation_keys", static_cast<int>(keys));
}

// The MIME type the bytes of an image are, by their magic numbers (PNG, JPEG), or "".
std::string sniff_mime(const Bytes& b) {
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G')
    return "image/png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "image/jpeg";
  return "";
}

TEST_P(RoundTrip, EveryContainerConversionKeepsImagesAndData) {
  const fs::path rig = GetParam();
  const json source = canonical(load_independent(rig));
  TempDir dir;
  for (Form form : kForms) {
    const fs::path in = write_in_form(rig, form, dir / (std::string("in-") + to_string(form)));
    ASSERT_EQ(first_difference(source, canonical(load_independent(in))), "")
        << "the test's own " << to_string(form) << " copy of " << rig.filename();
    Document doc = load(in);
    // Only cleaned (every key kept, float): compression does not touch images or other data,
    // and the command-line test (test_e2e_rigs.cpp) converts with the default too.
    CleanOptions options;
    options.reduce = false;
    options.quantize = QuantizeMode::Float;
    clean_document(doc, options);
    for (const char* ext : {".glb", ".gltf"}) {
      const std::string what = rig.filename().string() + " as " + to_string(form) + " -> " + ext;
      std::string folder = "out-", file = "o";  // appended: GCC 12 warns falsely on "o" + ...
      folder += to_string(form);
      folder += ext;
      file += ext;
      const fs::path out = dir / folder / file;
      fs::create_directories(out.parent_path());
      write(doc, out);
      const Loaded got = load_independent(out);
      EXPECT_EQ(first_difference(source, canonical(got)), "") << what;
      for (const json& img : got.j.value("images", json::array())) {
        if (!img.contains("bufferView")) continue;
        EXPECT_EQ(img.value("mimeType", ""), sniff_mime(image_bytes(got, img))) << what;
      }
    }
  }
}

std::string rig_name(const ::testing::TestParamInfo<fs::path>& info) {
  return rig_param_name(info.param);
}

INSTANTIATE_TEST_SUITE_P(Rigs, RoundTrip, ::testing::ValuesIn(testdata_rigs()), rig_name);

}  // namespace
}  // namespace rotclean::test

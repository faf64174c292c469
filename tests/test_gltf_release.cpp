// LoadOptions::keep_rotation_bytes = false (gltf_release.cpp): the rotation bytes the writer
// writes again from the tracks are freed, and nothing the writer writes changes. Judged by the
// written bytes themselves: a document loaded either way writes byte-identical files, as loaded
// and after a clean, on every testdata rig, a generated clip and synthetic rigs whose rotation
// data shares accessors and views with data the writer copies.
#include <gtest/gtest.h>

#include "gltf_accessor.hpp"
#include "gltf_builder.hpp"
#include "malformed_cases.hpp"
#include "rotclean/clean.hpp"
#include "rotclean/gltf_io.hpp"
#include "source_file.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {

namespace fs = std::filesystem;
using namespace rotclean::test;
using nlohmann::json;

Document load_releasing(const fs::path& file) {
  LoadOptions o;
  o.keep_rotation_bytes = false;
  return load(file, o);
}

std::size_t buffer_bytes(const Document& doc) {
  std::size_t n = 0;
  for (const auto& b : doc.source->model.buffers) n += b.data.size();
  return n;
}

// Both loads write the same file, as loaded and after a default clean.
void expect_same_writes(const fs::path& file) {
  SCOPED_TRACE(file.string());
  Document kept = load(file);
  Document released = load_releasing(file);
  EXPECT_EQ(write_glb_to_memory(kept), write_glb_to_memory(released));
  CleanOptions o;
  o.jobs = 1;
  clean_document(kept, o);
  clean_document(released, o);
  EXPECT_EQ(write_glb_to_memory(kept), write_glb_to_memory(released));
}

TEST(GltfRelease, EveryTestdataRigWritesTheSame) {
  for (const fs::path& rig : testdata_rigs()) expect_same_writes(rig);
}

TEST(GltfRelease, AGeneratedClipFreesItsRotationOutputsAndWritesTheSame) {
  TempDir dir;
  const fs::path clip = dir / "g.glb";
  const RunResult r = run({(cli_path().parent_path() / "rotclean_gen").string(), "--joints", "12",
                           "--seconds", "2", "--seed", "4", "-o", clip.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Document kept = load(clip);
  const Document released = load_releasing(clip);
  std::size_t output_bytes = 0;
  for (const RotationChannel& rc : kept.animations[0].rotations)
    output_bytes += rc.track.values.size() * 16;  // float VEC4 outputs, one view each
  // Every rotation output goes; what stays is the times, the translation and the mesh.
  EXPECT_LE(buffer_bytes(released) + output_bytes, buffer_bytes(kept));
  EXPECT_GT(buffer_bytes(released), 0u);
  expect_same_writes(clip);
}

TEST(GltfRelease, SharedAndCopiedDataStaysAndFreedViewsCannotBeRead) {
  TempDir dir;
  const fs::path file = save(build(every_form(true)), dir / "strided.glb");
  expect_same_writes(file);
  expect_same_writes(save(build(every_form(false)), dir / "plain.gltf"));
  const Document kept = load(file);
  const Document released = load_releasing(file);
  EXPECT_LT(buffer_bytes(released), buffer_bytes(kept));
  const json& j = kept.source->json;
  const json& first = j["animations"][0];
  auto view_of = [&](int channel, const char* key) {
    const int s = first["channels"][channel]["sampler"].get<int>();
    const int acc = first["samplers"][s][key].get<int>();
    return j["accessors"][acc]["bufferView"].get<int>();
  };
  // Channel 0's output (its own view) is gone, and reading it fails loudly; the input it shares
  // with the translation, and the translation's output, read as before.
  EXPECT_THROW(detail::view_bytes(released.source->model, view_of(0, "output")),
               detail::AccessorError);
  for (auto [channel, key] : {std::pair{0, "input"}, std::pair{3, "output"}}) {
    const auto a = detail::view_bytes(kept.source->model, view_of(channel, key));
    const auto b = detail::view_bytes(released.source->model, view_of(channel, key));
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << channel << key;
  }
}

TEST(GltfRelease, DataAChannelKeepsVerbatimOrAnUnknownExtensionMayUseStays) {
  TempDir dir;
  // A KHR_animation_pointer channel (kept verbatim) on rotation channel 0's own sampler.
  Built pointer = build(every_form(true));
  json& anim = pointer.json["animations"][0];
  add_colour_pointer_channel(pointer, 0, anim["channels"][0]["sampler"].get<std::size_t>());
  const fs::path p = save(pointer, dir / "pointer.glb");
  expect_same_writes(p);
  const int s = anim["channels"][0]["sampler"].get<int>();
  const int view =
      pointer.json["accessors"][anim["samplers"][s]["output"].get<int>()]["bufferView"];
  EXPECT_NO_THROW(detail::view_bytes(load_releasing(p).source->model, view));
  // An extension the writer does not know: it keeps every old view, so nothing is freed.
  Built mystery = build(every_form(true));
  mystery.json["extensionsUsed"] = {"VENDOR_mystery"};
  mystery.json["extensions"]["VENDOR_mystery"] = {{"accessor", 1}};
  const fs::path m = save(mystery, dir / "mystery.glb");
  expect_same_writes(m);
  EXPECT_EQ(buffer_bytes(load_releasing(m)), buffer_bytes(load(m)));
}

}  // namespace
}  // namespace rotclean

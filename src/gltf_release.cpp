// release_rewritten_rotation_data (gltf_release.hpp): the source bytes of rotation outputs and
// times are read once, into the document's tracks, and the writer writes them again from those
// tracks. On a motion-capture clip they are nearly the whole file, held through the whole clean:
// here each buffer that holds such views is packed again without them.
//
// A view is given back only when nothing the writer reads refers to it: no mesh, skin, image,
// instancing or compression extension, no skipped channel (kept verbatim), no translation, scale
// or weights sampler (their outputs are copied at write time), no other accessor. The writer's
// safe mode (an extension that may refer to data unseen) keeps every old view, and files with
// EXT_meshopt_compression views (whose compressed bytes are found through the extension's own
// offsets) are left alone. A view given back points at no buffer: a read of it fails loudly
// (AccessorError), never with stale bytes.
#include "gltf_release.hpp"

#include <algorithm>
#include <set>

#include "gltf_meshopt.hpp"
#include "gltf_refs.hpp"

namespace rotclean {
namespace {

using detail::find_path;
using nlohmann::json;

struct Interval {
  std::size_t lo, hi;
};

std::size_t array_size(const json& j, const char* key) {
  const json* a = find_path(j, {key});
  return a && a->is_array() ? a->size() : 0;
}

// Marks entry v of `set` when v is an index into it.
void mark(std::vector<char>& set, const json* v) {
  if (!v || !v->is_number_integer()) return;
  const long long i = v->get<long long>();
  if (i >= 0 && std::size_t(i) < set.size()) set[std::size_t(i)] = 1;
}

// Whether channel c of animation a is a rotation the writer writes from the document's track.
bool written_from_track(const Document& doc, const SourceFile& src, std::size_t a, std::size_t c) {
  if (a >= doc.animations.size()) return false;
  if (a < src.skipped_channel.size() && c < src.skipped_channel[a].size() &&
      src.skipped_channel[a][c])
    return false;
  const auto& rotations = doc.animations[a].rotations;
  return std::any_of(rotations.begin(), rotations.end(),
                     [&](const RotationChannel& r) { return r.channel == int(c); });
}

// Accessors only rotation samplers written from tracks refer to.
std::vector<char> rewritten_accessors(const Document& doc, const SourceFile& src, json& j) {
  const std::size_t count = array_size(j, "accessors");
  std::vector<char> candidate(count, 0), needed(count, 0);
  detail::for_each_accessor_ref(j, [&](json& v) { mark(needed, &v); });
  if (const json* anims = find_path(j, {"animations"}); anims && anims->is_array())
    for (std::size_t a = 0; a < anims->size(); ++a) {
      const json* channels = find_path((*anims)[a], {"channels"});
      const json* samplers = find_path((*anims)[a], {"samplers"});
      if (!channels || !channels->is_array() || !samplers || !samplers->is_array()) continue;
      for (std::size_t c = 0; c < channels->size(); ++c) {
        const long long s = (*channels)[c].is_object() ? (*channels)[c].value("sampler", -1LL) : -1;
        if (s < 0 || std::size_t(s) >= samplers->size()) continue;
        std::vector<char>& set = written_from_track(doc, src, a, c) ? candidate : needed;
        for (const char* k : {"input", "output"})
          mark(set, find_path((*samplers)[std::size_t(s)], {k}));
      }
    }
  for (std::size_t i = 0; i < count; ++i) candidate[i] = candidate[i] && !needed[i];
  return candidate;
}

// Views that only rewritten accessors refer to.
std::vector<char> released_views(json& j, const std::vector<char>& rewritten) {
  const std::size_t count = array_size(j, "bufferViews");
  std::vector<char> release(count, 0), keep(count, 0);
  detail::for_each_view_ref_outside_accessors(j, [&](json& v) { mark(keep, &v); });
  if (json* accessors = find_path(j, {"accessors"}); accessors && accessors->is_array())
    for (std::size_t i = 0; i < accessors->size(); ++i)
      detail::for_each_view_ref_of_accessor((*accessors)[i], [&](json& v) {
        mark(i < rewritten.size() && rewritten[i] ? release : keep, &v);
      });
  for (std::size_t v = 0; v < count; ++v) release[v] = release[v] && !keep[v];
  return release;
}

// Buffer b packed again with only the bytes of views it keeps; each run of kept bytes keeps its
// offset modulo 16, so every accessor stays aligned as before.
void repack(tinygltf::Model& model, int b, const std::vector<char>& release) {
  std::vector<unsigned char>& data = model.buffers[std::size_t(b)].data;
  std::vector<Interval> kept;
  bool any = false;
  for (std::size_t v = 0; v < model.bufferViews.size(); ++v) {
    const tinygltf::BufferView& view = model.bufferViews[v];
    if (view.buffer != b) continue;
    if (v < release.size() && release[v]) {
      any = true;
      continue;
    }
    const std::size_t lo = std::min(view.byteOffset, data.size());
    kept.push_back({lo, lo + std::min(view.byteLength, data.size() - lo)});
  }
  if (!any) return;
  std::sort(kept.begin(), kept.end(),
            [](const Interval& x, const Interval& y) { return x.lo < y.lo; });
  std::vector<Interval> runs;
  for (const Interval& k : kept)
    if (!runs.empty() && k.lo <= runs.back().hi)
      runs.back().hi = std::max(runs.back().hi, k.hi);
    else
      runs.push_back(k);
  std::vector<unsigned char> packed;
  std::vector<std::size_t> start;  // each run's new offset
  for (const Interval& r : runs) {
    while (packed.size() % 16 != r.lo % 16) packed.push_back(0);
    start.push_back(packed.size());
    packed.insert(packed.end(), data.begin() + std::ptrdiff_t(r.lo),
                  data.begin() + std::ptrdiff_t(r.hi));
  }
  for (std::size_t v = 0; v < model.bufferViews.size(); ++v) {
    tinygltf::BufferView& view = model.bufferViews[v];
    if (view.buffer != b) continue;
    if (v < release.size() && release[v]) {
      view.buffer = -1;
      continue;
    }
    const std::size_t lo = std::min(view.byteOffset, data.size());
    auto run = std::upper_bound(runs.begin(), runs.end(), lo,
                                [](std::size_t x, const Interval& r) { return x < r.lo; });
    const std::size_t k = std::size_t(run - runs.begin()) - 1;  // the run that holds lo
    view.byteOffset = start[k] + (lo - runs[k].lo);
  }
  packed.shrink_to_fit();
  data.swap(packed);
}

}  // namespace

void detail::release_rewritten_rotation_data(const Document& doc, SourceFile& src) {
  if (detail::writer_keeps_old_data(src.json)) return;
  json j = src.json;  // the reference walkers take a mutable JSON
  if (const json* views = find_path(j, {"bufferViews"}); views && views->is_array())
    for (const json& v : *views)
      if (detail::meshopt_extension(v)) return;
  if (src.model.bufferViews.size() != array_size(j, "bufferViews")) return;
  const std::vector<char> release = released_views(j, rewritten_accessors(doc, src, j));
  for (std::size_t b = 0; b < src.model.buffers.size(); ++b)
    if (b >= src.placeholder_buffers.size() || !src.placeholder_buffers[b])
      repack(src.model, int(b), release);
}

}  // namespace rotclean

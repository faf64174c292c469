// The writer's plan of the output (private to gltf_write.cpp and gltf_pack.cpp): the edited
// JSON, buffer 0 and the files to copy, and the Builder that makes it from a document and its
// source: marking what is kept, rebuilding the animations' accessors (gltf_write.cpp), packing
// the buffer and its views (gltf_pack.cpp).
#pragma once
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include "gltf_meshopt.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "source_file.hpp"

namespace rotclean::detail::gltf_write {

namespace fs = std::filesystem;
using nlohmann::json;

enum class Target { Glb, Gltf };

struct FileCopy {
  fs::path from;
  std::string uri;  // relative to the output folder, percent-encoded
};

// Buffer 0 of the output as the pieces it is made of, in order: spans into the source's buffers
// (which outlive the writing) and into bytes the pieces own (new views, meshopt streams), written
// to the file one after the other. The buffer is never copied into one block, which would hold
// a second copy of everything the file stores.
class Pieces {
 public:
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  // Bytes that stay alive while the plan is used.
  void append(std::span<const std::uint8_t> bytes) {
    if (bytes.empty()) return;
    parts_.push_back(bytes);
    size_ += bytes.size();
  }
  // Takes `bytes` over and returns them, to append (a vector's data stays where it is when the
  // vector is moved).
  std::span<const std::uint8_t> keep(std::vector<std::uint8_t> bytes) {
    owned_.push_back(std::move(bytes));
    return owned_.back();
  }
  // Zeros until size() % 4 == mod.
  void pad_to(std::size_t mod) {
    static constexpr std::uint8_t kZeros[4] = {0, 0, 0, 0};
    append({kZeros, (mod + 4 - size_ % 4) % 4});
  }
  std::span<const std::span<const std::uint8_t>> parts() const { return parts_; }
  std::vector<std::uint8_t> joined() const {
    std::vector<std::uint8_t> out;
    out.reserve(size_);
    for (std::span<const std::uint8_t> p : parts_) out.insert(out.end(), p.begin(), p.end());
    return out;
  }

 private:
  std::vector<std::span<const std::uint8_t>> parts_;
  std::vector<std::vector<std::uint8_t>> owned_;
  std::size_t size_ = 0;
};

struct Plan {
  json j;
  Pieces bin;                    // buffer 0 of the output
  std::vector<FileCopy> copies;  // external files to place beside a .gltf
};

// A bufferView the writer creates. With meshopt_stride > 0 it is stored EXT_meshopt_compression
// mode ATTRIBUTES: `bytes` (already filtered) are the decoded data, count = size / stride.
struct NewView {
  std::vector<std::uint8_t> bytes;
  std::size_t meshopt_stride = 0;
  detail::MeshoptFilter filter = detail::MeshoptFilter::None;
  // Instead of `bytes`: the document's own memory, alive while the plan is written (a long clip's
  // float keys are written from their tracks rather than from a second copy).
  std::span<const std::uint8_t> borrowed;
  std::span<const std::uint8_t> data() const { return bytes.empty() ? borrowed : bytes; }
};

// How an animation accessor's view is stored: plain, or compressed (stride, filter).
struct Storage {
  std::size_t meshopt_stride = 0;  // 0: plain
  detail::MeshoptFilter filter = detail::MeshoptFilter::None;
  // Rotation data (outputs, and times some rotation track has): compressed, it gets streams of
  // its own, so that a view holds rotation data or other data, never both (a reader counting
  // rotation bytes by compressed views charges each view whole).
  bool rotation = false;
};

struct Builder {
  Builder(const Document& d, const SourceFile& s, Target t, std::string name, const WriteOptions& o)
      : doc(d), src(s), target(t), out_name(std::move(name)), options(o) {}
  const Document& doc;
  const SourceFile& src;
  Target target;
  std::string out_name;
  WriteOptions options;
  Plan plan;
  bool safe = false;

  std::size_t old_accessor_count = 0, old_view_count = 0;
  std::vector<int> accessor_map, view_map;  // old index -> new index (-1: dropped)
  std::size_t kept_accessors = 0, kept_views = 0;

  // New accessors (JSON with "bufferView" relative to the new views) and their data.
  std::vector<json> new_accessors;
  std::vector<NewView> new_views;
  // Accessors written so far by their JSON, storage and a fingerprint of their bytes; each entry
  // says where its bytes are, so that a match is confirmed byte for byte (the bytes themselves
  // are not kept a second time as a key).
  struct StoredAccessor {
    int index;
    int view;  // -1: no bytes
    std::size_t offset;
  };
  std::map<std::string, std::vector<StoredAccessor>> accessor_by_content;
  std::map<int, int> copied_output;  // old output accessor -> new accessor
  // (stride, filter, componentType, rotation) -> the new compressed view holding such accessors.
  std::map<std::tuple<std::size_t, int, int, bool>, int> compressed_view;
  // With WriteOptions::meshopt, the keys (bytes_key) of the key times of the rotation tracks
  // written: such times are rotation data (Storage::rotation).
  std::set<std::string> rotation_times;

  [[noreturn]] void internal(const std::string& what) const {
    throw OutputError(out_name + ": cannot write: " + what);
  }

  const json& source_array(const char* key) const {
    static const json empty = json::array();
    auto it = src.json.find(key);
    return it != src.json.end() && it->is_array() ? *it : empty;
  }

  void decide_mode();

  // Marks what survives: every accessor and view referenced outside rebuilt animation data.
  void mark();

  int new_view(std::vector<std::uint8_t> bytes, Storage storage = {});

  // With WriteOptions::meshopt, animation data of `element_size` bytes per element is stored
  // compressed when the codec can take it (mode ATTRIBUTES needs a stride multiple of 4).
  Storage animation_storage(std::size_t element_size,
                            detail::MeshoptFilter filter = detail::MeshoptFilter::None,
                            bool rotation = false) const;

  // Fills rotation_times.
  void find_rotation_times();

  // A new tightly packed accessor, shared with any earlier one of identical content. Compressed
  // accessors of one stride and filter share one bufferView (one stream, as gltfpack does): each
  // stream costs a header and a 32-byte tail, which on short tracks is a large part of the data.
  bool same_bytes(const StoredAccessor& s, std::span<const std::uint8_t> bytes) const;

  int add_accessor(json a, std::vector<std::uint8_t> bytes, Storage storage = {});

  // add_accessor() for plain bytes that stay alive while the plan is written (not copied).
  int add_borrowed_accessor(json a, std::span<const std::uint8_t> bytes);

  // The accessors written so far with a's JSON, this storage and a fingerprint of these bytes.
  std::vector<StoredAccessor>& same_content(const json& a, Storage storage,
                                            std::span<const std::uint8_t> bytes);

  // Records new accessor `a`, stored at `stored`, among those of its content.
  int record_accessor(json a, StoredAccessor stored, std::vector<StoredAccessor>& same);

  int add_times(const std::vector<float>& times, const std::string& ctx);

  int add_rotation_output(const RotationChannel& r, const std::string& ctx);

  // The track's keys as xyzw floats (CUBICSPLINE: in-tangent, value, out-tangent), checked.
  std::vector<float> rotation_floats(const RotationTrack& t, const std::string& ctx) const;

  // The track's keys (and tangents) match its times and are finite; an internal error if not.
  void check_rotation_keys(const RotationTrack& t, const std::string& ctx) const;

  // Shorts through the meshopt QUATERNION filter, r.meshopt_bits per component.
  int add_filtered_rotation(const RotationChannel& r, json a, const std::string& ctx);

  // A non-rotation output copied element-exact, tightly packed and densified.
  int copy_output(int old, const std::string& ctx);

  void rebuild_animations();

  // An output sampler: (source sampler, input, output, interpolation).
  using SamplerKey = std::tuple<long long, int, int, std::string>;

  // Animation `a` with fresh accessors and samplers; false when no channel is left.
  bool rebuild_animation(std::size_t a, json& anim);

  // The sampler channel `c` of animation `a` (using source sampler `s`) gets, its accessors
  // written; nullopt when the channel is removed.
  std::optional<SamplerKey> channel_sampler(std::size_t a, std::size_t c, long long s,
                                            const json& samplers);

  // A .glb holds every image it can in its BIN chunk (external files and data: URIs, which in a
  // GLB the validator warns about), tagged with the type its bytes are; a .gltf keeps data: URIs
  // and takes external files along. An image of unknown type stays a file (or URI) as it was.
  void handle_images();

  // Old references outside animations -> new indices. Runs before anything stores a NEW index
  // outside animations (handle_images): a new view index is not an old one, and remapping it as
  // one would point an embedded image at whatever old view had that number.
  void renumber();

  // Buffer 0 of the output: kept views copied in (normal mode), or the old buffer 0 grown.
  // Compressed views (EXT_meshopt_compression) keep their compressed bytes in buffer 0 and
  // point their parent range into one fallback buffer without data, as gltfpack -cc does:
  // real fallback data would more than double the animation bytes this option exists to
  // shrink, and the extension is then required (its rules: a fallback buffer without a uri
  // that is not the GLB chunk makes the extension required).
  struct Packing {
    json views = json::array();
    std::size_t fallback_index = 1;
    std::size_t fallback_length = 0;
    std::size_t compressed_views = 0;
  };

  // A compressed view's bytes into buffer 0, its parent range into the fallback buffer.
  void put_compressed(Packing& pk, json& v, std::span<const std::uint8_t> compressed);

  void put_plain(Packing& pk, std::span<const std::uint8_t> bytes);

  // Safe mode: buffer 0 and every old view stay where they are.
  void keep_old_views(Packing& pk);

  // An old view still compressed (mesh data, data of channels rotclean skips): copied through.
  void copy_compressed_view(Packing& pk, std::size_t i, json v,
                            const std::vector<std::size_t>& lengths);

  // Normal mode: every old view still referenced, copied into buffer 0.
  void copy_old_views(Packing& pk);

  // The views this writer made, each freed once it is in the buffer. A meshopt stream pays a
  // header and a tail: a view it does not make smaller is stored plain, as the bytes a player
  // reads after decoding (a filtered view's decoded shorts).
  void put_new_views(Packing& pk);

  // Buffer 0 (the GLB chunk or the .bin), safe mode's other buffers, the meshopt fallback.
  json output_buffers(const Packing& pk);

  // Safe mode's buffer i > 0: embedded in a .glb, copied beside a .gltf, or a placeholder kept.
  json kept_buffer(std::size_t i);

  void pack();

  // EXT_meshopt_compression in extensionsUsed and extensionsRequired exactly when some view is
  // compressed (required: the fallback buffers hold no data).
  void declare_meshopt(bool used);

  Plan run();
};

}  // namespace rotclean::detail::gltf_write

// The writer's new accessors (gltf_builder.hpp): views of fresh bytes shared by content (an
// accessor whose JSON, storage and bytes equal an earlier one's is that one), key times, rotation
// outputs in their encoding (a track's float keys written from the track's own memory), and
// other outputs copied element-exact.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "accessor.hpp"
#include "fingerprint.hpp"
#include "gltf_accessor.hpp"
#include "gltf_builder.hpp"
#include "gltf_meshopt.hpp"
#include "rotclean/meshopt_quat.hpp"
#include "rotclean/quat.hpp"
#include "source_file.hpp"

namespace rotclean {
using detail::Fingerprint;
using nlohmann::json;

namespace {

// Whether glm::quat holds x, y, z, w as four packed floats (GLM's default; a build that defines
// GLM_FORCE_QUAT_DATA_WXYZ does not), so that its memory is a float VEC4 accessor's bytes. The
// writer stores floats in the host's order, which glTF's little-endian bytes assume already.
bool quats_are_xyzw_floats() {
  static_assert(sizeof(glm::quat) == 4 * sizeof(float));
  const glm::quat q(4.0f, 1.0f, 2.0f, 3.0f);  // w, x, y, z
  float f[4];
  std::memcpy(f, &q, sizeof f);
  return f[0] == 1.0f && f[1] == 2.0f && f[2] == 3.0f && f[3] == 4.0f;
}

// Rotation floats `c` as `enc` into `bytes`, the accessor's componentType (and normalized) set
// in `a`; returns the element size.
std::size_t encode_rotation(const std::vector<float>& c, Encoding enc, json& a,
                            std::vector<std::uint8_t>& bytes) {
  if (enc == Encoding::Float) {
    a["componentType"] = detail::kFloat;
    bytes.resize(c.size() * 4);
    std::memcpy(bytes.data(), c.data(), bytes.size());
    return 16;
  }
  if (enc == Encoding::Int16) {
    a["componentType"] = detail::kShort;
    a["normalized"] = true;
    bytes.resize(c.size() * 2);
    for (std::size_t i = 0; i < c.size(); ++i) {
      auto v = std::int16_t(std::clamp(std::lround(double(c[i]) * 32767.0), -32767L, 32767L));
      std::memcpy(bytes.data() + 2 * i, &v, 2);
    }
    return 8;
  }
  a["componentType"] = detail::kByte;
  a["normalized"] = true;
  bytes.resize(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    auto v = std::int8_t(std::clamp(std::lround(double(c[i]) * 127.0), -127L, 127L));
    std::memcpy(bytes.data() + i, &v, 1);
  }
  return 4;
}

}  // namespace

namespace detail::gltf_write {

int Builder::new_view(std::vector<std::uint8_t> bytes, Storage storage) {
  new_views.push_back({std::move(bytes), storage.meshopt_stride, storage.filter, {}});
  return int(kept_views + new_views.size() - 1);
}

Storage Builder::animation_storage(std::size_t element_size, detail::MeshoptFilter filter,
                                   bool rotation) const {
  if (!options.meshopt || element_size == 0 || element_size % 4 != 0 || element_size > 256)
    return {};
  return {element_size, filter, rotation};
}

namespace {

// A map key for some bytes: their fingerprint and length.
std::string bytes_key(std::span<const std::uint8_t> bytes) {
  Fingerprint f;
  f.add(bytes.data(), bytes.size());
  return f.bytes() + std::to_string(bytes.size());
}

}  // namespace

void Builder::find_rotation_times() {
  for (const Animation& anim : doc.animations)
    for (const RotationChannel& r : anim.rotations)
      if (!r.remove)
        rotation_times.insert(
            bytes_key({reinterpret_cast<const std::uint8_t*>(r.track.times.data()),
                       r.track.times.size() * sizeof(float)}));
}

bool Builder::same_bytes(const StoredAccessor& s, std::span<const std::uint8_t> bytes) const {
  if (s.view < 0) return bytes.empty();
  const std::span<const std::uint8_t> v = new_views[std::size_t(s.view) - kept_views].data();
  return s.offset <= v.size() && bytes.size() <= v.size() - s.offset &&
         std::equal(bytes.begin(), bytes.end(), v.begin() + std::ptrdiff_t(s.offset));
}

std::vector<Builder::StoredAccessor>& Builder::same_content(const json& a, Storage storage,
                                                            std::span<const std::uint8_t> bytes) {
  std::string key = a.dump();
  key += '/' + std::to_string(storage.meshopt_stride) + detail::to_string(storage.filter) + '/';
  key += bytes_key(bytes);
  return accessor_by_content[key];
}

int Builder::record_accessor(json a, StoredAccessor stored, std::vector<StoredAccessor>& same) {
  new_accessors.push_back(std::move(a));
  const int index = int(kept_accessors + new_accessors.size() - 1);
  stored.index = index;
  same.push_back(stored);
  return index;
}

int Builder::add_borrowed_accessor(json a, std::span<const std::uint8_t> bytes) {
  std::vector<StoredAccessor>& same = same_content(a, {}, bytes);
  for (const StoredAccessor& s : same)
    if (same_bytes(s, bytes)) return s.index;
  StoredAccessor stored{0, -1, 0};
  if (!bytes.empty()) {
    new_views.push_back({{}, 0, detail::MeshoptFilter::None, bytes});
    stored.view = int(kept_views + new_views.size() - 1);
    a["bufferView"] = stored.view;
  }
  return record_accessor(std::move(a), stored, same);
}

int Builder::add_accessor(json a, std::vector<std::uint8_t> bytes, Storage storage) {
  std::vector<StoredAccessor>& same_key = same_content(a, storage, bytes);
  for (const StoredAccessor& s : same_key)
    if (same_bytes(s, bytes)) return s.index;
  StoredAccessor stored{0, -1, 0};
  if (!bytes.empty() && storage.meshopt_stride > 0) {
    // Like data with like (times apart from byte quaternions of the same stride).
    const auto group = std::make_tuple(storage.meshopt_stride, int(storage.filter),
                                       a.value("componentType", 0), storage.rotation);
    auto view = compressed_view.find(group);
    if (view == compressed_view.end())
      view = compressed_view.emplace(group, new_view({}, storage)).first;
    std::vector<std::uint8_t>& stream = new_views[std::size_t(view->second) - kept_views].bytes;
    if (!stream.empty()) a["byteOffset"] = stream.size();  // a multiple of the stride
    stored = {0, view->second, stream.size()};
    stream.insert(stream.end(), bytes.begin(), bytes.end());
    a["bufferView"] = view->second;
  } else if (!bytes.empty()) {
    stored.view = new_view(std::move(bytes), storage);
    a["bufferView"] = stored.view;
  }
  return record_accessor(std::move(a), stored, same_key);
}

int Builder::add_times(const std::vector<float>& times, const std::string& ctx) {
  if (times.empty()) internal(ctx + " has no keys");
  for (std::size_t i = 0; i < times.size(); ++i)
    if (!std::isfinite(times[i]) || times[i] < 0 || (i > 0 && !(times[i] > times[i - 1])))
      internal(ctx + ": key times are not finite, non-negative and strictly increasing");
  std::vector<std::uint8_t> bytes(times.size() * 4);
  std::memcpy(bytes.data(), times.data(), bytes.size());
  json a = {{"componentType", detail::kFloat},
            {"count", times.size()},
            {"type", "SCALAR"},
            {"min", {double(times.front())}},
            {"max", {double(times.back())}}};
  // Times keep every bit: filter NONE (the extension advises against lossy filters on inputs).
  const bool rotation = rotation_times.count(bytes_key(bytes)) > 0;
  return add_accessor(std::move(a), std::move(bytes),
                      animation_storage(4, detail::MeshoptFilter::None, rotation));
}

void Builder::check_rotation_keys(const RotationTrack& t, const std::string& ctx) const {
  const bool cubic = t.interpolation == Interpolation::CubicSpline;
  if (t.values.size() != t.times.size() || (cubic && (t.in_tangents.size() != t.times.size() ||
                                                      t.out_tangents.size() != t.times.size())))
    internal(ctx + ": the track's values and times do not match");
  auto finite = [](const glm::quat& q) {
    return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w);
  };
  // Tangents are written (and checked) for CUBICSPLINE only.
  for (const std::vector<glm::quat>* keys : {&t.values, &t.in_tangents, &t.out_tangents})
    if ((keys == &t.values || cubic) && !std::all_of(keys->begin(), keys->end(), finite))
      internal(ctx + ": the track has a non-finite value");
}

std::vector<float> Builder::rotation_floats(const RotationTrack& t, const std::string& ctx) const {
  const bool cubic = t.interpolation == Interpolation::CubicSpline;
  check_rotation_keys(t, ctx);
  std::vector<float> c;
  c.reserve(t.values.size() * (cubic ? 12 : 4));
  auto put = [&](const glm::quat& q) {
    auto xyzw = quat_to_xyzw(q);
    c.insert(c.end(), xyzw.begin(), xyzw.end());
  };
  for (std::size_t k = 0; k < t.values.size(); ++k) {
    if (cubic) put(t.in_tangents[k]);
    put(t.values[k]);
    if (cubic) put(t.out_tangents[k]);
  }
  return c;
}

int Builder::add_filtered_rotation(const RotationChannel& r, json a, const std::string& ctx) {
  // The QUATERNION filter: exactly meshopt_quat_encode(values, bits), the keys the pipeline
  // measured through meshopt_quat_roundtrip (CUBICSPLINE tangents are not unit quaternions
  // and cannot be filtered: such tracks fall through to plain shorts, filter NONE).
  std::vector<std::int16_t> filtered;
  try {
    filtered = meshopt_quat_encode(r.track.values, r.meshopt_bits);
  } catch (const std::invalid_argument& e) {
    internal(ctx + ": meshopt_bits " + std::to_string(r.meshopt_bits) + ": " + e.what());
  }
  a["componentType"] = detail::kShort;
  a["normalized"] = true;
  std::vector<std::uint8_t> bytes(filtered.size() * 2);
  std::memcpy(bytes.data(), filtered.data(), bytes.size());
  return add_accessor(std::move(a), std::move(bytes), {8, detail::MeshoptFilter::Quaternion, true});
}

int Builder::add_rotation_output(const RotationChannel& r, const std::string& ctx) {
  const bool cubic = r.track.interpolation == Interpolation::CubicSpline;
  static const bool xyzw = quats_are_xyzw_floats();
  if (r.encoding == Encoding::Float && !cubic && animation_storage(16).meshopt_stride == 0 &&
      xyzw) {
    // The accessor's bytes are the track's own floats: written from there, not copied.
    const RotationTrack& t = r.track;
    check_rotation_keys(t, ctx);
    json a = {{"count", t.values.size()}, {"type", "VEC4"}, {"componentType", detail::kFloat}};
    if (!r.compressed_at.empty()) a["extras"] = {{"rotclean_budget", r.compressed_at}};
    return add_borrowed_accessor(std::move(a),
                                 {reinterpret_cast<const std::uint8_t*>(t.values.data()),
                                  t.values.size() * sizeof(glm::quat)});
  }
  const std::vector<float> c = rotation_floats(r.track, ctx);
  Encoding enc = r.encoding;
  if (enc != Encoding::Float &&
      std::any_of(c.begin(), c.end(), [](float v) { return std::abs(v) > 1.0f; }))
    enc = Encoding::Float;  // tangents beyond [-1, 1] cannot be stored normalized
  json a = {{"count", c.size() / 4}, {"type", "VEC4"}};
  if (!r.compressed_at.empty()) a["extras"] = {{"rotclean_budget", r.compressed_at}};
  if (options.meshopt && enc == Encoding::Int16 && r.meshopt_bits > 0 && !cubic)
    return add_filtered_rotation(r, std::move(a), ctx);
  std::vector<std::uint8_t> bytes;
  const std::size_t element_size = encode_rotation(c, enc, a, bytes);
  return add_accessor(std::move(a), std::move(bytes),
                      animation_storage(element_size, detail::MeshoptFilter::None, true));
}

int Builder::copy_output(int old, const std::string& ctx) {
  auto found = copied_output.find(old);
  if (found != copied_output.end()) return found->second;
  std::vector<std::uint8_t> bytes;
  std::size_t element_size = 0;
  try {
    const detail::AccessorDesc d = detail::describe_accessor(src.model, old);
    element_size = detail::element_size(d);
    bytes = detail::gather(d);
  } catch (const detail::AccessorError& e) {
    internal(ctx + ": accessor " + std::to_string(old) + ": " + e.what());
  }
  json a = src.json["accessors"][std::size_t(old)];
  a.erase("bufferView");
  a.erase("byteOffset");
  a.erase("sparse");
  const int index = add_accessor(std::move(a), std::move(bytes), animation_storage(element_size));
  copied_output.emplace(old, index);
  return index;
}

}  // namespace detail::gltf_write
}  // namespace rotclean

// describe_accessor: index and range checks between tinygltf's structure and accessor.hpp.
#include "gltf_accessor.hpp"

#include <string>

namespace rotclean::detail {

std::span<const std::uint8_t> view_bytes(const tinygltf::Model& model, int view) {
  if (view < 0 || std::size_t(view) >= model.bufferViews.size())
    throw AccessorError("bufferView " + std::to_string(view) + " does not exist");
  const tinygltf::BufferView& v = model.bufferViews[std::size_t(view)];
  if (v.buffer < 0 || std::size_t(v.buffer) >= model.buffers.size())
    throw AccessorError("bufferView " + std::to_string(view) + " refers to buffer " +
                        std::to_string(v.buffer) + ", which does not exist");
  const std::vector<unsigned char>& data = model.buffers[std::size_t(v.buffer)].data;
  if (v.byteOffset > data.size() || v.byteLength > data.size() - v.byteOffset)
    throw AccessorError("bufferView " + std::to_string(view) + " (byteOffset " +
                        std::to_string(v.byteOffset) + ", byteLength " +
                        std::to_string(v.byteLength) + ") exceeds its buffer of " +
                        std::to_string(data.size()) + " bytes");
  return {data.data() + v.byteOffset, v.byteLength};
}

namespace {

// The spec: an accessor's byteOffset, and its offset into the buffer (plus the view's), MUST be
// multiples of its component size.
void check_alignment(const tinygltf::Model& model, int view, std::size_t offset,
                     std::size_t component, const char* what) {
  const std::size_t view_offset = model.bufferViews[std::size_t(view)].byteOffset;
  if (offset % component != 0 || (view_offset + offset) % component != 0)
    throw AccessorError(std::string(what) + " byteOffset " + std::to_string(offset) +
                        " plus bufferView " + std::to_string(view) + "'s byteOffset " +
                        std::to_string(view_offset) + " is not a multiple of its component size " +
                        std::to_string(component) + " (misaligned data)");
}

// The part of view `view` from `offset` on (sparse indices and values), whose view MUST NOT
// have byteStride or target.
std::span<const std::uint8_t> view_tail(const tinygltf::Model& model, int view, long long offset,
                                        std::size_t component, const char* what) {
  std::span<const std::uint8_t> bytes = view_bytes(model, view);
  if (offset < 0 || static_cast<unsigned long long>(offset) > bytes.size())
    throw AccessorError(std::string(what) + " byteOffset " + std::to_string(offset) +
                        " is outside its bufferView");
  const tinygltf::BufferView& v = model.bufferViews[std::size_t(view)];
  if (v.byteStride != 0 || v.target != 0)
    throw AccessorError(std::string(what) + " bufferView " + std::to_string(view) + " has " +
                        (v.byteStride != 0 ? "a byteStride" : "a target") +
                        " (sparse data must be tightly packed, with no target)");
  if (component) check_alignment(model, view, std::size_t(offset), component, what);
  return bytes.subspan(std::size_t(offset));
}

}  // namespace

AccessorDesc describe_accessor(const tinygltf::Model& model, int accessor) {
  if (accessor < 0 || std::size_t(accessor) >= model.accessors.size())
    throw AccessorError("accessor " + std::to_string(accessor) + " does not exist");
  const tinygltf::Accessor& a = model.accessors[std::size_t(accessor)];
  AccessorDesc d;
  d.component_type = a.componentType;
  if (component_size(a.componentType) == 0)
    throw AccessorError("unknown componentType " + std::to_string(a.componentType));
  d.normalized = a.normalized;
  const int components = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
  if (components <= 0) throw AccessorError("unknown type");
  if (components > 4 && component_size(a.componentType) < 4)
    throw AccessorError("matrix accessors of 1- or 2-byte components are not supported here");
  d.components = std::size_t(components);
  d.count = a.count;
  if (a.bufferView < 0) {
    d.has_view = false;
  } else {
    d.view = view_bytes(model, a.bufferView);
    d.byte_offset = a.byteOffset;
    d.byte_stride = model.bufferViews[std::size_t(a.bufferView)].byteStride;
    check_alignment(model, a.bufferView, a.byteOffset, component_size(a.componentType), "accessor");
  }
  if (a.sparse.isSparse) {
    if (a.sparse.count < 1) throw AccessorError("sparse count must be at least 1");
    SparseDesc s;
    s.count = std::size_t(a.sparse.count);
    s.index_component_type = a.sparse.indices.componentType;
    s.indices = view_tail(model, a.sparse.indices.bufferView, a.sparse.indices.byteOffset,
                          component_size(s.index_component_type), "sparse indices");
    s.values = view_tail(model, a.sparse.values.bufferView, a.sparse.values.byteOffset,
                         component_size(a.componentType), "sparse values");
    d.sparse = s;
  }
  return d;
}

}  // namespace rotclean::detail

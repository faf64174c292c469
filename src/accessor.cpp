// Bounds-checked accessor reads (see accessor.hpp). All size arithmetic is checked for overflow
// in 64 bits before any allocation.
#include "accessor.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>

namespace rotclean::detail {
namespace {

[[noreturn]] void fail(const std::string& what) { throw AccessorError(what); }

// a * b, or fail when it does not fit.
std::size_t mul(std::size_t a, std::size_t b, const char* what) {
  if (b != 0 && a > std::numeric_limits<std::size_t>::max() / b)
    fail(std::string(what) + " overflows");
  return a * b;
}

template <class T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

std::size_t read_index(const std::uint8_t* p, int component_type) {
  switch (component_type) {
    case kUnsignedByte:
      return *p;
    case kUnsignedShort:
      return load<std::uint16_t>(p);
    default:
      return load<std::uint32_t>(p);
  }
}

}  // namespace

std::size_t component_size(int component_type) {
  switch (component_type) {
    case kByte:
    case kUnsignedByte:
      return 1;
    case kShort:
    case kUnsignedShort:
      return 2;
    case kUnsignedInt:
    case kFloat:
      return 4;
    default:
      return 0;
  }
}

std::size_t element_size(const AccessorDesc& desc) {
  std::size_t c = component_size(desc.component_type);
  if (c == 0) fail("unknown componentType " + std::to_string(desc.component_type));
  if (desc.components < 1 || desc.components > 16) fail("bad component count");
  return c * desc.components;
}

std::vector<std::uint8_t> gather(const AccessorDesc& desc) {
  const std::size_t esize = element_size(desc);
  const std::size_t total = mul(desc.count, esize, "count * element size");

  // Check the dense part against the view before allocating anything.
  const std::size_t stride = desc.byte_stride == 0 ? esize : desc.byte_stride;
  if (desc.has_view && desc.count > 0) {
    if (stride < esize)
      fail("byteStride " + std::to_string(stride) + " is smaller than the element size " +
           std::to_string(esize));
    const std::size_t last = mul(desc.count - 1, stride, "count * byteStride");
    if (desc.byte_offset > desc.view.size() || last > desc.view.size() - desc.byte_offset ||
        esize > desc.view.size() - desc.byte_offset - last)
      fail("count " + std::to_string(desc.count) + " at byteOffset " +
           std::to_string(desc.byte_offset) + " does not fit in its bufferView of " +
           std::to_string(desc.view.size()) + " bytes");
  }
  const SparseDesc* sp = desc.sparse ? &*desc.sparse : nullptr;
  std::size_t isize = 0;
  if (sp) {
    if (sp->count > desc.count)
      fail("sparse count " + std::to_string(sp->count) + " exceeds count " +
           std::to_string(desc.count));
    isize = component_size(sp->index_component_type);
    if (isize == 0 || sp->index_component_type == kByte || sp->index_component_type == kShort ||
        sp->index_component_type == kFloat)
      fail("sparse indices componentType " + std::to_string(sp->index_component_type) +
           " is not unsigned byte, short or int");
    if (mul(sp->count, isize, "sparse count") > sp->indices.size())
      fail("sparse indices do not fit in their bufferView");
    if (mul(sp->count, esize, "sparse count") > sp->values.size())
      fail("sparse values do not fit in their bufferView");
  }
  if (!desc.has_view && !sp && desc.count > 0) fail("no bufferView and no sparse data");

  std::vector<std::uint8_t> out(total, 0);
  if (desc.has_view) {
    const std::uint8_t* src = desc.view.data() + desc.byte_offset;
    if (stride == esize) {
      if (total) std::memcpy(out.data(), src, total);
    } else {
      for (std::size_t i = 0; i < desc.count; ++i)
        std::memcpy(out.data() + i * esize, src + i * stride, esize);
    }
  }
  if (sp) {
    std::size_t previous = 0;
    for (std::size_t k = 0; k < sp->count; ++k) {
      std::size_t index = read_index(sp->indices.data() + k * isize, sp->index_component_type);
      if (index >= desc.count)
        fail("sparse index " + std::to_string(index) + " out of range (count " +
             std::to_string(desc.count) + ")");
      if (k > 0 && index <= previous) fail("sparse indices are not strictly increasing");
      previous = index;
      std::memcpy(out.data() + index * esize, sp->values.data() + k * esize, esize);
    }
  }
  return out;
}

void to_floats(std::span<const std::uint8_t> packed, int component_type, bool normalized,
               std::span<float> out) {
  const std::size_t cs = component_size(component_type);
  if (cs == 0) fail("unknown componentType " + std::to_string(component_type));
  if (packed.size() < out.size() * cs) fail("not enough data");
  const std::uint8_t* p = packed.data();
  const std::size_t n = out.size();
  switch (component_type) {
    case kFloat:
      if (n) std::memcpy(out.data(), p, n * 4);
      break;
    case kByte:
      for (std::size_t i = 0; i < n; ++i) {
        float c = static_cast<float>(static_cast<std::int8_t>(p[i]));
        out[i] = normalized ? std::max(c / 127.0f, -1.0f) : c;
      }
      break;
    case kUnsignedByte:
      for (std::size_t i = 0; i < n; ++i) {
        float c = static_cast<float>(p[i]);
        out[i] = normalized ? c / 255.0f : c;
      }
      break;
    case kShort:
      for (std::size_t i = 0; i < n; ++i) {
        float c = static_cast<float>(load<std::int16_t>(p + 2 * i));
        out[i] = normalized ? std::max(c / 32767.0f, -1.0f) : c;
      }
      break;
    case kUnsignedShort:
      for (std::size_t i = 0; i < n; ++i) {
        float c = static_cast<float>(load<std::uint16_t>(p + 2 * i));
        out[i] = normalized ? c / 65535.0f : c;
      }
      break;
    case kUnsignedInt:
      for (std::size_t i = 0; i < n; ++i) {
        double c = static_cast<double>(load<std::uint32_t>(p + 4 * i));
        out[i] = static_cast<float>(normalized ? c / 4294967295.0 : c);
      }
      break;
  }
}

std::vector<float> decode_floats(const AccessorDesc& desc) {
  std::vector<std::uint8_t> packed = gather(desc);
  std::vector<float> out(desc.count * desc.components);
  to_floats(packed, desc.component_type, desc.normalized, out);
  return out;
}

}  // namespace rotclean::detail

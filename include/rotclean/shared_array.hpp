// A contiguous array that copies share until one of them is written (copy on write): a rotation
// track's key times, which every channel of a clip usually shares in the file and every
// candidate of the compression stage shares with its source. On a long clip they are tens of
// megabytes that would otherwise be held once per track and once more per candidate.
//
// Reading is a std::vector's (size, data, begin / end, operator[] const, spans and
// const std::vector& by implicit conversion). Writing goes through mut() or the mutators below,
// which first copy an array some other copy still shares; no write is ever seen through
// another copy. Two copies may be read from several threads at once; a write needs the writer
// to own its copy, as for any object.
#pragma once
#include <cstddef>
#include <initializer_list>
#include <memory>
#include <span>
#include <utility>
#include <vector>

namespace rotclean {

template <class T>
class SharedArray {
 public:
  using value_type = T;
  using size_type = std::size_t;
  using const_iterator = const T*;
  using iterator = const T*;

  SharedArray() = default;
  SharedArray(std::vector<T> v)  // NOLINT(google-explicit-constructor): a vector's stand-in
      : p_(v.empty() ? nullptr : std::make_shared<std::vector<T>>(std::move(v))) {}
  SharedArray(std::initializer_list<T> l) : SharedArray(std::vector<T>(l)) {}
  template <class It>
  SharedArray(It first, It last) : SharedArray(std::vector<T>(first, last)) {}

  const std::vector<T>& vec() const { return p_ ? *p_ : empty_vector(); }
  operator const std::vector<T>&() const { return vec(); }  // NOLINT(google-explicit-constructor)
  operator std::span<const T>() const { return vec(); }     // NOLINT(google-explicit-constructor)

  std::size_t size() const { return p_ ? p_->size() : 0; }
  bool empty() const { return size() == 0; }
  const T* data() const { return p_ ? p_->data() : nullptr; }
  const T* begin() const { return data(); }
  const T* end() const { return data() + size(); }
  const T& operator[](std::size_t i) const { return (*p_)[i]; }
  const T& front() const { return p_->front(); }
  const T& back() const { return p_->back(); }

  // The array to write, owned by this copy alone from now on.
  std::vector<T>& mut() {
    if (!p_)
      p_ = std::make_shared<std::vector<T>>();
    else if (p_.use_count() > 1)
      p_ = std::make_shared<std::vector<T>>(*p_);
    return *p_;
  }
  void clear() { p_.reset(); }
  void assign(std::size_t n, const T& v) { *this = SharedArray(std::vector<T>(n, v)); }
  template <class It>
  void assign(It first, It last) {
    *this = SharedArray(first, last);
  }
  void resize(std::size_t n) { mut().resize(n); }
  void resize(std::size_t n, const T& v) { mut().resize(n, v); }
  void reserve(std::size_t n) { mut().reserve(n); }
  void push_back(const T& v) { mut().push_back(v); }
  void pop_back() { mut().pop_back(); }
  void set(std::size_t i, const T& v) { mut()[i] = v; }

  // The array as a vector of its own (moved out where no other copy shares it).
  std::vector<T> release() && {
    if (!p_) return {};
    std::vector<T> v = p_.use_count() == 1 ? std::move(*p_) : *p_;
    p_.reset();
    return v;
  }
  // Whether both copies read the very same array (not only equal values).
  bool shares(const SharedArray& o) const { return p_ != nullptr && p_ == o.p_; }

  friend bool operator==(const SharedArray& a, const SharedArray& b) {
    return a.p_ == b.p_ || a.vec() == b.vec();
  }
  friend bool operator==(const SharedArray& a, const std::vector<T>& b) { return a.vec() == b; }

 private:
  static const std::vector<T>& empty_vector() {
    static const std::vector<T> empty;
    return empty;
  }
  std::shared_ptr<std::vector<T>> p_;
};

}  // namespace rotclean

// A draw's vertex attributes from separate arrays (GL 4.5 §10.3, glVertexAttribPointer
// with one buffer per attribute) or constant values (§10.2: with its array disabled an
// attribute reads the current value set by glVertexAttrib*), instead of one interleaved
// array of the program's Attribs. Nothing is copied: the vertex stage reads each
// attribute from where it lies. A frame that draws a mesh from its own position, normal,
// uv and colour arrays does not build (and the vertex stage does not read back) an
// interleaved copy of them every frame: for the 1M-triangle torus's 500k vertices that
// copy was 22 MB written per frame.
#pragma once

#include <cstddef>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>

#include "rasterizer/error.h"

namespace xh {

// A of the program's Attribs<float> (a struct of floats only: program.h checks it).
template <class A>
class VertexArrays {
 public:
  static constexpr int kFloats = static_cast<int>(sizeof(A) / sizeof(float));
  static_assert(sizeof(A) % sizeof(float) == 0 && std::is_trivially_copyable_v<A>);

  // A tightly packed array: floats [first, first + floats) of every vertex's Attribs,
  // vertex v's at data + v * floats.
  struct Array {
    int first = 0, floats = 0;
    const float* data = nullptr;
  };

  // Vertices 0 .. count - 1 (the bound buffer's vertex count: indices are checked against
  // it as against an interleaved array's size). Every attribute starts as the constant 0:
  // GL's initial current value is (0, 0, 0, 1), but the floats here do not say which of
  // them is a fourth component, so a vec4 attribute whose w should be 1 says so with
  // constant().
  explicit VertexArrays(size_t count) : count_(count) {
    for (float& c : current_) c = 0.0f;
  }

  size_t size() const { return count_; }

  // glVertexAttribPointer + glEnableVertexAttribArray: the member of every vertex from
  // values[v] (values of the same size, floats only, e.g. glm::vec3 for tvec3<float>).
  // Replaces what the member read before. Throws xh::Error when values holds fewer than
  // size() vertices: the vertex stage would read past it.
  template <class T, class U>
  VertexArrays& array(T A::*member, std::span<const U> values) {
    static_assert(sizeof(U) == sizeof(T) && sizeof(U) % sizeof(float) == 0 && std::is_trivially_copyable_v<U>,
                  "an array's elements are the member's floats");
    const int first = offset_of(member), floats = static_cast<int>(sizeof(T) / sizeof(float));
    if (values.size() < count_) {
      throw Error("vertex arrays: the array of floats " + std::to_string(first) + ".." +
                  std::to_string(first + floats - 1) + " holds " + std::to_string(values.size()) +
                  " vertices, fewer than the " + std::to_string(count_) + " drawn from");
    }
    unbind(first);
    arrays_[num_arrays_++] = Array{first, floats, reinterpret_cast<const float*>(values.data())};
    return *this;
  }
  // glDisableVertexAttribArray + glVertexAttrib*: every vertex's member is `value`.
  template <class T, class U>
  VertexArrays& constant(T A::*member, const U& value) {
    static_assert(sizeof(U) == sizeof(T) && std::is_trivially_copyable_v<U>, "a value of the member's floats");
    const int first = offset_of(member);
    unbind(first);
    std::memcpy(current_ + first, &value, sizeof(T));
    return *this;
  }

  // What the vertex stage reads: the arrays, and for every float not in one, its value.
  int arrays() const { return num_arrays_; }
  const Array& array_at(int i) const { return arrays_[i]; }
  bool from_array(int f) const {
    for (int i = 0; i < num_arrays_; ++i) {
      if (f >= arrays_[i].first && f < arrays_[i].first + arrays_[i].floats) return true;
    }
    return false;
  }
  float current(int f) const { return current_[f]; }

  // Vertex v's attributes, as an interleaved array would hold them (v < size()).
  A vertex(size_t v) const {
    float f[kFloats];
    std::memcpy(f, current_, sizeof(f));
    for (int i = 0; i < num_arrays_; ++i) {
      const Array& a = arrays_[i];
      std::memcpy(f + a.first, a.data + v * static_cast<size_t>(a.floats), sizeof(float) * static_cast<size_t>(a.floats));
    }
    A r;
    std::memcpy(static_cast<void*>(&r), f, sizeof(r));
    return r;
  }

 private:
  template <class T> static int offset_of(T A::*member) {
    static_assert(std::is_default_constructible_v<A>);
    const A a{};
    return static_cast<int>((reinterpret_cast<const char*>(&(a.*member)) - reinterpret_cast<const char*>(&a)) /
                            static_cast<std::ptrdiff_t>(sizeof(float)));
  }
  // Drops the array that starts at float `first`, if any (members do not overlap).
  void unbind(int first) {
    for (int i = 0; i < num_arrays_; ++i) {
      if (arrays_[i].first != first) continue;
      arrays_[i] = arrays_[--num_arrays_];
      return;
    }
  }

  size_t count_;
  Array arrays_[kFloats];
  int num_arrays_ = 0;
  float current_[kFloats];
};

}  // namespace xh

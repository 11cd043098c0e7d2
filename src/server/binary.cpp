#include "binary.hpp"

#include <bit>
#include <cassert>
#include <cstring>
#include <limits>
#include <span>
#include <string_view>

namespace boodle::server {

namespace {

/// Appends little-endian 4-byte fields.
class ByteWriter {
 public:
  explicit ByteWriter(std::size_t bytes) { out_.reserve(bytes); }
  void magic(std::string_view four) {
    assert(four.size() == 4);
    out_.append(four);
  }
  void u32(std::uint32_t v) {
    for (int b = 0; b < 4; ++b) out_.push_back(static_cast<char>((v >> (8 * b)) & 0xFFU));
  }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  template <class T>
  void array(std::span<const T> values) {
    static_assert(sizeof(T) == 4);
    if constexpr (std::endian::native == std::endian::little) {
      const std::size_t at = out_.size();
      out_.resize(at + values.size_bytes());
      if (!values.empty()) std::memcpy(out_.data() + at, values.data(), values.size_bytes());
    } else {
      for (const T& v : values) u32(std::bit_cast<std::uint32_t>(v));
    }
  }
  [[nodiscard]] std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

std::uint32_t count32(std::size_t n) {
  assert(n <= std::numeric_limits<std::uint32_t>::max());
  return static_cast<std::uint32_t>(n);
}

}  // namespace

std::string encode_cloud(const app::VoxelCloudView& cloud) {
  const std::size_t n = cloud.count();
  assert(cloud.positions_um.size() == 3 * n && cloud.grey.size() == n);
  ByteWriter w(kCloudHeaderBytes + 20 * n);
  w.magic("BCLD");
  w.u32(kBinaryVersion);
  w.u32(count32(n));
  w.u32(cloud.total);
  w.f32(cloud.grey_min);
  w.f32(cloud.grey_max);
  w.u32(cloud.stride);
  w.u32(0);
  w.array(std::span<const float>(cloud.positions_um));
  w.array(std::span<const float>(cloud.grey));
  w.array(std::span<const std::uint32_t>(cloud.voxels));
  return w.take();
}

std::string encode_mesh(const preprocess::TriangleMesh& mesh) {
  const std::size_t v = mesh.vertices_um.size(), t = mesh.triangles.size();
  ByteWriter w(kMeshHeaderBytes + 12 * (v + t));
  w.magic("BMSH");
  w.u32(kBinaryVersion);
  w.u32(count32(v));
  w.u32(count32(t));
  for (const auto& p : mesh.vertices_um) w.array(std::span<const float>(p));
  for (const auto& tri : mesh.triangles) w.array(std::span<const std::uint32_t>(tri));
  return w.take();
}

std::string encode_image(const app::Thumbnail& image) {
  assert(image.pixels.size() == static_cast<std::size_t>(image.width) * image.height);
  ByteWriter w(kImageHeaderBytes);
  w.magic("BIMG");
  w.u32(kBinaryVersion);
  w.u32(image.width);
  w.u32(image.height);
  std::string out = w.take();
  out.append(reinterpret_cast<const char*>(image.pixels.data()), image.pixels.size());
  return out;
}

Response binary_response(std::string bytes) {
  return Response{200, "application/octet-stream", std::move(bytes)};
}

}  // namespace boodle::server

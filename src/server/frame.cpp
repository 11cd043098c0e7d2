#include "frame.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

namespace boodle::server {

// The frame is the host's bytes: every machine Boodle builds on is little-endian.
static_assert(std::endian::native == std::endian::little, "frames are little-endian");

namespace {

constexpr float kQuantisedMax = 65535.0f;

/// The position block's size: u16 triples padded to 4 bytes, or f32 triples.
std::size_t position_bytes(std::size_t particles, bool quantised) {
  return quantised ? (particles * 3 * 2 + 3) / 4 * 4 : particles * 3 * 4;
}

template <class T>
void put(std::string& out, std::size_t& at, T value) {
  std::memcpy(out.data() + at, &value, sizeof(T));
  at += sizeof(T);
}

template <class T>
void put_column(std::string& out, std::size_t& at, const std::vector<T>& column) {
  static_assert(sizeof(T) == 4);
  if (!column.empty()) std::memcpy(out.data() + at, column.data(), column.size() * 4);
  at += column.size() * 4;
}

/// The bounding box of the finite positions, per axis (origin, extent); {0, 0} when none.
void bounds(const std::vector<float>& v, float& origin, float& extent) {
  float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
  for (float x : v)
    if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
  origin = lo <= hi ? lo : 0.0f;
  extent = lo <= hi ? hi - lo : 0.0f;
}

}  // namespace

const std::string& FrameEncoder::encode(const sim::Model& model, const sim::World& world,
                                        bool quantised) {
  const sim::Particles& p = world.particles;
  const sim::Cells& c = world.cells;
  const std::size_t n = p.size(), cells = c.size();
  const std::size_t pos_bytes = position_bytes(n, quantised);
  buffer_.assign(kFrameHeaderBytes + pos_bytes + cells * 16, '\0');  // no allocation once grown
  const std::vector<float>* axes[3] = {&p.x, &p.y, &p.z};
  float origin[3] = {0, 0, 0}, scale[3] = {1, 1, 1};
  if (quantised)
    for (int a = 0; a < 3; ++a) {
      float extent = 0;
      bounds(*axes[a], origin[a], extent);
      scale[a] = extent > 0 ? extent / kQuantisedMax : 1.0f;
    }
  const bool has_field = !model.fields.empty();
  std::size_t at = 0;
  buffer_.replace(0, 4, "BFRM");
  at = 4;
  put(buffer_, at, kFrameVersion);
  put(buffer_, at, (quantised ? kFrameQuantised : 0u) | (has_field ? kFrameHasField : 0u));
  put(buffer_, at, static_cast<std::uint32_t>(world.step_index));
  put(buffer_, at, static_cast<float>(world.time_s));
  put(buffer_, at, static_cast<std::uint32_t>(cells));
  put(buffer_, at, static_cast<std::uint32_t>(n));
  put(buffer_, at, has_field ? 1u : 0u);
  for (float o : origin) put(buffer_, at, o);
  for (float s : scale) put(buffer_, at, s);
  put(buffer_, at, static_cast<std::uint32_t>(pos_bytes));
  put(buffer_, at, 0u);  // reserved
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      const float x = (*axes[a])[i];
      if (quantised) {
        const float q = std::isfinite(x) ? std::round((x - origin[a]) / scale[a]) : 0.0f;
        put(buffer_, at, static_cast<std::uint16_t>(std::clamp(q, 0.0f, kQuantisedMax)));
      } else {
        put(buffer_, at, x);
      }
    }
  at = kFrameHeaderBytes + pos_bytes;
  put_column(buffer_, at, c.begin);
  put_column(buffer_, at, c.type);
  put_column(buffer_, at, c.tensile_stress);
  put_column(buffer_, at, c.field_value);
  return buffer_;
}

std::shared_ptr<const std::string> FrameEncoder::encode_shared(const sim::Model& model,
                                                               const sim::World& world,
                                                               bool quantised) {
  return std::make_shared<const std::string>(encode(model, world, quantised));
}

namespace {

template <class T>
T get(std::string_view bytes, std::size_t at) {
  T value;
  std::memcpy(&value, bytes.data() + at, sizeof(T));
  return value;
}

template <class T>
std::vector<T> get_column(std::string_view bytes, std::size_t& at, std::size_t count) {
  std::vector<T> out(count);
  if (count > 0) std::memcpy(out.data(), bytes.data() + at, count * sizeof(T));
  at += count * sizeof(T);
  return out;
}

Error bad_frame(std::string what, std::string expected) {
  return make_error(ErrorCode::kFormat, "frame", std::move(what), std::move(expected));
}

}  // namespace

Expected<DecodedFrame> decode_frame(std::string_view bytes) {
  if (bytes.size() < kFrameHeaderBytes || bytes.substr(0, 4) != "BFRM")
    return bad_frame("no BFRM header", "a 64-byte header starting with \"BFRM\"");
  if (get<std::uint32_t>(bytes, 4) != kFrameVersion)
    return bad_frame("version " + std::to_string(get<std::uint32_t>(bytes, 4)), "version 1");
  DecodedFrame f;
  f.flags = get<std::uint32_t>(bytes, 8);
  f.step = get<std::uint32_t>(bytes, 12);
  f.time_s = get<float>(bytes, 16);
  f.cells = get<std::uint32_t>(bytes, 20);
  f.particles = get<std::uint32_t>(bytes, 24);
  f.field_count = get<std::uint32_t>(bytes, 28);
  for (int a = 0; a < 3; ++a) {
    f.origin[a] = get<float>(bytes, 32 + 4 * a);
    f.scale[a] = get<float>(bytes, 44 + 4 * a);
  }
  const bool quantised = (f.flags & kFrameQuantised) != 0;
  const std::size_t pos_bytes = get<std::uint32_t>(bytes, 56);
  const std::size_t size = kFrameHeaderBytes + pos_bytes + std::size_t{f.cells} * 16;
  if (pos_bytes != position_bytes(f.particles, quantised) || bytes.size() != size)
    return bad_frame(std::to_string(bytes.size()) + " bytes",
                     std::to_string(size) + " bytes for the header's counts");
  f.positions.resize(std::size_t{f.particles} * 3);
  for (std::size_t i = 0; i < f.positions.size(); ++i) {
    const int a = static_cast<int>(i % 3);
    f.positions[i] = quantised ? f.origin[a] + f.scale[a] * static_cast<float>(get<std::uint16_t>(
                                                                bytes, kFrameHeaderBytes + 2 * i))
                               : get<float>(bytes, kFrameHeaderBytes + 4 * i);
  }
  std::size_t at = kFrameHeaderBytes + pos_bytes;
  f.first_particle = get_column<std::uint32_t>(bytes, at, f.cells);
  f.type = get_column<std::uint32_t>(bytes, at, f.cells);
  f.stress = get_column<float>(bytes, at, f.cells);
  f.field_value = get_column<float>(bytes, at, f.cells);
  return f;
}

}  // namespace boodle::server

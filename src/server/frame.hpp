#pragma once
/// The binary simulation frame of the stream ("BFRM", docs/protocol.md, "The frame format"): a
/// 64-byte header of 4-byte fields, the particle positions (float32, or uint16 quantised over the
/// frame's bounding box), then four per-cell columns (first particle, type index, tensile stress,
/// field value). Little-endian, every field 4-byte aligned, so a browser reads each block with a
/// typed-array view. The encoder reuses its buffer: no allocation per frame once it has grown.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/world.hpp"

namespace boodle::server {

inline constexpr std::uint32_t kFrameVersion = 1;
inline constexpr std::size_t kFrameHeaderBytes = 64;
inline constexpr std::uint32_t kFrameQuantised = 1u << 0;  ///< flags bit 0: u16 positions
inline constexpr std::uint32_t kFrameHasField = 1u
                                                << 1;  ///< flags bit 1: the field column holds data

/// Encodes frames into one reused buffer. Not thread-safe (one per stepping thread).
class FrameEncoder {
 public:
  /// Encodes `world`; the bytes stay valid until the next call. `quantised`: u16 positions.
  const std::string& encode(const sim::Model& model, const sim::World& world, bool quantised);
  /// encode(), copied into the shared string the hub takes.
  [[nodiscard]] std::shared_ptr<const std::string> encode_shared(const sim::Model& model,
                                                                 const sim::World& world,
                                                                 bool quantised);

 private:
  std::string buffer_;
};

/// A decoded frame (tests, tools): positions dequantised to float.
struct DecodedFrame {
  std::uint32_t flags = 0, step = 0, cells = 0, particles = 0, field_count = 0;
  float time_s = 0;
  float origin[3] = {0, 0, 0}, scale[3] = {1, 1, 1};
  std::vector<float> positions;  ///< particles x 3
  std::vector<std::uint32_t> first_particle, type;
  std::vector<float> stress, field_value;
};

/// Decodes a frame. Errors (kFormat at "frame"): a wrong magic or version, or a size that does
/// not match the header's counts.
[[nodiscard]] Expected<DecodedFrame> decode_frame(std::string_view bytes);

}  // namespace boodle::server

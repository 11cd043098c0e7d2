#pragma once
/// A genome's Evaluation as bytes, exactly: the MPI workers send their results to the master in
/// this form (mpi.hpp), and the master's history must be byte-identical to the thread
/// evaluator's, so every double travels as its 64 bits (NaN payloads and -0 included) and every
/// field travels, including each target's segments and hull. Integers and doubles are written
/// little-endian whatever the machine, so ranks of different byte order agree.
///
/// Layout (version 1): "BEV" 0x01, then the fields in declaration order; a string or a vector is
/// a u64 count followed by its entries; a bool is one byte (0 or 1).

#include <string>
#include <string_view>

#include "boodle/core/error.hpp"
#include "boodle/optimize/evaluate.hpp"

namespace boodle::optimize {

/// Appends `e`'s bytes to `out`.
void encode_evaluation(const Evaluation& e, std::string& out);

/// The Evaluation that encode_evaluation wrote into `bytes` (all of it). Errors (kFormat) at
/// `where`: another magic or version, a truncated message, a count past the message's end, a
/// bool that is not 0 or 1, or bytes left over.
[[nodiscard]] Expected<Evaluation> decode_evaluation(std::string_view bytes,
                                                     std::string_view where);

}  // namespace boodle::optimize

#pragma once
/// The genotype codec: which spec parameters a genome sets, how many bits each takes and how a
/// bit string decodes into values. The paper's Table 1 takes 40 bits per cell type
/// (docs/optimise.md, "The genome"); a gene can be frozen to a value (it then takes no bits), as
/// the paper froze the morphogen genes. A genome writes its values into a sim::SceneSpec through
/// sim::set_parameter, and sim::compile checks the result, so the codec knows no engine internals.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/sim/spec.hpp"

namespace boodle::optimize {

/// A genome: one entry per bit, each 0 or 1 (the genotype's bit_count() entries).
using Bits = std::vector<std::uint8_t>;

/// One gene: a spec parameter (a sim::SpecParameter path), its range and its bits.
struct Gene {
  std::string path;  ///< "cell_types/<type>/<key>" or ".../behaviours/<behaviour>/<param>"
  sim::SpecParameterKind kind = sim::SpecParameterKind::kReal;
  double min = 0, max = 1;
  int bits = 1;                 ///< 1..32; make_genotype sets a frozen gene's to 0
  std::optional<double> frozen;  ///< the fixed value of a frozen gene
  int offset = 0;               ///< first bit in the genome (set by make_genotype)
};

/// An ordered gene list with its bit layout.
class Genotype {
 public:
  [[nodiscard]] std::span<const Gene> genes() const { return genes_; }
  /// Bits of a genome (the free genes' bits).
  [[nodiscard]] int bit_count() const { return bit_count_; }

  /// The value of each gene (frozen genes: their value). `bits` must have bit_count() entries.
  /// Codes map linearly: value = min + code * (max - min) / (2^bits - 1), integers rounded,
  /// switches and choices code >= 1 (one bit).
  [[nodiscard]] std::vector<double> decode(std::span<const std::uint8_t> bits) const;
  /// The bits whose decoded values are nearest to `values` (one per gene; frozen genes ignored).
  [[nodiscard]] Bits encode(std::span<const double> values) const;
  /// Writes the decoded values into `spec` (sim::set_parameter per gene).
  [[nodiscard]] Expected<void> apply(std::span<const std::uint8_t> bits,
                                     sim::SceneSpec& spec) const;

 private:
  friend Expected<Genotype> make_genotype(std::vector<Gene> genes, std::string_view where);
  std::vector<Gene> genes_;
  int bit_count_ = 0;
};

/// Checks `genes` and lays out their bits in order. `where` names the source in errors (an
/// experiment file's JSON pointer prefix, "exp.json#/genome"); each error is at where +
/// "/genes/<index>" and names the gene's path, what it held and what was expected. Errors (kInvalidArgument): bits outside 1..32 for a free gene; a switch or
/// choice with bits != 1; an integer range with more values than 2^bits ("does not fit its
/// bits"); min > max or a non-finite bound; a frozen value outside [min, max]; a duplicate path;
/// an empty path; a switch or choice whose range is not [0, 1]; an integer gene with fractional
/// bounds, or a frozen integer, switch or choice that is not a whole number.
[[nodiscard]] Expected<Genotype> make_genotype(std::vector<Gene> genes, std::string_view where);

/// Table 1's genes for one cell type, in the paper's order with its ranges and the 40-bit layout
/// (cohesion distance 5, cohesion threshold 4, stiffness 6, max clusters 4, stress division 1,
/// stress level 4, bi-directional 1, chemical division 1, division signal strength 5, emission
/// rate 7, reactivity 1, reaction 1). Offsets are left to make_genotype.
[[nodiscard]] std::vector<Gene> table1_genes(std::string_view cell_type);

/// Table 1 keys (the last path segment), in table1_genes order.
[[nodiscard]] std::span<const std::string_view> table1_keys();

}  // namespace boodle::optimize

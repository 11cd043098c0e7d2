/// The genotype codec: Table 1's genes, their checks and bit layout, and the linear map between a
/// gene's bits and its value.
///
/// Codes are plain binary, most-significant bit first, as in the paper's GA (Goldberg & Holland
/// 1988). Gray code would remove the Hamming cliffs between neighbouring codes (01111 -> 10000),
/// but plain binary keeps a genome's bits readable against Table 1 and comparable with the paper.

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <set>
#include <sstream>

#include "boodle/optimize/genome.hpp"

namespace boodle::optimize {

namespace {

using sim::SpecParameterKind;

/// A number as errors print it ("54", "0.01").
std::string fmt(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

/// A cell type name as one JSON pointer token (RFC 6901), as sim::set_parameter reads it.
std::string pointer_token(std::string_view name) {
  std::string token;
  for (char ch : name) token += ch == '~' ? "~0" : ch == '/' ? "~1" : std::string(1, ch);
  return token;
}

bool is_switch(SpecParameterKind kind) {
  return kind == SpecParameterKind::kBool || kind == SpecParameterKind::kChoice;
}

bool is_whole(double v) { return std::floor(v) == v; }

/// The largest code of `bits` bits (2^bits - 1).
std::uint64_t max_code(int bits) { return (std::uint64_t{1} << bits) - 1; }

/// A gene's value for `code`: linear over [min, max]; the top code gives max exactly, so the
/// ranges' ends are reached without rounding error.
double value_of(const Gene& g, std::uint64_t code) {
  if (is_switch(g.kind)) return code >= 1 ? 1 : 0;
  const std::uint64_t top = max_code(g.bits);
  double v = code == top ? g.max
                         : g.min + static_cast<double>(code) * (g.max - g.min) /
                                       static_cast<double>(top);
  if (g.kind == SpecParameterKind::kInteger) v = std::round(v);
  return v;
}

/// The code whose value is nearest to `v` (clamped to the range; NaN gives code 0).
std::uint64_t code_of(const Gene& g, double v) {
  if (std::isnan(v)) return 0;
  if (is_switch(g.kind)) return v >= 0.5 ? 1 : 0;
  if (g.max == g.min) return 0;
  const double top = static_cast<double>(max_code(g.bits));
  const double t = (std::clamp(v, g.min, g.max) - g.min) / (g.max - g.min);
  return static_cast<std::uint64_t>(std::llround(t * top));
}

/// The gene's checks; "" when it is valid, else what is wrong (expected form included).
std::string gene_problem(const Gene& g) {
  if (g.path.empty()) return "has no path";
  const std::string range = "range [" + fmt(g.min) + ", " + fmt(g.max) + "]";
  if (!std::isfinite(g.min) || !std::isfinite(g.max)) return range + " is not finite";
  if (g.min > g.max) return range + " has min > max";
  if (is_switch(g.kind) && (g.min != 0 || g.max != 1))
    return "a switch or choice has " + range + " (expected [0, 1])";
  const bool integer = g.kind == SpecParameterKind::kInteger;
  if (integer && (!is_whole(g.min) || !is_whole(g.max)))
    return "an integer gene has " + range + " (expected whole bounds)";
  if (g.frozen) {
    const double v = *g.frozen;
    if (!(v >= g.min && v <= g.max)) return "frozen value " + fmt(v) + " is outside its " + range;
    if ((integer || is_switch(g.kind)) && !is_whole(v))
      return "frozen value " + fmt(v) + " is not a whole number";
    return "";
  }
  if (g.bits < 1 || g.bits > 32) return "has " + std::to_string(g.bits) + " bits (expected 1..32)";
  if (is_switch(g.kind) && g.bits != 1)
    return "a switch or choice has " + std::to_string(g.bits) + " bits (expected 1)";
  if (integer) {
    const double values = g.max - g.min + 1;
    if (values > static_cast<double>(max_code(g.bits)) + 1)
      return "does not fit its bits: " + range + " has " + fmt(values) + " whole values but " +
             std::to_string(g.bits) + " bits encode " + std::to_string(max_code(g.bits) + 1);
  }
  return "";
}

}  // namespace

Expected<Genotype> make_genotype(std::vector<Gene> genes, std::string_view where) {
  Genotype out;
  std::set<std::string, std::less<>> paths;
  int offset = 0;
  for (std::size_t i = 0; i < genes.size(); ++i) {
    Gene& g = genes[i];
    const std::string at = std::string(where) + "/genes/" + std::to_string(i);
    if (std::string problem = gene_problem(g); !problem.empty())
      return make_error(ErrorCode::kInvalidArgument, at, "gene '" + g.path + "' " + problem);
    if (!paths.insert(g.path).second)
      return make_error(ErrorCode::kInvalidArgument, at,
                        "gene '" + g.path + "' repeats an earlier gene's path",
                        "each parameter at most once");
    if (g.frozen) g.bits = 0;  // a frozen gene takes no bits, whatever it held
    g.offset = offset;
    offset += g.bits;
  }
  out.genes_ = std::move(genes);
  out.bit_count_ = offset;
  return out;
}

std::vector<double> Genotype::decode(std::span<const std::uint8_t> bits) const {
  assert(bits.size() == static_cast<std::size_t>(bit_count_));
  std::vector<double> values;
  values.reserve(genes_.size());
  for (const Gene& g : genes_) {
    if (g.frozen) {
      values.push_back(*g.frozen);
      continue;
    }
    std::uint64_t code = 0;
    for (int b = 0; b < g.bits; ++b) code = (code << 1) | (bits[g.offset + b] & 1U);
    values.push_back(value_of(g, code));
  }
  return values;
}

Bits Genotype::encode(std::span<const double> values) const {
  assert(values.size() == genes_.size());
  Bits bits(static_cast<std::size_t>(bit_count_), 0);
  for (std::size_t i = 0; i < genes_.size(); ++i) {
    const Gene& g = genes_[i];
    if (g.frozen) continue;
    const std::uint64_t code = code_of(g, values[i]);
    for (int b = 0; b < g.bits; ++b)
      bits[g.offset + b] = static_cast<std::uint8_t>((code >> (g.bits - 1 - b)) & 1U);
  }
  return bits;
}

Expected<void> Genotype::apply(std::span<const std::uint8_t> bits, sim::SceneSpec& spec) const {
  const std::vector<double> values = decode(bits);
  for (std::size_t i = 0; i < genes_.size(); ++i) {
    if (auto r = sim::set_parameter(spec, genes_[i].path, values[i]); !r) return r;
  }
  return ok();
}

namespace {

struct Table1Gene {
  std::string_view key;
  SpecParameterKind kind;
  double min, max;
  int bits;
};

// Table 1 of the paper with the 40-bit layout of ARCHITECTURE.md ("Units and the paper's
// genotype"); keys and kinds as sim::optimisable_parameters lists them.
constexpr Table1Gene kTable1[] = {
    {"cohesion_distance", SpecParameterKind::kReal, 54, 85, 5},
    {"cohesion_threshold", SpecParameterKind::kReal, 43, 58, 4},
    {"stiffness", SpecParameterKind::kReal, 0.01, 1, 6},
    {"max_clusters", SpecParameterKind::kInteger, 1, 16, 4},
    {"stress_division", SpecParameterKind::kBool, 0, 1, 1},
    {"stress_level", SpecParameterKind::kReal, 1.2, 1.5, 4},
    {"bidirectional_division", SpecParameterKind::kBool, 0, 1, 1},
    {"chemical_division", SpecParameterKind::kBool, 0, 1, 1},
    {"division_signal_strength", SpecParameterKind::kReal, 5, 36, 5},
    {"emission_rate", SpecParameterKind::kReal, 0, 127, 7},
    {"morphogen_reactivity", SpecParameterKind::kBool, 0, 1, 1},
    {"morphogen_reaction", SpecParameterKind::kChoice, 0, 1, 1},
};

constexpr auto kTable1Keys = [] {
  std::array<std::string_view, std::size(kTable1)> keys{};
  for (std::size_t i = 0; i < keys.size(); ++i) keys[i] = kTable1[i].key;
  return keys;
}();

}  // namespace

std::vector<Gene> table1_genes(std::string_view cell_type) {
  const std::string base = "cell_types/" + pointer_token(cell_type) + "/";
  std::vector<Gene> genes;
  genes.reserve(std::size(kTable1));
  for (const Table1Gene& t : kTable1)
    genes.push_back({base + std::string(t.key), t.kind, t.min, t.max, t.bits, std::nullopt, 0});
  return genes;
}

std::span<const std::string_view> table1_keys() { return kTable1Keys; }

}  // namespace boodle::optimize

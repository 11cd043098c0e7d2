// The genotype codec: Table 1's 40 bits per type with the paper's ranges, the linear code map and
// its round trip, frozen genes, make_genotype's errors, and a genome applied to a spec that
// compile accepts.
#include "boodle/optimize/genome.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

namespace boodle::optimize {
namespace {

using sim::SpecParameterKind;

/// A valid two-type spec (centre-based cells; the field that chemical division reads).
sim::SceneSpec two_type_spec() {
  sim::SceneSpec s;
  sim::FieldSpec f;
  f.name = "m";
  f.dims = {8, 8, 8};
  s.fields.push_back(f);
  sim::CellTypeSpec a;
  a.name = "a";
  a.particles = 1;
  sim::CellTypeSpec b = a;
  b.name = "b/c";  // a name that needs JSON pointer escaping
  s.cell_types = {a, b};
  s.cells.push_back({"a", {0, 0, 0}, {0, 0, 0}, 0});
  s.cells.push_back({"b/c", {9, 0, 0}, {0, 0, 0}, 0});
  return s;
}

Genotype table1_genotype(const std::vector<std::string>& types) {
  std::vector<Gene> genes;
  for (const std::string& t : types) {
    std::vector<Gene> g = table1_genes(t);
    genes.insert(genes.end(), g.begin(), g.end());
  }
  auto genotype = make_genotype(std::move(genes), "exp.json#/genome");
  EXPECT_TRUE(genotype.has_value()) << genotype.error().message();
  return std::move(*genotype);
}

Error genotype_error(std::vector<Gene> genes) {
  auto g = make_genotype(std::move(genes), "exp.json#/genome");
  EXPECT_FALSE(g.has_value());
  return g ? Error{} : g.error();
}

TEST(OptimizeGenome, Table1TakesFortyBitsPerTypeInThePapersOrder) {
  const std::vector<Gene> genes = table1_genes("a");
  ASSERT_EQ(genes.size(), 12U);
  ASSERT_EQ(table1_keys().size(), 12U);
  int bits = 0;
  for (std::size_t i = 0; i < genes.size(); ++i) {
    EXPECT_EQ(genes[i].path, "cell_types/a/" + std::string(table1_keys()[i]));
    EXPECT_FALSE(genes[i].frozen);
    bits += genes[i].bits;
  }
  EXPECT_EQ(bits, 40);
  EXPECT_EQ(table1_genotype({"a"}).bit_count(), 40);
  EXPECT_EQ(table1_genotype({"a", "b/c"}).bit_count(), 80);
  EXPECT_EQ(table1_genes("b/c~")[0].path, "cell_types/b~1c~0/cohesion_distance");
  const int layout[] = {5, 4, 6, 4, 1, 4, 1, 1, 5, 7, 1, 1};
  for (std::size_t i = 0; i < genes.size(); ++i) EXPECT_EQ(genes[i].bits, layout[i]) << i;
}

TEST(OptimizeGenome, Table1GenesAgreeWithTheSpecsOptimisableParameters) {
  const sim::SceneSpec spec = two_type_spec();
  const std::vector<sim::SpecParameter> params = sim::optimisable_parameters(spec);
  std::vector<Gene> genes = table1_genes("a");
  const std::vector<Gene> b = table1_genes("b/c");
  genes.insert(genes.end(), b.begin(), b.end());
  ASSERT_EQ(params.size(), genes.size());  // no behaviours: Table 1 only
  for (std::size_t i = 0; i < genes.size(); ++i) {
    EXPECT_EQ(genes[i].path, params[i].path);
    EXPECT_EQ(genes[i].kind, params[i].kind) << genes[i].path;
    EXPECT_EQ(genes[i].min, params[i].min) << genes[i].path;
    EXPECT_EQ(genes[i].max, params[i].max) << genes[i].path;
  }
}

TEST(OptimizeGenome, CodesZeroAndMaxDecodeToTheExactRangeEnds) {
  const Genotype g = table1_genotype({"a"});
  const std::vector<double> lo = g.decode(Bits(40, 0));
  const std::vector<double> hi = g.decode(Bits(40, 1));
  const double min[] = {54, 43, 0.01, 1, 0, 1.2, 0, 0, 5, 0, 0, 0};
  const double max[] = {85, 58, 1, 16, 1, 1.5, 1, 1, 36, 127, 1, 1};
  for (std::size_t i = 0; i < 12; ++i) {
    EXPECT_EQ(lo[i], min[i]) << g.genes()[i].path;
    EXPECT_EQ(hi[i], max[i]) << g.genes()[i].path;
  }
}

TEST(OptimizeGenome, BitsAreMostSignificantFirstAndCohesionDecodesToWholeNumbers) {
  const Genotype g = table1_genotype({"a"});
  Bits bits(40, 0);
  bits[4] = 1;  // cohesion distance's last bit: code 1
  EXPECT_EQ(g.decode(bits)[0], 55);
  bits[4] = 0;
  bits[0] = 1;  // its first bit: code 16
  EXPECT_EQ(g.decode(bits)[0], 70);
  // 5 bits over [54, 85] and 4 over [43, 58]: every code is a whole number.
  for (std::uint64_t code = 0; code < 32; ++code) {
    for (int b = 0; b < 5; ++b) bits[b] = (code >> (4 - b)) & 1U;
    for (int b = 0; b < 4; ++b) bits[5 + b] = (code >> (3 - b)) & 1U;
    const std::vector<double> v = g.decode(bits);
    EXPECT_EQ(v[0], 54.0 + static_cast<double>(code));
    EXPECT_EQ(v[1], 43.0 + static_cast<double>(code % 16));
  }
}

TEST(OptimizeGenome, EncodeOfDecodeIsTheIdentity) {
  const Genotype g = table1_genotype({"a", "b/c"});
  std::uint64_t state = 12345;
  for (int trial = 0; trial < 200; ++trial) {
    Bits bits(static_cast<std::size_t>(g.bit_count()));
    for (auto& bit : bits) {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      bit = static_cast<std::uint8_t>(state >> 63);
    }
    EXPECT_EQ(g.encode(g.decode(bits)), bits) << trial;
  }
  // Values between codes go to the nearest code; out of range, to the nearest end.
  std::vector<double> v = g.decode(Bits(80, 0));
  v[0] = 60.4;
  v[2] = 5;  // stiffness above 1
  const std::vector<double> back = g.decode(g.encode(v));
  EXPECT_EQ(back[0], 60);
  EXPECT_EQ(back[2], 1);
}

TEST(OptimizeGenome, FrozenGenesTakeNoBitsAndDecodeToTheirValue) {
  std::vector<Gene> genes = table1_genes("a");
  for (Gene& g : genes) {
    if (g.path.ends_with("emission_rate")) g.frozen = 0;
    if (g.path.ends_with("morphogen_reactivity")) g.frozen = 0;
    if (g.path.ends_with("morphogen_reaction")) g.frozen = 1;
  }
  auto g = make_genotype(genes, "exp.json#/genome");
  ASSERT_TRUE(g.has_value()) << g.error().message();
  EXPECT_EQ(g->bit_count(), 40 - 7 - 1 - 1);
  EXPECT_EQ(g->genes()[9].bits, 0);
  EXPECT_EQ(g->genes()[9].offset, g->genes()[10].offset);
  const std::vector<double> v = g->decode(Bits(31, 1));
  EXPECT_EQ(v[8], 36);  // free: the top code
  EXPECT_EQ(v[9], 0);   // frozen
  EXPECT_EQ(v[10], 0);
  EXPECT_EQ(v[11], 1);
  EXPECT_EQ(g->encode(v), Bits(31, 1));
}

TEST(OptimizeGenome, MakeGenotypeNamesTheGeneAndWhatWasExpected) {
  auto with = [](auto edit) {
    std::vector<Gene> genes = table1_genes("a");
    edit(genes);
    return genotype_error(genes);
  };
  Error e = with([](std::vector<Gene>& g) { 
    g[3].min = 0;
    g[3].max = 40;
    g[3].bits = 5;
   });
  EXPECT_EQ(e.code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(e.where, "exp.json#/genome/genes/3");
  EXPECT_EQ(e.what,
            "gene 'cell_types/a/max_clusters' does not fit its bits: range [0, 40] has 41 whole "
            "values but 5 bits encode 32");
  e = with([](std::vector<Gene>& g) { g[0].bits = 0; });
  EXPECT_EQ(e.what, "gene 'cell_types/a/cohesion_distance' has 0 bits (expected 1..32)");
  e = with([](std::vector<Gene>& g) { g[1].bits = 33; });
  EXPECT_EQ(e.where, "exp.json#/genome/genes/1");
  EXPECT_NE(e.what.find("33 bits"), std::string::npos);
  e = with([](std::vector<Gene>& g) { g[4].bits = 2; });
  EXPECT_EQ(e.what, "gene 'cell_types/a/stress_division' a switch or choice has 2 bits "
                    "(expected 1)");
  e = with([](std::vector<Gene>& g) { g[2].min = 2; });
  EXPECT_EQ(e.what, "gene 'cell_types/a/stiffness' range [2, 1] has min > max");
  e = with([](std::vector<Gene>& g) { g[2].max = std::numeric_limits<double>::infinity(); });
  EXPECT_NE(e.what.find("is not finite"), std::string::npos);
  e = with([](std::vector<Gene>& g) { g[0].frozen = 90; });
  EXPECT_EQ(e.what, "gene 'cell_types/a/cohesion_distance' frozen value 90 is outside its range "
                    "[54, 85]");
  e = with([](std::vector<Gene>& g) { g[3].frozen = 2.5; });
  EXPECT_NE(e.what.find("frozen value 2.5 is not a whole number"), std::string::npos);
  e = with([](std::vector<Gene>& g) { g[3].min = 0.5; });
  EXPECT_NE(e.what.find("expected whole bounds"), std::string::npos);
  e = with([](std::vector<Gene>& g) { g.push_back(g[5]); });
  EXPECT_EQ(e.where, "exp.json#/genome/genes/12");
  EXPECT_EQ(e.what, "gene 'cell_types/a/stress_level' repeats an earlier gene's path");
  e = with([](std::vector<Gene>& g) { g[0].path.clear(); });
  EXPECT_EQ(e.what, "gene '' has no path");
}

TEST(OptimizeGenome, ApplyWritesTheValuesIntoASpecThatCompiles) {
  const Genotype g = table1_genotype({"a", "b/c"});
  Bits bits(80, 0);
  std::fill(bits.begin() + 40, bits.end(), 1);  // type b/c: every top code and switch on
  sim::SceneSpec spec = two_type_spec();
  ASSERT_TRUE(g.apply(bits, spec));
  const sim::CellTypeSpec& a = spec.cell_types[0];
  const sim::CellTypeSpec& b = spec.cell_types[1];
  EXPECT_EQ(a.cohesion_distance, 54);
  EXPECT_EQ(a.max_clusters, 1);
  EXPECT_FALSE(a.stress_division);
  EXPECT_EQ(a.morphogen_reaction, sim::MorphogenReaction::kAttraction);
  EXPECT_EQ(b.cohesion_distance, 85);
  EXPECT_EQ(b.stiffness, 1);
  EXPECT_EQ(b.max_clusters, 16);
  EXPECT_EQ(b.stress_level, 1.5);
  EXPECT_TRUE(b.stress_division);
  EXPECT_TRUE(b.bidirectional_division);
  EXPECT_TRUE(b.chemical_division);
  EXPECT_EQ(b.division_signal_strength, 36);
  EXPECT_EQ(b.emission_rate, 127);
  EXPECT_TRUE(b.morphogen_reactivity);
  EXPECT_EQ(b.morphogen_reaction, sim::MorphogenReaction::kRepulsion);
  const std::vector<double> values = g.decode(bits);
  EXPECT_EQ(*sim::get_parameter(spec, "cell_types/a/stiffness"), values[2]);
  EXPECT_EQ(*sim::get_parameter(spec, "cell_types/b~1c/emission_rate"), values[21]);
  auto model = sim::compile(spec);
  EXPECT_TRUE(model.has_value()) << model.error().message();
  // A genome for a type the spec lacks is set_parameter's error, naming the path.
  sim::SceneSpec one = two_type_spec();
  one.cell_types.pop_back();
  one.cells.pop_back();
  auto r = g.apply(bits, one);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(r.error().where, "cell_types/b~1c/cohesion_distance");
}

}  // namespace
}  // namespace boodle::optimize

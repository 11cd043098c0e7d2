// Plain driver for the scene fuzz target (no libFuzzer needed, so it builds with GCC): runs
// LLVMFuzzerTestOneInput over the seed corpus, then over a fixed-seed series of mutations of it:
// byte flips, truncations, splices, numbers replaced by extreme values, keys swapped, values
// replaced inside the parsed JSON, deep nesting. ctest runs it in the dev preset, so ASan/UBSan
// check every input; a crash or a sanitizer report fails the test.
//
//   test_scene_fuzz_corpus [CORPUS_DIR] [--mutations N] [--seed S] [--save DIR] [--verbose]
//
// --save writes every generated input (to replay one under a debugger, or to seed libFuzzer).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

/// splitmix64: a tiny deterministic generator, the same sequence on every platform.
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  std::size_t below(std::size_t n) { return n ? static_cast<std::size_t>(next() % n) : 0; }
  bool coin() { return next() & 1; }
};

// Values that have broken parsers and validators before: range edges, overflows, wrong types.
const char* const kNumbers[] = {
    "0", "-0", "1", "-1", "0.5", "1e-320", "1e-45", "3.5e38", "3.5e39", "1e308", "1e999",
    "-1e999", "1e300", "-1e300", "2147483647", "2147483648", "-2147483649", "4294967295",
    "4294967296", "9223372036854775807", "9223372036854775808", "-9223372036854775809",
    "18446744073709551615", "18446744073709551616", "1024", "1025", "1000000", "10000000",
    "123456789012345678901234567890", "0.1", "1e9", "1e12", "1e15", "4", "3", "2", "127", "128"};
const char* const kValues[] = {"null", "true", "false", "[]", "{}", "\"\"", "\"m\"", "\"a\"",
                               "[0, 0, 0]", "[1e39, 0, 0]", "[1, 2]", "[1, 2, 3, 4]",
                               "[\"x\", 1, 2]", "{\"name\": \"m\"}", "NaN", "Infinity"};
const char* const kKeys[] = {
    "boodle_scene", "name", "dt_s", "substeps", "seed", "gravity_um_per_s2", "max_cells",
    "cell_types", "cells", "populate", "colliders", "fields", "reactions", "particles",
    "radius_um", "type", "position_um", "shape", "counts", "count", "dims", "spacing_um",
    "origin_um", "diffusion_um2_per_s", "decay_per_s", "production_per_s", "a", "b", "product",
    "rate", "field", "emission_rate", "normal", "min_um", "max_um", "stiffness", "inside",
    "sort_every_steps"};
const char* const kPunct[] = {"{", "}", "[", "]", ",", ":", "\"", "\\", "\\u", "\\ud800", "-",
                              ".", "e", "E", "+", "\x00", "\xff", "\xc3", "/*", "\n"};

template <std::size_t N>
std::string pick(Rng& r, const char* const (&list)[N]) {
  return list[r.below(N)];
}

bool is_num_char(char c) {
  return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E';
}

/// Text mutations: the result is usually not valid JSON, which exercises the error paths.
void mutate_text(std::string& s, const std::vector<std::string>& corpus, Rng& r) {
  switch (r.below(9)) {
    case 0:  // flip a byte
      if (!s.empty()) s[r.below(s.size())] ^= static_cast<char>(1u << r.below(8));
      break;
    case 1:  // truncate
      s.resize(r.below(s.size() + 1));
      break;
    case 2:  // insert punctuation
      s.insert(r.below(s.size() + 1), pick(r, kPunct));
      break;
    case 3: {  // replace a number token with an extreme one
      std::vector<std::size_t> starts;
      for (std::size_t i = 0; i < s.size(); ++i) {
        if ((s[i] >= '0' && s[i] <= '9') && (i == 0 || !is_num_char(s[i - 1]))) starts.push_back(i);
      }
      if (starts.empty()) break;
      std::size_t b = starts[r.below(starts.size())], e = b;
      if (b > 0 && s[b - 1] == '-') --b;
      while (e < s.size() && is_num_char(s[e])) ++e;
      s.replace(b, e - b, pick(r, kNumbers));
      break;
    }
    case 4: {  // replace a quoted string (a key or a name) with a known key
      std::vector<std::size_t> quotes;
      for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '"') quotes.push_back(i);
      }
      if (quotes.size() < 2) break;
      const std::size_t q = r.below(quotes.size() / 2) * 2;
      s.replace(quotes[q] + 1, quotes[q + 1] - quotes[q] - 1, pick(r, kKeys));
      break;
    }
    case 5: {  // splice a slice of another seed
      const std::string& o = corpus[r.below(corpus.size())];
      if (o.empty()) break;
      const std::size_t b = r.below(o.size()), n = r.below(std::min<std::size_t>(200, o.size() - b) + 1);
      s.insert(r.below(s.size() + 1), o.substr(b, n));
      break;
    }
    case 6: {  // duplicate a slice of itself (repeated keys, longer arrays)
      if (s.empty()) break;
      const std::size_t b = r.below(s.size()), n = r.below(std::min<std::size_t>(400, s.size() - b) + 1);
      s.insert(b, s.substr(b, n));
      break;
    }
    case 7:  // insert a value where one may or may not belong
      s.insert(r.below(s.size() + 1), pick(r, kValues));
      break;
    default: {  // deep nesting
      const std::size_t depth = 1 + r.below(20000);
      const bool array = r.coin();
      std::string open, close;
      for (std::size_t d = 0; d < depth; ++d) open += array ? "[" : "{\"a\":";
      if (r.coin())
        for (std::size_t d = 0; d < depth; ++d) close += array ? "]" : "}";
      s.insert(r.below(s.size() + 1), open + "1" + close);
      break;
    }
  }
}

/// A random node of a JSON document (objects and arrays are entered with some probability).
nlohmann::json* random_node(nlohmann::json& j, Rng& r) {
  nlohmann::json* n = &j;
  for (int depth = 0; depth < 8; ++depth) {
    if (!(n->is_object() || n->is_array()) || n->empty() || r.below(4) == 0) break;
    auto it = n->begin();
    std::advance(it, static_cast<std::ptrdiff_t>(r.below(n->size())));
    n = &*it;
  }
  return n;
}

nlohmann::json random_value(Rng& r, const std::vector<nlohmann::json>& docs) {
  switch (r.below(6)) {
    case 0: {
      const std::string t = pick(r, kNumbers);
      try {
        return nlohmann::json::parse(t);
      } catch (const std::exception&) {
        return 1e300;
      }
    }
    case 1: {
      const std::string t = pick(r, kValues);
      try {
        return nlohmann::json::parse(t);
      } catch (const std::exception&) {
        return nullptr;
      }
    }
    case 2:
      return pick(r, kKeys);
    case 3: {  // a subtree of another seed
      const nlohmann::json& d = docs[r.below(docs.size())];
      nlohmann::json copy = d;
      return *random_node(copy, r);
    }
    case 4:
      return nlohmann::json::array({r.below(2000), -static_cast<double>(r.below(100)), 1e38});
    default:
      return static_cast<double>(r.next() >> 11) * 0x1.0p-53 * std::pow(10.0, r.below(40)) *
             (r.coin() ? 1 : -1);
  }
}

/// Structural mutations of a valid document: the result is valid JSON, which exercises the
/// validator and, when it passes, the world and the step.
void mutate_json(nlohmann::json& j, const std::vector<nlohmann::json>& docs, Rng& r) {
  nlohmann::json* n = random_node(j, r);
  switch (r.below(5)) {
    case 0:
    case 1:
      *n = random_value(r, docs);
      break;
    case 2:  // add a (maybe unknown, maybe duplicate-meaning) key
      if (n->is_object()) (*n)[pick(r, kKeys)] = random_value(r, docs);
      break;
    case 3:  // erase a member or an element
      if ((n->is_object() || n->is_array()) && !n->empty()) {
        auto it = n->begin();
        std::advance(it, static_cast<std::ptrdiff_t>(r.below(n->size())));
        n->erase(it);
      }
      break;
    default:  // duplicate an element of an array
      if (n->is_array() && !n->empty() && n->size() < 4096) n->push_back((*n)[r.below(n->size())]);
      break;
  }
}

/// Runs one input; reports the slow ones (libFuzzer would call them timeouts).
void run(const std::string& input, bool verbose, std::size_t index, double& slowest) {
  if (verbose) std::fprintf(stderr, "input %zu (%zu bytes)\n", index, input.size());
  const auto t0 = std::chrono::steady_clock::now();
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  slowest = std::max(slowest, s);
  if (s > 2.0) {
    std::fprintf(stderr, "slow input %zu: %.1f s: %.300s\n", index, s, input.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = BOODLE_SCENE_CORPUS_DIR;
  std::size_t mutations = 2000;
  std::uint64_t seed = 20240601;
  std::string save;
  bool verbose = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--mutations" && i + 1 < argc) {
      mutations = std::stoull(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::stoull(argv[++i]);
    } else if (a == "--save" && i + 1 < argc) {
      save = argv[++i];
    } else if (a == "--verbose") {
      verbose = true;
    } else {
      dir = a;
    }
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.is_regular_file()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());  // directory order is not deterministic
  if (files.empty()) {
    std::fprintf(stderr, "no seed inputs in %s\n", dir.c_str());
    return 1;
  }
  std::vector<std::string> corpus;
  std::vector<nlohmann::json> docs;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    corpus.push_back(ss.str());
    try {
      docs.push_back(nlohmann::json::parse(corpus.back()));
    } catch (const std::exception&) {
      // not JSON: only text mutations start from it
    }
  }
  if (docs.empty()) docs.push_back(nlohmann::json::object());
  if (!save.empty()) std::filesystem::create_directories(save);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t index = 0;
  double slowest = 0;
  for (const std::string& s : corpus) run(s, verbose, index++, slowest);
  Rng r{seed};
  for (std::size_t m = 0; m < mutations; ++m) {
    std::string input;
    if (r.coin()) {
      nlohmann::json j = docs[r.below(docs.size())];
      const std::size_t n = 1 + r.below(3);
      for (std::size_t k = 0; k < n; ++k) mutate_json(j, docs, r);
      input = j.dump();
      if (r.below(8) == 0) mutate_text(input, corpus, r);
    } else {
      input = corpus[r.below(corpus.size())];
      const std::size_t n = 1 + r.below(3);
      for (std::size_t k = 0; k < n; ++k) mutate_text(input, corpus, r);
    }
    if (!save.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "/mut-%06zu.json", m);
      std::ofstream(save + name, std::ios::binary) << input;
    }
    run(input, verbose, index++, slowest);
  }
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("scene fuzz corpus: %zu seeds + %zu mutations, no crash (%.1f s, slowest input %.2f s)\n",
              corpus.size(), mutations, s, slowest);
  return 0;
}

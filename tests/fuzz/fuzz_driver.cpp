// The plain corpus driver of every fuzz target (see fuzz_driver.hpp). Mutations:
// - text: byte flips, truncations, punctuation, numbers replaced by extreme values, words and
//   keys swapped for others of the corpus, splices, repeated slices, deep nesting;
// - binary: little-endian integers of interesting values written over header bytes, erased runs;
// - JSON (seeds that parse as JSON): values replaced inside the parsed document, keys added or
//   erased, array elements repeated.
#include "fuzz_driver.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace boodle::fuzz {
namespace {

namespace fs = std::filesystem;

// Values that have broken parsers and validators before: range edges, overflows, wrong types.
const char* const kNumbers[] = {
    "0", "-0", "1", "-1", "0.5", "1e-320", "1e-45", "3.5e38", "3.5e39", "1e308", "1e999",
    "-1e999", "1e300", "-1e300", "2147483647", "2147483648", "-2147483649", "4294967295",
    "4294967296", "4294967297", "9223372036854775807", "9223372036854775808",
    "-9223372036854775809", "18446744073709551615", "18446744073709551616", "1024", "1025",
    "1000000", "10000000", "123456789012345678901234567890", "0.1", "1e9", "1e12", "1e15", "4",
    "3", "2", "127", "128", "nan", "inf", "-inf"};
const char* const kValues[] = {"null", "true", "false", "[]", "{}", "\"\"", "\"m\"", "\"a\"",
                               "[0, 0, 0]", "[1e39, 0, 0]", "[1, 2]", "[1, 2, 3, 4]",
                               "[\"x\", 1, 2]", "{\"name\": \"m\"}", "NaN", "Infinity"};
const char* const kPunct[] = {"{", "}", "[", "]", ",", ":", "\"", "\\", "\\u", "\\ud800", "-",
                              ".", "e", "E", "+", "\x00", "\xff", "\xc3", "/*", "\n", "#",
                              "=", " ", "\t", "\r\n", "\xe9"};
// Integers written over binary headers (little-endian, 1, 2, 4 or 8 bytes).
const std::uint64_t kIntegers[] = {0, 1, 2, 3, 4, 7, 8, 16, 255, 256, 348, 352, 540, 0x7f,
                                   0x80, 0x7fff, 0x8000, 0xffff, 0x7fffffff, 0x80000000,
                                   0xffffffff, 0x100000001ULL, 0x7fffffffffffffffULL,
                                   0xffffffffffffffffULL};

template <std::size_t N>
std::string pick(Rng& r, const char* const (&list)[N]) {
  return list[r.below(N)];
}

bool is_num_char(char c) {
  return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E';
}

/// The corpus: the seeds' bytes, the ones that parse as JSON, and the words to swap in (JSON
/// keys, or for text formats the seeds' whitespace-separated tokens).
struct Corpus {
  std::vector<std::string> inputs;
  std::vector<nlohmann::json> docs;
  std::vector<std::string> words;
};

void replace_number(std::string& s, Rng& r) {
  std::vector<std::size_t> starts;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if ((s[i] >= '0' && s[i] <= '9') && (i == 0 || !is_num_char(s[i - 1]))) starts.push_back(i);
  }
  if (starts.empty()) return;
  std::size_t b = starts[r.below(starts.size())], e = b;
  if (b > 0 && s[b - 1] == '-') --b;
  while (e < s.size() && is_num_char(s[e])) ++e;
  s.replace(b, e - b, pick(r, kNumbers));
}

void replace_word(std::string& s, const Corpus& c, Rng& r) {
  if (c.words.empty()) return;
  const std::string& word = c.words[r.below(c.words.size())];
  std::vector<std::size_t> quotes;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '"') quotes.push_back(i);
  }
  if (quotes.size() >= 2) {  // a quoted string (a key or a name)
    const std::size_t q = r.below(quotes.size() / 2) * 2;
    s.replace(quotes[q] + 1, quotes[q + 1] - quotes[q] - 1, word);
  } else {
    s.insert(r.below(s.size() + 1), word);
  }
}

void deep_nesting(std::string& s, Rng& r) {
  const std::size_t depth = 1 + r.below(20000);
  const bool array = r.coin();
  std::string open, close;
  for (std::size_t d = 0; d < depth; ++d) open += array ? "[" : "{\"a\":";
  if (r.coin())
    for (std::size_t d = 0; d < depth; ++d) close += array ? "]" : "}";
  s.insert(r.below(s.size() + 1), open + "1" + close);
}

/// Writes an interesting integer over bytes at an offset (mostly within a header's first bytes).
void overwrite_integer(std::string& s, Rng& r) {
  if (s.empty()) return;
  const std::size_t width = std::size_t{1} << r.below(4);
  const std::size_t limit = r.coin() ? std::min<std::size_t>(s.size(), 1024) : s.size();
  const std::size_t at = r.below(limit);
  std::uint64_t v = kIntegers[r.below(std::size(kIntegers))];
  if (r.below(4) == 0) v = ~v + 1;  // its negative
  for (std::size_t b = 0; b < width && at + b < s.size(); ++b) {
    s[at + b] = static_cast<char>((v >> (8 * b)) & 0xffu);
  }
}

/// Byte and text mutations: the result is usually not valid, which exercises the error paths.
void mutate_bytes(std::string& s, const Corpus& c, Rng& r) {
  switch (r.below(11)) {
    case 0:  // flip a byte
      if (!s.empty()) s[r.below(s.size())] ^= static_cast<char>(1u << r.below(8));
      break;
    case 1:  // truncate
      s.resize(r.below(s.size() + 1));
      break;
    case 2:  // insert punctuation
      s.insert(r.below(s.size() + 1), pick(r, kPunct));
      break;
    case 3:
      replace_number(s, r);
      break;
    case 4:
      replace_word(s, c, r);
      break;
    case 5: {  // splice a slice of another seed
      const std::string& o = c.inputs[r.below(c.inputs.size())];
      if (o.empty()) break;
      const std::size_t b = r.below(o.size());
      const std::size_t n = r.below(std::min<std::size_t>(200, o.size() - b) + 1);
      s.insert(r.below(s.size() + 1), o.substr(b, n));
      break;
    }
    case 6: {  // repeat a slice of itself (repeated keys and lines, longer arrays)
      if (s.empty()) break;
      const std::size_t b = r.below(s.size());
      const std::size_t n = r.below(std::min<std::size_t>(400, s.size() - b) + 1);
      s.insert(b, s.substr(b, n));
      break;
    }
    case 7:  // insert a value where one may or may not belong
      s.insert(r.below(s.size() + 1), pick(r, kValues));
      break;
    case 8:
      overwrite_integer(s, r);
      break;
    case 9: {  // erase a run
      if (s.empty()) break;
      const std::size_t b = r.below(s.size());
      s.erase(b, r.below(std::min<std::size_t>(64, s.size() - b) + 1));
      break;
    }
    default:
      deep_nesting(s, r);
      break;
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

nlohmann::json parsed_or(const std::string& text, nlohmann::json fallback) {
  try {
    return nlohmann::json::parse(text);
  } catch (const std::exception&) {
    return fallback;
  }
}

nlohmann::json random_value(Rng& r, const Corpus& c) {
  switch (r.below(6)) {
    case 0:
      return parsed_or(pick(r, kNumbers), 1e300);
    case 1:
      return parsed_or(pick(r, kValues), nullptr);
    case 2:
      return c.words.empty() ? std::string("a") : c.words[r.below(c.words.size())];
    case 3: {  // a subtree of another seed
      nlohmann::json copy = c.docs[r.below(c.docs.size())];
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
/// validator and what runs after it.
void mutate_json(nlohmann::json& j, const Corpus& c, Rng& r) {
  nlohmann::json* n = random_node(j, r);
  switch (r.below(5)) {
    case 0:
    case 1:
      *n = random_value(r, c);
      break;
    case 2:  // add a (maybe unknown, maybe duplicate-meaning) key
      if (n->is_object() && !c.words.empty()) (*n)[c.words[r.below(c.words.size())]] = random_value(r, c);
      break;
    case 3:  // erase a member or an element
      if ((n->is_object() || n->is_array()) && !n->empty()) {
        auto it = n->begin();
        std::advance(it, static_cast<std::ptrdiff_t>(r.below(n->size())));
        n->erase(it);
      }
      break;
    default:  // repeat an element of an array
      if (n->is_array() && !n->empty() && n->size() < 4096) n->push_back((*n)[r.below(n->size())]);
      break;
  }
}

void collect_keys(const nlohmann::json& j, std::set<std::string>& keys) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      keys.insert(it.key());
      collect_keys(it.value(), keys);
    }
  } else if (j.is_array()) {
    for (const auto& e : j) collect_keys(e, keys);
  }
}

void collect_tokens(std::string_view text, std::set<std::string>& words) {
  constexpr std::size_t kMaxWords = 512;
  std::size_t i = 0;
  while (i < text.size() && words.size() < kMaxWords) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    std::size_t e = i;
    while (e < text.size() && !std::isspace(static_cast<unsigned char>(text[e])) && e - i < 64) ++e;
    const std::string_view w = text.substr(i, e - i);
    // Words, not numbers: numbers are replace_number's.
    if (!w.empty() && !is_num_char(w[0])) words.insert(std::string(w));
    i = e + 1;
  }
}

void add_seed(const fs::path& file, std::size_t max_bytes, std::vector<fs::path>& files) {
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec || size > max_bytes) {
    std::fprintf(stderr, "note: seed %s skipped (over %zu bytes)\n", file.c_str(), max_bytes);
    return;
  }
  files.push_back(file);
}

std::vector<fs::path> seed_files(const std::vector<std::string>& paths, std::size_t max_bytes) {
  std::vector<fs::path> files;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<fs::path> in_dir;
      for (const auto& e : fs::directory_iterator(p)) {
        if (e.is_regular_file()) in_dir.push_back(e.path());
      }
      std::sort(in_dir.begin(), in_dir.end());  // directory order is not deterministic
      for (const auto& f : in_dir) add_seed(f, max_bytes, files);
    } else if (fs::is_regular_file(p, ec)) {
      add_seed(p, max_bytes, files);
    } else {
      std::fprintf(stderr, "note: no seeds at %s (skipped)\n", p.c_str());
    }
  }
  return files;
}

Corpus read_corpus(const std::vector<fs::path>& files) {
  Corpus c;
  std::set<std::string> keys, tokens;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    c.inputs.push_back(ss.str());
    try {
      c.docs.push_back(nlohmann::json::parse(c.inputs.back()));
      collect_keys(c.docs.back(), keys);
    } catch (const std::exception&) {
      collect_tokens(c.inputs.back(), tokens);  // not JSON: only byte mutations start from it
    }
  }
  const std::set<std::string>& words = keys.empty() ? tokens : keys;
  c.words.assign(words.begin(), words.end());
  return c;
}

/// Runs one input; reports the slow ones (libFuzzer would call them timeouts).
void run(const std::string& input, bool verbose, std::size_t index, double& slowest) {
  if (verbose) std::fprintf(stderr, "input %zu (%zu bytes)\n", index, input.size());
  const auto t0 = std::chrono::steady_clock::now();
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  slowest = std::max(slowest, s);
  if (s > 2.0) std::fprintf(stderr, "slow input %zu: %.1f s: %.300s\n", index, s, input.c_str());
}

/// The next generated input: a structural JSON mutation (half the time, when there is JSON),
/// or one to three byte mutations of a seed.
std::string mutant(const Corpus& c, Rng& r) {
  std::string input;
  if (!c.docs.empty() && r.coin()) {
    nlohmann::json j = c.docs[r.below(c.docs.size())];
    const std::size_t n = 1 + r.below(3);
    for (std::size_t k = 0; k < n; ++k) mutate_json(j, c, r);
    input = j.dump();
    if (r.below(8) == 0) mutate_bytes(input, c, r);
  } else {
    input = c.inputs[r.below(c.inputs.size())];
    const std::size_t n = 1 + r.below(3);
    for (std::size_t k = 0; k < n; ++k) mutate_bytes(input, c, r);
  }
  return input;
}

struct Args {
  std::vector<std::string> seeds;
  std::size_t mutations = 2000;
  std::uint64_t seed = 20240601;
  std::size_t max_seed_bytes = std::size_t{1} << 20;
  std::string save;
  bool verbose = false;
};

Args parse_args(int argc, char** argv, const Target& target) {
  Args a;
  a.seeds.push_back(target.corpus_dir);
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--mutations" && has_value) {
      a.mutations = std::stoull(argv[++i]);
    } else if (arg == "--seed" && has_value) {
      a.seed = std::stoull(argv[++i]);
    } else if (arg == "--save" && has_value) {
      a.save = argv[++i];
    } else if (arg == "--max-seed-bytes" && has_value) {
      a.max_seed_bytes = std::stoull(argv[++i]);
    } else if (arg == "--verbose") {
      a.verbose = true;
    } else {
      a.seeds.push_back(arg);
    }
  }
  return a;
}

}  // namespace

int corpus_main(int argc, char** argv, const Target& target) {
  const Args a = parse_args(argc, argv, target);
  const Corpus c = read_corpus(seed_files(a.seeds, a.max_seed_bytes));
  if (c.inputs.empty()) {
    std::fprintf(stderr, "no seed inputs for %s\n", target.name);
    return 1;
  }
  if (!a.save.empty()) fs::create_directories(a.save);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t index = 0;
  double slowest = 0;
  for (const std::string& s : c.inputs) run(s, a.verbose, index++, slowest);
  Rng r{a.seed};
  for (std::size_t m = 0; m < a.mutations; ++m) {
    const std::string input = mutant(c, r);
    if (!a.save.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "/mut-%06zu", m);
      std::ofstream(a.save + name, std::ios::binary) << input;
    }
    run(input, a.verbose, index++, slowest);
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s fuzz corpus: %zu seeds + %zu mutations, no crash (%.1f s, slowest input %.2f s)\n",
              target.name, c.inputs.size(), a.mutations, s, slowest);
  return 0;
}

}  // namespace boodle::fuzz

/// The spec's small lookups and its optimisable parameters: the values a genome writes into a
/// spec before compiling it (Table 1 per cell type, plus the registered behaviours' genes).

#include <variant>

#include "boodle/sim/spec.hpp"
#include "spec_check.hpp"

namespace boodle::sim {

namespace {

/// The element of `list` whose name is `name`, or nullptr (const or not, as `list`).
template <typename List>
auto find_named(List& list, std::string_view name) -> decltype(&list[0]) {
  for (auto& x : list) {
    if (x.name == name) return &x;
  }
  return nullptr;
}

}  // namespace

const ParamSetting* BehaviourSpec::find(std::string_view param) const {
  return find_named(params, param);
}

void BehaviourSpec::set(std::string_view param, double value) {
  if (ParamSetting* p = find_named(params, param))
    p->value = value;
  else
    params.push_back({std::string(param), value, ""});
}

const BehaviourSpec* CellTypeSpec::behaviour(std::string_view name) const {
  return find_named(behaviours, name);
}
BehaviourSpec* CellTypeSpec::behaviour(std::string_view name) {
  return find_named(behaviours, name);
}

const CellTypeSpec* SceneSpec::cell_type(std::string_view type_name) const {
  return find_named(cell_types, type_name);
}
CellTypeSpec* SceneSpec::cell_type(std::string_view type_name) {
  return find_named(cell_types, type_name);
}

namespace {

using Member = std::variant<double CellTypeSpec::*, std::int64_t CellTypeSpec::*,
                            bool CellTypeSpec::*, MorphogenReaction CellTypeSpec::*>;

/// One optimisable Table 1 value. Ranges are the paper's; those of values that are a built-in
/// behaviour's parameter come from its ParamSpec (`behaviour`, `param`), as compile's do.
struct Table1Key {
  const char* key;
  Member member;
  double min = 0, max = 1;
  const char* behaviour = nullptr;
  std::size_t param = 0;
};

const Table1Key kTable1[] = {
    {"cohesion_distance", &CellTypeSpec::cohesion_distance, 54, 85},
    {"cohesion_threshold", &CellTypeSpec::cohesion_threshold, 43, 58},
    {"stiffness", &CellTypeSpec::stiffness, 0.01, 1},
    {"max_clusters", &CellTypeSpec::max_clusters, 1, kMaxBondsPerCell},
    {"stress_division", &CellTypeSpec::stress_division},
    {"stress_level", &CellTypeSpec::stress_level, 0, 0, "stress_division",
     param::stress_division::kLevel},
    {"bidirectional_division", &CellTypeSpec::bidirectional_division},
    {"chemical_division", &CellTypeSpec::chemical_division},
    {"division_signal_strength", &CellTypeSpec::division_signal_strength, 0, 0, "chemical_division",
     param::chemical_division::kSignalStrength},
    {"emission_rate", &CellTypeSpec::emission_rate, 0, 0, "emission", param::emission::kRate},
    {"morphogen_reactivity", &CellTypeSpec::morphogen_reactivity},
    {"morphogen_reaction", &CellTypeSpec::morphogen_reaction},
};

SpecParameterKind kind_of(const Member& m) {
  switch (m.index()) {
    case 0:
      return SpecParameterKind::kReal;
    case 1:
      return SpecParameterKind::kInteger;
    case 2:
      return SpecParameterKind::kBool;
    default:
      return SpecParameterKind::kChoice;
  }
}

double read(const CellTypeSpec& t, const Member& m) {
  return std::visit([&](auto member) { return static_cast<double>(t.*member); }, m);
}

void write(CellTypeSpec& t, const Member& m, double v) {
  std::visit(
      [&](auto member) {
        using T = std::remove_reference_t<decltype(t.*member)>;
        if constexpr (std::is_same_v<T, bool>)
          t.*member = v != 0;
        else if constexpr (std::is_same_v<T, MorphogenReaction>)
          t.*member = v != 0 ? MorphogenReaction::kRepulsion : MorphogenReaction::kAttraction;
        else
          t.*member = static_cast<T>(v);
      },
      m);
}

SpecParameterKind kind_of(ParamKind k) {
  switch (k) {
    case ParamKind::kInteger:
      return SpecParameterKind::kInteger;
    case ParamKind::kBool:
      return SpecParameterKind::kBool;
    default:
      return SpecParameterKind::kReal;
  }
}

/// Un-escapes one JSON pointer token ("~1" -> "/", "~0" -> "~").
std::string unescape(std::string_view token) {
  std::string out;
  for (std::size_t i = 0; i < token.size(); ++i) {
    if (token[i] == '~' && i + 1 < token.size()) {
      out += token[i + 1] == '1' ? '/' : '~';
      ++i;
    } else {
      out += token[i];
    }
  }
  return out;
}

/// A parsed parameter path: "cell_types/<type>/<key>",
/// "cell_types/<type>/behaviours/<behaviour>/<param>" or "cell_types/<type>/graph/<node>/<param>".
struct ParamPath {
  std::string type, key, behaviour, param;
  bool graph = false;  ///< behaviour holds the node id
};

Expected<ParamPath> parse_path(std::string_view path) {
  std::vector<std::string> tokens;
  for (std::size_t start = 0;;) {
    const std::size_t slash = path.find('/', start);
    tokens.push_back(unescape(path.substr(start, slash - start)));
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  const bool table1 = tokens.size() == 3;
  const bool behaviour = tokens.size() == 5 && tokens[2] == "behaviours";
  const bool graph = tokens.size() == 5 && tokens[2] == "graph";
  if (tokens[0] != "cell_types" || !(table1 || behaviour || graph))
    return make_error(ErrorCode::kInvalidArgument, std::string(path), "is not a parameter path",
                      "cell_types/<type>/<Table 1 key>, "
                      "cell_types/<type>/behaviours/<behaviour>/<parameter> or "
                      "cell_types/<type>/graph/<node id>/<parameter>");
  if (table1) return ParamPath{tokens[1], tokens[2], "", "", false};
  return ParamPath{tokens[1], "", tokens[3], tokens[4], graph};
}

const Table1Key* table1_key(std::string_view key) {
  for (const Table1Key& k : kTable1) {
    if (k.key == key) return &k;
  }
  return nullptr;
}

const BehaviourRegistry& registry_or_builtin(const BehaviourRegistry* r) {
  return r ? *r : BehaviourRegistry::builtin();
}

Error not_found(std::string_view path, std::string what, std::string expected) {
  return make_error(ErrorCode::kNotFound, std::string(path), std::move(what), std::move(expected));
}

/// The parameter at `path`: a Table 1 key, a behaviour entry and its ParamSpec, or a gene
/// parameter of the type's graph.
struct Target {
  const Table1Key* key = nullptr;
  const BehaviourSpec* entry = nullptr;
  const ParamSpec* spec = nullptr;
  const GraphParam* graph = nullptr;
};

/// The gene-annotated parameter p.param of node p.behaviour in the type's graph.
Expected<Target> find_graph_target(const CellTypeSpec& t, const ParamPath& p,
                                   std::string_view path) {
  const GraphNodeSpec* node = t.graph && t.graph->loaded ? t.graph->node(p.behaviour) : nullptr;
  if (!node)
    return not_found(path, "cell type '" + p.type + "' has no graph node '" + p.behaviour + "'",
                     "a node of the type's graph (a graph file is read by read_scene_spec_file)");
  const GraphParam* gp = node->param(p.param);
  if (!gp || !gp->gene)
    return not_found(path, "'" + p.param + "' is not a gene of node '" + p.behaviour + "'",
                     "a parameter with a gene annotation");
  return Target{nullptr, nullptr, nullptr, gp};
}

Expected<Target> find_target(const SceneSpec& spec, const ParamPath& p, std::string_view path,
                             const BehaviourRegistry& registry) {
  const CellTypeSpec* t = spec.cell_type(p.type);
  if (!t) return not_found(path, "no cell type named '" + p.type + "'", "a type of the spec");
  if (p.graph) return find_graph_target(*t, p, path);
  if (p.behaviour.empty()) {
    if (const Table1Key* k = table1_key(p.key)) return Target{k, nullptr, nullptr, nullptr};
    return not_found(path, "'" + p.key + "' is not an optimisable Table 1 key",
                     "a key listed by optimisable_parameters");
  }
  const BehaviourSpec* entry = t->behaviour(p.behaviour);
  if (!entry)
    return not_found(path, "cell type '" + p.type + "' lists no behaviour '" + p.behaviour + "'",
                     "a behaviour of the type's behaviours list");
  const Behaviour* b = registry.find(p.behaviour);
  const auto k = b ? param_index(*b, p.param) : std::nullopt;
  if (!k || !is_gene(b->params[*k]))
    return not_found(path, "'" + p.param + "' is not a gene of behaviour '" + p.behaviour + "'",
                     "a parameter listed by optimisable_parameters");
  return Target{nullptr, entry, &b->params[*k], nullptr};
}

}  // namespace

std::vector<SpecParameter> optimisable_parameters(const SceneSpec& spec,
                                                  const BehaviourRegistry* registry) {
  const BehaviourRegistry& r = registry_or_builtin(registry);
  std::vector<SpecParameter> out;
  for (const CellTypeSpec& t : spec.cell_types) {
    const std::string base = "cell_types/" + detail::escape_pointer(t.name) + "/";
    for (const Table1Key& k : kTable1) {
      SpecParameter p{base + k.key, kind_of(k.member), k.min, k.max, read(t, k.member)};
      if (p.kind == SpecParameterKind::kBool || p.kind == SpecParameterKind::kChoice) p.max = 1;
      if (k.behaviour) {
        const ParamSpec& ps = r.find(k.behaviour)->params[k.param];
        p.min = ps.min;
        p.max = ps.max;
      }
      out.push_back(std::move(p));
    }
    for (const BehaviourSpec& entry : t.behaviours) {
      const Behaviour* b = r.find(entry.name);
      if (!b) continue;  // compile names it
      for (const ParamSpec& ps : b->params) {
        if (!is_gene(ps)) continue;
        const ParamSetting* s = entry.find(ps.name);
        out.push_back({base + "behaviours/" + detail::escape_pointer(b->name) + "/" + ps.name,
                       kind_of(ps.kind), ps.min, ps.max, s ? s->value : ps.default_value});
      }
    }
    if (!t.graph || !t.graph->loaded) continue;
    for (const GraphNodeSpec& node : t.graph->nodes) {
      for (const GraphParam& gp : node.params) {
        if (!gp.gene) continue;
        out.push_back({base + "graph/" + detail::escape_pointer(node.id) + "/" +
                           detail::escape_pointer(gp.name),
                       gp.boolean ? SpecParameterKind::kBool : SpecParameterKind::kReal,
                       gp.gene->min, gp.gene->max, gp.value});
      }
    }
  }
  return out;
}

Expected<void> set_parameter(SceneSpec& spec, std::string_view path, double value,
                             const BehaviourRegistry* registry) {
  auto p = parse_path(path);
  if (!p) return p.error();
  auto target = find_target(spec, *p, path, registry_or_builtin(registry));
  if (!target) return target.error();
  CellTypeSpec& t = *spec.cell_type(p->type);
  if (target->graph) {
    GraphParam& gp = *t.graph->node(p->behaviour)->param(p->param);
    gp.value = gp.boolean ? (value != 0 ? 1.0 : 0.0) : value;
    return ok();
  }
  if (target->key)
    write(t, target->key->member, value);
  else
    t.behaviour(p->behaviour)->set(p->param, value);
  return ok();
}

Expected<void> use_table1_graph(SceneSpec& spec, const GraphSpec& table1) {
  for (CellTypeSpec& t : spec.cell_types) {
    t.graph = table1;
    t.graph_mode = GraphMode::kReplace;
    const std::string base = "cell_types/" + detail::escape_pointer(t.name) + "/graph/";
    // Node id/parameter of scenes/graphs/table1.json, and the Table 1 key it takes.
    const std::pair<const char*, double> values[] = {
        {"growth_rate/value", t.growth_rate_per_s},
        {"apoptosis_rate/value", t.apoptosis_rate_per_s},
        {"stress_division/value", t.stress_division ? 1 : 0},
        {"stress_over/level", t.stress_level},
        {"chemical_division/value", t.chemical_division ? 1 : 0},
        {"signal_over/level", t.division_signal_strength},
        {"bidirectional_division/value", t.bidirectional_division ? 1 : 0},
        {"morphogen_reactivity/value", t.morphogen_reactivity ? 1 : 0},
        {"chemotaxis/attraction", t.morphogen_reaction == MorphogenReaction::kAttraction ? 1 : 0},
        {"chemotaxis/accel_um_per_s2", t.chemotaxis_accel_um_per_s2},
        {"emission_rate/value", t.emission_rate},
    };
    for (const auto& [path, value] : values) {
      if (auto r = set_parameter(spec, base + path, value); !r) return r.error();
    }
  }
  return ok();
}

Expected<double> get_parameter(const SceneSpec& spec, std::string_view path,
                               const BehaviourRegistry* registry) {
  auto p = parse_path(path);
  if (!p) return p.error();
  auto target = find_target(spec, *p, path, registry_or_builtin(registry));
  if (!target) return target.error();
  if (target->graph) return target->graph->value;
  if (target->key) return read(*spec.cell_type(p->type), target->key->member);
  const ParamSetting* s = target->entry->find(p->param);
  return s ? s->value : target->spec->default_value;
}

}  // namespace boodle::sim

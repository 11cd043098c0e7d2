#pragma once
/// The behaviour registry: the biology of a cell type is a list of registered, stateless
/// functions. Each behaviour declares its parameters with their ranges (they become genes of the
/// genetic algorithm), what it reads and writes, the per-cell attributes it keeps and what happens
/// to them on division. Table 1's switches (stress division, chemical division, emission, ...) are
/// built-in behaviours; a scene adds others by name ("behaviours": [...], docs/model.md), and C++
/// users register their own (BehaviourRegistry::add) before compiling a scene. Behaviour graphs
/// (graph.hpp, docs/graphs.md), the paper's Blueprints, compile into programs that run in these
/// same phases, after each phase's behaviours, and make their division and removal requests
/// through the same functions (request_division, request_removal).
///
/// A behaviour runs once per step for every cell of a type that lists it, in phase order
/// (Phase), after the physics substeps. Calls are serial and in dense cell order, so a behaviour
/// may write any per-cell value of its own cell and may draw random numbers through
/// BehaviourContext::rng (keyed by seed, step, cell slot and behaviour), which keeps results
/// independent of threads and cell order.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/core/rng.hpp"

namespace boodle::sim {

struct Model;
struct World;
struct BehaviourInstance;

/// Most parameters / attributes of one behaviour.
inline constexpr std::size_t kMaxBehaviourParams = 8;
inline constexpr std::size_t kMaxBehaviourAttributes = 4;

/// What a behaviour reads or writes (bit flags of Behaviour::reads / writes).
enum Access : std::uint32_t {
  kAccessPosition = 1u << 0,    ///< particle positions, cell centres
  kAccessVelocity = 1u << 1,    ///< particle velocities (active forces)
  kAccessRestShape = 1u << 2,   ///< rest volume, rest scale, particle radius and mass
  kAccessStress = 1u << 3,      ///< stress, tensile stress, pressure
  kAccessMorphogen = 1u << 4,   ///< the cell's field sample, field values (emission)
  kAccessBonds = 1u << 5,       ///< cohesion bonds
  kAccessDivision = 1u << 6,    ///< the division request of the cell (or of a partner)
  kAccessDeath = 1u << 7,       ///< the removal request of the cell
  kAccessAttributes = 1u << 8,  ///< the behaviour's own per-cell attributes
};

/// When a behaviour runs within the biology stage. The engine executes the requested divisions
/// and removals between kPropagate and kAct.
enum class Phase : std::uint8_t {
  kGrow = 0,       ///< rest shape changes
  kDecide = 1,     ///< division / death requests from the cell's own state
  kPropagate = 2,  ///< requests that depend on other cells' requests (bi-directional division)
  kAct = 3,        ///< forces and emission, on the post-division population
};
inline constexpr int kPhaseCount = 4;

enum class ParamKind : std::uint8_t {
  kReal,     ///< a number in [min, max]
  kInteger,  ///< an integer in [min, max]
  kBool,     ///< 0 or 1 (JSON true / false)
  kField,    ///< a morphogen field, by name in the scene; the value is its index
};

/// One parameter. Scenes give it by name; the range is checked at compile time and is the
/// gene's range for the optimiser.
struct ParamSpec {
  std::string name;
  ParamKind kind = ParamKind::kReal;
  double min = 0, max = 1, default_value = 0;
  std::string unit;  ///< "" when dimensionless
  std::string doc;
  bool gene = true;  ///< the optimiser may change it
};

/// What a daughter gets of an attribute when its cell divides.
enum class OnDivision : std::uint8_t {
  kCopy,   ///< both daughters keep the mother's value
  kSplit,  ///< both daughters get half (an amount)
  kReset,  ///< daughter B gets the initial value (daughter A keeps the mother's)
};

/// A per-cell value a behaviour keeps between steps (its only state: the function is stateless).
struct AttributeSpec {
  std::string name;
  float initial = 0;
  OnDivision on_division = OnDivision::kCopy;
  std::string doc;
};

/// What every call of a behaviour sees.
struct BehaviourContext {
  const Model& model;
  World& world;
  double dt_s = 0;
  /// Parameters in ParamSpec order, and this cell's attributes in AttributeSpec order.
  std::span<const float> params;
  std::span<float> attributes;
  std::uint32_t behaviour = 0;  ///< index in Model::behaviours (keys the random stream)

  /// A random stream for this (step, cell, behaviour, purpose).
  [[nodiscard]] CounterRng rng(std::uint32_t cell, std::uint64_t purpose = 0) const;
};

using BehaviourFn = void (*)(const BehaviourContext& ctx, std::uint32_t cell);

struct Behaviour {
  std::string name;
  std::string doc;
  Phase phase = Phase::kAct;
  std::uint32_t reads = 0, writes = 0;  ///< Access flags
  std::vector<ParamSpec> params;        ///< at most kMaxBehaviourParams
  std::vector<AttributeSpec> attributes;  ///< at most kMaxBehaviourAttributes
  BehaviourFn run = nullptr;
};

/// A behaviour of a cell type with its parameter values (Model::behaviours index + values).
struct BehaviourInstance {
  std::uint32_t behaviour = 0;
  std::array<float, kMaxBehaviourParams> params{};
  std::uint32_t attribute_offset = 0;  ///< first of its attributes in the cell's attribute row
};

/// Positions of the built-in behaviours' parameters in BehaviourContext::params and
/// BehaviourInstance::params, by name. BehaviourRegistry::builtin() checks each against the name
/// in its ParamSpec table (a mismatch aborts at start-up), so code that reads or writes a
/// built-in's parameter uses these, never a bare position.
namespace param {
namespace growth {
inline constexpr std::size_t kRate = 0;  ///< "rate_per_s"
}
namespace apoptosis {
inline constexpr std::size_t kRate = 0;  ///< "rate_per_s"
}
namespace stress_division {
inline constexpr std::size_t kLevel = 0;  ///< "stress_level"
}
namespace chemical_division {
inline constexpr std::size_t kSignalStrength = 0;  ///< "signal_strength"
inline constexpr std::size_t kField = 1;           ///< "field"
}  // namespace chemical_division
namespace chemotaxis {
inline constexpr std::size_t kAttraction = 0;  ///< "attraction"
inline constexpr std::size_t kAccel = 1;       ///< "accel_um_per_s2"
inline constexpr std::size_t kField = 2;       ///< "field"
}  // namespace chemotaxis
namespace migration {
inline constexpr std::size_t kSpeed = 0;        ///< "speed_um_per_s"
inline constexpr std::size_t kPersistence = 1;  ///< "persistence_s"
inline constexpr std::size_t kBias = 2;         ///< "bias"
inline constexpr std::size_t kBiasX = 3;        ///< "bias_x" (then bias_y, bias_z)
}  // namespace migration
namespace emission {
inline constexpr std::size_t kRate = 0;   ///< "rate"
inline constexpr std::size_t kField = 1;  ///< "field"
}  // namespace emission
}  // namespace param

/// The position of parameter `name` in `b.params`, or nullopt.
[[nodiscard]] std::optional<std::size_t> param_index(const Behaviour& b, std::string_view name);

/// A set of behaviours by name. builtin() holds the paper's (Table 1) and Boodle's extensions;
/// copy it and add() your own to extend a scene's vocabulary.
class BehaviourRegistry {
 public:
  [[nodiscard]] static const BehaviourRegistry& builtin();

  /// Adds a behaviour. Errors: empty or duplicate name, no function, too many parameters or
  /// attributes, a parameter whose default is outside its range, and access flags that break
  /// the engine's contract: division or removal requests (writes kAccessDivision or
  /// kAccessDeath) from Phase::kAct, whose requests the engine would drop; a field parameter
  /// without kAccessMorphogen; attributes without kAccessAttributes.
  [[nodiscard]] Expected<void> add(Behaviour behaviour);
  [[nodiscard]] const Behaviour* find(std::string_view name) const;
  [[nodiscard]] const std::vector<Behaviour>& all() const { return behaviours_; }

 private:
  std::vector<Behaviour> behaviours_;
};

/// Makes an instance of `b` with every parameter at its default.
[[nodiscard]] BehaviourInstance default_instance(const Behaviour& b, std::uint32_t index);

/// One optimisable parameter of a compiled model (cell type, behaviour instance, parameter).
struct Gene {
  std::uint32_t type = 0;
  std::uint32_t instance = 0;  ///< index in CellType::behaviours
  std::uint32_t param = 0;
  std::string name;  ///< "type/behaviour/param"
  ParamKind kind = ParamKind::kReal;
  double min = 0, max = 1;
  float value = 0;
};

/// Division causes (World::scratch.divide). The engine executes requests between kPropagate and
/// kAct, in dense cell order.
enum DivisionCause : std::uint32_t {
  kNoDivision = 0,
  kDivisionBySignal = 1,   ///< chemical division
  kDivisionByStress = 2,   ///< stress division (the one bi-directional division propagates)
  kDivisionByPartner = 3,  ///< bi-directional division
  kDivisionByOther = 4,    ///< user behaviours
  /// Or-ed into a request's cause: divide along a random axis rather than the stress axis
  /// (a graph's divide node with "axis": "random"). division_request returns the cause without it.
  kDivisionRandomAxis = 0x100,
  /// Or-ed into a request's cause with the field's index in the top 16 bits
  /// (division_gradient_cause): divide along the gradient of that morphogen at the cell's centre
  /// (the stress axis where the gradient vanishes or the field does not exist).
  kDivisionGradientAxis = 0x200,
  kDivisionCauseMask = 0xff,  ///< the cause without the axis flags
};

/// A cause that divides along the gradient of field `field` (kDivisionGradientAxis).
[[nodiscard]] constexpr std::uint32_t division_gradient_cause(std::uint32_t cause,
                                                              std::uint32_t field) {
  return cause | kDivisionGradientAxis | (field << 16);
}

/// Asks the engine to divide `cell`. Refused (false) while the cell is refractory
/// (CellType::min_division_interval_s since its last division), dying, or already dividing.
/// `cause` may carry kDivisionRandomAxis or kDivisionGradientAxis.
bool request_division(const BehaviourContext& ctx, std::uint32_t cell, std::uint32_t cause);
/// The cell's pending division request (kNoDivision when none).
[[nodiscard]] DivisionCause division_request(const BehaviourContext& ctx, std::uint32_t cell);
/// Asks the engine to remove `cell` (apoptosis). A dying cell does not divide.
void request_removal(const BehaviourContext& ctx, std::uint32_t cell);

/// Whether parameter `p` is a gene: the optimiser may change it (ParamSpec::gene, not a field).
/// The one rule behind behaviour_genes and optimisable_parameters (spec.hpp).
[[nodiscard]] bool is_gene(const ParamSpec& p);

/// Every gene of the model's behaviours (is_gene), in type and instance order: the compiled
/// model's view of optimisable_parameters (spec.hpp), which lists the same behaviour parameters
/// by spec path and adds Table 1's own values.
[[nodiscard]] std::vector<Gene> behaviour_genes(const Model& model);

}  // namespace boodle::sim

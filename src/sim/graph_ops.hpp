#pragma once
/// Internal: the instruction set of compiled behaviour graphs (GraphInstr::op), shared by the
/// compiler (graph_compile.cpp) and the executor (graph_exec.cpp).

#include <cstdint>

namespace boodle::sim::detail {

/// A register index that reads as "true" (an action's unconnected trigger or condition).
inline constexpr std::uint16_t kAlways = 0xffff;
/// The random stream of a graph's own random nodes (behaviours use 0x100 + their index).
inline constexpr std::uint64_t kGraphRandomStream = 0x200;

enum class GraphOp : std::uint16_t {
  // inputs: out = a per-cell value
  kConst,         ///< k[0]
  kDivisionRole,  ///< 1 when the cell divided this step in role aux (1 mother, 2 daughter)
  kStress,
  kTensileStress,
  kVolume,
  kRestVolume,
  kAge,             ///< time since the last division, s
  kType,            ///< the cell's type index
  kBondCount,       ///< cohesion bonds of the cell
  kNeighbourCount,  ///< neighbouring cells of the contact broadphase (StepScratch)
  kCellEvent,       ///< 1 when CellEvent bit aux happened to the cell in this step
  kGrey,            ///< Model::grey at the centre (0 without one)
  kPosition,        ///< centre, 3 registers
  kMorphogen,       ///< field aux at the centre (0 without a field)
  kGradient,        ///< its gradient, 3 registers
  kTime,            ///< simulation time, s
  kDt,              ///< step, s
  kRandom,          ///< uniform [0, 1) of stream (aux, key)
  kStateLoad,       ///< state register aux, as stored at the end of the last step
  // math and logic over in[0..2]
  kAdd,
  kSub,
  kMul,
  kDiv,
  kMin,
  kMax,
  kCompare,  ///< aux: CompareOp
  kAnd,
  kOr,
  kNot,
  kSelect,      ///< in[0] ? in[1] : in[2]
  kClamp,       ///< clamp(in[0], in[1], in[2])
  kSmoothstep,  ///< smoothstep(edge0 in[1], edge1 in[2], x in[0])
  kCopy,
  kLength,  ///< |in[0..2]|
  kIsType,  ///< in[0] == aux
  // actions: in[0] trigger, in[1] condition (kAlways: true), in[2] value
  kGrow,
  kDie,
  kDivide,  ///< aux: a DivisionCause, with kDivisionRandomAxis or-ed in for a random axis
  kDividePartner,
  kEmit,        ///< field aux
  kChemotaxis,  ///< field aux, k[0] 1 attraction / 0 repulsion
  kStateStore,  ///< state register aux = in[2]
  kMigrate,     ///< direction in[2] (3 registers), speed register aux
  kChangeType,  ///< to type aux, at the end of the biology stage
  // population graphs (population_graph.hpp): the candidate's inputs, and the outcome
  kCandidateGrey,      ///< mean grey value of the gathered voxels
  kCandidatePosition,  ///< centroid of the gathered voxels, µm, 3 registers
  kCandidateVoxels,    ///< number of gathered voxels
  kPlace,              ///< the outcome: cell type in[0] (kSkipTypeValue: skip)
};

enum CompareOp : std::uint32_t { kLess, kLessEqual, kGreater, kGreaterEqual, kEqual, kNotEqual };

}  // namespace boodle::sim::detail

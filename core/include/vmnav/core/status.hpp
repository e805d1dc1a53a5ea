// vmnav/core/status.hpp -- the one status code every fallible core function returns.
//
// Contract (all core functions): on any value other than Status::Ok the outputs are left
// in a documented safe state (usually zero / identity) and never contain NaN or Inf.
#pragma once

#include <cstdint>

namespace vmnav {

enum class Status : std::uint8_t {
  Ok = 0,                   ///< Success; outputs are valid and finite.
  TooFewPoints,             ///< Fewer points than the method needs (4 for H, 8 for F, ...).
  Degenerate,               ///< Degenerate configuration: collinear, coincident, rank loss.
  NonFiniteInput,           ///< An input coordinate or parameter was NaN or Inf.
  NoValidSolution,          ///< The algebra ran but no solution passed the physical checks.
  CapacityExceeded,         ///< A count is larger than its compile-time capacity.
  InvalidArgument,          ///< A parameter is out of its documented range (or a null pointer).
  NumericalFailure,         ///< An intermediate result became non-finite or ill-conditioned.
};

/// Human-readable, static, never null.
constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::Ok: return "ok";
    case Status::TooFewPoints: return "too few points";
    case Status::Degenerate: return "degenerate configuration";
    case Status::NonFiniteInput: return "non-finite input";
    case Status::NoValidSolution: return "no valid solution";
    case Status::CapacityExceeded: return "capacity exceeded";
    case Status::InvalidArgument: return "invalid argument";
    case Status::NumericalFailure: return "numerical failure";
  }
  return "unknown status";
}

constexpr bool ok(Status s) { return s == Status::Ok; }

}  // namespace vmnav

// vmnav/hal/prediction_sink.hpp -- where each step's predictions go: back to the tracker, which
// starts following the path points the navigator predicts in view (Navigator::predictions(),
// the paper's step 2). A UNIX datagram on Linux (linux/unix_feature_source.hpp:
// UnixPredictionSink).
#pragma once

#include <cstdint>

#include "vmnav/core/nav/navigator.hpp"
#include "vmnav/hal/clock.hpp"

namespace vmnav::hal {

enum class PredictionResult : std::uint8_t {
  Ok = 0,      ///< handed to the transport whole
  NoListener,  ///< nobody receives them (no tracker yet, or it went away): dropped, counted
  WouldBlock,  ///< the receiver's queue is full (a slow tracker): dropped, counted
  Error,       ///< any other failure (also: the sink is not open)
};

const char* to_string(PredictionResult r);

/// Called once per navigator step (a new frame stepped), after that tick's velocity went to
/// the VelocitySink: the command is never late for the tracker's sake. Must not block.
class PredictionSink {
 public:
  /// `predictions`: Navigator::predictions() of the step (possibly empty: nothing to predict,
  /// or a fault); capture_time: the stepped frame's, as the feature source gave it, so the
  /// tracker knows which of its frames they belong to.
  virtual PredictionResult publish(const Predictions& predictions, Nanoseconds capture_time) = 0;

 protected:
  ~PredictionSink() = default;
};

}  // namespace vmnav::hal

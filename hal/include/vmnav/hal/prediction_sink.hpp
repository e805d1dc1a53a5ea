// vmnav/hal/prediction_sink.hpp -- the way back to the tracker: each step's predictions, the
// path points the navigator predicts in view, where the tracker starts following them
// (Navigator::predictions(), the paper's step 2); and a request for a new view when the
// navigator cannot go on without one (NavigationTaskConfig::view_request_every_steps). A UNIX
// datagram on Linux (linux/unix_feature_source.hpp: UnixPredictionSink).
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

/// Why the navigator needs a new view: its state and fault of the step that asked (the codes
/// of the status frame, docs/wire-format.md). A view to plan from (vmnav-fw --memory) lifts
/// either: the robot is localized again in the visual memory and a new path is loaded.
struct ViewRequest {
  NavState state{NavState::Unloaded};  ///< Fault (with fault SetLost) or Unloaded (no path)
  FaultReason fault{FaultReason::None};
  Nanoseconds capture_time{0};         ///< the stepped frame's, as the feature source gave it
};

/// Called once per navigator step (a new frame stepped), after that tick's velocity went to
/// the VelocitySink: the command is never late for the tracker's sake. Must not block.
class PredictionSink {
 public:
  /// `predictions`: Navigator::predictions() of the step (possibly empty: nothing to predict,
  /// or a fault); capture_time: the stepped frame's, as the feature source gave it, so the
  /// tracker knows which of its frames they belong to.
  virtual PredictionResult publish(const Predictions& predictions, Nanoseconds capture_time) = 0;
  /// Asks the tracker for a view to plan from (its keypoints with descriptors). Called on a
  /// step tick, before that step's publish(): a tracker that reads the step's predictions has
  /// the request already. Same results as publish(); must not block.
  virtual PredictionResult request_view(const ViewRequest& request) = 0;

 protected:
  ~PredictionSink() = default;
};

}  // namespace vmnav::hal

// to_string of every hal result code (static strings, never null).
#include "vmnav/hal/can_port.hpp"
#include "vmnav/hal/feature_source.hpp"
#include "vmnav/hal/prediction_sink.hpp"
#include "vmnav/hal/velocity_sink.hpp"
#include "vmnav/hal/watchdog.hpp"

namespace vmnav::hal {

const char* to_string(FeatureResult r) {
  switch (r) {
    case FeatureResult::NewFrame: return "new frame";
    case FeatureResult::NoNewFrame: return "no new frame";
    case FeatureResult::EndOfStream: return "end of stream";
    case FeatureResult::Malformed: return "malformed frame";
    case FeatureResult::Error: return "error";
  }
  return "unknown";
}

const char* to_string(CanSendResult r) {
  switch (r) {
    case CanSendResult::Ok: return "ok";
    case CanSendResult::WouldBlock: return "would block";
    case CanSendResult::DeadlineMissed: return "deadline missed";
    case CanSendResult::BusOff: return "bus off";
    case CanSendResult::Down: return "down";
    case CanSendResult::Error: return "error";
  }
  return "unknown";
}

const char* to_string(CanReceiveResult r) {
  switch (r) {
    case CanReceiveResult::Ok: return "ok";
    case CanReceiveResult::Empty: return "empty";
    case CanReceiveResult::Down: return "down";
    case CanReceiveResult::Error: return "error";
    case CanReceiveResult::More: return "more pending";
  }
  return "unknown";
}

const char* to_string(CanBusState s) {
  switch (s) {
    case CanBusState::ErrorActive: return "error-active";
    case CanBusState::ErrorWarning: return "error-warning";
    case CanBusState::ErrorPassive: return "error-passive";
    case CanBusState::BusOff: return "bus-off";
    case CanBusState::Down: return "down";
  }
  return "unknown";
}

const char* to_string(SinkResult r) {
  switch (r) {
    case SinkResult::Ok: return "ok";
    case SinkResult::WouldBlock: return "would block";
    case SinkResult::DeadlineMissed: return "deadline missed";
    case SinkResult::BusOff: return "bus off";
    case SinkResult::Down: return "down";
    case SinkResult::Error: return "error";
    case SinkResult::InvalidConfig: return "invalid config";
  }
  return "unknown";
}

const char* to_string(PredictionResult r) {
  switch (r) {
    case PredictionResult::Ok: return "ok";
    case PredictionResult::NoListener: return "no listener";
    case PredictionResult::WouldBlock: return "would block";
    case PredictionResult::Error: return "error";
  }
  return "unknown";
}

const char* to_string(WatchdogResult r) {
  switch (r) {
    case WatchdogResult::Ok: return "ok";
    case WatchdogResult::InvalidArgument: return "invalid argument";
    case WatchdogResult::NotStarted: return "not started";
    case WatchdogResult::Error: return "error";
  }
  return "unknown";
}

}  // namespace vmnav::hal

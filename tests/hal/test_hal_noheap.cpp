// No heap in the portable hal code (it runs on the bare-metal image too): encoder, decoder,
// reference receiver, operator command gate, executive, CAN velocity sink and navigation task (with a
// prediction sink), under the allocation
// counter of tests/support.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "fakes.hpp"
#include "vmnav/hal/can_velocity_sink.hpp"
#include "vmnav/hal/executive.hpp"
#include "vmnav/hal/navigation_task.hpp"
#include "vmnav/wire/command_receiver.hpp"
#include "vmnav/wire/crc8.hpp"
#include "vmnav/wire/operator_command.hpp"

using namespace vmnav;
using namespace vmnav::hal;

namespace {

// A port with a fixed buffer (the test fakes use std::vector).
class CountingPort final : public CanPort {
 public:
  CanFrame last[3];
  int n{0};
  CanSendResult send(const CanFrame& f, Nanoseconds) override {
    last[n % 3] = f;
    ++n;
    return CanSendResult::Ok;
  }
  CanReceiveResult receive(CanFrame&, Nanoseconds&) override { return CanReceiveResult::Empty; }
  CanBusState bus_state() const override { return CanBusState::ErrorActive; }
  const CanPortCounters& counters() const override { return c_; }

 private:
  CanPortCounters c_{};
};

class FixedSource final : public FeatureSource {
 public:
  int calls{0};
  FeatureResult poll(TrackedFrame& f, Nanoseconds& t) override {
    ++calls;
    if (calls % 2) return FeatureResult::NoNewFrame;
    f.count = 0;
    t = calls;
    return FeatureResult::NewFrame;
  }
};

// Counts the predictions it is handed (a fixed-size sink: no container).
class CountingPredictionSink final : public PredictionSink {
 public:
  int calls{0};
  PredictionResult publish(const Predictions&, Nanoseconds) override {
    ++calls;
    return PredictionResult::Ok;
  }
  PredictionResult request_view(const ViewRequest&) override {
    ++requests;
    return PredictionResult::Ok;
  }
  int requests{0};
};

class SteppingClock final : public Clock {
 public:
  Nanoseconds t{0};
  Nanoseconds now() override { return t += 1000; }
  SleepResult sleep_until(Nanoseconds w) override {
    if (t < w) t = w;
    return SleepResult::Ok;
  }
};

}  // namespace

TEST(HalNoHeap, WireEncoderDecoderReceiver) {
  wire::TickEncoder enc;
  wire::CommandReceiver rx;
  wire::TickFrames f;
  wire::VectorFrame vf;
  wire::StatusFrame sf;
  const std::uint8_t msg[9] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  test::AllocScope scope;
  ASSERT_EQ(enc.configure(wire::WireConfig{}), wire::WireStatus::Ok);
  ASSERT_EQ(rx.configure(wire::ReceiverConfig{}), wire::WireStatus::Ok);
  for (int k = 0; k < 500; ++k) {
    Vec6 v = Vec6::Constant(0.00001 * k);
    ASSERT_EQ(enc.encode(v, wire::StatusReport{}, wire::OutputGuard::None, f), wire::WireStatus::Ok);
    wire::decode_vector_frame(f.linear, f.linear.id, vf);
    wire::decode_status_frame(f.status, f.status.id, sf);
    rx.on_frame(f.linear, k * 1000000);
    rx.on_frame(f.angular, k * 1000000);
    rx.on_frame(f.status, k * 1000000);
    rx.update(k * 1000000);
  }
  EXPECT_EQ(wire::crc8_autosar(msg, 9), 0xDF);
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(HalNoHeap, OperatorCommandGate) {
  wire::CommandGate gate;
  wire::CanFrame f;
  wire::CommandFrame c;
  int accepted = 0;
  test::AllocScope scope;
  ASSERT_EQ(gate.configure(wire::CommandGateConfig{}), wire::WireStatus::Ok);
  for (int k = 0; k < 500; ++k) {
    ASSERT_EQ(wire::encode_command_frame(wire::kDefaultCommandId, static_cast<std::uint8_t>(k / 5),
                                         wire::OperatorCommand::Rearm, f),
              wire::WireStatus::Ok);
    accepted += gate.on_frame(f, k * 1000000, c) == wire::CommandVerdict::New;
  }
  EXPECT_EQ(accepted, 100);
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(HalNoHeap, ExecutiveSinkAndNavigationTask) {
  static Navigator nav;  // unloaded: the task's path through step() is what is measured here
  CountingPort port;
  CanVelocitySink sink(port, wire::WireConfig{});
  FixedSource source;
  CountingPredictionSink predictions;
  NavigationTaskConfig cfg;
  cfg.view_request_every_steps = 10;  // the view-request path too (unloaded: it needs a view)
  NavigationTask task(nav, source, sink, cfg, &predictions);
  SteppingClock clock;
  PeriodicExecutive exec(clock);
  test::AllocScope scope;
  task.request_rearm();  // the re-arm path too (unloaded: refused)
  EXPECT_EQ(exec.run(task, {1000000, 200}), ExecutiveStatus::TickLimit);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(port.n, 600);
  EXPECT_EQ(task.counters().rearms_refused, 1u);
  EXPECT_EQ(predictions.calls, 100);  // one a step: every second tick has a frame
  EXPECT_EQ(predictions.requests, 10);  // one every 10 steps
}

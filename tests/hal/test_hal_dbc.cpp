// The DBC file describes every frame the encoder produces: decoding encoder frames with the
// DBC (an independent reader, tests/hal/dbc_reader.cpp) gives back the encoded values.
#include <gtest/gtest.h>

#include "dbc_reader.hpp"
#include "vmnav/wire/operator_command.hpp"
#include "vmnav/wire/wire_format.hpp"

using namespace vmnav;
using namespace vmnav::wire;
using vmnav::test::Dbc;
using vmnav::test::dbc_physical;
using vmnav::test::dbc_raw;
using vmnav::test::load_dbc;

namespace {

double signal(const Dbc& dbc, const CanFrame& f, const char* name) {
  const auto* msg = dbc.find(f.id);
  if (msg == nullptr) throw std::runtime_error("no DBC message for id");
  const auto* s = msg->find(name);
  if (s == nullptr) throw std::runtime_error(std::string("no signal ") + name);
  return dbc_physical(*s, dbc_raw(*s, f.data, f.length));
}

}  // namespace

TEST(Dbc, DescribesTheFourFramesWithDefaultIds) {
  const Dbc dbc = load_dbc(VMNAV_DBC_FILE);
  ASSERT_EQ(dbc.messages.size(), 4u);
  for (std::uint32_t id : {kDefaultLinearId, kDefaultAngularId, kDefaultStatusId, kDefaultCommandId}) {
    const auto* m = dbc.find(id);
    ASSERT_NE(m, nullptr) << std::hex << id;
    EXPECT_EQ(m->length, 8);
    int bits = 0;
    for (const auto& s : m->signals) {
      EXPECT_TRUE(s.little_endian) << s.name;
      bits += s.length;
    }
    EXPECT_LE(bits, 64);
  }
  const auto* lin = dbc.find(kDefaultLinearId);
  for (const char* n : {"VX", "VY", "VZ"}) {
    const auto* s = lin->find(n);
    ASSERT_NE(s, nullptr) << n;
    EXPECT_DOUBLE_EQ(s->factor, kVelocityLsb);
    EXPECT_TRUE(s->is_signed);
    EXPECT_EQ(s->unit, "m/s");
    EXPECT_DOUBLE_EQ(s->maximum, kVelocityRepresentable);
  }
  const auto* st = dbc.find(kDefaultStatusId);
  // The value tables list every enum value the firmware can send.
  EXPECT_EQ(st->find("NAV_STATE")->values.size(), static_cast<std::size_t>(NavState::Fault) + 1);
  EXPECT_EQ(st->find("FAULT")->values.size(), static_cast<std::size_t>(kLastFaultReason) + 1);
  EXPECT_EQ(st->find("OUTPUT_GUARD")->values.size(), static_cast<std::size_t>(OutputGuard::Stopped) + 1);
  EXPECT_EQ(st->find("NAV_STATE")->values.at(static_cast<int>(NavState::FinalServo)), "FinalServo");
  // ... and the signal ranges admit them (a tool that checks ranges would refuse the rest).
  EXPECT_EQ(st->find("FAULT")->maximum, static_cast<double>(kLastFaultReason));
  EXPECT_EQ(st->find("NAV_STATE")->maximum, static_cast<double>(NavState::Fault));
  EXPECT_EQ(st->find("OUTPUT_GUARD")->maximum, static_cast<double>(OutputGuard::Stopped));
  const auto* cmd = dbc.find(kDefaultCommandId);
  EXPECT_EQ(cmd->find("COMMAND")->values.size(), static_cast<std::size_t>(kLastOperatorCommand));
  EXPECT_EQ(cmd->find("COMMAND")->values.at(static_cast<int>(OperatorCommand::Rearm)), "Rearm");
  EXPECT_EQ(cmd->find("COMMAND")->maximum, static_cast<double>(kLastOperatorCommand));
}

TEST(Dbc, DecodesCommandFrames) {
  const Dbc dbc = load_dbc(VMNAV_DBC_FILE);
  CanFrame f;
  ASSERT_EQ(encode_command_frame(kDefaultCommandId, 201, OperatorCommand::Rearm, f), WireStatus::Ok);
  EXPECT_EQ(signal(dbc, f, "CMD_CRC"), f.data[0]);
  EXPECT_EQ(signal(dbc, f, "CMD_COUNTER"), 201);
  EXPECT_EQ(signal(dbc, f, "COMMAND"), static_cast<int>(OperatorCommand::Rearm));
  EXPECT_EQ(signal(dbc, f, "CMD_RESERVED"), 0);
}

TEST(Dbc, DecodesEncoderFrames) {
  const Dbc dbc = load_dbc(VMNAV_DBC_FILE);
  Vec6 v;
  v << 0.4321, -0.0001, -1.5, 0.25, -0.125, 2.0;
  StatusReport r;
  r.state = NavState::FinalServo;
  r.fault = FaultReason::None;
  r.interest_set = -1;
  r.visible_count = 200;
  r.overrun_count = 4242;
  r.flags = kFlagStepped | kFlagSetChanged;
  TickFrames f;
  ASSERT_EQ(encode_tick(WireConfig{}, v, r, 99, OutputGuard::None, f), WireStatus::Ok);
  const char* lin[3] = {"VX", "VY", "VZ"};
  const char* ang[3] = {"WX", "WY", "WZ"};
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(signal(dbc, f.linear, lin[k]), v[k], 1e-9);
    EXPECT_NEAR(signal(dbc, f.angular, ang[k]), v[3 + k], 1e-9);
  }
  EXPECT_EQ(signal(dbc, f.linear, "LIN_COUNTER"), 99);
  EXPECT_EQ(signal(dbc, f.angular, "ANG_COUNTER"), 99);
  EXPECT_EQ(signal(dbc, f.status, "ST_COUNTER"), 99);
  EXPECT_EQ(signal(dbc, f.linear, "LIN_CRC"), f.linear.data[0]);
  EXPECT_EQ(signal(dbc, f.status, "NAV_STATE"), static_cast<int>(NavState::FinalServo));
  EXPECT_EQ(signal(dbc, f.status, "OUTPUT_GUARD"), 0);
  EXPECT_EQ(signal(dbc, f.status, "FAULT"), 0);
  EXPECT_EQ(signal(dbc, f.status, "FLAG_STEPPED"), 1);
  EXPECT_EQ(signal(dbc, f.status, "FLAG_SET_CHANGED"), 1);
  EXPECT_EQ(signal(dbc, f.status, "INTEREST_SET"), -1);
  EXPECT_EQ(signal(dbc, f.status, "VISIBLE_COUNT"), 200);
  EXPECT_EQ(signal(dbc, f.status, "OVERRUN_COUNT"), 4242);

  // A guarded tick: NaN -> zeros, guard NonFinite, fault code passed through.
  v[2] = std::numeric_limits<double>::quiet_NaN();
  r.state = NavState::Fault;
  r.fault = FaultReason::GeometryFailure;
  ASSERT_EQ(encode_tick(WireConfig{}, v, r, 100, OutputGuard::None, f), WireStatus::Ok);
  EXPECT_EQ(signal(dbc, f.linear, "VX"), 0);
  EXPECT_EQ(signal(dbc, f.status, "OUTPUT_GUARD"), static_cast<int>(OutputGuard::NonFinite));
  EXPECT_EQ(signal(dbc, f.status, "FAULT"), static_cast<int>(FaultReason::GeometryFailure));
}

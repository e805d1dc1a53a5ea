// A small DBC reader for the tests: messages (BO_), signals (SG_), value tables (VAL_).
// Enough of the format to decode hal/can/vmnav.dbc independently of the encoder's code.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace vmnav::test {

struct DbcSignal {
  std::string name;
  int start_bit{0};
  int length{0};
  bool little_endian{true};  ///< @1 (Intel); @0 is Motorola
  bool is_signed{false};
  double factor{1}, offset{0}, minimum{0}, maximum{0};
  std::string unit;
  std::map<std::int64_t, std::string> values;  ///< VAL_ table
};

struct DbcMessage {
  std::uint32_t id{0};
  std::string name;
  int length{0};
  std::vector<DbcSignal> signals;
  const DbcSignal* find(const std::string& signal) const;
};

struct Dbc {
  std::vector<DbcMessage> messages;
  const DbcMessage* find(std::uint32_t id) const;
};

/// Parses a DBC file; throws std::runtime_error with file:line on a malformed BO_/SG_/VAL_.
Dbc load_dbc(const std::string& file);

/// Raw value of a little-endian signal in an 8-byte payload (sign-extended if signed).
std::int64_t dbc_raw(const DbcSignal& s, const std::uint8_t* data, int length);
inline double dbc_physical(const DbcSignal& s, std::int64_t raw) { return raw * s.factor + s.offset; }

}  // namespace vmnav::test

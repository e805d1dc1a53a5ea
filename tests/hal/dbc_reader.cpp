#include "dbc_reader.hpp"

#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace vmnav::test {

const DbcSignal* DbcMessage::find(const std::string& signal) const {
  for (const auto& s : signals)
    if (s.name == signal) return &s;
  return nullptr;
}

const DbcMessage* Dbc::find(std::uint32_t id) const {
  for (const auto& m : messages)
    if (m.id == id) return &m;
  return nullptr;
}

Dbc load_dbc(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot open " + file);
  static const std::regex bo(R"(^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+(\w+)\s*$)");
  static const std::regex sg(
      R"(^\s+SG_\s+(\w+)\s*:\s*(\d+)\|(\d+)@([01])([+-])\s*\(([^,]+),([^)]+)\)\s*\[([^|]+)\|([^\]]+)\]\s*\"([^\"]*)\"\s*(.*)$)");
  static const std::regex val(R"(^VAL_\s+(\d+)\s+(\w+)\s+(.*);\s*$)");
  static const std::regex pair(R"((-?\d+)\s+\"([^\"]*)\")");
  Dbc dbc;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::smatch m;
    const std::string where = file + ":" + std::to_string(n);
    if (line.rfind("BO_ ", 0) == 0) {
      if (!std::regex_match(line, m, bo)) throw std::runtime_error(where + ": malformed BO_");
      DbcMessage msg;
      msg.id = static_cast<std::uint32_t>(std::stoul(m[1]));
      msg.name = m[2];
      msg.length = std::stoi(m[3]);
      dbc.messages.push_back(msg);
    } else if (line.find("SG_ ") != std::string::npos && line.rfind(" SG_", 0) == 0) {
      if (!std::regex_match(line, m, sg)) throw std::runtime_error(where + ": malformed SG_");
      if (dbc.messages.empty()) throw std::runtime_error(where + ": SG_ before any BO_");
      DbcSignal s;
      s.name = m[1];
      s.start_bit = std::stoi(m[2]);
      s.length = std::stoi(m[3]);
      s.little_endian = m[4] == "1";
      s.is_signed = m[5] == "-";
      s.factor = std::stod(m[6]);
      s.offset = std::stod(m[7]);
      s.minimum = std::stod(m[8]);
      s.maximum = std::stod(m[9]);
      s.unit = m[10];
      dbc.messages.back().signals.push_back(s);
    } else if (line.rfind("VAL_ ", 0) == 0) {
      if (!std::regex_match(line, m, val)) throw std::runtime_error(where + ": malformed VAL_");
      const auto id = static_cast<std::uint32_t>(std::stoul(m[1]));
      DbcMessage* msg = nullptr;
      for (auto& x : dbc.messages)
        if (x.id == id) msg = &x;
      if (msg == nullptr) throw std::runtime_error(where + ": VAL_ for unknown message");
      DbcSignal* sig = nullptr;
      for (auto& s : msg->signals)
        if (s.name == m[2]) sig = &s;
      if (sig == nullptr) throw std::runtime_error(where + ": VAL_ for unknown signal");
      const std::string body = m[3];
      for (std::sregex_iterator it(body.begin(), body.end(), pair), end; it != end; ++it)
        sig->values[std::stoll((*it)[1])] = (*it)[2];
    }
  }
  return dbc;
}

std::int64_t dbc_raw(const DbcSignal& s, const std::uint8_t* data, int length) {
  if (!s.little_endian) throw std::runtime_error("Motorola signals are not used by vmnav");
  std::uint64_t payload = 0;
  for (int k = 0; k < length && k < 8; ++k) payload |= static_cast<std::uint64_t>(data[k]) << (8 * k);
  const std::uint64_t mask = s.length >= 64 ? ~0ull : ((1ull << s.length) - 1);
  std::uint64_t raw = (payload >> s.start_bit) & mask;
  if (s.is_signed && s.length < 64 && (raw >> (s.length - 1)) & 1u) raw |= ~mask;  // sign-extend
  return static_cast<std::int64_t>(raw);
}

}  // namespace vmnav::test

// vmnav-rerecord: a golden recording (.vmrp) brought up to date with this build's navigator
// (sim::rerecord): for a deliberate change of the core's outputs, e.g. a test's recording.
#include <cstdio>
#include <exception>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "vmnav/sim/replay_writer.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr,
                 "usage: vmnav-rerecord IN.vmrp OUT.vmrp\n"
                 "  Steps IN's recorded frames through this build's navigator and writes them to OUT\n"
                 "  with this build's outputs (OUT may be IN). Exit 0: written; 1: IN unreadable;\n"
                 "  2: usage; 3: OUT not written.\n");
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "vmnav-rerecord: cannot read %s\n", argv[1]);
    return 1;
  }
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  vmnav::sim::Rerecorded r;
  try {
    r = vmnav::sim::rerecord(bytes);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vmnav-rerecord: %s: %s\n", argv[1], e.what());
    return 1;
  }
  std::ofstream out(argv[2], std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(r.bytes.data()), static_cast<std::streamsize>(r.bytes.size()));
  out.close();
  if (!out) {
    std::fprintf(stderr, "vmnav-rerecord: cannot write %s\n", argv[2]);
    return 3;
  }
  std::printf("%s: %u ticks, %u outputs changed", argv[2], r.ticks, r.changed);
  if (r.changed > 0) std::printf(" (the first at tick %lld)", static_cast<long long>(r.first_changed));
  std::printf("\n");
  return 0;
}

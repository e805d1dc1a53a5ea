// vmnav-bench-replay: the cost of every tick of a recorded run (a golden replay file written by
// vmnav-sim --record), measured input by input on the host:
//   vmnav-bench-replay RUN.vmrp [REPS] [--csv FILE]
// Each tick is stepped REPS times (default 21) from the same navigator state (a copy taken
// before the tick, restored between repetitions, the copy not timed) and its median kept: the
// cost of that input with the machine's noise (preemption, interrupts of a shared VM) mostly
// removed. The worst median over the run is the worst tick of the code on these inputs; the
// largest single timing is what the machine added on top. Every repetition's output must hash
// to the recorded one (exit 1 otherwise): the restored state is the recorded run's, bit for
// bit, so the figures are those of the real run and not of a drifted one.
// Host only (std::vector, <chrono>); not part of the core.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <vector>

#include "vmnav/core/replay/replay.hpp"

namespace {

using vmnav::NavOutput;
using vmnav::Navigator;
using vmnav::NavigatorParams;
using vmnav::TrackedFrame;
using namespace vmnav::replay;

struct Tick {
  std::unique_ptr<TrackedFrame> frame;
  double t{0};
  std::uint64_t expected{0};
};

struct TickCost {
  std::uint32_t k{0};
  double median_us{0}, min_us{0}, max_us{0};
  NavOutput out{};
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)));
  return v[std::min(i, v.size() - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s RUN.vmrp [REPS] [--csv FILE]\n", argv[0]);
    return 2;
  }
  int reps = 21;
  const char* csv_path = nullptr;
  for (int a = 2; a < argc; ++a) {
    if (std::strcmp(argv[a], "--csv") == 0 && a + 1 < argc)
      csv_path = argv[++a];
    else
      reps = static_cast<int>(std::strtol(argv[a], nullptr, 10));
  }
  if (reps < 1) reps = 1;
  std::ifstream f(argv[1], std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  Header h;
  if (read_header(bytes.data(), bytes.size(), h) != ReplayStatus::Ok ||
      kHeaderBytes + h.setup_bytes > bytes.size()) {
    std::fprintf(stderr, "%s: not a replay file (header)\n", argv[1]);
    return 2;
  }
  NavigatorParams params;
  const auto path = std::make_unique<vmnav::ImagePath>();
  if (read_setup(bytes.data() + kHeaderBytes, h.setup_bytes, params, *path) != ReplayStatus::Ok) {
    std::fprintf(stderr, "%s: bad setup section\n", argv[1]);
    return 2;
  }
  std::vector<Tick> ticks;
  std::size_t at = kHeaderBytes + h.setup_bytes;
  for (std::uint32_t k = 0; k < h.tick_count; ++k) {
    if (at + 4 > bytes.size()) return std::fprintf(stderr, "truncated at tick %u\n", k), 2;
    const std::uint32_t n = load_u32(bytes.data() + at);
    at += 4;
    Tick tk;
    tk.frame = std::make_unique<TrackedFrame>();
    if (n > kMaxTickBytes || at + n > bytes.size() ||
        read_tick(bytes.data() + at, n, *tk.frame, tk.t, tk.expected) != ReplayStatus::Ok)
      return std::fprintf(stderr, "bad tick record %u\n", k), 2;
    at += n;
    ticks.push_back(std::move(tk));
  }
  if (bytes.size() != at + 8) {  // the trailer (the run hash), then the end of the file
    std::fprintf(stderr, "%s: %s after the ticks\n", argv[1], bytes.size() < at + 8 ? "no trailer" : "bytes after the trailer");
    return 2;
  }

  // The navigator is ~100 kB: heap objects here (static storage on the firmware).
  const auto nav = std::make_unique<Navigator>();
  const auto before = std::make_unique<Navigator>();
  if (nav->load(path.get(), params) != vmnav::Status::Ok) {
    std::fprintf(stderr, "load() refused the recorded path or parameters\n");
    return 2;
  }
  std::vector<TickCost> costs;
  std::vector<double> all_us;
  std::vector<double> rep_us(static_cast<std::size_t>(reps));
  unsigned mismatches = 0;
  for (std::uint32_t k = 0; k < ticks.size(); ++k) {
    const Tick& tk = ticks[k];
    *before = *nav;
    TickCost c;
    c.k = k;
    for (int r = 0; r < reps; ++r) {
      if (r > 0) *nav = *before;
      const auto t0 = std::chrono::steady_clock::now();
      const NavOutput out = nav->step(*tk.frame, static_cast<vmnav::Real>(tk.t));
      const auto t1 = std::chrono::steady_clock::now();
      rep_us[static_cast<std::size_t>(r)] = std::chrono::duration<double, std::micro>(t1 - t0).count();
      if (hash_output(out) != tk.expected) ++mismatches;
      c.out = out;
    }
    all_us.insert(all_us.end(), rep_us.begin(), rep_us.end());
    c.median_us = quantile(rep_us, 0.5);
    c.min_us = *std::min_element(rep_us.begin(), rep_us.end());
    c.max_us = *std::max_element(rep_us.begin(), rep_us.end());
    costs.push_back(c);
  }
  if (csv_path != nullptr) {
    std::FILE* csv = std::fopen(csv_path, "w");
    if (csv == nullptr) return std::fprintf(stderr, "cannot write %s\n", csv_path), 2;
    std::fprintf(csv, "tick,median_us,min_us,max_us,state,interest_set,set_changed,tracked,visible\n");
    for (const TickCost& c : costs)
      std::fprintf(csv, "%u,%.2f,%.2f,%.2f,%s,%d,%d,%d,%d\n", c.k, c.median_us, c.min_us, c.max_us,
                   vmnav::to_string(c.out.status.state), c.out.status.interest_set, c.out.status.set_changed ? 1 : 0,
                   c.out.status.tracked_count, c.out.status.visible_count);
    std::fclose(csv);
  }
  std::vector<double> medians;
  int max_tracked = 0;
  for (const TickCost& c : costs) {
    medians.push_back(c.median_us);
    max_tracked = std::max(max_tracked, static_cast<int>(c.out.status.tracked_count));
  }
  std::vector<TickCost> worst = costs;
  std::sort(worst.begin(), worst.end(), [](const TickCost& a, const TickCost& b) { return a.median_us > b.median_us; });
  std::printf("%s: %zu ticks x %d repetitions, up to %d tracked points of the interest set; outputs %s\n", argv[1],
              ticks.size(), reps, max_tracked,
              mismatches == 0 ? "equal to the recorded ones at every repetition" : "DIFFER from the recorded ones");
  std::printf("tick cost, median of the repetitions, over the ticks: median %.1f us, p99 %.1f us, worst %.1f us\n",
              quantile(medians, 0.5), quantile(medians, 0.99), worst.empty() ? 0.0 : worst[0].median_us);
  std::printf("every single timing: p99.9 %.1f us, max %.1f us (the machine's noise on top)\n", quantile(all_us, 0.999),
              all_us.empty() ? 0.0 : *std::max_element(all_us.begin(), all_us.end()));
  std::printf("the 5 worst ticks (median): ");
  for (std::size_t i = 0; i < worst.size() && i < 5; ++i)
    std::printf("%s%u %.1f us (%s, set %d%s, %d tracked)", i ? "; " : "", worst[i].k, worst[i].median_us,
                vmnav::to_string(worst[i].out.status.state), worst[i].out.status.interest_set,
                worst[i].out.status.set_changed ? " changed" : "", worst[i].out.status.tracked_count);
  std::printf("\n");
  if (mismatches != 0) {
    std::fprintf(stderr, "%u outputs differ from the recording\n", mismatches);
    return 1;
  }
  return 0;
}

// ARM semihosting calls (semihosting.hpp). Operation numbers and parameter blocks: "Semihosting
// for AArch32 and AArch64", ARM, version 3.0.
#include "vmnav/board/semihosting.hpp"

namespace vmnav::board::semihosting {
namespace {

enum Op : int {
  kSysOpen = 0x01,
  kSysClose = 0x02,
  kSysWrite0 = 0x04,
  kSysRead = 0x06,
  kSysGetCmdline = 0x15,
  kSysExit = 0x18,
  kSysExitExtended = 0x20,
};
constexpr std::uint32_t kApplicationExit = 0x20026;  // ADP_Stopped_ApplicationExit
constexpr std::uint32_t kRunTimeError = 0x20023;     // ADP_Stopped_RunTimeErrorUnknown

// r1 holds a parameter block address or, for SYS_EXIT, the reason code itself: an integer.
int call(int op, std::uintptr_t arg) {
  register int r0 __asm("r0") = op;
  register std::uintptr_t r1 __asm("r1") = arg;
  __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}
int call(int op, const void* arg) { return call(op, reinterpret_cast<std::uintptr_t>(arg)); }

std::size_t length(const char* s) {
  std::size_t n = 0;
  while (n < 4096 && s[n] != '\0') ++n;
  return n;
}

}  // namespace

void write(const char* text) { call(kSysWrite0, text); }

int open_read(const char* path) {
  const std::uint32_t block[3] = {reinterpret_cast<std::uint32_t>(path), 1u /* "rb" */,
                                  static_cast<std::uint32_t>(length(path))};
  return call(kSysOpen, block);
}

bool read(int handle, std::uint8_t* dst, std::size_t n) {
  std::size_t done = 0;
  for (std::size_t tries = 0; done < n && tries < n; ++tries) {  // each try reads >= 1 byte
    const std::uint32_t block[3] = {static_cast<std::uint32_t>(handle), reinterpret_cast<std::uint32_t>(dst + done),
                                    static_cast<std::uint32_t>(n - done)};
    const int not_read = call(kSysRead, block);  // bytes NOT read
    if (not_read < 0 || static_cast<std::size_t>(not_read) >= n - done) return false;
    done = n - static_cast<std::size_t>(not_read);
  }
  return done == n;
}

void close(int handle) {
  const std::uint32_t block[1] = {static_cast<std::uint32_t>(handle)};
  call(kSysClose, block);
}

std::size_t command_line(char* buf, std::size_t capacity) {
  if (capacity == 0) return 0;
  std::uint32_t block[2] = {reinterpret_cast<std::uint32_t>(buf), static_cast<std::uint32_t>(capacity)};
  if (call(kSysGetCmdline, block) != 0) {
    buf[0] = '\0';
    return 0;
  }
  const std::size_t n = block[1] < capacity ? block[1] : capacity - 1;
  buf[n] = '\0';
  return n;
}

void exit(int status) {
  const std::uint32_t block[2] = {kApplicationExit, static_cast<std::uint32_t>(status)};
  call(kSysExitExtended, block);
  // A host without SYS_EXIT_EXTENDED: only "success" or "error" can be told.
  call(kSysExit, std::uintptr_t{status == 0 ? kApplicationExit : kRunTimeError});
  for (;;) __asm volatile("wfi");
}

void Line::put(char c) {
  if (n_ + 1 < sizeof buf_) buf_[n_++] = c;
}

Line& Line::operator<<(const char* text) {
  for (std::size_t k = 0; k < sizeof buf_ && text[k] != '\0'; ++k) put(text[k]);
  return *this;
}

Line& Line::dec(std::int64_t v) {
  char digits[20];
  int n = 0;
  std::uint64_t u = v < 0 ? 0u - static_cast<std::uint64_t>(v) : static_cast<std::uint64_t>(v);
  do {
    digits[n++] = static_cast<char>('0' + u % 10);
    u /= 10;
  } while (u != 0 && n < 20);
  if (v < 0) put('-');
  while (n > 0) put(digits[--n]);
  return *this;
}

Line& Line::hex(std::uint64_t v, int digits) {
  for (int k = digits - 1; k >= 0; --k) put("0123456789abcdef"[(v >> (4 * k)) & 0xFu]);
  return *this;
}

void Line::flush() {
  if (n_ == 0) return;
  buf_[n_] = '\0';
  write(buf_);
  n_ = 0;
}

}  // namespace vmnav::board::semihosting

// vmnav/board/semihosting.hpp -- ARM semihosting: console, host files, command line, exit.
//
// The calls trap with `bkpt 0xAB`; a debugger or QEMU (-semihosting-config enable=on) serves
// them. Without one attached the core halts at the first call: only the test images use this,
// never a flight image. No heap, no newlib stdio (which would allocate its FILE buffers).
#pragma once

#include <cstddef>
#include <cstdint>

namespace vmnav::board::semihosting {

/// Writes a NUL-terminated string on the host console (SYS_WRITE0).
void write(const char* text);

/// Opens a host file for binary reading (SYS_OPEN, mode "rb"). Returns a handle >= 0, or -1.
int open_read(const char* path);

/// Reads exactly n bytes (SYS_READ, repeated until done). Returns false at end of file or on an
/// error before n bytes arrived.
bool read(int handle, std::uint8_t* dst, std::size_t n);

/// Closes a handle from open_read (SYS_CLOSE).
void close(int handle);

/// The command line QEMU was given (-semihosting-config ...,arg=A,arg=B gives "A B"), NUL-
/// terminated in buf (SYS_GET_CMDLINE). Returns its length, 0 when there is none.
std::size_t command_line(char* buf, std::size_t capacity);

/// Ends the program with an exit status the host sees (SYS_EXIT_EXTENDED; QEMU exits with it).
[[noreturn]] void exit(int status);

/// A line built in a fixed buffer (longer lines are cut), written by flush() or destruction.
class Line {
 public:
  Line() = default;
  Line(const Line&) = delete;
  Line& operator=(const Line&) = delete;
  ~Line() { flush(); }
  Line& operator<<(const char* text);
  Line& dec(std::int64_t v);
  Line& hex(std::uint64_t v, int digits);
  void flush();

 private:
  void put(char c);
  char buf_[200]{};
  std::size_t n_{0};
};

}  // namespace vmnav::board::semihosting

#pragma once
// ARM semihosting (the "Angel" interface, BKPT 0xAB on M-profile): the bare-metal image's console,
// file input and exit status when it runs under a debugger or qemu -semihosting. Only what the
// images need: open/read/close a host file, write to the console, the command line, exit with a status.
#include <cstddef>
#include <cstdint>

namespace ff::hal::baremetal::semihosting {

// Opens a host file for reading in binary mode; returns a handle >= 0, or -1.
int open_read(const char* path);
// Reads up to `size` bytes; returns the number read (0 at the end of the file), or -1.
long read(int handle, void* buffer, std::size_t size);
int close(int handle);
// Writes to the host's standard output (":tt").
void write(const char* text, std::size_t size);
void write(const char* text);  // NUL-terminated
// The command line qemu was given (-semihosting-config arg=...,arg=...), words separated by
// spaces; false if there is none or it does not fit.
bool command_line(char* out, std::size_t size);
// Ends the program: qemu exits with `status` (SYS_EXIT_EXTENDED, ADP_Stopped_ApplicationExit).
[[noreturn]] void exit(int status);

}  // namespace ff::hal::baremetal::semihosting

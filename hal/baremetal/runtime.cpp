// The C++ runtime pieces a heap-free, exception-free image still references, each defined here so
// that nothing from libsupc++'s unwinder or picolibc's stdio and signal machinery is linked in:
//  - __cxa_pure_virtual: in the vtables of the abstract hal/ interfaces (libsupc++'s calls
//    std::terminate, which brings in the unwinder);
//  - abort, __assert_func: picolibc's go through its stdio and signal machinery.
// Nothing here stands in for the heap: no allocator, operator new or operator delete is defined or
// referenced (the hal/ interfaces have protected non-virtual destructors, so no class has a
// deleting destructor; Eigen's heap fallback is not instantiated for the firmware's fixed sizes).
// tools/targets/check_heap.py fails an image that has any of them.
#include "ff/hal/baremetal/semihosting.hpp"

namespace sh = ff::hal::baremetal::semihosting;

extern "C" [[noreturn]] void ff_fatal(const char* what) {
  sh::write("fatal: ");
  sh::write(what);
  sh::write("\n");
  sh::exit(121);
}

extern "C" [[noreturn]] void __cxa_pure_virtual() { ff_fatal("pure virtual function called"); }
extern "C" [[noreturn]] void abort() { ff_fatal("abort"); }
extern "C" [[noreturn]] void __assert_func(const char* file, int, const char*, const char* expr) {
  sh::write(file);
  sh::write(": ");
  ff_fatal(expr);
}

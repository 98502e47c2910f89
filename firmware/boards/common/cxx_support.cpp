// The few C++ runtime hooks g++ expects that avr-libc and a bare-metal newlib do not provide.
//
// The firmware has no heap objects, no exceptions and no static destructors; these exist only so
// that classes with pure virtual functions (the Hal interface) link.
#include <stddef.h>

extern "C" void __cxa_pure_virtual() {
    for (;;) {
    }
}

void operator delete(void*) noexcept {}
void operator delete(void*, size_t) noexcept {}

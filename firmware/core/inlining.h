// Inlining the firmware asks for where the Mega's tick cycles depend on it (tools/mega-tick-cycles).
#pragma once

#if defined(__GNUC__)
#define DELTA_FW_NOINLINE __attribute__((noinline))
#define DELTA_FW_ALWAYS_INLINE __attribute__((always_inline))
#else
#define DELTA_FW_NOINLINE
#define DELTA_FW_ALWAYS_INLINE
#endif

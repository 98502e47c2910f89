# CMake toolchain for the ATmega2560 (Arduino Mega 2560) with Debian's gcc-avr 5.4 and avr-libc.
# avr-gcc 5.4 knows C++14 at most and ships no libstdc++: firmware code is C++14 on <stdint.h>.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR avr)
set(CMAKE_C_COMPILER avr-gcc)
set(CMAKE_CXX_COMPILER avr-g++)
set(CMAKE_ASM_COMPILER avr-gcc)
set(CMAKE_OBJCOPY avr-objcopy CACHE FILEPATH "objcopy for the AVR")
set(CMAKE_SIZE avr-size CACHE FILEPATH "size for the AVR")
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(DELTA_AVR_MCU atmega2560 CACHE STRING "avr-gcc -mmcu")
set(DELTA_AVR_F_CPU 16000000 CACHE STRING "CPU clock [Hz]")

set(CMAKE_C_FLAGS_INIT "-mmcu=${DELTA_AVR_MCU} -DF_CPU=${DELTA_AVR_F_CPU}UL -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "-mmcu=${DELTA_AVR_MCU} -DF_CPU=${DELTA_AVR_F_CPU}UL -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(CMAKE_ASM_FLAGS_INIT "-mmcu=${DELTA_AVR_MCU} -DF_CPU=${DELTA_AVR_F_CPU}UL")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-mmcu=${DELTA_AVR_MCU} -Wl,--gc-sections")
set(CMAKE_C_FLAGS_RELEASE "-Os -DNDEBUG" CACHE STRING "Release flags: size first")
set(CMAKE_CXX_FLAGS_RELEASE "-Os -DNDEBUG" CACHE STRING "Release flags: size first")

set(CMAKE_FIND_ROOT_PATH /usr/lib/avr)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)

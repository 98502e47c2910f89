// Pid::update in AVR assembly, beside the portable C it must equal (pid.cpp, Pid::update's
// 16-bit path; tools/mega-pid-equivalence checks the two in simavr).
#include "firmware/core/pid.h"

#if DELTA_PID_ASM
namespace delta {
namespace fw {
// Pid::update in AVR assembly: the 16-bit path above, step for step and bit for bit (the same
// products, shifts, clamps and wrap-around; checked against it in simavr over millions of updates,
// tools/mega-pid-equivalence), the wide path by a jump to updateWide. Why: avr-gcc keeps the
// 32-bit state in 18 saved registers and a stack frame (about 660 cycles a column); here the
// products accumulate straight into the output, four registers are saved, ~500 cycles.
// Registers: Z = this, r12..r15 velocity (read only), r16..r19 input, r20..r23 set point, then
// temporaries; r24..r27 the output being formed, r28:r29 the error e (16 bits), T = |e| > 24.
// The member offsets are checked by static_assert in Pid::configure.
// clang-format off
// o3..o0 += a (u16, aH:aL) × b (s16, bH:bL), z a zero register (bH, aH, aL in r16..r23: MULSU).
#define DELTA_PID_MAC(o0, o1, o2, o3, aL, aH, bL, bH, z) \
    "mul " #aL ", " #bL "\n\t" \
    "add " #o0 ", r0\n\tadc " #o1 ", r1\n\tadc " #o2 ", " #z "\n\tadc " #o3 ", " #z "\n\t" \
    "mul " #aH ", " #bL "\n\t" \
    "add " #o1 ", r0\n\tadc " #o2 ", r1\n\tadc " #o3 ", " #z "\n\t" \
    "mulsu " #bH ", " #aL "\n\t" \
    "sbc " #o3 ", " #z "\n\tadd " #o1 ", r0\n\tadc " #o2 ", r1\n\tadc " #o3 ", " #z "\n\t" \
    "mulsu " #bH ", " #aH "\n\t" \
    "add " #o2 ", r0\n\tadc " #o3 ", r1\n\t" \
    "clr r1\n\t"
// r24..r27 clamped to ±M (M in r16..r19, M ≥ 0); exact for every 32-bit value (the sign of x + M
// is taken from S = N ⊕ V, i.e. with the carry-out).
#define DELTA_PID_CLAMP(tag) \
    "cp r16, r24\n\tcpc r17, r25\n\tcpc r18, r26\n\tcpc r19, r27\n\t" \
    "brge .Lpid_" #tag "_notabove\n\t" \
    "movw r24, r16\n\tmovw r26, r18\n\trjmp .Lpid_" #tag "_done\n" \
    ".Lpid_" #tag "_notabove:\n\t" \
    "add r24, r16\n\tadc r25, r17\n\tadc r26, r18\n\tadc r27, r19\n\t" \
    "brlt .Lpid_" #tag "_below\n\t" \
    "sub r24, r16\n\tsbc r25, r17\n\tsbc r26, r18\n\tsbc r27, r19\n\trjmp .Lpid_" #tag "_done\n" \
    ".Lpid_" #tag "_below:\n\t" \
    "clr r24\n\tclr r25\n\tmovw r26, r24\n\t" \
    "sub r24, r16\n\tsbc r25, r17\n\tsbc r26, r18\n\tsbc r27, r19\n" \
    ".Lpid_" #tag "_done:\n\t"
// a 16-bit value (lo, hi) from a 32-bit one whose upper bytes are b2, b3: clamp16(v, 0x7FFF); t a
// temporary (r16..r31).
#define DELTA_PID_SAT16(lo, hi, b2, b3, t, tag) \
    "mov " #t ", " #hi "\n\tlsl " #t "\n\tsbc " #t ", " #t "\n\t" \
    "cp " #b2 ", " #t "\n\tcpc " #b3 ", " #t "\n\tbrne .Lpid_" #tag "_sat\n\t" \
    "cpi " #lo ", 0\n\tbrne .Lpid_" #tag "_ok\n\tcpi " #hi ", 0x80\n\tbrne .Lpid_" #tag "_ok\n\t" \
    "ldi " #lo ", 1\n\trjmp .Lpid_" #tag "_ok\n" \
    ".Lpid_" #tag "_sat:\n\t" \
    "ldi " #lo ", 0xFF\n\tldi " #hi ", 0x7F\n\tsbrs " #b3 ", 7\n\trjmp .Lpid_" #tag "_ok\n\t" \
    "ldi " #lo ", 0x01\n\tldi " #hi ", 0x80\n" \
    ".Lpid_" #tag "_ok:\n\t"
#define DELTA_PID_LDM "ldd r16, Z+27\n\tldd r17, Z+28\n\tldd r18, Z+29\n\tldd r19, Z+30\n\t" // outMaxQ16_
asm(".section .text._ZN5delta2fw3Pid6updateElll,\"ax\",@progbits\n\t"
    ".global _ZN5delta2fw3Pid6updateElll\n\t"
    ".type _ZN5delta2fw3Pid6updateElll, @function\n"
    "_ZN5delta2fw3Pid6updateElll:\n\t"
    "movw r30, r24\n\t"
    "ld r0, Z\n\t"                       // narrow_
    "tst r0\n\t"
    "brne .Lpid_narrow\n\t"
    "jmp _ZN5delta2fw3Pid10updateWideElll\n"
    ".Lpid_narrow:\n\t"
    "push r16\n\tpush r17\n\tpush r28\n\tpush r29\n\t"
    // e32 = (setpoint >> 8) − input · 16 → r20..r23, errorQ4_
    "movw r24, r16\n\tmovw r26, r18\n\t"
    "lsl r24\n\trol r25\n\trol r26\n\trol r27\n\t"
    "lsl r24\n\trol r25\n\trol r26\n\trol r27\n\t"
    "lsl r24\n\trol r25\n\trol r26\n\trol r27\n\t"
    "lsl r24\n\trol r25\n\trol r26\n\trol r27\n\t"
    "mov r20, r21\n\tmov r21, r22\n\tmov r22, r23\n\tclr r23\n\tsbrc r22, 7\n\tcom r23\n\t"
    "sub r20, r24\n\tsbc r21, r25\n\tsbc r22, r26\n\tsbc r23, r27\n\t"
    "std Z+55, r20\n\tstd Z+56, r21\n\tstd Z+57, r22\n\tstd Z+58, r23\n\t"
    // e = clamp16(e32, 0x7FFF) → r28:r29
    "movw r28, r20\n\t"
    DELTA_PID_SAT16(r28, r29, r22, r23, r24, e)
    // derivative on measurement: d = input − lastInput_, lastInput_ = input, dIn = clamp(d, ±1024) → r16:r17
    "ldd r20, Z+43\n\tldd r21, Z+44\n\tldd r22, Z+45\n\tldd r23, Z+46\n\t"
    "std Z+43, r16\n\tstd Z+44, r17\n\tstd Z+45, r18\n\tstd Z+46, r19\n\t"
    "sub r16, r20\n\tsbc r17, r21\n\tsbc r18, r22\n\tsbc r19, r23\n\t"
    "mov r24, r17\n\tlsl r24\n\tsbc r24, r24\n\t"
    "cp r18, r24\n\tcpc r19, r24\n\tbrne .Lpid_din_sat\n\t"
    "ldi r24, 0x04\n\tcpi r16, 0x01\n\tcpc r17, r24\n\tbrge .Lpid_din_pos\n\t"   // d ≥ 1025
    "ldi r24, 0xFC\n\tcpi r16, 0x00\n\tcpc r17, r24\n\tbrge .Lpid_din_ok\n"      // d ≥ −1024
    ".Lpid_din_neg:\n\t"
    "ldi r16, 0x00\n\tldi r17, 0xFC\n\trjmp .Lpid_din_ok\n"
    ".Lpid_din_sat:\n\t"
    "sbrc r19, 7\n\trjmp .Lpid_din_neg\n"
    ".Lpid_din_pos:\n\t"
    "ldi r16, 0x00\n\tldi r17, 0x04\n"
    ".Lpid_din_ok:\n\t"
    // t32 = dIn · 65536 − dFiltQ16_ → r24..r27 (dFiltQ16_ in r20..r23)
    "ldd r20, Z+47\n\tldd r21, Z+48\n\tldd r22, Z+49\n\tldd r23, Z+50\n\t"
    "clr r24\n\tclr r25\n\tsub r24, r20\n\tsbc r25, r21\n\t"
    "mov r26, r16\n\tsbc r26, r22\n\tmov r27, r17\n\tsbc r27, r23\n\t"
    // dFiltQ16_ += mulAlpha(t32 >> 8, alpha16_)
    "ldd r18, Z+9\n\tldd r19, Z+10\n\t"
    "tst r19\n\tbreq .Lpid_amul\n\t"
    "add r21, r25\n\tadc r22, r26\n\tadc r23, r27\n\trjmp .Lpid_astore\n"   // alpha ≥ 256: t << 8
    ".Lpid_amul:\n\t"                                                       // t · alpha, low 32 bits
    "clr r16\n\tsbrc r27, 7\n\tcom r16\n\tclr r17\n\t"
    "mul r25, r18\n\tadd r20, r0\n\tadc r21, r1\n\tadc r22, r17\n\tadc r23, r17\n\t"
    "mul r26, r18\n\tadd r21, r0\n\tadc r22, r1\n\tadc r23, r17\n\t"
    "mul r27, r18\n\tadd r22, r0\n\tadc r23, r1\n\t"
    "mul r16, r18\n\tadd r23, r0\n\t"
    "clr r1\n"
    ".Lpid_astore:\n\t"
    "std Z+47, r20\n\tstd Z+48, r21\n\tstd Z+49, r22\n\tstd Z+50, r23\n\t"
    // dQ12 = clamp16(dFilt >> 4, 0x7FFF) → r20:r21
    "asr r23\n\tror r22\n\tror r21\n\tror r20\n\t"
    "asr r23\n\tror r22\n\tror r21\n\tror r20\n\t"
    "asr r23\n\tror r22\n\tror r21\n\tror r20\n\t"
    "asr r23\n\tror r22\n\tror r21\n\tror r20\n\t"
    DELTA_PID_SAT16(r20, r21, r22, r23, r24, dq)
    // integral: eI = clamp(e, ±4096) → r18:r19; acc = iFracQ24_ + ki · eI → r24..r27
    "movw r18, r28\n\t"
    "ldi r24, 0x10\n\tcpi r28, 0x01\n\tcpc r29, r24\n\tbrlt .Lpid_ei_lo\n\t"    // e ≥ 4097
    "ldi r18, 0x00\n\tldi r19, 0x10\n\trjmp .Lpid_ei_ok\n"
    ".Lpid_ei_lo:\n\t"
    "ldi r24, 0xF0\n\tcpi r28, 0x00\n\tcpc r29, r24\n\tbrge .Lpid_ei_ok\n\t"    // e ≥ −4096
    "ldi r18, 0x00\n\tldi r19, 0xF0\n"
    ".Lpid_ei_ok:\n\t"
    "ldd r22, Z+15\n\tldd r23, Z+16\n\t"
    "ldd r24, Z+2\n\tclr r25\n\tclr r26\n\tclr r27\n\tclr r16\n\t"
    DELTA_PID_MAC(r24, r25, r26, r27, r22, r23, r18, r19, r16)
    "std Z+2, r24\n\t"                                                      // iFracQ24_ = (uint8_t)acc
    // iTerm = iTermQ16_ + (acc >> 8), clamped to ±outMax, stored; the output starts from it
    "mov r24, r25\n\tmov r25, r26\n\tmov r26, r27\n\tclr r27\n\tsbrc r26, 7\n\tcom r27\n\t"
    "ldd r16, Z+39\n\tadd r24, r16\n\tldd r16, Z+40\n\tadc r25, r16\n\t"
    "ldd r16, Z+41\n\tadc r26, r16\n\tldd r16, Z+42\n\tadc r27, r16\n\t"
    DELTA_PID_LDM
    DELTA_PID_CLAMP(it)
    "std Z+39, r24\n\tstd Z+40, r25\n\tstd Z+41, r26\n\tstd Z+42, r27\n\t"
    // D: dQ12 > dSat16_ → −2 outMax; dQ12 < −dSat16_ → +2 outMax; else − kd · dQ12
    "ldd r22, Z+5\n\tldd r23, Z+6\n\t"
    "cp r22, r20\n\tcpc r23, r21\n\tbrlt .Lpid_d_pos\n\t"
    "neg r23\n\tneg r22\n\tsbc r23, r1\n\t"
    "cp r20, r22\n\tcpc r21, r23\n\tbrlt .Lpid_d_neg\n\t"
    "neg r21\n\tneg r20\n\tsbc r21, r1\n\t"
    "ldd r22, Z+19\n\tldd r23, Z+20\n\tclr r16\n\t"
    DELTA_PID_MAC(r24, r25, r26, r27, r22, r23, r20, r21, r16)
    "rjmp .Lpid_p\n"
    ".Lpid_d_pos:\n\trcall .Lpid_sub2m\n\trjmp .Lpid_p\n"
    ".Lpid_d_neg:\n\trcall .Lpid_add2m\n\trjmp .Lpid_p\n"
    ".Lpid_add2m:\n\t" DELTA_PID_LDM
    "add r24, r16\n\tadc r25, r17\n\tadc r26, r18\n\tadc r27, r19\n\t"
    "add r24, r16\n\tadc r25, r17\n\tadc r26, r18\n\tadc r27, r19\n\tret\n"
    ".Lpid_sub2m:\n\t" DELTA_PID_LDM
    "sub r24, r16\n\tsbc r25, r17\n\tsbc r26, r18\n\tsbc r27, r19\n\t"
    "sub r24, r16\n\tsbc r25, r17\n\tsbc r26, r18\n\tsbc r27, r19\n\tret\n"
    // P: e > pSat16_ → +2 outMax; e < −pSat16_ → −2 outMax; else + kp · e
    ".Lpid_p:\n\t"
    "ldd r22, Z+3\n\tldd r23, Z+4\n\t"
    "cp r22, r28\n\tcpc r23, r29\n\tbrlt .Lpid_p_pos\n\t"
    "neg r23\n\tneg r22\n\tsbc r23, r1\n\t"
    "cp r28, r22\n\tcpc r29, r23\n\tbrlt .Lpid_p_neg\n\t"
    "movw r20, r28\n\t"
    "ldd r22, Z+11\n\tldd r23, Z+12\n\tclr r16\n\t"
    DELTA_PID_MAC(r24, r25, r26, r27, r22, r23, r20, r21, r16)
    "rjmp .Lpid_fflag\n"
    ".Lpid_p_pos:\n\trcall .Lpid_add2m\n\trjmp .Lpid_fflag\n"
    ".Lpid_p_neg:\n\trcall .Lpid_sub2m\n"
    // T = e > 24 || e < −24 (the friction's dead band; e's registers are free after this)
    ".Lpid_fflag:\n\t"
    "clt\n\t"
    "ldi r16, 0x00\n\tcpi r28, 25\n\tcpc r29, r16\n\tbrge .Lpid_fbig\n\t"
    "ldi r16, 0xFF\n\tcpi r28, 0xE8\n\tcpc r29, r16\n\tbrge .Lpid_ff\n"
    ".Lpid_fbig:\n\t"
    "set\n"
    // feed-forward, when velocity ≠ 0 and ffSat16_ ≠ 0: v = clamp16(velocity, 0x7FFF) → r20:r21
    ".Lpid_ff:\n\t"
    "mov r16, r12\n\tor r16, r13\n\tor r16, r14\n\tor r16, r15\n\tbrne .Lpid_ff_v\n\trjmp .Lpid_ff_done\n"
    ".Lpid_ff_v:\n\t"
    "ldd r18, Z+7\n\tldd r19, Z+8\n\tcp r18, r1\n\tcpc r19, r1\n\tbrne .Lpid_ff_on\n\trjmp .Lpid_ff_done\n"
    ".Lpid_ff_on:\n\t"
    "movw r20, r12\n\t"
    DELTA_PID_SAT16(r20, r21, r14, r15, r16, v)
    "cp r18, r20\n\tcpc r19, r21\n\tbrlt .Lpid_ff_pos\n\t"
    "neg r19\n\tneg r18\n\tsbc r19, r1\n\t"
    "cp r20, r18\n\tcpc r21, r19\n\tbrlt .Lpid_ff_neg\n\t"
    // f = ff · v → r16..r19 (mulUS), >> ffShift_ (bits 2, 1, 0), added
    "ldd r22, Z+35\n\tldd r23, Z+36\n\tclr r28\n\t"
    "mul r22, r20\n\tmovw r16, r0\n\t"
    "mulsu r21, r23\n\tmovw r18, r0\n\t"
    "mul r23, r20\n\tadd r17, r0\n\tadc r18, r1\n\tadc r19, r28\n\t"
    "mulsu r21, r22\n\tsbc r19, r28\n\tadd r17, r0\n\tadc r18, r1\n\tadc r19, r28\n\t"
    "clr r1\n\t"
    "ldd r22, Z+1\n\t"
    "sbrs r22, 2\n\trjmp .Lpid_s2\n\t"
    "asr r19\n\tror r18\n\tror r17\n\tror r16\n\t"
    "asr r19\n\tror r18\n\tror r17\n\tror r16\n\t"
    "asr r19\n\tror r18\n\tror r17\n\tror r16\n\t"
    "asr r19\n\tror r18\n\tror r17\n\tror r16\n"
    ".Lpid_s2:\n\t"
    "sbrs r22, 1\n\trjmp .Lpid_s1\n\t"
    "asr r19\n\tror r18\n\tror r17\n\tror r16\n\t"
    "asr r19\n\tror r18\n\tror r17\n\tror r16\n"
    ".Lpid_s1:\n\t"
    "sbrs r22, 0\n\trjmp .Lpid_s0\n\t"
    "asr r19\n\tror r18\n\tror r17\n\tror r16\n"
    ".Lpid_s0:\n\t"
    "add r24, r16\n\tadc r25, r17\n\tadc r26, r18\n\tadc r27, r19\n\t"
    "rjmp .Lpid_ff_done\n"
    ".Lpid_ff_pos:\n\trcall .Lpid_add2m\n\trjmp .Lpid_ff_done\n"
    ".Lpid_ff_neg:\n\trcall .Lpid_sub2m\n"
    ".Lpid_ff_done:\n\t"
    // friction: frictionQ16_ > 0 and |e| > 24 → ± frictionQ16_ in the direction of the output
    "brtc .Lpid_fr_done\n\t"
    "ldd r16, Z+31\n\tldd r17, Z+32\n\tldd r18, Z+33\n\tldd r19, Z+34\n\t"
    "cp r1, r16\n\tcpc r1, r17\n\tcpc r1, r18\n\tcpc r1, r19\n\tbrge .Lpid_fr_done\n\t"
    "cp r1, r24\n\tcpc r1, r25\n\tcpc r1, r26\n\tcpc r1, r27\n\tbrlt .Lpid_fr_pos\n\t"
    "sub r24, r16\n\tsbc r25, r17\n\tsbc r26, r18\n\tsbc r27, r19\n\trjmp .Lpid_fr_done\n"
    ".Lpid_fr_pos:\n\t"
    "add r24, r16\n\tadc r25, r17\n\tadc r26, r18\n\tadc r27, r19\n"
    ".Lpid_fr_done:\n\t"
    // the output clamped to ±outMax, stored; returned rounded to whole duty
    DELTA_PID_LDM
    DELTA_PID_CLAMP(out)
    "std Z+51, r24\n\tstd Z+52, r25\n\tstd Z+53, r26\n\tstd Z+54, r27\n\t"
    "ldi r16, 0x80\n\tadd r25, r16\n\tadc r26, r1\n\tadc r27, r1\n\t"
    "movw r24, r26\n\t"
    "pop r29\n\tpop r28\n\tpop r17\n\tpop r16\n\t"
    "ret\n\t"
    ".size _ZN5delta2fw3Pid6updateElll, .-_ZN5delta2fw3Pid6updateElll\n\t"
    ".text\n");
// clang-format on
} // namespace fw
} // namespace delta
#endif

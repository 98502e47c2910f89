// fixed_ik.cpp with the portable C primitives (DELTA_FIK_C) in its own namespace, for fixed_ik_check.cpp.
#define DELTA_FIK_C
#define delta delta_ref
#include "firmware/core/fixed_ik.cpp"
#undef delta

extern "C" bool refColumnDrop(const void* k, void* s, const int32_t p[3], int32_t* targetQ) {
    return delta_ref::fw::fik::columnDrop(*static_cast<const delta_ref::fw::fik::Column*>(k),
                                          *static_cast<delta_ref::fw::fik::State*>(s), p, *targetQ);
}

# core/kinematics: host IK/FK, reachability, Jacobian, segment check, workspace, batched SIMD solvers.
target_sources(delta_core PRIVATE kinematics.cpp workspace.cpp batch.cpp)
# The batched kernels: vectorised in every build type, sqrt without errno (vectorisable), no FMA
# contraction (bitwise equal to the scalar solvers). ISA selection is at run time (target_clones).
set_source_files_properties(batch.cpp TARGET_DIRECTORY delta_core PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-O3;-fno-math-errno;-ffp-contract=off>")

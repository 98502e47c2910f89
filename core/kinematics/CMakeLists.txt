# core/kinematics: host IK/FK, reachability, Jacobian, segment check, workspace, batched SIMD solvers.
target_sources(delta_core PRIVATE kinematics.cpp workspace.cpp)

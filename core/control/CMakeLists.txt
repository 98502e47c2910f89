# core/control: control models — the firmware-form PID, step-response metrics, relay autotune
# analysis and tuning rules, offline experiments on the plant model (core/plant).
target_sources(delta_core PRIVATE
  pid.h pid.cpp
  step_metrics.h step_metrics.cpp
  autotune.h autotune.cpp
  plant_runs.h plant_runs.cpp
)
target_link_libraries(delta_core PUBLIC delta::plant)

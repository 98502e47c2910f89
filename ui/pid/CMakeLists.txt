# ui/pid: the PID tuning panel (gains, step tests, plots, metrics, autotune) and its backends.
target_sources(delta_ui PRIVATE
  pid_backend.h pid_backend.cpp
  pid_panel.h pid_panel.cpp
  robot_pid_backend.h robot_pid_backend.cpp
)

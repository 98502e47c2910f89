# ui/pid: the PID tuning panel (gains, step tests, plots, metrics, autotune); the tuning it drives
# is device/pid_tuning and device/robot_pid_tuning.
target_sources(delta_ui PRIVATE
  pid_panel.h pid_panel.cpp
)

# core/analysis: judging what the robot did against what it was told — the contour error of a
# measured trace against a program's commanded path.
target_sources(delta_core PRIVATE
  contour_error.h contour_error.cpp
  trace_stream.h trace_stream.cpp
  trace_csv.h trace_csv.cpp
  trace_report.h trace_report.cpp
)

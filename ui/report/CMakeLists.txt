# ui/report: what a job did, after it ran — the contour report of its trace (figures, worst places, error
# along the path).
target_sources(delta_ui PRIVATE
  contour_report_panel.h contour_report_panel.cpp
)

# core/program: programs, G-code parse/generate, sketches, SVG import, travel optimisation, validation, the job check.
target_sources(delta_core PRIVATE
  program.cpp
  gcode_parser.cpp
  gcode_writer.cpp
  job_time.cpp
  job_check.cpp
  cam_lines.cpp
  tool_mapping.cpp
  job_resume_record.cpp
  command_text.cpp
  sketch.cpp
  travel_order.cpp
  generator.cpp
  job_files.cpp
  program_validation.cpp
  svg_import.cpp
)

# core/base: what every core folder uses: number text, atomic file saving, strict JSON reading.
target_sources(delta_core PRIVATE
  number_format.cpp
  atomic_file.cpp
  json_reader.cpp
)

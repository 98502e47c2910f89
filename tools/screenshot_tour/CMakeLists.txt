# deltastudio-screenshots: the docs tool behind tools/screenshots (docs/images). Not installed: it
# is no part of the product, it only drives the studio (ui/studio) through a scripted tour.
add_executable(deltastudio-screenshots main.cpp screenshot_tour.h screenshot_tour.cpp
  ${PROJECT_SOURCE_DIR}/resources/deltastudio.qrc)
set_target_properties(deltastudio-screenshots PROPERTIES AUTORCC ON RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(deltastudio-screenshots PRIVATE delta::ui)
target_compile_definitions(deltastudio-screenshots PRIVATE DELTA_VERSION="${PROJECT_VERSION}")
delta_target_defaults(deltastudio-screenshots)

# Translation template: lupdate collects every tr() string of the window into deltastudio.ts
# (built with the default target; installed to share/deltastudio/translations for translators).
find_package(Qt6 6.4 REQUIRED COMPONENTS LinguistTools)
file(GLOB_RECURSE ts_sources CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/ui/*.cpp ${PROJECT_SOURCE_DIR}/ui/*.h ${PROJECT_SOURCE_DIR}/app/deltastudio_main.cpp)
set(ts_file ${CMAKE_CURRENT_BINARY_DIR}/deltastudio.ts)
add_custom_command(OUTPUT ${ts_file}
  COMMAND Qt6::lupdate -silent -I ${PROJECT_SOURCE_DIR} -no-obsolete -locations relative -source-language en ${ts_sources} -ts ${ts_file}
  DEPENDS ${ts_sources}
  COMMENT "Generating the translation template deltastudio.ts"
  VERBATIM)
add_custom_target(deltastudio_translations ALL DEPENDS ${ts_file})
install(FILES ${ts_file} DESTINATION ${CMAKE_INSTALL_DATADIR}/deltastudio/translations)

# resources/: installed to ${CMAKE_INSTALL_DATADIR}/deltastudio (the default profile is found there by core/profile).
install(DIRECTORY profiles DESTINATION ${CMAKE_INSTALL_DATADIR}/deltastudio)

# The window's desktop entry, icon and translation template (ui/).
if(DELTA_BUILD_GUI)
  install(FILES deltastudio.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
  # The window opens the thesis drawing job on a first start.
  install(DIRECTORY jobs DESTINATION ${CMAKE_INSTALL_DATADIR}/deltastudio)
  install(FILES icons/deltastudio.svg DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps RENAME deltastudio.svg)
  add_subdirectory(translations)
endif()

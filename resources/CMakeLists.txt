# resources/: installed to ${CMAKE_INSTALL_DATADIR}/deltastudio (the default profile is found there by core/profile).
install(DIRECTORY profiles DESTINATION ${CMAKE_INSTALL_DATADIR}/deltastudio)

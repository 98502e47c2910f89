# CPack: `cpack -G DEB` in a build directory makes a .deb of what `cmake --install` puts in place.
set(CPACK_PACKAGE_NAME "deltastudio")
set(CPACK_PACKAGE_VENDOR "DeltaStudio maintainers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_CONTACT "DeltaStudio maintainers <maintainers@users.noreply.github.com>")
set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGING_INSTALL_PREFIX "/usr")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "Path sketching, jogging and PID tuning for a three-column linear delta robot.\n DeltaStudio (the window), deltactl (command line) and deltasim (the simulated robot\n on a pseudo-terminal).")
include(CPack)

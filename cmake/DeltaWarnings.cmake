# Warning and sanitizer flags for the project's own targets (never for third-party code).
add_library(delta_warnings INTERFACE)
add_library(delta::warnings ALIAS delta_warnings)
target_compile_options(delta_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow
                                 -Wnon-virtual-dtor -Woverloaded-virtual>)
if(DELTA_WERROR)
  target_compile_options(delta_warnings INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-Werror>)
  # GCC 12 reports false positives at -O2/-O3 for -Wmaybe-uninitialized inside Eigen's SSE loads
  # (seen in ui/view3d) and for -Wrestrict inside libstdc++'s string concatenation
  # ("literal" + std::string, seen in core/program); they stay warnings, printed, but do not fail
  # the build.
  target_compile_options(delta_warnings INTERFACE
    $<$<CXX_COMPILER_ID:GNU>:-Wno-error=maybe-uninitialized -Wno-error=restrict>)
endif()
if(DELTA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# delta_target_defaults(<target>): warnings for our own code.
function(delta_target_defaults target)
  target_link_libraries(${target} PRIVATE delta::warnings)
endfunction()

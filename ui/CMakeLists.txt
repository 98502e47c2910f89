# ui/: MainWindow and its panels. Arranges and displays; never parses or stores machine state.
# Each subfolder adds its sources to delta_ui with target_sources().
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonColor FiltersCore FiltersSources FiltersGeometry
  RenderingCore RenderingOpenGL2 RenderingAnnotation InteractionStyle IOImage)

file(GLOB ui_subdirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
set(ui_parts)
foreach(sub ${ui_subdirs})
  if(IS_DIRECTORY ${sub} AND EXISTS ${sub}/CMakeLists.txt)
    list(APPEND ui_parts ${sub})
  endif()
endforeach()
if(NOT ui_parts)
  return()
endif()

add_library(delta_ui STATIC)
add_library(delta::ui ALIAS delta_ui)
target_include_directories(delta_ui PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(delta_ui PUBLIC delta::core Qt6::Widgets Qt6::Charts Qt6::Svg
                      PRIVATE ${VTK_LIBRARIES})
if(TARGET delta::device)
  target_link_libraries(delta_ui PUBLIC delta::device)
endif()
delta_target_defaults(delta_ui)
set_target_properties(delta_ui PROPERTIES AUTORCC ON AUTOUIC ON)
# VTK's object factories (OpenGL2 backend) must be registered or nothing renders.
vtk_module_autoinit(TARGETS delta_ui MODULES ${VTK_LIBRARIES})

foreach(sub ${ui_parts})
  add_subdirectory(${sub})
endforeach()

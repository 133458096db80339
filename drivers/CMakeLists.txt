add_library(relia_drivers
  src/tracker_source.cpp
)
target_include_directories(relia_drivers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(relia_drivers PUBLIC relia_model)

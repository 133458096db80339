add_library(relia_model
  src/skeleton.cpp
)
target_include_directories(relia_model PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(relia_model PUBLIC Eigen3::Eigen)

add_library(relia_model
  src/animator.cpp
  src/features.cpp
  src/frame_model.cpp
  src/file_io.cpp
  src/metrics.cpp
  src/network_config.cpp
  src/skeleton.cpp
  src/weights.cpp
)
target_include_directories(relia_model PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(relia_model PUBLIC Eigen3::Eigen PRIVATE ZLIB::ZLIB)
# The shipped default model: found installed, or else in this source tree.
target_compile_definitions(relia_model PRIVATE
  RELIA_INSTALLED_WEIGHTS="${CMAKE_INSTALL_FULL_DATADIR}/relia/models/default.rlw"
  RELIA_SOURCE_WEIGHTS="${CMAKE_CURRENT_SOURCE_DIR}/weights/default.rlw")
install(FILES weights/default.rlw weights/window-baseline.pt DESTINATION ${CMAKE_INSTALL_DATADIR}/relia/models OPTIONAL)

if(Torch_FOUND)
  add_subdirectory(train)
endif()

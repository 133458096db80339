# relia_model: the animator runtime only (the ReliaAvatar network in Eigen,
# its input stage and its weights file).
relia_add_library(relia_model
  src/anchoring.cpp
  src/animator.cpp
  src/features.cpp
  src/frame_model.cpp
  src/transition_blend.cpp
  src/layers/encoder_layer.cpp
  src/layers/gru.cpp
  src/layers/joint_decoder.cpp
  src/layers/layer_norm.cpp
  src/layers/layer_weights.cpp
  src/layers/linear.cpp
  src/layers/sparse_linear.cpp
  src/network_config.cpp
  src/tracker_input.cpp
  src/weights.cpp
)
target_link_libraries(relia_model PUBLIC relia_core PRIVATE ZLIB::ZLIB)
# The shipped default model: found installed, or else in this source tree.
target_compile_definitions(relia_model PRIVATE
  RELIA_INSTALLED_WEIGHTS="${CMAKE_INSTALL_FULL_DATADIR}/relia/models/default.rlw"
  RELIA_SOURCE_WEIGHTS="${CMAKE_CURRENT_SOURCE_DIR}/weights/default.rlw")
install(FILES weights/default.rlw weights/window-baseline.pt DESTINATION ${CMAKE_INSTALL_DATADIR}/relia/models OPTIONAL)

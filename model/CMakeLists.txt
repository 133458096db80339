# relia_model: the animator runtime only (the ReliaAvatar network in Eigen,
# its input stage, its weights file, and the stages after it that reliad and
# the evaluation share: the speed hold and the output-rate prediction).
relia_add_library(relia_model
  src/anchoring.cpp
  src/calibration.cpp
  src/body_stream.cpp
  src/animator.cpp
  src/dropout_bridge.cpp
  src/features.cpp
  src/frame_model.cpp
  src/grounding.cpp
  src/kernels/gemm_avx2.cpp
  src/kernels/gemm_avx512.cpp
  src/kernels/gemm_portable.cpp
  src/kernels/kernels.cpp
  src/transition_blend.cpp
  src/layers/contact_head.cpp
  src/layers/encoder_layer.cpp
  src/layers/gru.cpp
  src/layers/joint_decoder.cpp
  src/layers/layer_norm.cpp
  src/layers/layer_weights.cpp
  src/layers/linear.cpp
  src/layers/sparse_linear.cpp
  src/network_config.cpp
  src/procedural_body.cpp
  src/tracker_input.cpp
  src/two_bone_ik.cpp
  src/weights.cpp
)
target_link_libraries(relia_model PUBLIC relia_core PRIVATE ZLIB::ZLIB)
# One kernel object per instruction set (src/kernels/gemm.hpp); the CPU picks at load time.
# -Wno-psabi: the 16-float panel passed by value between the kernels' own internal functions;
# -Wno-maybe-uninitialized: GCC 12's false positive inside avx512fintrin.h's _mm512_cvtph_ps.
set_source_files_properties(src/kernels/gemm_portable.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=fast;-Wno-psabi")
set_source_files_properties(src/kernels/gemm_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mf16c;-ffp-contract=fast;-Wno-psabi")
set_source_files_properties(src/kernels/gemm_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mfma;-mf16c;-ffp-contract=fast;$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>")
# The shipped models: found installed, or else in this source tree.
target_compile_definitions(relia_model PRIVATE
  RELIA_INSTALLED_MODELS="${CMAKE_INSTALL_FULL_DATADIR}/relia/models"
  RELIA_SOURCE_MODELS="${CMAKE_CURRENT_SOURCE_DIR}/weights")
install(FILES weights/default.rlw weights/default-pelvis.rlw weights/window-baseline.pt
        DESTINATION ${CMAKE_INSTALL_DATADIR}/relia/models OPTIONAL)

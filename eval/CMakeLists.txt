# relia_eval: the pose-error metrics, the reference models, the paper's
# benchmark through the replay driver and the model's input stage, and the report.
relia_add_library(relia_eval
  src/evaluation.cpp
  src/metrics.cpp
  src/placement.cpp
  src/reference_models.cpp
  src/report.cpp
)
target_link_libraries(relia_eval PUBLIC relia_model relia_replay relia_core PRIVATE Threads::Threads)

# Fuzz targets, one per parser. With RELIA_FUZZ=ON and clang they are
# libFuzzer programs (see docs/hardware.md, "Fuzzing"); otherwise each is built
# with a small driver that runs its corpus, and CTest runs that.
# Each entry: TARGET:LIBRARY (the library whose parser it feeds).
set(fuzz_targets
  hydra:relia_protocols wintracker:relia_protocols latus:relia_protocols can_tracker:relia_protocols
  device_recording:relia_protocols
  config:relia_daemon recording:relia_replay weights:relia_model bvh:relia_data npy:relia_data
  joint_map:relia_data npz:relia_data solarxr:relia_outputs slimevr_input:relia_drivers calibration:relia_daemon)
foreach(entry ${fuzz_targets})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 target)
  list(GET parts 1 library)
  if(RELIA_FUZZ)
    add_executable(fuzz_${target} ${target}_fuzz.cpp)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    add_executable(fuzz_${target} ${target}_fuzz.cpp replay_corpus.cpp)
    add_test(NAME fuzz.${target}_corpus COMMAND fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    set_tests_properties(fuzz.${target}_corpus PROPERTIES PASS_REGULAR_EXPRESSION "[1-9][0-9]* inputs ran clean")
  endif()
  target_link_libraries(fuzz_${target} PRIVATE ${library})
endforeach()
target_link_libraries(fuzz_weights PRIVATE ZLIB::ZLIB)
target_link_libraries(fuzz_solarxr PRIVATE relia_solarxr_schema)

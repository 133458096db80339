# Fuzz targets, one per parser. With RELIA_FUZZ=ON and clang they are
# libFuzzer programs (see README, "Fuzzing"); otherwise each is built with a
# small driver that runs its corpus, and CTest runs that.
set(fuzz_targets hydra wintracker latus can_tracker device_recording)
foreach(target ${fuzz_targets})
  if(RELIA_FUZZ)
    add_executable(fuzz_${target} ${target}_fuzz.cpp)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    add_executable(fuzz_${target} ${target}_fuzz.cpp replay_corpus.cpp)
    add_test(NAME fuzz.${target}_corpus COMMAND fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    set_tests_properties(fuzz.${target}_corpus PROPERTIES PASS_REGULAR_EXPRESSION "[1-9][0-9]* inputs ran clean")
  endif()
  target_link_libraries(fuzz_${target} PRIVATE relia_protocols)
endforeach()

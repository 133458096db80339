find_package(GTest REQUIRED)
include(GoogleTest)

# Test-only helpers: synthetic BVH files with a known SMPL pose behind them.
add_library(relia_test_support STATIC support/synthetic_bvh.cpp)
target_include_directories(relia_test_support PUBLIC support)
target_link_libraries(relia_test_support PUBLIC relia_data)

# One folder per source folder.
add_executable(relia_tests
  core/file_io_test.cpp
  core/rotations_test.cpp
  core/skeleton_test.cpp
  core/tracker_frame_test.cpp
  model/anchoring_test.cpp
  model/body_stream_test.cpp
  model/calibration_test.cpp
  model/grounding_test.cpp
  model/procedural_body_test.cpp
  model/animator_test.cpp
  model/dropout_bridge_test.cpp
  model/kernels_test.cpp
  replay/loss_test.cpp
  replay/recording_test.cpp
  replay/replay_source_test.cpp
  data/amass_test.cpp
  data/bvh_test.cpp
  data/dataset_test.cpp
  data/joint_map_test.cpp
  data/retarget_test.cpp
  eval/evaluation_test.cpp
)
target_link_libraries(relia_tests PRIVATE relia_test_support relia_data relia_eval relia_model PkgConfig::LIBZIP GTest::gtest_main)
target_include_directories(relia_tests PRIVATE support)
target_compile_definitions(relia_tests PRIVATE
  RELIA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RELIA_SAMPLE_RECORDING="${PROJECT_SOURCE_DIR}/replay/recordings/bandai-sample.rrec")
gtest_discover_tests(relia_tests DISCOVERY_TIMEOUT 60)

# The hardware drivers without hardware: parsers, the state machine, CAN
# through a socketpair, device recordings.
add_executable(relia_driver_tests
  drivers/device_driver_test.cpp
  drivers/protocols_test.cpp
)
target_link_libraries(relia_driver_tests PRIVATE relia_drivers GTest::gtest_main)
gtest_discover_tests(relia_driver_tests DISCOVERY_TIMEOUT 60)

# The real hidapi and libusb code paths under umockdev (emulated sysfs, udev
# and device nodes). Run through umockdev-wrapper; skipped (77) without it.
pkg_check_modules(UMOCKDEV QUIET IMPORTED_TARGET umockdev-1.0)
find_program(UMOCKDEV_WRAPPER umockdev-wrapper)
if(UMOCKDEV_FOUND AND UMOCKDEV_WRAPPER)
  foreach(suite hid usb)
    add_executable(relia_umockdev_${suite}_tests drivers/umockdev_${suite}_test.cpp)
    target_link_libraries(relia_umockdev_${suite}_tests PRIVATE relia_drivers PkgConfig::UMOCKDEV GTest::gtest)
    target_compile_definitions(relia_umockdev_${suite}_tests PRIVATE RELIA_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
    add_test(NAME umockdev.${suite} COMMAND ${UMOCKDEV_WRAPPER} $<TARGET_FILE:relia_umockdev_${suite}_tests>)
    set_tests_properties(umockdev.${suite} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  endforeach()
  add_test(NAME umockdev.skips_when_not_wrapped COMMAND relia_umockdev_hid_tests)
  set_tests_properties(umockdev.skips_when_not_wrapped PROPERTIES PASS_REGULAR_EXPRESSION "not under umockdev-wrapper: skipped")
  # The relia tool against the same emulated devices.
  set(fixtures ${CMAKE_CURRENT_SOURCE_DIR}/fixtures)
  find_program(UMOCKDEV_RUN umockdev-run REQUIRED)
  add_test(NAME cli.devices_lists_a_hydra
    COMMAND ${UMOCKDEV_RUN} -d ${fixtures}/hydra.umockdev -i /dev/hidraw0=${fixtures}/hydra-hidraw.ioctl -- $<TARGET_FILE:relia> devices)
  set_tests_properties(cli.devices_lists_a_hydra PROPERTIES PASS_REGULAR_EXPRESSION "hydra +/dev/hidraw0 +Razer Hydra +ready")
  add_test(NAME cli.devices_explains_permissions
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/drivers/devices_permission_test.sh ${UMOCKDEV_RUN} ${fixtures} $<TARGET_FILE:relia>)
  set_tests_properties(cli.devices_explains_permissions PROPERTIES SKIP_RETURN_CODE 77
    PASS_REGULAR_EXPRESSION "hydra +/dev/hidraw0 +Razer Hydra +NOT USABLE[^\n]*\n +/dev/hidraw0: permission denied\\. Install Relia's udev rules")
  add_test(NAME cli.record_device_latus
    COMMAND ${UMOCKDEV_RUN} -d ${fixtures}/latus.umockdev -i /dev/bus/usb/001/004=${fixtures}/latus-stream.ioctl
            -- $<TARGET_FILE:relia> record-device latus --seconds 0.3 -o ${CMAKE_CURRENT_BINARY_DIR}/latus.rdev)
  set_tests_properties(cli.record_device_latus PROPERTIES FIXTURES_SETUP latus_rdev
    PASS_REGULAR_EXPRESSION "recorded [1-9][0-9]* messages from the latus")
  add_test(NAME cli.play_device_latus COMMAND relia play-device ${CMAKE_CURRENT_BINARY_DIR}/latus.rdev --fast)
  set_tests_properties(cli.play_device_latus PROPERTIES FIXTURES_REQUIRED latus_rdev
    PASS_REGULAR_EXPRESSION "[1-9][0-9]* frames. valid: head \\(sensor 1\\) 9[0-9]\\.[0-9]% left_hand \\(sensor 2\\) 8[0-9]\\.[0-9]%")
else()
  message(WARNING "umockdev (libumockdev-dev, umockdev) not found: the hidapi/libusb integration tests are not built")
endif()

add_subdirectory(fuzz)

# A user's bug report (a recorded Hydra session) replayed through the driver.
# (No ';' in these expressions: CTest would split them into alternatives.)
add_test(NAME cli.play_device_hydra_bug_report
  COMMAND relia play-device ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/hydra-session.rdev --fast)
set_tests_properties(cli.play_device_hydra_bug_report PROPERTIES
  PASS_REGULAR_EXPRESSION "120 frames. valid: left_hand \\(sensor 0\\) 99\\.2% right_hand \\(sensor 1\\) 95\\.0%.*# Razer Hydra: 0 malformed reports, 1 sequence gaps")
add_test(NAME cli.devices_without_any COMMAND relia devices)
set_tests_properties(cli.devices_without_any PROPERTIES PASS_REGULAR_EXPRESSION "Supported devices:.*hydra.*latus")

# step() allocates nothing: a binary of its own, since it replaces malloc.
add_executable(relia_allocation_tests daemon/allocation_test.cpp)
target_link_libraries(relia_allocation_tests PRIVATE relia_daemon GTest::gtest_main)
target_include_directories(relia_allocation_tests PRIVATE support)
gtest_discover_tests(relia_allocation_tests)

# Benchmarks: built, not run as tests (timings belong in reports, not assertions).
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(relia_bench bench/animator_bench.cpp)
  target_link_libraries(relia_bench PRIVATE relia_model benchmark::benchmark)
  target_include_directories(relia_bench PRIVATE support)
  if(TARGET relia_train)  # libtorch's network beside the Eigen one, in the same run
    target_link_libraries(relia_bench PRIVATE relia_train)
    target_compile_options(relia_bench PRIVATE -Wno-pedantic)
  endif()
endif()
add_executable(relia_latency_bench bench/latency_bench.cpp)
target_link_libraries(relia_latency_bench PRIVATE relia_client)
target_include_directories(relia_latency_bench PRIVATE support)
target_compile_definitions(relia_latency_bench PRIVATE RELIAD_PATH="$<TARGET_FILE:reliad>")
add_dependencies(relia_latency_bench reliad)
add_executable(relia_torture bench/torture_bench.cpp)
target_link_libraries(relia_torture PRIVATE relia_client)
target_include_directories(relia_torture PRIVATE support)
target_compile_definitions(relia_torture PRIVATE RELIAD_PATH="$<TARGET_FILE:reliad>" CHECK_READER_PATH="$<TARGET_FILE:check_reader>")
add_dependencies(relia_torture reliad check_reader)
# A short run of it in CTest, so the command itself cannot rot.
add_test(NAME bench.torture_short COMMAND relia_torture --seconds 2 --readers 2 --cycles 2)
set_tests_properties(bench.torture_short PROPERTIES PASS_REGULAR_EXPRESSION "torture passed" TIMEOUT 120 RUN_SERIAL TRUE)

# The tests that need libtorch: the trainer, and parity of Eigen and torch.
if(TARGET relia_train)
  add_executable(relia_torch_tests train/layer_parity_test.cpp train/parity_test.cpp train/trainer_test.cpp
    train/distributed_test.cpp
    train/augmentation_test.cpp train/initial_weights_test.cpp)
  target_link_libraries(relia_torch_tests PRIVATE relia_train relia_replay GTest::gtest_main)
  target_include_directories(relia_torch_tests PRIVATE support)
  target_compile_options(relia_torch_tests PRIVATE -Wno-pedantic)
  target_compile_definitions(relia_torch_tests PRIVATE
    RELIA_SAMPLE_RECORDING="${PROJECT_SOURCE_DIR}/replay/recordings/bandai-sample.rrec")
  gtest_discover_tests(relia_torch_tests DISCOVERY_TIMEOUT 120)
  # Two ranks as real processes over loopback: a killed rank, a restart that resumes.
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/ddp-data)
  file(COPY ${PROJECT_SOURCE_DIR}/replay/recordings/bandai-sample.rrec DESTINATION ${CMAKE_CURRENT_BINARY_DIR}/ddp-data)
  add_test(NAME cli.train_two_ranks_kill_and_resume
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/train/distributed_cli_test.sh $<TARGET_FILE:relia>
      ${CMAKE_CURRENT_BINARY_DIR}/ddp-data ${CMAKE_CURRENT_BINARY_DIR}/ddp-test)
  set_tests_properties(cli.train_two_ranks_kill_and_resume PROPERTIES
    PASS_REGULAR_EXPRESSION "distributed training: all checks passed" TIMEOUT 300 RUN_SERIAL TRUE)
endif()

# The relia tool as a person runs it: real processes, real files.
set(sample ${PROJECT_SOURCE_DIR}/replay/recordings/bandai-sample.rrec)
add_test(NAME cli.replay_sample_summary
  COMMAND relia replay ${sample} --fast --summary --loss instantaneous:0.5 --seed 7)
set_tests_properties(cli.replay_sample_summary PROPERTIES
  PASS_REGULAR_EXPRESSION "frames replayed. lost: head (4[5-9]|5[0-5])\\.[0-9]% left_hand (4[5-9]|5[0-5])\\.[0-9]%")
# Samples past the distance limit are counted by role and cause, with a warning.
add_test(NAME cli.replay_counts_refused_samples
  COMMAND relia replay ${sample} --fast --summary --animate --max-tracker-distance 1)
set_tests_properties(cli.replay_counts_refused_samples PROPERTIES
  PASS_REGULAR_EXPRESSION "WARNING: the input stage refused [0-9]+ samples \\(head [0-9]+ too far[^)]*\\); they count as lost trackers")
add_test(NAME cli.replay_rejects_bad_loss COMMAND relia replay ${sample} --loss sometimes)
set_tests_properties(cli.replay_rejects_bad_loss PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.replay_rejects_absurd_rate COMMAND relia replay ${sample} --fast --summary --rate 1e-12)
set_tests_properties(cli.replay_rejects_absurd_rate PROPERTIES PASS_REGULAR_EXPRESSION "--rate: Value 1e-12 not in range")
add_test(NAME cli.replay_rejects_missing_file COMMAND relia replay ${CMAKE_CURRENT_BINARY_DIR}/no-such.rrec)
set_tests_properties(cli.replay_rejects_missing_file PROPERTIES WILL_FAIL TRUE)
add_executable(write_fixture support/write_fixture.cpp)
target_link_libraries(write_fixture PRIVATE relia_test_support)
set(fixture_bvh ${CMAKE_CURRENT_BINARY_DIR}/bandai-skeleton.bvh)
add_test(NAME cli.write_fixture COMMAND write_fixture ${fixture_bvh})
set_tests_properties(cli.write_fixture PROPERTIES FIXTURES_SETUP bandai_bvh)
add_test(NAME cli.convert_bvh_builtin_map
  COMMAND relia convert bvh ${fixture_bvh} -o ${CMAKE_CURRENT_BINARY_DIR}/bandai-skeleton.rrec)
set_tests_properties(cli.convert_bvh_builtin_map PROPERTIES FIXTURES_REQUIRED bandai_bvh
  PASS_REGULAR_EXPRESSION "59 frames at 60 Hz.*mean bone error 0\\.0[0-9] deg, 0 of 16 checks failed")
add_test(NAME cli.convert_folders_maps_and_describe
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tools/convert_test.sh $<TARGET_FILE:relia> $<TARGET_FILE:write_fixture>
    ${CMAKE_CURRENT_BINARY_DIR}/convert-test)
set_tests_properties(cli.convert_folders_maps_and_describe PROPERTIES PASS_REGULAR_EXPRESSION "convert: all checks passed")
add_test(NAME cli.replay_converted
  COMMAND relia replay ${CMAKE_CURRENT_BINARY_DIR}/bandai-skeleton.rrec --fast --every 1)
set_tests_properties(cli.replay_converted PROPERTIES DEPENDS cli.convert_bvh_builtin_map
  FIXTURES_REQUIRED bandai_bvh PASS_REGULAR_EXPRESSION "59 frames replayed")

# The daemon: configuration, publisher and loop in-process; reliad as a real
# process with reader processes written in C against the client header.
# The Python reader against a real reliad (python/relia): with numpy, and
# with it hidden (the tuples path); dump_frame is the C reader's view of a
# frame for it to compare with. Debian's python3, which the package targets.
add_executable(dump_frame python/dump_frame.c)
target_link_libraries(dump_frame PRIVATE relia_client)
find_program(RELIA_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(RELIA_PYTHON3)
  foreach(numpy with without)
    add_test(NAME python.reader_${numpy}_numpy
      COMMAND ${RELIA_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/python/reader_test.py --${numpy}-numpy)
    set_tests_properties(python.reader_${numpy}_numpy PROPERTIES RUN_SERIAL TRUE ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;RELIAD=$<TARGET_FILE:reliad>;DUMP_FRAME=$<TARGET_FILE:dump_frame>")
  endforeach()
  # The bench, briefly, so that it keeps working (its figures: docs/measured.md).
  add_test(NAME bench.python_reader_short
    COMMAND ${RELIA_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/bench/python_reader_bench.py 2)
  set_tests_properties(bench.python_reader_short PROPERTIES RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "python reader \\([a-z]+\\): [1-9][0-9]* frames"
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;RELIAD=$<TARGET_FILE:reliad>")
endif()
add_executable(check_reader support/check_reader.c)
target_link_libraries(check_reader PRIVATE relia_client m)
target_compile_options(check_reader PRIVATE -Wall -Wextra -Wpedantic)
# Monado's solarxr driver's own reader of what a SolarXR server sends
# (support/monado_solarxr/README.md), kept as Monado wrote it.
add_library(monado_solarxr_protocol STATIC support/monado_solarxr/protocol.c)
target_include_directories(monado_solarxr_protocol PUBLIC support/monado_solarxr support/monado_solarxr/stubs)
set_target_properties(monado_solarxr_protocol PROPERTIES C_STANDARD 11 COMPILE_OPTIONS "-w;-Werror=implicit-function-declaration")
add_executable(relia_daemon_tests
  tools/watch_screen_test.cpp
  daemon/client_test.cpp
  daemon/config_test.cpp
  daemon/daemon_process_test.cpp
  daemon/publisher_test.cpp
  daemon/tick_loop_test.cpp
  outputs/osc_output_test.cpp
  outputs/solarxr_test.cpp
)
target_link_libraries(relia_daemon_tests PRIVATE relia_daemon relia_eval relia_watch_screen PkgConfig::LIBLO
  relia_solarxr_schema monado_solarxr_protocol GTest::gtest_main)
target_include_directories(relia_daemon_tests PRIVATE support)
target_compile_definitions(relia_daemon_tests PRIVATE
  RELIAD_PATH="$<TARGET_FILE:reliad>"
  CHECK_READER_PATH="$<TARGET_FILE:check_reader>"
  RELIA_PATH="$<TARGET_FILE:relia>"
  RELIA_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/daemon/reliad.example.toml"
  RELIA_USER_SERVICE_CONFIG="${PROJECT_SOURCE_DIR}/systemd/user/reliad-runtime.toml"
  RELIA_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
add_dependencies(relia_daemon_tests reliad relia check_reader)
# Real processes with real-time deadlines: one at a time, so that the other
# suites running beside them (ctest -j2) cannot starve their threads.
gtest_discover_tests(relia_daemon_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)

# The service file as systemd reads it, pointing at the reliad built here.
set(RELIA_RELIAD_PATH "$<TARGET_FILE:reliad>")
set(RELIA_DOC_DIR "${PROJECT_SOURCE_DIR}")
configure_file(${PROJECT_SOURCE_DIR}/systemd/reliad.service.in ${CMAKE_CURRENT_BINARY_DIR}/reliad.service.genex @ONLY)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/unit/reliad.service INPUT ${CMAKE_CURRENT_BINARY_DIR}/reliad.service.genex)
add_test(NAME systemd.verify_unit
  COMMAND sh -c "command -v systemd-analyze >/dev/null || { echo 'systemd-analyze not installed'; exit 77; }; systemd-analyze verify \"$1\"" sh ${CMAKE_CURRENT_BINARY_DIR}/unit/reliad.service)
set_tests_properties(systemd.verify_unit PROPERTIES SKIP_RETURN_CODE 77)
# The user service likewise, read by a user manager's rules (which need a runtime folder of their own).
set(RELIA_RUNTIME_CONFIG "${PROJECT_SOURCE_DIR}/systemd/user/reliad-runtime.toml")
configure_file(${PROJECT_SOURCE_DIR}/systemd/user/reliad.service.in ${CMAKE_CURRENT_BINARY_DIR}/reliad-user.service.genex @ONLY)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/user-unit/reliad.service INPUT ${CMAKE_CURRENT_BINARY_DIR}/reliad-user.service.genex)
add_test(NAME systemd.verify_user_unit
  COMMAND sh -c "command -v systemd-analyze >/dev/null || { echo 'systemd-analyze not installed'; exit 77; }; d=$(mktemp -d); XDG_RUNTIME_DIR=$d systemd-analyze --user verify \"$1\"; s=$?; rm -rf \"$d\"; exit $s" sh ${CMAKE_CURRENT_BINARY_DIR}/user-unit/reliad.service)
set_tests_properties(systemd.verify_user_unit PROPERTIES SKIP_RETURN_CODE 77)
# The unit's exposure as systemd-analyze scores it: at most 2.0 (its scale
# is 0-10; --threshold counts tenths).
add_test(NAME systemd.security_score_at_most_2
  COMMAND sh -c "command -v systemd-analyze >/dev/null || { echo 'systemd-analyze not installed'; exit 77; }; systemd-analyze security --offline=yes --threshold=20 \"$1\" | tail -1" sh ${CMAKE_CURRENT_BINARY_DIR}/unit/reliad.service)
set_tests_properties(systemd.security_score_at_most_2 PROPERTIES SKIP_RETURN_CODE 77
  PASS_REGULAR_EXPRESSION "Overall exposure level for reliad.service: (0\\.[0-9]|1\\.[0-9]|2\\.0) ")
# The user unit's, by a user manager's rules: at most 5.0 (issue 37's goal; it scores 2.2 now).
add_test(NAME systemd.user_security_score_at_most_5
  COMMAND sh -c "command -v systemd-analyze >/dev/null || { echo 'systemd-analyze not installed'; exit 77; }; d=$(mktemp -d); XDG_RUNTIME_DIR=$d systemd-analyze --user security --offline=yes --threshold=50 \"$1\" | tail -1; s=$?; rm -rf \"$d\"; exit $s" sh ${CMAKE_CURRENT_BINARY_DIR}/user-unit/reliad.service)
set_tests_properties(systemd.user_security_score_at_most_5 PROPERTIES SKIP_RETURN_CODE 77
  PASS_REGULAR_EXPRESSION "Overall exposure level for reliad.service: ([0-4]\\.[0-9]|5\\.0) ")
add_test(NAME daemon.reliad_links_only_what_it_runs
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/daemon/reliad_links_test.sh $<TARGET_FILE:reliad>)
set_tests_properties(daemon.reliad_links_only_what_it_runs PROPERTIES SKIP_RETURN_CODE 77
  PASS_REGULAR_EXPRESSION "reliad links only")
# relia_tests links replay, data and eval; relia_torch_tests the trainer.
set(RELIA_DEVICE_FREE_LINKS ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/relia_tests.dir/link.txt)
if(TARGET relia_torch_tests)
  list(APPEND RELIA_DEVICE_FREE_LINKS ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/relia_torch_tests.dir/link.txt)
endif()
add_test(NAME replay.recordings_are_read_without_device_libraries
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/replay/device_free_links_test.sh ${RELIA_DEVICE_FREE_LINKS})
set_tests_properties(replay.recordings_are_read_without_device_libraries PROPERTIES SKIP_RETURN_CODE 77
  PASS_REGULAR_EXPRESSION "none of them links")
add_test(NAME model.kernel_objects_define_only_their_own_functions
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/model/kernel_symbols_test.sh "$<TARGET_OBJECTS:relia_model>"
  COMMAND_EXPAND_LISTS)
set_tests_properties(model.kernel_objects_define_only_their_own_functions PROPERTIES SKIP_RETURN_CODE 77
  PASS_REGULAR_EXPRESSION "define only their own")
add_test(NAME cli.reliad_checks_example_config COMMAND reliad --check --config ${PROJECT_SOURCE_DIR}/daemon/reliad.example.toml)
set_tests_properties(cli.reliad_checks_example_config PROPERTIES PASS_REGULAR_EXPRESSION "configuration is valid")
add_test(NAME install.layout_and_c_consumer
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install-test ${CMAKE_INSTALL_PREFIX})
set_tests_properties(install.layout_and_c_consumer PROPERTIES PASS_REGULAR_EXPRESSION "a C consumer built against it")

# relia eval end to end on a 59-frame recording, with its report.
set(eval_data ${CMAKE_CURRENT_BINARY_DIR}/eval-data)
file(MAKE_DIRECTORY ${eval_data})
add_test(NAME cli.eval_prepare
  COMMAND relia convert bvh ${fixture_bvh} -o ${eval_data}/bandai-skeleton.rrec)
set_tests_properties(cli.eval_prepare PROPERTIES FIXTURES_REQUIRED bandai_bvh FIXTURES_SETUP eval_data)
# An unreadable recording among them is skipped and reported, not fatal.
file(WRITE ${eval_data}/unreadable.rrec "not a recording")
add_test(NAME cli.eval_report
  COMMAND relia eval default --data ${eval_data} --report ${CMAKE_CURRENT_BINARY_DIR}/eval-report)
set_tests_properties(cli.eval_report PROPERTIES FIXTURES_REQUIRED eval_data
  PASS_REGULAR_EXPRESSION "skipping .*unreadable.rrec.*prolonged M=60.*evaluated in [0-9]+ s.*report: .*eval-report/report.md.*skipped 1 unreadable file")

# The source layout of .clang-format holds for every file.
add_test(NAME format.clang_format_clean COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/format_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(format.clang_format_clean PROPERTIES SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "every source file is formatted")

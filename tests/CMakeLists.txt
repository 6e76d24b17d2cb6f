find_package(GTest REQUIRED)
include(GoogleTest)

# Test files whose every test simulates or reconstructs whole sessions through several methods
# (a rig session and small models built in each test's own process): 5 to 60 s each in the
# release build, ten times that under AddressSanitizer. Their tests carry the one label
# unit_asan_slow (gtest_discover_tests takes a single label value): `ctest -L unit` matches it (a
# regular expression), the sanitizer stage's `-LE asan_slow` leaves it out (see asan_slow_tests).
set(asan_slow_files
  fault_injection_test
  pipeline_weight_bias_test
  pipeline_single_board_test
  pipeline_board_only_test
  live_session_test)

# Test programs compile at a lower optimisation than the code they test (the libraries keep the
# configuration's): a test body calls into the libraries and does little arithmetic of its own,
# while its objects were half of each build's compiler time (docs/benchmarks.md, "CI time"). gcc
# -O1 against -O3 takes a sixth less; under the sanitizers clang -O0 against -O1 takes three fifths
# less and the sanitizer tests run about a quarter longer.
if(FORCECAP_SANITIZE)
  set(test_optimization -O0)
elseif(CMAKE_BUILD_TYPE STREQUAL "Release")
  set(test_optimization -O1)
endif()

# one executable per test file, mirroring the source tree: tests/recon/momenta/feet_test.cc -> recon_feet_test
foreach(area recon sim hw app)
  file(GLOB_RECURSE tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cc")
  foreach(src ${tests})
    get_filename_component(stem ${src} NAME_WE)
    set(exe ${area}_${stem})
    add_executable(${exe} ${src})
    target_compile_options(${exe} PRIVATE ${FORCECAP_WARNINGS} ${test_optimization})
    target_link_libraries(${exe} PRIVATE forcecap_sim forcecap_hw GTest::gtest GTest::gtest_main)
    if(area STREQUAL "app")
      target_link_libraries(${exe} PRIVATE forcecap_app)
    endif()
    target_compile_definitions(${exe} PRIVATE
      FORCECAP_SOURCE_DATA_DIR="${FORCECAP_SOURCE_DATA_DIR}"
      FORCECAP_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
      FORCECAP_BINARY="$<TARGET_FILE:forcecap>")
    set(labels unit)
    if(stem MATCHES "regression")
      set(labels regression)
    elseif(stem IN_LIST asan_slow_files)
      set(labels unit_asan_slow)
    endif()
    gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${labels}")
  endforeach()
endforeach()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# Unit tests that simulate or replay long sessions through several methods: each takes over a
# minute under AddressSanitizer on the CI machine (214, 119, 72, 71 and 65 s in the fresh-clone run
# of 20 December 2026, docs/benchmarks.md "CI time"), against 7 s at most in the release build. They
# keep the label unit and add asan_slow; the release stage runs them, the sanitizer stage of
# scripts/test.sh leaves them out (-LE asan_slow). The properties are set after the discovered
# tests are read (a TEST_INCLUDE_FILES entry after every gtest_discover_tests one). ctest ignores
# a name that no longer exists, so scripts.asan_slow_names checks that every one was found.
set(asan_slow_tests
  PipelineTest.MovedModelGivesTheSamePoses
  PipelineTest.StepAllocatesNothing
  PipelineTest.StepAllocatesNothingWithEveryHandSource
  Reference.EverySuiteScenarioBuilds
  ComHorizontalNet.TracksAnUnseenSwayInClosedLoop
  Arms.WiimoteNetClosedLoopOnUnseenMotionAndBaseline)
set(asan_slow_file ${CMAKE_CURRENT_BINARY_DIR}/asan_slow_labels.cmake)
set(asan_slow_text "")
foreach(name ${asan_slow_tests})
  string(APPEND asan_slow_text "set_tests_properties(${name} PROPERTIES LABELS \"unit;asan_slow;asan_slow_named\")\n")
endforeach()
file(WRITE ${asan_slow_file} "${asan_slow_text}")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${asan_slow_file})
list(LENGTH asan_slow_tests asan_slow_count)
add_test(NAME scripts.asan_slow_names COMMAND ${CMAKE_CTEST_COMMAND} -N -L asan_slow_named
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(scripts.asan_slow_names PROPERTIES LABELS scripts
  PASS_REGULAR_EXPRESSION "Total Tests: ${asan_slow_count}\n")

# scripts/check_house.py on fixture trees: fails naming a long function and a long file, passes a clean tree
add_test(NAME scripts.check_house COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_house_test.sh)
set_tests_properties(scripts.check_house PROPERTIES LABELS scripts)

# no ci threshold went up after the ledger's baseline (scripts/check_thresholds.py on this
# checkout's git history), and the script's self-test on a generated repository
add_test(NAME scripts.threshold_ledger
  COMMAND python3 ${FORCECAP_SOURCE_DATA_DIR}/scripts/check_thresholds.py ${FORCECAP_SOURCE_DATA_DIR})
add_test(NAME scripts.check_thresholds COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_thresholds_test.sh)
set_tests_properties(scripts.threshold_ledger scripts.check_thresholds PROPERTIES LABELS scripts)

# cmake --install and find_package(forcecap) from another project
add_test(NAME install.find_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install-check)
set_tests_properties(install.find_package PROPERTIES LABELS install TIMEOUT 600)

# the viewer (forcecap view): its scene builder without a window, always; the window itself
# under Xvfb, only when xvfb-run is found (scripts/install-deps.sh installs it). The window test
# runs the forcecap binary, so it carries the label viewer, not unit: the sanitizer stage's
# -L unit leaves Mesa's software GL out of its leak checks.
add_executable(viewer_scene_test viewer/viewer_scene_test.cc)
target_compile_options(viewer_scene_test PRIVATE ${FORCECAP_WARNINGS})
target_link_libraries(viewer_scene_test PRIVATE forcecap_viewer_scene GTest::gtest GTest::gtest_main)
gtest_discover_tests(viewer_scene_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
# the live view's feed against viewer_data, and fed by a live replay: it simulates and reconstructs
# a session, so it carries unit_asan_slow as the live session's own test does
add_executable(viewer_live_feed_test viewer/live_feed_test.cc)
target_compile_options(viewer_live_feed_test PRIVATE ${FORCECAP_WARNINGS} ${test_optimization})
target_link_libraries(viewer_live_feed_test PRIVATE forcecap_viewer_scene GTest::gtest GTest::gtest_main)
target_compile_definitions(viewer_live_feed_test PRIVATE
  FORCECAP_SOURCE_DATA_DIR="${FORCECAP_SOURCE_DATA_DIR}"
  FORCECAP_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
gtest_discover_tests(viewer_live_feed_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit_asan_slow)
find_program(XVFB_RUN xvfb-run)
if(XVFB_RUN)
  add_executable(viewer_window_test viewer/viewer_window_test.cc)
  target_compile_options(viewer_window_test PRIVATE ${FORCECAP_WARNINGS})
  target_link_libraries(viewer_window_test PRIVATE opencv_core opencv_imgcodecs GTest::gtest GTest::gtest_main)
  target_compile_definitions(viewer_window_test PRIVATE
    FORCECAP_SOURCE_DATA_DIR="${FORCECAP_SOURCE_DATA_DIR}"
    FORCECAP_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    FORCECAP_BINARY="$<TARGET_FILE:forcecap>"
    XVFB_RUN="${XVFB_RUN}")
  add_dependencies(viewer_window_test forcecap)
  gtest_discover_tests(viewer_window_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS viewer RUN_SERIAL TRUE)
  # run_viewer with a feed, in the test's own process: ctest starts it under xvfb-run
  add_executable(viewer_feed_test viewer/viewer_feed_test.cc)
  target_compile_options(viewer_feed_test PRIVATE ${FORCECAP_WARNINGS})
  target_link_libraries(viewer_feed_test PRIVATE forcecap_viewer GTest::gtest GTest::gtest_main)
  target_compile_definitions(viewer_feed_test PRIVATE FORCECAP_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  set_target_properties(viewer_feed_test PROPERTIES CROSSCOMPILING_EMULATOR "${XVFB_RUN};-a")
  gtest_discover_tests(viewer_feed_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS viewer RUN_SERIAL TRUE)
else()
  message(STATUS "xvfb-run not found: the viewer's window test is not registered")
endif()

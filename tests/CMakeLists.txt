find_package(GTest REQUIRED)
include(GoogleTest)

# Test files whose every test simulates and reconstructs whole rig sessions (most with small
# models trained in each test's own process): 2 to 60 s each in the release build, eight to ten
# times that under AddressSanitizer. Their tests carry the one label
# unit_asan_slow (gtest_discover_tests takes a single label value): `ctest -L unit` matches it (a
# regular expression), the sanitizer stage's `-LE asan_slow` leaves it out (see asan_slow_tests).
set(asan_slow_files
  fault_injection_test
  pipeline_weight_bias_test
  pipeline_single_board_test
  pipeline_board_only_test
  live_session_test
  # four motions through the rig with the Move hands, 12 s in all in release, 91 s under the
  # sanitizers (the fresh clone at 56d0ba7). The height prior and bounds still run there, in
  # pipeline_test (paper_ik carries them) and PipelineGap.WeightOnTheFloorIsFlaggedAndTheHeightHeld;
  # what no longer does is a bound engaged by hands overhead or a squat with the arms up
  pipeline_height_test)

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

# The sanitizer build compiles only the test programs its stage runs (scripts/test.sh:
# `ctest -L unit -LE asan_slow`): not the regression tests, the asan_slow files or the viewer's
# window tests, about 120 s of its compiler and linker CPU (docs/benchmarks.md, "CI time").
# -DFORCECAP_SANITIZE_EVERY_TEST=ON builds them too, to run one under the sanitizers by hand.
option(FORCECAP_SANITIZE_EVERY_TEST "sanitizer build: also the tests scripts/test.sh does not run there" OFF)
set(stage_tests_only OFF)
if(FORCECAP_SANITIZE AND NOT FORCECAP_SANITIZE_EVERY_TEST)
  set(stage_tests_only ON)
endif()

# One precompiled header for every test program of the areas (GoogleTest, Eigen, nlohmann/json
# and the standard headers most test files include): each test object otherwise parses them
# again, a fifth to a third of its compile time at the tests' low optimisation (docs/benchmarks.md,
# "CI time"). It is built once, by forcecap_test_pch, with the test programs' exact flags (a PCH
# is valid only for the flags and the compiler it was made with; release and sanitizer builds each
# make their own), and reused by every test object. A file that must define a macro before Eigen
# is first included (pipeline_test.cc: EIGEN_RUNTIME_NO_MALLOC) skips it, and so do the files on
# which gcc 12 with the header reports its false -Warray-bounds in libstdc++'s inlined
# std::string operator+ (a string literal appended to a temporary; without the header the same
# code compiles clean): add a file here when gcc reports that warning from char_traits.h.
set(test_pch_headers <algorithm> <cmath> <cstdio> <filesystem> <fstream> <map> <random> <sstream>
  <string> <vector> <Eigen/Core> <Eigen/Geometry> <gtest/gtest.h> <nlohmann/json.hpp>)
set(test_pch_skip recon/pipeline_test.cc hw/xwiimote_board_test.cc app/camera_test.cc
  app/skeleton_send_test.cc)
function(forcecap_test_flags exe)
  target_compile_options(${exe} PRIVATE ${FORCECAP_WARNINGS} ${test_optimization})
  target_link_libraries(${exe} PRIVATE forcecap_sim GTest::gtest GTest::gtest_main)
  # the OpenCV headers of hw's interface, in every test program and the header alike (a
  # precompiled header is reused only with the flags it was made with)
  target_include_directories(${exe} SYSTEM PRIVATE $<TARGET_PROPERTY:forcecap_hw,INTERFACE_INCLUDE_DIRECTORIES>)
  target_compile_definitions(${exe} PRIVATE
    FORCECAP_SOURCE_DATA_DIR="${FORCECAP_SOURCE_DATA_DIR}"
    FORCECAP_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    FORCECAP_BINARY="$<TARGET_FILE:forcecap>")
endfunction()
set(test_pch_source ${CMAKE_CURRENT_BINARY_DIR}/test_pch.cc)
if(NOT EXISTS ${test_pch_source})
  file(WRITE ${test_pch_source} "// the object of the tests' precompiled header (tests/CMakeLists.txt)\n")
endif()
add_library(forcecap_test_pch OBJECT ${test_pch_source})
forcecap_test_flags(forcecap_test_pch)
target_precompile_headers(forcecap_test_pch PRIVATE ${test_pch_headers})

# One test program per area and label (recon_tests, recon_slow_tests, sim_regression_tests, ...),
# not one per file: each program links the whole library and is listed by gtest_discover_tests
# once, and the ninety per-file programs' links and listings were 105 s of the release build's
# job time and 251 s of the sanitizer build's (ninja's logs of the fresh-clone run at d53a5d7;
# docs/benchmarks.md, "CI time", item 7). ctest still runs
# each test in its own process, under the test's own name and the labels of its file. What keeps
# the files of one program apart:
#   - a test file's helpers are in anonymous namespaces (scripts/check_house.py refuses any other
#     definition at namespace scope in a *_test.cc), so two files' helpers of one name are two
#     functions, never one ODR-merged definition;
#   - the heap counter's replacements of malloc and operator new are compiled once per program
#     (recon/alloc_counter.cc, linked into the recon and sim programs) and the header links only
#     with them;
#   - a file that changes what a shared header compiles to stays a program of its own
#     (solo_test_files: pipeline_test.cc defines EIGEN_RUNTIME_NO_MALLOC before Eigen, which
#     changes Eigen's inline allocation functions; in one program with other files the linker
#     would keep one of the two versions).
set(solo_test_files recon/pipeline_test.cc)
set(alloc_counter_source ${CMAKE_CURRENT_SOURCE_DIR}/recon/alloc_counter.cc)
# With FORCECAP_UNITY_BUILD (scripts/build.sh) the test programs compile as unity sources too, of
# FORCECAP_TEST_UNITY_BATCH test files each: the files of an area include the same headers and
# instantiate the same Eigen and GoogleTest templates, and one source compiles them once
# (docs/benchmarks.md, "CI time", item 8). In one unity source the files' anonymous namespaces
# are one namespace and what a file declares reaches the files after it, so scripts/check_house.py
# refuses a file-local name that two test files of an area, or a test file and a test header,
# declare (it would clash, or silently overload or hide), a using-directive at namespace scope and
# a #define or #pragma in a test file (scripts/check_house.py reads solo_test_files from here). The heap counter (its malloc replacements) and the files that skip the
# precompiled header compile alone. Both CI builds are unity builds, so a test file that misses an
# include an earlier file of its batch has compiles there; the default build (unity off) finds it.
set(FORCECAP_TEST_UNITY_BATCH 8 CACHE STRING "test files per unity source")
set_source_files_properties(${alloc_counter_source} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# A test program names the archives of its area's libraries first on its link line, whole, before
# the test objects: a template or inline function that a test object and a library object both
# instantiate (Eigen's products, std containers) is kept once, from the first object that has it,
# and the test objects compile at a lower optimisation than the libraries; with the libraries
# first, the libraries' own calls keep their optimised copies. Measured in the sanitizer build
# with every recon test in one program: Cascor.LearnsXorFarBetterThanLinear 17.7 s with the test
# objects' -O0 copies, 3.6 s with the libraries first (5.1 s in its own program of before, which
# had its own file's -O0 copies). Only the area's own libraries: hw's would bring OpenCV's shared
# libraries into every recon test's process (0.26 s at each start; both builds link with
# --as-needed, scripts/build.sh, so a library no object calls is not loaded). The app
# programs' forcecap_app objects (an object library, the link's first inputs) come after those
# archives and before the test objects, so they keep their own copies too. A program of
# one solo file keeps the old order: pipeline_test's own Eigen copies, built with
# EIGEN_RUNTIME_NO_MALLOC, must be the ones the libraries call for its malloc check to see them.
set(whole_libraries_recon forcecap_recon forcecap_sim)
set(whole_libraries_sim forcecap_recon forcecap_sim)
set(whole_libraries_hw forcecap_recon forcecap_sim forcecap_hw)
set(whole_libraries_app forcecap_recon forcecap_sim forcecap_hw)
function(forcecap_test_program exe area labels)
  add_executable(${exe} ${ARGN})
  forcecap_test_flags(${exe})
  list(LENGTH ARGN file_count)
  list(GET ARGN 0 first_file)
  file(RELATIVE_PATH first_rel ${CMAKE_CURRENT_SOURCE_DIR} ${first_file})
  if(NOT (file_count EQUAL 1 AND first_rel IN_LIST solo_test_files))
    set(whole "LINKER:--whole-archive")
    foreach(lib ${whole_libraries_${area}})
      list(APPEND whole "$<TARGET_FILE:${lib}>")
    endforeach()
    target_link_options(${exe} PRIVATE ${whole} "LINKER:--no-whole-archive")
  endif()
  foreach(src ${ARGN})
    file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
    if(rel IN_LIST test_pch_skip)
      set_source_files_properties(${src} PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
    endif()
  endforeach()
  target_precompile_headers(${exe} REUSE_FROM forcecap_test_pch)
  # hw only where its code is called: in a recon or sim program its objects were pulled in by a
  # libgtest symbol they also define, and with them OpenCV's 250 shared libraries at every start
  if(area STREQUAL "hw" OR area STREQUAL "app")
    target_link_libraries(${exe} PRIVATE forcecap_hw)
  endif()
  if(area STREQUAL "app")
    target_link_libraries(${exe} PRIVATE forcecap_app)
  endif()
  if(area STREQUAL "recon" OR area STREQUAL "sim")
    target_sources(${exe} PRIVATE ${alloc_counter_source})
  endif()
  if(FORCECAP_UNITY_BUILD)
    set_target_properties(${exe} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${FORCECAP_TEST_UNITY_BATCH})
  endif()
  gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${labels}")
endfunction()
foreach(area recon sim hw app)
  file(GLOB_RECURSE tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cc")
  set(group_unit)
  set(group_unit_asan_slow)
  set(group_regression)
  foreach(src ${tests})
    get_filename_component(stem ${src} NAME_WE)
    file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
    set(labels unit)
    if(stem MATCHES "regression")
      set(labels regression)
    elseif(stem IN_LIST asan_slow_files)
      set(labels unit_asan_slow)
    endif()
    if(stage_tests_only AND NOT labels STREQUAL "unit")
      continue()
    endif()
    if(rel IN_LIST solo_test_files)
      forcecap_test_program(${area}_${stem} ${area} ${labels} ${src})
    else()
      list(APPEND group_${labels} ${src})
    endif()
  endforeach()
  if(group_unit)
    forcecap_test_program(${area}_tests ${area} unit ${group_unit})
  endif()
  if(group_unit_asan_slow)
    forcecap_test_program(${area}_slow_tests ${area} unit_asan_slow ${group_unit_asan_slow})
  endif()
  if(group_regression)
    forcecap_test_program(${area}_regression_tests ${area} regression ${group_regression})
  endif()
endforeach()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# Unit tests that simulate or replay long sessions through several methods: each takes over a
# minute under AddressSanitizer on the CI machine (214, 119, 72, 71 and 65 s in the fresh-clone run
# of 20 December 2026, docs/benchmarks.md "CI time"), against 7 s at most in the release build. They
# keep the label unit and add asan_slow; the release stage runs them, the sanitizer stage of
# scripts/test.sh leaves them out (-LE asan_slow). The properties are set after the discovered
# tests are read (a TEST_INCLUDE_FILES entry after every gtest_discover_tests one). ctest ignores
# a name that no longer exists, so scripts.asan_slow_names checks that every one was found.
# BvhClips.EveryBandai2ClipImportsWithTheMapAloneAndPassesTheCheck (75 s under the sanitizers,
# 126 real clips through the BVH reader and the retargeting) joined them in issue 16: the same
# reader and retargeting run under the sanitizers in bvh_test and bvh_conventions_test on shorter
# clips, and the BVH fuzzer feeds the reader arbitrary bytes.
# BvhClips.AnActiveClipStandsOnTheRigWithItsReferenceSmoothed (session 23) simulates one real clip
# twice, unsmoothed and smoothed; the rig runs under the sanitizers in rig_test on shorter motions.
# BvhClips.AClipWhoseContactsChatterAtItsStepIsRunAgainAtHalfTheStep (session 25) simulates one real
# clip four times (2 ms, 2 and 1 ms, 1 ms); the halving itself runs under the sanitizers in
# rig_step_test on a short stand.
set(asan_slow_tests
  PipelineTest.MovedModelGivesTheSamePoses
  PipelineTest.StepAllocatesNothing
  PipelineTest.StepAllocatesNothingWithEveryHandSource
  Reference.EverySuiteScenarioBuilds
  ComHorizontalNet.TracksAnUnseenSwayInClosedLoop
  Arms.WiimoteNetClosedLoopOnUnseenMotionAndBaseline
  BvhClips.EveryBandai2ClipImportsWithTheMapAloneAndPassesTheCheck
  BvhClips.AnActiveClipStandsOnTheRigWithItsReferenceSmoothed
  BvhClips.AClipWhoseContactsChatterAtItsStepIsRunAgainAtHalfTheStep)
set(asan_slow_file ${CMAKE_CURRENT_BINARY_DIR}/asan_slow_labels.cmake)
set(asan_slow_text "")
foreach(name ${asan_slow_tests})
  string(APPEND asan_slow_text "set_tests_properties(${name} PROPERTIES LABELS \"unit;asan_slow;asan_slow_named\")\n")
endforeach()
file(WRITE ${asan_slow_file} "${asan_slow_text}")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${asan_slow_file})
list(LENGTH asan_slow_tests asan_slow_count)
add_test(NAME scripts.asan_slow_names COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/list_labelled_tests.sh
  ${CMAKE_CTEST_COMMAND} ${CMAKE_CURRENT_BINARY_DIR} asan_slow_named)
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
# a session, so it carries unit_asan_slow as the live session's own test does (and the sanitizer
# build leaves it out with them)
if(NOT stage_tests_only)
  add_executable(viewer_live_feed_test viewer/live_feed_test.cc)
  target_compile_options(viewer_live_feed_test PRIVATE ${FORCECAP_WARNINGS} ${test_optimization})
  target_link_libraries(viewer_live_feed_test PRIVATE forcecap_viewer_scene GTest::gtest GTest::gtest_main)
  target_compile_definitions(viewer_live_feed_test PRIVATE
    FORCECAP_SOURCE_DATA_DIR="${FORCECAP_SOURCE_DATA_DIR}"
    FORCECAP_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  gtest_discover_tests(viewer_live_feed_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit_asan_slow)
endif()
find_program(XVFB_RUN xvfb-run)
if(XVFB_RUN AND NOT stage_tests_only)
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
elseif(NOT XVFB_RUN)
  message(STATUS "xvfb-run not found: the viewer's window test is not registered")
endif()

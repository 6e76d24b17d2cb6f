cmake_minimum_required(VERSION 3.25)
project(forcecap VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(FORCECAP_BUILD_TESTS "build the GoogleTest suite" ON)
option(FORCECAP_BUILD_BENCH "build the Google Benchmark suite" ON)
option(FORCECAP_SANITIZE "build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FORCECAP_FUZZ "build libFuzzer targets (needs clang)" OFF)

include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(mujoco REQUIRED)
find_package(NLopt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio)
find_package(Threads REQUIRED)

# strict warnings on project code only
set(FORCECAP_WARNINGS -Wall -Wextra -Wpedantic -Werror)
if(FORCECAP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FORCECAP_FUZZ)
  if(NOT FORCECAP_SANITIZE OR NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FORCECAP_FUZZ needs clang and FORCECAP_SANITIZE=ON")
  endif()
  # coverage instrumentation for the code the fuzzers fuzz: the fuzz targets and the parsers'
  # sources (forcecap_fuzzed_sources below), not the rest of the libraries nor the test programs.
  # Its counters and comparison hooks run in every instrumented function, in the sanitizer tests
  # too: on the whole libraries they made a recon test under the sanitizers up to twice as slow
  # (docs/benchmarks.md, "CI time", item 10)
  set(FORCECAP_FUZZ_FLAGS -fsanitize=fuzzer-no-link)
endif()

# where models/ and scenarios/ are found when not installed
set(FORCECAP_SOURCE_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
set(FORCECAP_INSTALL_DATA_DIR "${CMAKE_INSTALL_FULL_DATADIR}/forcecap")

# Unity builds of the libraries and the command's objects (scripts/build.sh turns them on for both
# of the CI's builds; the test programs' own, tests/CMakeLists.txt): the files of one library include the same Eigen, MuJoCo and nlohmann/json
# headers and instantiate the same templates, which a unity source of FORCECAP_UNITY_BATCH files
# parses and compiles once (docs/benchmarks.md, "CI time"). Off by default: a change to one file
# recompiles its whole batch. A file whose file-local helpers share a name with another file's
# (two `number` functions in anonymous namespaces would be overloads of each other in one unity
# source) or that opens a namespace with `using namespace` is listed in forcecap_unity_skip and
# compiled alone; a file with its own compile definitions (data_paths.cc) CMake leaves alone. A
# new file's file-local helpers need names no other file of its library uses, or the file joins
# the list: the same name with the same signature fails to compile, with another signature it
# compiles and may call the other file's helper.
option(FORCECAP_UNITY_BUILD "unity builds of the libraries and the test programs (scripts/build.sh turns it on)" OFF)
set(FORCECAP_UNITY_BATCH 8 CACHE STRING "files per unity source")
set(forcecap_unity_skip
  # session_detail's `using namespace`; at, columns_of (c3d_read.cc, training.cc)
  recon/contract/session.cc recon/contract/session_csv.cc recon/contract/session_json.cc
  # check_sequence, fill_input, to_matrix (recon/arms/wiimote.cc)
  recon/momenta/com_horizontal_net.cc
  # json_vector, vector_json (each other's)
  recon/ik/pose_space.cc recon/learn/cascor.cc
  # num (recon/body/humanoid.cc)
  recon/export/bvh_export.cc recon/export/tables.cc
  # kDegToRad, number, read_boards, vec3 (bvh.cc, board_statics.cc, controller.cc)
  sim/scenario.cc
  # kGravity, require (sensor_models.cc)
  sim/rig.cc
  # kDeg, wrap (reference.cc, bvh_decompose.cc)
  sim/reference_solver.cc sim/reference_bvh.cc
  # draw (reference.cc)
  sim/body_variation.cc
  # hours, number (evemu_board.cc, camera_intrinsics.cc); first_time (import_session.cc)
  hw/import_csv.cc hw/live/replay_source.cc
  # with every member of PoseUdpSender defined in the same source, clang's -Wunused-private-field
  # reports its port_, set by the constructor and read nowhere (a header of hw/live left as it is)
  hw/live/pose_stream.cc
  # positive (skeleton_send.cc); seconds_since (evaluate_tables.cc); usable (plot_svg.cc);
  # number (balance.cc)
  app/wiimote_calibrate.cc app/train.cc app/train_suite.cc app/evaluation.cc)
list(TRANSFORM forcecap_unity_skip PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")
set_source_files_properties(${forcecap_unity_skip} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
function(forcecap_unity target)
  if(FORCECAP_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${FORCECAP_UNITY_BATCH})
  endif()
endfunction()

function(forcecap_library name dir)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cc")
  add_library(${name} ${srcs})
  forcecap_unity(${name})
  target_compile_options(${name} PRIVATE ${FORCECAP_WARNINGS})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/forcecap>)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${dir})
  add_library(forcecap::${dir} ALIAS ${name})
endfunction()

forcecap_library(forcecap_recon recon)
target_link_libraries(forcecap_recon PUBLIC Eigen3::Eigen mujoco::mujoco nlohmann_json::nlohmann_json
  PRIVATE NLopt::nlopt)
# only data_paths.cc names the data folders: the other objects do not depend on the checkout's path
set_source_files_properties(recon/contract/data_paths.cc PROPERTIES COMPILE_DEFINITIONS
  "FORCECAP_SOURCE_DATA_DIR=\"${FORCECAP_SOURCE_DATA_DIR}\";FORCECAP_INSTALL_DATA_DIR=\"${FORCECAP_INSTALL_DATA_DIR}\"")

forcecap_library(forcecap_sim sim)
target_link_libraries(forcecap_sim PUBLIC forcecap_recon PRIVATE yaml-cpp)

# evemu recordings of the kernel's balance-board device are read with Debian's libevemu
find_package(PkgConfig REQUIRED)
pkg_check_modules(EVEMU REQUIRED IMPORTED_TARGET evemu)
# live devices: xwiimote (boards: discovery, corners, battery; the Wiimote hand IMU) and libevdev
# (the board's front button)
pkg_check_modules(XWIIMOTE REQUIRED IMPORTED_TARGET libxwiimote)
pkg_check_modules(LIBEVDEV REQUIRED IMPORTED_TARGET libevdev)
forcecap_library(forcecap_hw hw)
# the webcam sphere tracker: images in (cv::Mat), chessboard intrinsics, V4L2 capture
target_link_libraries(forcecap_hw PUBLIC forcecap_recon opencv_core opencv_imgproc opencv_calib3d
  PRIVATE PkgConfig::EVEMU PkgConfig::XWIIMOTE PkgConfig::LIBEVDEV opencv_imgcodecs opencv_videoio
  Threads::Threads)

# The parsers the fuzzers in tests/fuzz feed (each target's parser, its reader and writer, the CSV
# reader that the session, evemu and CSV parsers share, and the skeleton joints' names the
# skeleton stream's columns are read by): with FORCECAP_FUZZ these alone of the libraries'
# sources carry the coverage instrumentation, so the fuzzers are guided by the edges of the code
# they test. Not listed, though a parser calls them: the body model (recon/body/humanoid.cc), the
# board timing a scenario's boards solve for (sim/sensor_models.cc), the clip paths and board
# poses (recon/contract/data_paths.cc, board_geometry.cc); they run under the sanitizers on every
# fuzz input all the same. A source with its own compile options is compiled outside the unity
# sources (CMake leaves such files alone). scripts/check_house.py refuses a listed file that does
# not exist, and a fuzz target that includes a project header whose own .cc is not listed.
set(forcecap_fuzzed_sources
  recon/contract/session.cc recon/contract/session_csv.cc recon/contract/session_json.cc  # session
  recon/contract/csv.cc recon/contract/samples.cc  # the CSV reader, the skeleton joints' names
  recon/export/c3d.cc recon/export/c3d_read.cc                                             # c3d
  sim/bvh.cc sim/scenario.cc                                                               # bvh, scenario
  hw/board_units.cc hw/evdev_frames.cc hw/evemu_board.cc hw/import_csv.cc hw/skeleton_udp.cc)
if(FORCECAP_FUZZ)
  foreach(src ${forcecap_fuzzed_sources})
    if(NOT EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${src}")
      message(FATAL_ERROR "forcecap_fuzzed_sources: no file ${src}")
    endif()
    set_property(SOURCE ${src} APPEND PROPERTY COMPILE_OPTIONS ${FORCECAP_FUZZ_FLAGS})
  endforeach()
endif()

# the subcommands, report and rendering: an object library so that tests/app links the same objects
find_library(OSMESA_LIBRARY OSMesa REQUIRED)
file(GLOB app_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/app/*.cc")
list(REMOVE_ITEM app_srcs "${CMAKE_CURRENT_SOURCE_DIR}/app/main.cc")
add_library(forcecap_app OBJECT ${app_srcs})
forcecap_unity(forcecap_app)
target_compile_options(forcecap_app PRIVATE ${FORCECAP_WARNINGS})
target_link_libraries(forcecap_app PUBLIC forcecap_sim forcecap_hw ${OSMESA_LIBRARY} opencv_core opencv_imgproc
  opencv_imgcodecs opencv_videoio Threads::Threads)
# the viewer (forcecap view): its scene builder, free of any window, and the GLFW window, linked
# into the command and the tests that need them only
find_package(glfw3 REQUIRED)
add_library(forcecap_viewer_scene STATIC app/viewer/viewer_scene.cc app/viewer/live_feed.cc)
target_compile_options(forcecap_viewer_scene PRIVATE ${FORCECAP_WARNINGS})
target_link_libraries(forcecap_viewer_scene PUBLIC forcecap_app)
add_library(forcecap_viewer OBJECT app/viewer/viewer.cc app/viewer/view_cmd.cc)
target_compile_options(forcecap_viewer PRIVATE ${FORCECAP_WARNINGS})
target_link_libraries(forcecap_viewer PUBLIC forcecap_viewer_scene glfw)
add_executable(forcecap app/main.cc)
target_compile_options(forcecap PRIVATE ${FORCECAP_WARNINGS})
target_link_libraries(forcecap PRIVATE forcecap_app forcecap_viewer)

if(FORCECAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FORCECAP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FORCECAP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# install: the command, the libraries, the headers, the data and a CMake package
install(TARGETS forcecap_recon forcecap_sim forcecap_hw EXPORT forcecapTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS forcecap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(dir recon sim hw)
  install(DIRECTORY ${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/forcecap/${dir} FILES_MATCHING PATTERN "*.h")
endforeach()
install(DIRECTORY models scenarios DESTINATION ${CMAKE_INSTALL_DATADIR}/forcecap)
install(EXPORT forcecapTargets NAMESPACE forcecap:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/forcecap)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/forcecapConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/forcecapConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/forcecap)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/forcecapConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/forcecapConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/forcecapConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/forcecap)

# libFuzzer targets: tests/fuzz/<name>_fuzz.cc with a seed corpus in tests/fuzz/corpus/<name>/.
# The coverage that guides a target comes from its own object and from the library sources listed
# in forcecap_fuzzed_sources (CMakeLists.txt): a new target's parser sources join that list.
file(GLOB fuzzers CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cc")
foreach(src ${fuzzers})
  get_filename_component(stem ${src} NAME_WE)
  add_executable(${stem} ${src})
  target_compile_options(${stem} PRIVATE ${FORCECAP_FUZZ_FLAGS})
  target_link_options(${stem} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${stem} PRIVATE forcecap_sim forcecap_hw)
endforeach()

# libFuzzer targets (QUATFEAT_BUILD_FUZZERS, Clang): quatfeat-fuzz-<what>, each with its seed
# corpus in corpus/<target>/ and, where useful, a dictionary <what>.dict. scripts/fuzz.sh
# builds and runs them. The top-level CMakeLists.txt has added the sanitizer flags to every
# target, and quatfeat_fuzz_coverage() the coverage hooks to the readers and flag parsers;
# the fuzz executables get the hooks too and link libFuzzer's main.

# quatfeat_add_fuzzer(<what> SOURCES ... LIBS ... [DEFINITIONS ...])
function(quatfeat_add_fuzzer what)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;DEFINITIONS" ${ARGN})
  set(target quatfeat-fuzz-${what})
  add_executable(${target} ${ARG_SOURCES})
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE quatfeat::quatfeat ${ARG_LIBS})
  target_compile_definitions(${target} PRIVATE ${ARG_DEFINITIONS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  quatfeat_fuzz_coverage(TARGETS ${target})
  quatfeat_add_dev_target(${target})
endfunction()

if(QUATFEAT_HAVE_CERES)
  quatfeat_add_fuzzer(bal SOURCES bal_fuzzer.cpp LIBS quatfeat_bal)
  foreach(scalar double float)
    quatfeat_add_fuzzer(core-${scalar} SOURCES core_fuzzer.cpp LIBS quatfeat::ceres
                        DEFINITIONS QUATFEAT_FUZZ_SCALAR=${scalar})
  endforeach()
else()
  message(STATUS "quatfeat: the BAL and core fuzzers need Ceres: skipped")
endif()
quatfeat_add_fuzzer(vio-config SOURCES vio_config_fuzzer.cpp LIBS quatfeat_vio_config)
quatfeat_add_fuzzer(colmap SOURCES colmap_fuzzer.cpp LIBS quatfeat_colmap)
# Every app's parse(): every entry of the registry (src/apps), so every app the build has.
quatfeat_add_fuzzer(cli-all SOURCES cli_fuzzer.cpp LIBS quatfeat_app_registry)

# quatfeat-fuzzers: every fuzz target and only what they link (scripts/fuzz.sh builds it).
set(_quatfeat_fuzzers quatfeat-fuzz-vio-config quatfeat-fuzz-colmap quatfeat-fuzz-cli-all)
if(QUATFEAT_HAVE_CERES)
  list(APPEND _quatfeat_fuzzers quatfeat-fuzz-bal quatfeat-fuzz-core-double quatfeat-fuzz-core-float)
endif()
add_custom_target(quatfeat-fuzzers DEPENDS ${_quatfeat_fuzzers})

add_library(quatfeat_common STATIC chi_square.cpp cli.cpp output.cpp plot.cpp progress.cpp)
quatfeat_module_includes(quatfeat_common)
target_link_libraries(quatfeat_common PUBLIC quatfeat::quatfeat CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(quatfeat_common PRIVATE
  QUATFEAT_PLOT_SCRIPT_DIR="${PROJECT_SOURCE_DIR}/apps/plots")
quatfeat_add_dev_target(quatfeat_common)
quatfeat_fuzz_coverage(TARGETS quatfeat_common)

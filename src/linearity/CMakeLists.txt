# quatfeat_linearity: the linearity index of Civera et al. (2008) for XYZ, inverse depth and
# the feature quaternion, and the sweep behind quatfeat-linearity (docs/linearity.md).
add_library(quatfeat_linearity STATIC linearity.cpp sweep.cpp linearity_app.cpp)
quatfeat_module_includes(quatfeat_linearity)
target_link_libraries(quatfeat_linearity PUBLIC quatfeat::quatfeat quatfeat_common
  nlohmann_json::nlohmann_json)
quatfeat_add_dev_target(quatfeat_linearity)
quatfeat_fuzz_coverage(SOURCES linearity_app.cpp)

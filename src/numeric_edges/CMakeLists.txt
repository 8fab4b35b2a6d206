# quatfeat_numeric_edges: the measurements behind quatfeat-numeric-edges (docs/numeric_edges.md).
# The Ceres manifold's invariants are measured only when quatfeat::ceres exists.
add_library(quatfeat_numeric_edges STATIC edges.cpp edges_report.cpp numeric_edges_app.cpp)
quatfeat_module_includes(quatfeat_numeric_edges)
target_link_libraries(quatfeat_numeric_edges PUBLIC quatfeat::quatfeat quatfeat_common
  nlohmann_json::nlohmann_json)
if(QUATFEAT_HAVE_CERES)
  target_link_libraries(quatfeat_numeric_edges PRIVATE quatfeat::ceres)
  target_compile_definitions(quatfeat_numeric_edges PRIVATE QUATFEAT_NUMERIC_EDGES_HAVE_CERES=1)
endif()
quatfeat_add_dev_target(quatfeat_numeric_edges)
quatfeat_fuzz_coverage(SOURCES numeric_edges_app.cpp)

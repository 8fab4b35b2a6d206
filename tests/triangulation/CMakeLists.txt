# Tests of src/triangulation and of the two apps. Suites are named Triangulation* and
# InitBound* so that `ctest -R "Triangulation|InitBound"` selects them.
quatfeat_add_test(triangulation_test
  SOURCES lm_test.cpp experiment_test.cpp sweep_test.cpp
  LIBS quatfeat_triangulation)
quatfeat_add_test(init_bound_test SOURCES init_bound_test.cpp LIBS quatfeat_triangulation)

# The apps' command lines, run as subprocesses (bad flags must exit 2 with a clear message).
if(TARGET quatfeat-triangulation AND TARGET quatfeat-init-bound)
  quatfeat_add_test(triangulation_cli_test SOURCES cli_test.cpp LIBS quatfeat_triangulation)
  target_compile_definitions(triangulation_cli_test PRIVATE
    QUATFEAT_TRIANGULATION_APP="$<TARGET_FILE:quatfeat-triangulation>"
    QUATFEAT_INIT_BOUND_APP="$<TARGET_FILE:quatfeat-init-bound>")
  add_dependencies(triangulation_cli_test quatfeat-triangulation quatfeat-init-bound)
endif()

# Core tests: the math of include/quatfeat/*.hpp, typed over float and double.
# Test suites are named Core* so that `ctest -R Core` selects them.
# One executable, so that the files share their units (QUATFEAT_UNITY_TESTS); the README
# example has its own, so that it compiles with its own includes only.
quatfeat_add_test(core_test
  SOURCES jpl_test.cpp so3_test.cpp feature_quaternion_test.cpp transform_test.cpp
          measurement_test.cpp parameterizations_test.cpp initialization_test.cpp
          cheirality_test.cpp)
quatfeat_add_test(core_readme_example_test SOURCES readme_example_test.cpp)

# ceres::Jet through the core (autodiff against the analytic Jacobians). Ceres is linked
# into this executable only: the core itself is Eigen-only.
if(QUATFEAT_HAVE_CERES)
  quatfeat_add_test(core_jet_test SOURCES jet_test.cpp LIBS Ceres::ceres)
endif()

# Tests of src/common (the apps' shared support code).
quatfeat_add_test(common_test SOURCES chi_square_test.cpp cli_test.cpp names_test.cpp LIBS quatfeat_common)

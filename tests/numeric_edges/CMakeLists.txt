# Tests of src/numeric_edges and of quatfeat-numeric-edges. Suites are named NumericEdges*.
quatfeat_add_test(numeric_edges_test SOURCES edges_test.cpp LIBS quatfeat_numeric_edges)

# The app's command line: bad flags exit 2 naming the flag, a tiny run exits 0.
if(TARGET quatfeat-numeric-edges)
  set(expect sh ${PROJECT_SOURCE_DIR}/tests/bundle_adjustment/expect_exit.sh)
  set(app $<TARGET_FILE:quatfeat-numeric-edges>)
  add_test(NAME NumericEdgesApp.ZeroSamples COMMAND ${expect} 2 "--samples" ${app} --samples 0)
  add_test(NAME NumericEdgesApp.NotANumber COMMAND ${expect} 2 "--samples" ${app} --samples x)
  add_test(NAME NumericEdgesApp.UnknownFlag COMMAND ${expect} 2 "--bogus" ${app} --bogus)
  add_test(NAME NumericEdgesApp.TinyRun
           COMMAND ${expect} 0 "Float verdict per operation" ${app} --quiet --samples 3
                   --json ${CMAKE_CURRENT_BINARY_DIR}/tiny.json
                   --markdown ${CMAKE_CURRENT_BINARY_DIR}/tiny.md)
endif()

# Tests of the registry of the apps (src/apps); suites are named AppRegistry*.
# The executables apps/ configured (quatfeat_add_app records them) are the independent list
# the registry is compared with; empty when the apps are not built.
get_property(_quatfeat_app_executables GLOBAL PROPERTY QUATFEAT_APP_EXECUTABLES)
string(REPLACE ";" "," _quatfeat_app_executables_csv "${_quatfeat_app_executables}")
quatfeat_add_test(app_registry_test SOURCES registry_test.cpp LIBS quatfeat_app_registry)
target_compile_definitions(app_registry_test PRIVATE
  QUATFEAT_APP_EXECUTABLES="${_quatfeat_app_executables_csv}"
  QUATFEAT_APPS_BUILT=$<BOOL:${QUATFEAT_BUILD_APPS}>)

# Each executable's main() runs its own app: --help exits 0 with its name in the usage line,
# a bad flag value exits 2 naming the flag.
set(expect sh ${PROJECT_SOURCE_DIR}/tests/bundle_adjustment/expect_exit.sh)
foreach(executable IN LISTS _quatfeat_app_executables)
  add_test(NAME AppRegistry.MainHelp_${executable}
           COMMAND ${expect} 0 "Usage: [^ ]*${executable} " $<TARGET_FILE:${executable}> --help)
  add_test(NAME AppRegistry.MainBadFlag_${executable}
           COMMAND ${expect} 2 "--quiet = maybe" $<TARGET_FILE:${executable}> --quiet=maybe)
endforeach()

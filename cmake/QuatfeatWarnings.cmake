# Warning and sanitizer flags for quatfeat's own tests and apps. They are attached to the
# private target quatfeat_dev_flags and never to the exported targets, so consumers of
# quatfeat::quatfeat get none of them.
add_library(quatfeat_dev_flags INTERFACE)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(quatfeat_dev_flags INTERFACE -Wall -Wextra -Wpedantic)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # GoogleTest's TYPED_TEST_SUITE(Name, Types) leaves its macro's "..." empty, which
    # Clang's -Wpedantic reports at every use (GCC does not).
    target_compile_options(quatfeat_dev_flags INTERFACE -Wno-gnu-zero-variadic-macro-arguments)
  endif()
  if(QUATFEAT_WERROR)
    target_compile_options(quatfeat_dev_flags INTERFACE -Werror)
  endif()
  if(QUATFEAT_SANITIZE)
    # -O1 -g1 (line tables only, after the build type's flags, so they win): reports keep
    # file:line, and GCC's variable tracking at -O2 -g, which took 15 of the 50 minutes of
    # the sanitized build on bundle_adjuster.cpp alone (53 s at -O1 -g1), is skipped.
    target_compile_options(quatfeat_dev_flags INTERFACE -O1 -g1
      -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    target_link_options(quatfeat_dev_flags INTERFACE -fsanitize=address,undefined)
  endif()
endif()

# quatfeat_add_dev_target(<target>): our warning/sanitizer flags and the system include
# treatment of third-party headers.
function(quatfeat_add_dev_target target)
  target_link_libraries(${target} PRIVATE quatfeat_dev_flags)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
endfunction()

# Shared build settings for evlink targets.

# Warnings for evlink's own targets (dependencies are included as system headers).
function(evlink_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                             -Wcast-align -Wunused -Woverloaded-virtual)
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      # GCC 12 reports false "may be used uninitialized" inside Eigen's fixed-size LDLT at -O3.
      target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
    endif()
    if(EVLINK_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
endfunction()

if(EVLINK_SANITIZE)
  add_compile_options(-fsanitize=${EVLINK_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${EVLINK_SANITIZE})
endif()

# One GoogleTest executable per test folder: every *_test.cpp below DIR (except below the
# sub-folders named in EXCLUDE, which have their own executable) is compiled into test_<NAME> and
# its tests are registered with ctest under the label NAME.
function(evlink_add_test_dir name dir)
  cmake_parse_arguments(ARG "" "" "LIBS;EXCLUDE" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS "${dir}/*_test.cpp")
  foreach(sub ${ARG_EXCLUDE})
    list(FILTER srcs EXCLUDE REGEX "/${dir}/${sub}/")
  endforeach()
  if(NOT srcs)
    return()
  endif()
  add_executable(test_${name} ${srcs})
  target_link_libraries(test_${name} PRIVATE ${ARG_LIBS} evlink_testing GTest::gtest_main GTest::gmock)
  evlink_warnings(test_${name})
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${name})
endfunction()

find_package(GTest REQUIRED)
find_package(ZLIB REQUIRED)
include(GoogleTest)

# Shared helpers for tests: seeded generators, access to ../shared/data, gzip reading.
add_library(evlink_testing STATIC testing/shared_data.cpp testing/generators.cpp)
target_include_directories(evlink_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(evlink_testing PUBLIC evlink::core GTest::gtest ZLIB::ZLIB)
target_compile_definitions(evlink_testing PUBLIC
  EVLINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  EVLINK_DEFAULT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
evlink_warnings(evlink_testing)

evlink_add_test_dir(io estimator/io LIBS evlink::core)
evlink_add_test_dir(estimator estimator/estimator LIBS evlink::estimator)
if(TARGET evlink_fileio)
  evlink_add_test_dir(apps apps LIBS evlink_fileio evlink::estimator EXCLUDE testbed)
  if(TARGET test_apps AND HDF5_FOUND)
    # The HDF5 tests build synthetic Metavision files with libhdf5 itself.
    target_link_libraries(test_apps PRIVATE HDF5::HDF5)
    target_compile_definitions(test_apps PRIVATE EVLINK_HAVE_HDF5=1)
  endif()
endif()
if(TARGET evlink_render)
  evlink_add_test_dir(render render LIBS evlink::render)
endif()
if(TARGET evlink_sim)
  evlink_add_test_dir(sim sim LIBS evlink::sim)
endif()
if(TARGET evlink_testbed)
  evlink_add_test_dir(testbed apps/testbed LIBS evlink::testbed)
endif()

# The estimator must build beside a real camera: no OpenCV, yaml-cpp, GL/OSMesa, sim/ or render/.
add_test(NAME estimator_include_hygiene
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}/estimator
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/estimator/include_hygiene.cmake)

# The command line: exit codes and one-line errors (needs the evlink executable).
if(TARGET evlink AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/apps/cli_test.sh)
  add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/cli_test.sh $<TARGET_FILE:evlink>
                            ${PROJECT_SOURCE_DIR})
endif()

# The testbed's command line: run, sweep (shards in parallel processes, resume), merge, floors.
if(TARGET evlink AND TARGET evlink_testbed)
  add_test(NAME sweep_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/sweep_cli_test.sh $<TARGET_FILE:evlink>
                                  ${PROJECT_SOURCE_DIR})
  add_test(NAME sweep_ci COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/sweep_ci_test.sh $<TARGET_FILE:evlink>
                                 ${PROJECT_SOURCE_DIR})
endif()

if(EVLINK_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "EVLINK_BUILD_FUZZ needs clang (CXX=clang++)")
  endif()
  add_subdirectory(fuzz)
endif()

# The hardware-capable library. Depends on the C++ standard library (evlink::core) and Eigen
# (evlink::estimator) only, so that it builds beside a real camera; tests/estimator/include_hygiene
# checks that nothing here includes OpenCV, yaml-cpp, GL/OSMesa, sim/ or render/ headers.

# evlink::core: event types and file formats (std only).
file(GLOB_RECURSE core_srcs CONFIGURE_DEPENDS src/io/*.cpp src/core/*.cpp)
add_library(evlink_core STATIC ${core_srcs})
add_library(evlink::core ALIAS evlink_core)
target_include_directories(evlink_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(evlink_core PUBLIC cxx_std_20)
evlink_warnings(evlink_core)

# evlink::estimator: spatial filter, buffers, trackers, decoder, pipeline (std + Eigen).
file(GLOB_RECURSE est_srcs CONFIGURE_DEPENDS src/estimator/*.cpp)
find_package(Threads REQUIRED)
if(est_srcs)
  add_library(evlink_estimator STATIC ${est_srcs})
  target_link_libraries(evlink_estimator PUBLIC evlink::core Eigen3::Eigen Threads::Threads)
  evlink_warnings(evlink_estimator)
else()  # header-only while the first sources are being written
  add_library(evlink_estimator INTERFACE)
  target_link_libraries(evlink_estimator INTERFACE evlink::core Eigen3::Eigen Threads::Threads)
endif()
add_library(evlink::estimator ALIAS evlink_estimator)

# evlink::sim — scenarios, transmitters, motion, scene, ground truth, sweeps (and, later, the
# emulator). Sources are globbed so that new files in src/ need no edit here.
find_package(yaml-cpp REQUIRED)

file(GLOB sim_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(evlink_sim STATIC ${sim_srcs})
add_library(evlink::sim ALIAS evlink_sim)
target_include_directories(evlink_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(evlink_sim PUBLIC evlink::render evlink::estimator yaml-cpp Eigen3::Eigen)
target_compile_features(evlink_sim PUBLIC cxx_std_20)
evlink_warnings(evlink_sim)

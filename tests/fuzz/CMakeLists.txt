# libFuzzer targets, one per tests/fuzz/*_fuzz.cpp. Built only with clang and EVLINK_BUILD_FUZZ=ON
# (scripts/fuzz configures such a build and runs each target for a given number of seconds).
file(GLOB fuzz_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
foreach(src ${fuzz_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE evlink::core)
  if(TARGET evlink_fileio)
    target_link_libraries(${name} PRIVATE evlink_fileio)
  endif()
endforeach()

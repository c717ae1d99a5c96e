# evlink::render — the light reaching each pixel: closed-form and OSMesa (headless GL) renderers.
# Knows neither events nor estimation nor scenarios (sim/ builds SceneInstants from scenarios).
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

file(GLOB render_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(evlink_render STATIC ${render_srcs})
add_library(evlink::render ALIAS evlink_render)
target_include_directories(evlink_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(evlink_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(evlink_render PUBLIC evlink::core Eigen3::Eigen
                                    PRIVATE PkgConfig::OSMESA ${OpenCV_LIBS})
target_compile_features(evlink_render PUBLIC cxx_std_20)
evlink_warnings(evlink_render)

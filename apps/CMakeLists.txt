find_package(CLI11 REQUIRED)
add_executable(crosshatch main.cpp)
target_link_libraries(crosshatch PRIVATE crosshatch_io crosshatch_npr CLI11::CLI11 crosshatch_flags)

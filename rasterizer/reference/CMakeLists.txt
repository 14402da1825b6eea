# The reference: Embree ray casts that check the rasterizer's visibility (visibility.h).
# Embree and oneTBB are linked PRIVATE: nothing outside sees their types.
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
add_library(crosshatch_reference visibility.cpp)
target_include_directories(crosshatch_reference PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crosshatch_reference PUBLIC crosshatch_rasterizer PRIVATE embree TBB::tbb crosshatch_flags)

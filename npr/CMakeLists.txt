# The filters: header-only shader programs over the core (one file per filter).
add_library(crosshatch_npr INTERFACE)
target_include_directories(crosshatch_npr INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(crosshatch_npr INTERFACE crosshatch_rasterizer)

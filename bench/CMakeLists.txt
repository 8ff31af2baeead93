# Benchmarks: each prints a table and asserts nothing.
add_executable(bench_geometry bench_geometry.cpp)
target_link_libraries(bench_geometry PRIVATE geometry OpenMP::OpenMP_CXX)
target_compile_definitions(bench_geometry PRIVATE MESHRET_SHARED_DATA="${MESHRET_SHARED_DATA}")

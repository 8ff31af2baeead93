# Benchmarks: programs that print tables; they assert nothing and are not tests.
add_executable(bench_autograd bench_autograd.cpp)
target_link_libraries(bench_autograd PRIVATE autograd)

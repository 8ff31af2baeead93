# Short programs for reading the method (README, docs/DESIGN.md). They build with everything else;
# tests/train/CMakeLists.txt runs them.
add_executable(first_loss first_loss.cpp)
target_link_libraries(first_loss PRIVATE meshret)

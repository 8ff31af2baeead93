# ThreadSanitizer's own check (configured only with -DMESHRET_TSAN=ON): the race canary must be
# reported, with the OpenMP runtime's Archer annotations and its own accesses ignored, exactly as
# the suite is run (docs/DEVELOPING.md, "Sanitizers and fuzzing").
find_package(OpenMP REQUIRED)
add_executable(tsan_race_canary race_canary.cpp)
target_link_libraries(tsan_race_canary PRIVATE OpenMP::OpenMP_CXX)
add_test(NAME tsan_race_canary_is_reported COMMAND tsan_race_canary)
set_tests_properties(tsan_race_canary_is_reported PROPERTIES
  ENVIRONMENT "TSAN_OPTIONS=ignore_noninstrumented_modules=1 exitcode=66"
  PASS_REGULAR_EXPRESSION "WARNING: ThreadSanitizer: data race")

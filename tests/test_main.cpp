// The one main() of every test binary.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

// LeakSanitizer (the ASan builds) reads this. assimp 5.2's FBX parser leaks what it has parsed
// when a truncated file makes it throw (test_character_fbx.cpp reads such files on purpose): the
// leak is inside the library, where the project cannot free it. Any other leak is still reported.
extern "C" const char* __lsan_default_suppressions() { return "leak:libassimp.so\n"; }

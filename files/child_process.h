// Running risky work in a child process, so that a crash there does not end this one. For
// parsers of untrusted files inside libraries we do not build or fuzz ourselves (assimp, the
// FBX path): a crash while parsing becomes that file's error instead of ending a whole batch.
#pragma once

#include <functional>
#include <string>

namespace files {

// Runs `work` in a fork()ed child and says how the child ended: "" when `work` returned (or
// threw: an exception is the parent's to see when it runs the work itself), else why not, for
// example "killed by signal 11 (Segmentation fault)" or "exited with status 1" (a sanitizer's
// report ends that way). Nothing comes back from the child: once it is known to end well, run
// the work again here. Also "" when no child can be made (the work then runs uncontained).
std::string crash_in_child(const std::function<void()>& work);

}  // namespace files

#include "files/child_process.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>

namespace files {

std::string crash_in_child(const std::function<void()>& work) {
  const pid_t child = fork();
  if (child < 0) return "";  // no child: the caller runs the work uncontained, as before
  if (child == 0) {
    try {
      work();
    } catch (...) {
    }
    _exit(0);  // not exit(): the parent's atexit handlers and buffers are not the child's to run
  }
  int status = 0;
  while (waitpid(child, &status, 0) < 0)
    if (errno != EINTR) return "";
  if (WIFSIGNALED(status)) {
    const int s = WTERMSIG(status);
    return "killed by signal " + std::to_string(s) + " (" + strsignal(s) + ")";
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0) return "exited with status " + std::to_string(WEXITSTATUS(status));
  return "";
}

}  // namespace files

#include "files/child_process.h"

#include <doctest/doctest.h>

#include <unistd.h>

#include <csignal>
#include <stdexcept>

TEST_CASE("crash_in_child: a crash, an abort or a failing exit is reported; work that returns or throws is not") {
  int here = 0;
  CHECK(files::crash_in_child([&] { here = 1; }) == "");
  CHECK(here == 0);  // the work ran in the child, not here
  CHECK(files::crash_in_child([] { throw std::runtime_error("bad file"); }) == "");
  const std::string aborted = files::crash_in_child([] { std::abort(); });
  CHECK(aborted.find("signal " + std::to_string(SIGABRT)) != std::string::npos);
  CHECK(files::crash_in_child([] { _exit(3); }) == "exited with status 3");
  // A null write: a signal, or under a sanitizer its report and a failing exit.
  const std::string crashed = files::crash_in_child([] {
    volatile int* nowhere = nullptr;
    *nowhere = 1;
  });
  MESSAGE("a null write in the child: " << crashed);
  CHECK((crashed.find("signal") != std::string::npos || crashed.find("exited with status") != std::string::npos));
}

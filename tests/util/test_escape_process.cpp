// Quoting for HTML and gnuplot, and external programs without a shell.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "grainwave/util/escape.hpp"
#include "grainwave/util/process.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

TEST_CASE("html_escape leaves no markup and gnuplot_string cannot be closed from inside", "[unit][safety]") {
  CHECK(html_escape("<b>bold</b> & \"q\" 'a'") == "&lt;b&gt;bold&lt;/b&gt; &amp; &quot;q&quot; &#39;a&#39;");
  CHECK(html_escape("plain text") == "plain text");
  CHECK(gnuplot_string("a'b") == "'a''b'");
  CHECK(gnuplot_string("x\nsystem(\"touch F\")") == "'x system(\"touch F\")'");
  CHECK(gnuplot_string("back\\slash") == "'back\\slash'");
}

TEST_CASE("run_program passes arguments as data, never to a shell", "[unit][safety]") {
  const fs::path dir = fs::temp_directory_path() / ("gw-process-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path marker = dir / "marker";
  // Were this a shell command line, `;touch marker` would create the file.
  const ProgramResult r = run_program({"echo", "x;touch " + marker.string() + ";#", "$(touch " + marker.string() + ")"},
                                      dir, dir / "log");
  CHECK(r.ok());
  CHECK_FALSE(fs::exists(marker));
  std::ifstream log(dir / "log");
  std::string line;
  std::getline(log, line);
  CHECK(line.find("x;touch") == 0);
  // The working directory is the one given.
  CHECK(run_program({"touch", "made-here"}, dir).ok());
  CHECK(fs::exists(dir / "made-here"));
  // A missing program is reported, not thrown.
  const ProgramResult missing = run_program({"grainwave-no-such-program-xyz"});
  CHECK_FALSE(missing.ok());
  CHECK_FALSE(program_available("grainwave-no-such-program-xyz"));
  CHECK(program_available("sh"));
  fs::remove_all(dir);
}

TEST_CASE("spawn_program: the program inherits no descriptor, so a lock held at the fork ends with its close",
          "[unit][safety]") {
  // Another thread writing an HDF5 file holds it open with an flock while a
  // figure's program is started; the copy of that descriptor in the child
  // kept the lock after the writer closed it, and reading the file back
  // then failed (an ensemble's realisations run side by side).
  const std::filesystem::path f =
      std::filesystem::temp_directory_path() / ("gw-lock-" + std::to_string(::getpid()));
  const int fd = ::open(f.c_str(), O_CREAT | O_RDWR, 0644);
  REQUIRE(fd >= 0);
  REQUIRE(::flock(fd, LOCK_EX | LOCK_NB) == 0);
  const int pid = grainwave::spawn_program({"sleep", "2"});
  REQUIRE(pid > 0);
  ::usleep(300000);  // the child has run exec (closing what it inherited)
  ::close(fd);  // the parent's last descriptor of the file: its lock ends here
  const int again = ::open(f.c_str(), O_RDWR);
  REQUIRE(again >= 0);
  CHECK(::flock(again, LOCK_EX | LOCK_NB) == 0);  // while sleep still runs
  ::close(again);
  CHECK(grainwave::wait_program(pid).exit_code == 0);
  std::filesystem::remove(f);
}

// Quoting for HTML and gnuplot, and external programs without a shell.
#include <catch2/catch.hpp>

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

// The command line's conventions: global options before or after the verb,
// an unknown verb named with the list of verbs, --version on the program and
// on every verb, the exit codes in --help, -q silent but for errors, `check`
// showing every stage, and the bash completion and man page listing every verb.
#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "grainwave/util/process.hpp"
#include "grainwave/version.hpp"
#include "support/cli.hpp"

namespace fs = std::filesystem;
using grainwave::test::run_cli;

namespace {

/// The first word of each entry of a section ("Subcommands:", "Options:")
/// of a CLI11 help text; an option entry "-o,--output TEXT" gives -o and --output.
std::vector<std::string> help_section(const std::string& help, const std::string& section) {
  std::vector<std::string> words;
  std::istringstream in(help);
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != ' ') inside = line == section;
    else if (inside && line.size() > 2 && line.rfind("  ", 0) == 0 && line[2] != ' ') {
      std::string first = line.substr(2, line.find(' ', 2) - 2);
      std::istringstream names(first);
      for (std::string n; std::getline(names, n, ',');) words.push_back(n);
    }
  }
  return words;
}

std::vector<std::string> verbs(const fs::path& scratch) {
  const auto r = run_cli("--help", scratch);
  REQUIRE(r.exit_code == 0);
  return help_section(r.out, "Subcommands:");
}

const std::string small_case = "[packing]\nnz = 12\nseed = 1\n[pulse]\nduration_s = 1e-4\n";

}  // namespace

TEST_CASE("cli: --threads and -q are taken before and after the verb", "[unit][cli]") {
  const fs::path dir = grainwave::test::fresh_test_dir("cli-globals");
  std::ofstream(dir / "case.toml") << small_case;
  const std::string c = (dir / "case.toml").string();
  for (const std::string& args : {"--threads 2 check " + c, "check " + c + " --threads 2", "check --threads 2 " + c}) {
    const auto r = run_cli(args, dir);
    INFO(args << "\n" << r.err);
    CHECK(r.exit_code == 0);
    CHECK(r.out.find("case is valid") != std::string::npos);
  }
  for (const std::string& args : {"-q check " + c, "check " + c + " -q", "--quiet --threads 2 check " + c}) {
    const auto r = run_cli(args, dir);
    INFO(args);
    CHECK(r.exit_code == 0);
    CHECK(r.out.empty());
    CHECK(r.err.empty());
  }
  // The check of the value holds wherever the option stands.
  CHECK(run_cli("check " + c + " --threads 0", dir).exit_code == 2);
  CHECK(run_cli("--threads 0 check " + c, dir).exit_code == 2);
  // A real run with the globals after the verb's own options.
  const auto r = run_cli("pack " + c + " -o " + (dir / "out").string() + " --threads 2 -q", dir);
  CHECK(r.exit_code == 0);
  CHECK(r.out.empty());
  CHECK(fs::exists(dir / "out" / "summary.json"));
  fs::remove_all(dir);
}

TEST_CASE("cli: an unknown verb is named with the list of verbs, exit code 2", "[unit][cli]") {
  const fs::path dir = grainwave::test::fresh_test_dir("cli-unknown");
  const auto all = verbs(dir);
  REQUIRE(all.size() >= 9);
  for (const char* args : {"bogus", "--threads 2 bogus", "-q bogus extra"}) {
    const auto r = run_cli(args, dir);
    INFO(args << "\n" << r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find("unknown verb 'bogus'") != std::string::npos);
    for (const auto& v : all) CHECK(r.err.find(v) != std::string::npos);
  }
  const auto none = run_cli("", dir);
  CHECK(none.exit_code == 2);
  CHECK(none.err.find("a verb is required") != std::string::npos);
  const auto option = run_cli("--no-such-option", dir);
  CHECK(option.exit_code == 2);
  CHECK(option.err.find("unknown option --no-such-option") != std::string::npos);
  // A bad value is reported as such, not as a missing verb.
  const auto value = run_cli("--threads abc", dir);
  CHECK(value.exit_code == 2);
  CHECK(value.err.find("verb") == std::string::npos);
  CHECK(value.err.find("abc") != std::string::npos);
  // A known verb with a bad option is not an unknown verb.
  const auto bad = run_cli("check --no-such-option x.toml", dir);
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("unknown verb") == std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("cli: --version on the program and on every verb prints the name and version.hpp's version", "[unit][cli]") {
  const fs::path dir = grainwave::test::fresh_test_dir("cli-version");
  const std::string expected = "grainwave " + std::string(grainwave::version) + "\n";
  CHECK(run_cli("--version", dir).out == expected);
  for (const auto& v : verbs(dir)) {
    const auto r = run_cli(v + " --version", dir);
    INFO(v);
    CHECK(r.exit_code == 0);
    CHECK(r.out == expected);
  }
  fs::remove_all(dir);
}

TEST_CASE("cli: --help of the program and of every verb lists the exit codes and the global options", "[unit][cli]") {
  const fs::path dir = grainwave::test::fresh_test_dir("cli-help");
  std::vector<std::string> args{""};
  for (const auto& v : verbs(dir)) args.push_back(v + " ");
  for (const auto& a : args) {
    const auto r = run_cli(a + "--help", dir);
    INFO(a);
    CHECK(r.exit_code == 0);
    CHECK(r.out.find("Exit codes: 0 success; 1 a run failed") != std::string::npos);
    CHECK(r.out.find("2 bad input") != std::string::npos);
    const auto opts = help_section(r.out, "Options:");
    for (const char* o : {"--threads", "-q", "--quiet", "--version"})
      CHECK(std::find(opts.begin(), opts.end(), o) != opts.end());
  }
  fs::remove_all(dir);
}

TEST_CASE("cli: -q prints nothing on an ensemble run, but errors still show", "[physics][cli]") {
  const fs::path dir = grainwave::test::fresh_test_dir("cli-quiet");
  std::ofstream(dir / "case.toml") << "[packing]\nnz = 12\nseeds = [1, 2]\n[pulse]\nduration_s = 1e-4\n";
  const auto r = run_cli("run " + (dir / "case.toml").string() + " -o " + (dir / "out").string() + " -q", dir);
  CHECK(r.exit_code == 0);
  CHECK(r.out.empty());
  CHECK(r.err.empty());
  CHECK(fs::exists(dir / "out" / "seed-2" / "summary.json"));
  CHECK(fs::exists(dir / "out" / "report.md"));
  std::ofstream(dir / "bad.toml") << "[packing]\nnz = 0\n";
  const auto bad = run_cli("-q pack " + (dir / "bad.toml").string() + " -o " + (dir / "bad").string(), dir);
  CHECK(bad.exit_code == 2);
  CHECK(bad.out.empty());
  CHECK(bad.err.find("nz") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "bad"));
  fs::remove_all(dir);
}

TEST_CASE("cli: check prints every stage the case asks for and the resource estimates", "[unit][cli]") {
  const fs::path dir = grainwave::test::fresh_test_dir("cli-check");
  std::ofstream(dir / "case.toml")
      << "[packing]\nnz = 12\nseed = 1\n[pulse]\nsource = \"tone\"\ntone_frequency_hz = 12345\nduration_s = 2.5e-4\n"
         "[analysis]\nlayer = 7\nwindow = \"none\"\n[modes]\nspectrum = \"full\"\nnev = 6\ntarget_khz = 15\n";
  const auto r = run_cli("check " + (dir / "case.toml").string(), dir);
  REQUIRE(r.exit_code == 0);
  for (const char* s : {"packing   FCC 4 x 4 x 12", "contact", "relax", "pulse     P tone burst f = 12345 Hz",
                        "T = 0.00025 s", "analysis  sigma_zz of layer 7, none window", "modes     full spectrum",
                        "window of 6 modes near 15000 Hz", "estimates", "case is valid"}) {
    INFO(s << "\n" << r.out);
    CHECK(r.out.find(s) != std::string::npos);
  }
  fs::remove_all(dir);
}

TEST_CASE("cli: the bash completion offers every verb of --help and every option of each verb", "[unit][cli]") {
  const fs::path dir = grainwave::test::fresh_test_dir("cli-completion");
  const fs::path script = fs::path(GRAINWAVE_SOURCE_DIR) / "share/bash-completion/completions/grainwave";
  REQUIRE(fs::exists(script));
  // COMPREPLY for the words typed so far (the last one being completed).
  auto complete = [&](const std::string& words) {
    std::ofstream(dir / "complete.sh") << "source " << script.string() << "\nCOMP_WORDS=(" << GRAINWAVE_CLI << " "
                                       << words << ")\nCOMP_CWORD=$((${#COMP_WORDS[@]} - 1))\n_grainwave\n"
                                       << "printf '%s\\n' \"${COMPREPLY[@]}\"\n";
    fs::remove(dir / "reply");
    REQUIRE(grainwave::run_program({"bash", (dir / "complete.sh").string()}, {}, dir / "reply").ok());
    std::set<std::string> reply;
    std::ifstream in(dir / "reply");
    for (std::string w; in >> w;) reply.insert(w);
    return reply;
  };
  const auto all = verbs(dir);
  CHECK(complete("''") == std::set<std::string>(all.begin(), all.end()));
  CHECK(complete("--threads 2 ''") == std::set<std::string>(all.begin(), all.end()));
  CHECK(complete("ru") == std::set<std::string>{"run"});
  for (const auto& v : all) {
    const auto help = run_cli(v + " --help", dir);
    const auto offered = complete(v + " -");
    for (const auto& o : help_section(help.out, "Options:")) {
      INFO(v << " " << o);
      CHECK(offered.count(o) == 1);
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("cli: the man page (help2man) lists every verb and the exit codes", "[unit][cli]") {
  const std::string page = GRAINWAVE_MAN_PAGE;
  if (page.empty()) {
    WARN("help2man was not found when the build was configured: no man page to check");
    return;
  }
  const fs::path dir = grainwave::test::fresh_test_dir("cli-man");
  REQUIRE(fs::exists(page));
  const std::string text = grainwave::test::read_text(page);
  CHECK(text.find(".TH GRAINWAVE \"1\"") != std::string::npos);
  CHECK(text.find(grainwave::version) != std::string::npos);
  for (const auto& v : verbs(dir)) {
    INFO(v);
    // roff writes a hyphen of the help text as "\-" (export-lammps -> export\-lammps)
    std::string roff;
    for (char ch : v) roff += ch == '-' ? std::string("\\-") : std::string(1, ch);
    CHECK(text.find(roff) != std::string::npos);
  }
  CHECK(text.find("Exit codes") != std::string::npos);
  fs::remove_all(dir);
}

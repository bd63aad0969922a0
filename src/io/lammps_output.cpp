// Reading LAMMPS's output of a handed-over pulse (io/lammps_output.hpp).
#include "grainwave/io/lammps_output.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "grainwave/util/errors.hpp"

namespace grainwave {

namespace {

[[noreturn]] void refuse(const std::string& path, long line, const std::string& what) {
  throw InputError("LAMMPS output " + path + (line > 0 ? ":" + std::to_string(line) : "") + ": " + what);
}

/// The lines of a text file (no shell, no size beyond what the run wrote);
/// refused when it is missing, unreadable or does not end with an end of line.
class Lines {
 public:
  explicit Lines(const std::string& path) : path_(path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
      refuse(path, 0, "not found (run the deck in its directory first: mpirun -np N lmp -in in.pulse)");
    in_.open(path, std::ios::binary);
    if (!in_) refuse(path, 0, "cannot be read");
    in_.seekg(0, std::ios::end);
    const auto size = in_.tellg();
    if (size > 0) {
      in_.seekg(-1, std::ios::end);
      char last = 0;
      in_.get(last);
      if (last != '\n') ends_cut_ = true;
    }
    in_.seekg(0);
  }
  /// The next line that is not a '#' comment; false at the end of the file.
  bool next(std::string& s) {
    while (std::getline(in_, s)) {
      ++line_;
      if (!s.empty() && s[0] == '#') continue;
      if (in_.eof() && ends_cut_)
        refuse(path_, line_, "the file ends inside this line (no final end of line): the output is cut short");
      return true;
    }
    if (in_.bad()) refuse(path_, line_, "read error");
    return false;
  }
  long line() const { return line_; }

 private:
  std::string path_;
  std::ifstream in_;
  long line_ = 0;
  bool ends_cut_ = false;
};

/// Exactly `n` finite numbers separated by blanks, or refuse.
void numbers(const std::string& path, long line, const std::string& s, int n, double* out) {
  const char* p = s.c_str();
  for (int k = 0; k < n; ++k) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(p, &end);
    if (end == p)
      refuse(path, line, "expected " + std::to_string(n) + " numbers, found " + std::to_string(k) + " in '" + s + "'");
    if (!std::isfinite(v) || errno == ERANGE) refuse(path, line, "a value is not a finite number in '" + s + "'");
    if (*end != '\0' && *end != ' ' && *end != '\t' && *end != '\r')
      refuse(path, line, "'" + s + "' holds something that is not a number");
    out[k] = v;
    p = end;
  }
  while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
  if (*p != '\0') refuse(path, line, "more than " + std::to_string(n) + " numbers in '" + s + "'");
}

long whole(const std::string& path, long line, double v, const char* what) {
  if (!(v >= 0 && v <= 9e15 && v == std::floor(v)))
    refuse(path, line, std::string(what) + " " + std::to_string(v) + " is not a whole number >= 0");
  return long(v);
}

}  // namespace

LammpsLayerFrames read_lammps_layers(const std::string& path, int n_layers, long frames) {
  LammpsLayerFrames r;
  r.n_layers = n_layers;
  Lines in(path);
  std::string s;
  double head[3], row[1 + LammpsLayerFrames::columns];
  while (in.next(s)) {
    const long hl = in.line();
    if (long(r.step.size()) == frames)
      refuse(path, hl, "more frames than the deck's " + std::to_string(frames - 1) + " steps (another deck's output?)");
    numbers(path, hl, s, 3, head);
    const long step = whole(path, hl, head[0], "time step");
    if (step != long(r.step.size()))
      refuse(path, hl, "time step " + std::to_string(step) + " where step " + std::to_string(r.step.size()) +
                           " was expected (the deck writes every step from 0)");
    if (whole(path, hl, head[1], "chunk count") != n_layers)
      refuse(path, hl, "the frame has " + std::to_string(long(head[1])) + " chunks; the packing has " +
                           std::to_string(n_layers) + " layers");
    const long total = whole(path, hl, head[2], "total count");
    double sum = 0.0;
    r.step.push_back(step);
    r.line.push_back(int(hl));
    for (int l = 0; l < n_layers; ++l) {
      if (!in.next(s))
        refuse(path, in.line(), "the file ends inside the frame of step " + std::to_string(step) + " (row " +
                                    std::to_string(l + 1) + " of " + std::to_string(n_layers) + " missing): cut short");
      numbers(path, in.line(), s, 1 + LammpsLayerFrames::columns, row);
      if (row[0] != double(l + 1))
        refuse(path, in.line(), "chunk " + std::to_string(row[0]) + " where chunk " + std::to_string(l + 1) +
                                    " was expected");
      sum += row[1];
      r.values.insert(r.values.end(), row + 1, row + 1 + LammpsLayerFrames::columns);
    }
    if (sum != double(total))
      refuse(path, hl, "the chunk counts sum to " + std::to_string(std::llround(sum)) + ", the frame says " +
                           std::to_string(total));
  }
  if (long(r.step.size()) < frames)
    refuse(path, in.line(), "the file ends after " + std::to_string(r.step.size()) + " frames; the deck writes " +
                                std::to_string(frames) + " (steps 0.." + std::to_string(frames - 1) +
                                "): the run stopped early or the output is cut short");
  return r;
}

LammpsEnergyFrames read_lammps_energy(const std::string& path, long frames) {
  LammpsEnergyFrames r;
  Lines in(path);
  std::string s;
  double v[4];
  while (in.next(s)) {
    const long ln = in.line();
    if (long(r.step.size()) == frames)
      refuse(path, ln, "more lines than the deck's " + std::to_string(frames - 1) + " steps (another deck's output?)");
    numbers(path, ln, s, 4, v);
    const long step = whole(path, ln, v[0], "time step");
    if (step != long(r.step.size()))
      refuse(path, ln, "time step " + std::to_string(step) + " where step " + std::to_string(r.step.size()) +
                           " was expected (the deck writes every step from 0)");
    whole(path, ln, v[3], "contact count");
    r.step.push_back(step);
    r.line.push_back(int(ln));
    r.translation.push_back(v[1]);
    r.rotation.push_back(v[2]);
    r.contacts2.push_back(v[3]);
  }
  if (long(r.step.size()) < frames)
    refuse(path, in.line(), "the file ends after " + std::to_string(r.step.size()) + " lines; the deck writes " +
                                std::to_string(frames) + " (steps 0.." + std::to_string(frames - 1) +
                                "): the run stopped early or the output is cut short");
  return r;
}

}  // namespace grainwave

// The LAMMPS deck of a handed-over pulse (io/lammps_deck.hpp): numbers that
// LAMMPS reads back bit for bit, the pair style of each law, refusals.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "grainwave/io/lammps_deck.hpp"

using namespace grainwave;

namespace {

LammpsDeck sample_deck() {
  LammpsDeck d;
  d.kn = 1e5;
  d.dt = 4.0668411797547416e-07;
  d.steps = 494;
  d.skin = 5e-5;
  d.n_layers = 52;
  d.z_layer0 = 0.0;
  d.layer_spacing = 0.0014135064555919083;
  d.source_layer = 1;
  d.vz = 0.01;
  return d;
}

/// The words after `key` on the deck's line that starts with it.
std::string value_of(const std::string& deck, const std::string& key) {
  std::istringstream in(deck);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + " ", 0) == 0) return line.substr(key.size() + 1);
  return "";
}

}  // namespace

TEST_CASE("LAMMPS deck: time step, skin and layer spacing read back bit for bit", "[lammps][io]") {
  const LammpsDeck d = sample_deck();
  const std::string deck = lammps_pulse_deck(d);
  CHECK(std::strtod(value_of(deck, "timestep").c_str(), nullptr) == d.dt);
  CHECK(std::strtod(value_of(deck, "neighbor").c_str(), nullptr) == d.skin);
  CHECK(value_of(deck, "run") == "494");
  CHECK(value_of(deck, "pair_style") == "gran/hooke 100000 0 0 0 0 0");
  CHECK(value_of(deck, "velocity") == "source set 0 0 0.01 units box");
  CHECK(value_of(deck, "variable source") == "atom v_layer==2");  // layer 1 is chunk 2
  CHECK(deck.find("/0.0014135064555919083+0.5)+1") != std::string::npos);
  LammpsDeck h = d;
  h.pair = LammpsPairStyle::hertz;
  h.kn = 4.5e7 / std::sqrt(0.5e-3);
  const std::string hertz = value_of(lammps_pulse_deck(h), "pair_style");
  CHECK(hertz.rfind("gran/hertz/history ", 0) == 0);
  CHECK(std::strtod(hertz.c_str() + 19, nullptr) == h.kn);
}

TEST_CASE("LAMMPS deck: numbers LAMMPS would misread are refused", "[lammps][io]") {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto refused = [](LammpsDeck d) {
    CHECK_THROWS_AS(lammps_pulse_deck(d), std::invalid_argument);
  };
  LammpsDeck d = sample_deck();
  d.kn = nan; refused(d);
  d = sample_deck(); d.dt = 0; refused(d);
  d = sample_deck(); d.dt = inf; refused(d);
  d = sample_deck(); d.steps = 0; refused(d);
  d = sample_deck(); d.vz = nan; refused(d);
  d = sample_deck(); d.source_layer = 0; refused(d);           // a wall
  d = sample_deck(); d.source_layer = d.n_layers - 1; refused(d);
  d = sample_deck(); d.layer_spacing = -1; refused(d);
  CHECK_NOTHROW(lammps_pulse_deck(sample_deck()));
}

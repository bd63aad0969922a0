// in.pulse: the LAMMPS deck of a handed-over pulse (io/lammps_deck.hpp,
// docs/lammps.md has the mapping of every line).
#include "grainwave/io/lammps_deck.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "grainwave/io/atomic_file.hpp"

namespace grainwave {

namespace {

/// A number as LAMMPS reads it back bit for bit (17 significant digits).
std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

void check(const LammpsDeck& d) {
  auto finite = [](double x) { return std::isfinite(x); };
  if (!(finite(d.kn) && d.kn > 0)) throw std::invalid_argument("LAMMPS deck: Kn must be finite and > 0");
  if (!(finite(d.dt) && d.dt > 0)) throw std::invalid_argument("LAMMPS deck: dt must be finite and > 0");
  if (!(d.steps >= 1 && d.steps <= 2000000000L)) throw std::invalid_argument("LAMMPS deck: steps must be in [1, 2e9]");
  if (!(finite(d.skin) && d.skin >= 0)) throw std::invalid_argument("LAMMPS deck: skin must be finite and >= 0");
  if (!(d.n_layers >= 3)) throw std::invalid_argument("LAMMPS deck: at least 3 layers");
  if (!(finite(d.z_layer0) && finite(d.layer_spacing) && d.layer_spacing > 0))
    throw std::invalid_argument("LAMMPS deck: the layer plane and spacing must be finite, h > 0");
  if (!(d.source_layer >= 1 && d.source_layer <= d.n_layers - 2))
    throw std::invalid_argument("LAMMPS deck: the source layer must be a mobile layer");
  if (!(finite(d.vx) && finite(d.vz))) throw std::invalid_argument("LAMMPS deck: the source velocity must be finite");
  if (!(d.thermo_every >= 1)) throw std::invalid_argument("LAMMPS deck: thermo_every must be >= 1");
}

}  // namespace

std::string lammps_pulse_deck(const LammpsDeck& d) {
  check(d);
  std::string s;
  auto line = [&s](const std::string& t) { s += t + "\n"; };
  line("# grainwave pulse handed to LAMMPS (GRANULAR package); docs/lammps.md maps every line.");
  line("# Run in this directory: mpirun -np N lmp -in in.pulse; then grainwave import-lammps DIR.");
  line("units si");
  line("atom_style sphere");
  line("dimension 3");
  line("boundary p p f");
  line("newton on");
  line("comm_modify vel yes");
  line(std::string("read_data ") + lammps_data_file);
  line("group mobile type 1");
  line("group wall type 2");
  line("# contact law: damping off (gamma_n = gamma_t = 0), no tangential force (Kt = 0, mu = 0)");
  line(std::string("pair_style ") + (d.pair == LammpsPairStyle::hooke ? "gran/hooke " : "gran/hertz/history ") +
       num(d.kn) + " 0 0 0 0 0");
  line("pair_coeff * *");
  line("# the fixed walls do not touch each other (grainwave has no wall-wall contacts)");
  line("neighbor " + num(d.skin) + " bin");
  line("neigh_modify delay 0 every 1 check yes exclude type 2 2");
  line("timestep " + num(d.dt));
  line("# layer l (0 = bottom wall) is chunk l + 1, from the positions at t = 0");
  line("variable layer atom floor((z-(" + num(d.z_layer0) + "))/" + num(d.layer_spacing) + "+0.5)+1");
  line("compute layer all chunk/atom v_layer nchunk once ids once compress no");
  line("# per-particle virial of the contacts only [Pa m^3]; displacement from t = 0 [m]");
  line("compute stress all stress/atom NULL pair");
  line("compute disp all displace/atom");
  // norm none: each chunk's value is the sum over its particles (one sample
  // per output, Nrepeat = 1); one MPI reduction per step for all six.
  line("# every step: chunk, count, sums of szz, sxz [Pa m^3], dz, dx [m], vz, vx [m/s] over the layer");
  line("fix layers all ave/chunk 1 1 1 layer c_stress[3] c_stress[5] c_disp[3] c_disp[1] vz vx norm none ave one "
       "file " + std::string(lammps_layers_file) + " format \" %.17g\"");
  line("compute ke mobile ke");
  line("compute erot mobile erotate/sphere");
  line("compute contact all contact/atom");
  line("compute contacts all reduce sum c_contact");
  line("# every step: kinetic energy of translation and rotation [J], twice the touching pairs");
  line(std::string("fix energy all ave/time 1 1 1 c_ke c_erot c_contacts file ") + lammps_energy_file +
       " format \" %.17g\"");
  line("# the source: velocity of every particle of layer " + std::to_string(d.source_layer) + " at t = 0");
  line("variable source atom v_layer==" + std::to_string(d.source_layer + 1));
  line("group source variable source");
  line("velocity source set " + num(d.vx) + " 0 " + num(d.vz) + " units box");
  line("# velocity Verlet on the mobile particles; the walls stay");
  line("fix verlet mobile nve");
  line("thermo " + std::to_string(d.thermo_every));
  line("run " + std::to_string(d.steps));
  return s;
}

void write_lammps_deck(const std::string& path, const LammpsDeck& deck) {
  write_text_atomically(path, lammps_pulse_deck(deck));
}

}  // namespace grainwave

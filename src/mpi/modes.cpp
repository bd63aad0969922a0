// Rank 0's commands and the other ranks' loop that answers them.
#include "grainwave/mpi/modes.hpp"

#include <mpi.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "grainwave/mpi/session.hpp"
#include "system.hpp"

namespace grainwave::mpi {

using detail::Command;

namespace {

/// The numbers of a KPM or window command (the callbacks stay on rank 0).
struct KpmParameters {
  int moments, random_vectors, k_stride, panel, ldos_particles;
  std::uint64_t seed;
  bool spectral_P, spectral_S;
  double ab;
};
struct WindowParameters {
  int nev, ncv, max_iterations;
  double tolerance, sigma;
};
struct SliceParameters {
  double f_lo_hz, f_hi_hz, tolerance;
  int bins, modes_per_slice, modes_per_bin, bin_stride, histogram_bins, max_iterations;
};

template <class T>
void broadcast_value(T& x) {
  MPI_Bcast(&x, int(sizeof(T)), MPI_BYTE, 0, MPI_COMM_WORLD);
}

/// Every start vector of o in one recursion (the progress callback stays on rank 0).
KpmSpectrumResult kpm_command(KpmSpectrumOptions o, double ab) {
  KpmParameters k{o.moments,         o.random_vectors, o.k_stride,   o.panel, int(o.ldos_particles.size()),
                  o.seed,            o.spectral_P,     o.spectral_S, ab};
  broadcast_value(k);
  o.moments = k.moments;
  o.random_vectors = k.random_vectors;
  o.k_stride = k.k_stride;
  o.panel = k.panel;
  o.seed = k.seed;
  o.spectral_P = k.spectral_P;
  o.spectral_S = k.spectral_S;
  o.ldos_particles.resize(std::size_t(k.ldos_particles));
  MPI_Bcast(o.ldos_particles.data(), k.ldos_particles, MPI_UINT32_T, 0, MPI_COMM_WORLD);
  return detail::run_kpm(detail::shared_system(), o, k.ab);
}

Modes window_command(ModeRequest r, double sigma) {
  WindowParameters w{r.nev, r.ncv, r.max_iterations, r.tolerance, sigma};
  broadcast_value(w);
  r.nev = w.nev;
  r.ncv = w.ncv;
  r.max_iterations = w.max_iterations;
  r.tolerance = w.tolerance;
  return detail::run_window(detail::shared_system(), r, w.sigma);
}

ParticipationBins slices_command(SliceOptions o) {
  SliceParameters p{o.f_lo_hz,        o.f_hi_hz,         o.window.tolerance, o.bins,
                    o.modes_per_slice, o.modes_per_bin, o.bin_stride,       o.histogram_bins,
                    o.window.max_iterations};
  broadcast_value(p);
  o.f_lo_hz = p.f_lo_hz;
  o.f_hi_hz = p.f_hi_hz;
  o.window.tolerance = p.tolerance;
  o.bins = p.bins;
  o.modes_per_slice = p.modes_per_slice;
  o.modes_per_bin = p.modes_per_bin;
  o.bin_stride = p.bin_stride;
  o.histogram_bins = p.histogram_bins;
  o.window.max_iterations = p.max_iterations;
  return detail::run_slicing(detail::shared_system(), o);
}

}  // namespace

void share_system(const Packing& p, const ContactLaw& law, const std::vector<Pair>& pairs,
                  const std::vector<std::uint8_t>& exclude, bool rotations, bool prestress) {
  start();  // one process without mpirun: MPI as a singleton
  detail::send(Command::share);
  detail::System& s = detail::shared_system();
  s.p = p;
  s.law = law;
  s.pairs = pairs;
  s.exclude = exclude;
  s.rotations = rotations;
  s.prestress = prestress;
  detail::share(s);
}

KpmSpectrumResult kpm_spectrum_moments(const KpmSpectrumOptions& options, double ab) {
  detail::send(Command::kpm);
  return kpm_command(options, ab);
}

Modes window(const ModeRequest& request, double sigma) {
  detail::send(Command::window);
  return window_command(request, sigma);
}

ParticipationBins participation_by_slices(const SliceOptions& o) {
  validate_slice_options(o);
  if (!(o.window.tolerance > 0.0) || o.window.max_iterations < 1)
    throw std::invalid_argument("participation_by_slices: the tolerance and max_iterations must be > 0");
  detail::send(Command::slices);
  return slices_command(o);
}

void stop() {
  if (size() > 1) detail::send(Command::stop);
  detail::shared_system().release();
}

int serve(const ContactLaw& law) {
  detail::System& s = detail::shared_system();
  s.law = law;
  for (;;) {
    int c = 0;
    MPI_Bcast(&c, 1, MPI_INT, 0, MPI_COMM_WORLD);
    switch (Command(c)) {
      case Command::share: detail::share(s); break;
      case Command::kpm: kpm_command({}, 0.0); break;
      case Command::window: window_command({}, 0.0); break;
      case Command::slices: slices_command({}); break;
      case Command::stop: s.release(); return 0;
    }
  }
}

}  // namespace grainwave::mpi

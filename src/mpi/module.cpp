// The module's entry point (grainwave/mpi/module.hpp): the table of the
// functions the CLI calls.
#include "grainwave/mpi/module.hpp"

#include <optional>

#include "grainwave/mpi/session.hpp"
#include "grainwave/version.hpp"

namespace grainwave::mpi {
namespace {

std::optional<Session> session;

void begin(int* argc, char*** argv) {
  if (!session) session.emplace(argc, argv);
}
void end() { session.reset(); }

const Module table{version, begin,          end,  rank, size, stop, serve, share_system, kpm_spectrum_moments,
                   window,  participation_by_slices};

}  // namespace
}  // namespace grainwave::mpi

extern "C" const grainwave::mpi::Module* grainwave_mpi_module() { return &grainwave::mpi::table; }

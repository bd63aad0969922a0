// contact/stiffness.hpp and modes/: K and M, solve_modes, the DOS and
// S(k, f) of a case's modes stage, windows of modes.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "bindings.hpp"
#include "modes_system.hpp"

namespace grainwave::python {

namespace {

void bind_dofs(py::module_& m) {
  py::class_<DofMap>(m, "DofMap", "Which particle and component each row of K is.")
      .def_readonly("dofs_per_particle", &DofMap::dofs_per_particle, "3 (translations) or 6 (and rotations)")
      .def("__len__", &DofMap::size)
      .def_property_readonly("first_dof", [](py::object self) { return view(self.cast<const DofMap&>().first_dof, self); },
                             "first row of particle i or -1 (fixed, rattler), int32, shape (N,)")
      .def_property_readonly("particle", [](py::object self) { return view(self.cast<const DofMap&>().particle, self); },
                             "particle of each row, uint32, shape (ndof,)")
      .def_property_readonly("component", [](py::object self) { return view(self.cast<const DofMap&>().component, self); },
                             "0..2 = u_x, u_y, u_z; 3..5 = theta_x, theta_y, theta_z; uint8, shape (ndof,)");
  m.def("make_dof_map", &make_dof_map, py::arg("packing"), py::arg("rotations"),
        py::arg("exclude") = std::vector<std::uint8_t>{},
        "DOFs of the mobile particles not flagged in `exclude` (shape (N,) or empty), in particle order.");
  m.def(
      "assemble_stiffness",
      [](const Packing& p, const ContactLaw& law, const ContactList& c, const DofMap& d, bool prestress) {
        SparseMatrix K;
        {
          py::gil_scoped_release release;
          K = assemble_stiffness(p, law, c, d, prestress);
        }
        return csr_matrix(K);
      },
      py::arg("packing"), py::arg("law"), py::arg("contacts"), py::arg("dofs"), py::arg("prestress") = true,
      "Stiffness K [N/m, N/rad, N m/rad] as scipy.sparse.csr_matrix, shape (ndof, ndof), symmetric.");
  m.def("mass_diagonal", &mass_diagonal, py::arg("packing"), py::arg("dofs"),
        "Diagonal of M (m, m, m, I, I, I per particle) [kg, kg m^2], shape (ndof,).");
}

void bind_solver(py::module_& m) {
  py::class_<Modes>(m, "Modes", "Eigenpairs of K phi = w^2 M phi. Arrays are read-only views (no copy).")
      .def_readonly("solver", &Modes::solver)
      .def_property_readonly("ok", &Modes::ok)
      .def_readonly("message", &Modes::message)
      .def_readonly("omega2", &Modes::omega2, "w^2 [rad^2/s^2], ascending, shape (nmodes,)")
      .def_readonly("frequency", &Modes::frequency, "f = sign(w^2) sqrt(|w^2|) / (2 pi) [Hz], shape (nmodes,)")
      .def_readonly("vectors", &Modes::vectors,
                    "M-orthonormal eigenvectors (columns) [kg^-1/2], shape (ndof, nmodes); empty without vectors")
      .def_readonly("residual", &Modes::residual, "|K phi - w^2 M phi| / |K phi|, shape (nmodes,)")
      .def_readonly("sigma", &Modes::sigma, "shift w^2 [rad^2/s^2] (window solvers)")
      .def_readonly("iterations", &Modes::iterations)
      .def_readonly("seconds", &Modes::seconds, "wall time [s]");
  m.def(
      "solve_modes",
      [](const SparseMatrix& K, const Eigen::VectorXd& mass, const std::string& solver, int nev, double target_hz,
         bool lowest, bool vectors, double tolerance, std::vector<int> dof_block) {
        ModeRequest rq;
        rq.solver = mode_solver_from_string(solver);
        rq.nev = nev;
        rq.target_hz = target_hz;
        rq.lowest = lowest;
        rq.vectors = vectors;
        rq.tolerance = tolerance;
        rq.dof_block = std::move(dof_block);
        py::gil_scoped_release release;
        return solve_modes(K, mass, rq);
      },
      py::arg("K"), py::arg("mass"), py::arg("solver") = "block", py::arg("nev") = 20, py::arg("target_hz") = 0.0,
      py::arg("lowest") = false, py::arg("vectors") = true, py::arg("tolerance") = 1e-11,
      py::arg("dof_block") = std::vector<int>{},
      "Solve K phi = w^2 M phi (modes/eigensolver.hpp). K: scipy.sparse (ndof, ndof) symmetric [N/m]; mass: "
      "diagonal of M, shape (ndof,) [kg]. solver: 'dense' or 'banded' (all modes), 'spectra', 'arpack' or "
      "'block' (the nev modes nearest target_hz [Hz], or the lowest). Returns Modes (check .ok). Releases the GIL.");
}

void bind_system(py::module_& m) {
  py::class_<SpeedFit>(m, "SpeedFit", "w = V k + b through the mean wavenumbers")
      .def_readonly("speed", &SpeedFit::speed, "V [m/s]")
      .def_readonly("intercept", &SpeedFit::intercept, "b [rad/s]")
      .def_readonly("rms", &SpeedFit::rms, "[rad/s]")
      .def_readonly("points", &SpeedFit::points);
  py::class_<Spectra>(m, "Spectra", "DOS and S(k, f) of the modes stage. Arrays are read-only views.")
      .def_readonly("method", &Spectra::method, "'kpm' or 'full'")
      .def_readonly("frequency", &Spectra::frequency, "bin centres [Hz], shape (nbins,)")
      .def_readonly("dos", &Spectra::dos, "DOS [1/Hz], shape (nbins,); integrates to ndof")
      .def_readonly("k", &Spectra::k, "k_n = n pi / ((nz+1) h) [rad/m], shape (nz,)")
      .def_readonly("S_P", &Spectra::S_P, "S(k, f) of P [1/Hz], shape (nz, nbins)")
      .def_readonly("S_S", &Spectra::S_S, "S(k, f) of S [1/Hz], shape (nz, nbins)")
      .def_readonly("mean_k_P", &Spectra::mean_k_P, "cut-off mean wavenumber [rad/m], NaN in gaps, shape (nbins,)")
      .def_readonly("mean_k_S", &Spectra::mean_k_S, "[rad/m], shape (nbins,)")
      .def_readonly("speed_P", &Spectra::speed_P)
      .def_readonly("speed_S", &Spectra::speed_S)
      .def_readonly("full_frequency", &Spectra::full_frequency, "full spectrum: all frequencies [Hz], shape (ndof,)")
      .def_readonly("full_participation", &Spectra::full_participation, "full spectrum: PR, shape (ndof,)")
      .def_readonly("full_residual", &Spectra::full_residual, "full spectrum: residuals, shape (ndof,)")
      .def_readonly("seconds", &Spectra::seconds, "[s]");
  py::class_<ModeWindow>(m, "ModeWindow", "A window of modes.")
      .def_readonly("modes", &ModeWindow::modes)
      .def_property_readonly("frequency", [](const ModeWindow& w) -> const Eigen::VectorXd& { return w.modes.frequency; },
                             "[Hz], shape (nev,)")
      .def_readonly("participation_ratio", &ModeWindow::participation_ratio, "shape (nev,)")
      .def_readonly("layer_amplitude", &ModeWindow::layer_amplitude, "M-norm share per layer, shape (nz, nev)");

  py::class_<ModesSystem>(m, "ModesSystem",
                          "K, M and the grids of a prepared packing with the case's [modes] settings, as the "
                          "command line's modes stage makes them (rattlers excluded; rotations with tangential "
                          "springs).")
      .def(py::init([](const Case& c, const PreparedPacking& p) {
             py::gil_scoped_release release;
             return make_modes_system(c, p);
           }),
           py::arg("case"), py::arg("prepared"))
      .def_property_readonly("K", [](const ModesSystem& s) { return csr_matrix(s.K); },
                             "stiffness [N/m ...], scipy.sparse.csr_matrix (ndof, ndof)")
      .def_readonly("mass", &ModesSystem::m, "diagonal of M [kg, kg m^2], shape (ndof,)")
      .def_property_readonly(
          "M", [](const ModesSystem& s) { return py::module_::import("scipy.sparse").attr("diags")(s.m).attr("tocsr")(); },
          "M as scipy.sparse.csr_matrix (ndof, ndof)")
      .def_readonly("dofs", &ModesSystem::dofs)
      .def_readonly("packing", &ModesSystem::packing)
      .def_readonly("k", &ModesSystem::k, "plane-wave wavenumbers [rad/m], shape (nz,)")
      .def_readonly("f_bound_hz", &ModesSystem::f_bound_hz, "Gershgorin bound of the highest frequency [Hz]")
      .def_property_readonly("f_max_hz", [](const ModesSystem& s) { return s.bins.f_max; }, "top of the bins [Hz]")
      .def_property_readonly(
          "bin_centres",
          [](const ModesSystem& s) {
            std::vector<double> c = s.bins.centres();
            return own(std::move(c));
          },
          "[Hz], shape (nbins,)")
      .def_readonly("rattlers", &ModesSystem::rattlers)
      .def("spectra", &compute_spectra, py::call_guard<py::gil_scoped_release>(),
           "DOS and S(k, f) by the case's method (kpm or full), mean wavenumbers, wave speeds. Releases the GIL.")
      .def(
          "window",
          [](const ModesSystem& s, std::optional<int> nev, std::optional<double> target_hz, std::optional<bool> lowest,
             std::optional<std::string> solver) {
            const int n = nev.value_or(s.config.nev);
            const double t = target_hz.value_or(s.config.target_hz);
            const bool lo = lowest.value_or(s.config.lowest);
            const std::string sv = solver.value_or("");
            py::gil_scoped_release release;
            return compute_window(s, n, t, lo, sv);
          },
          py::arg("nev") = py::none(), py::arg("target_hz") = py::none(), py::arg("lowest") = py::none(),
          py::arg("solver") = py::none(),
          "The window of the modes stage (defaults: the case's nev, target_hz [Hz], lowest, solver rule). "
          "Returns ModeWindow. Releases the GIL.")
      .def("dof_layers", [](const ModesSystem& s) { return dof_layers(s.packing, s.dofs); },
           "lattice layer of each DOF row, shape (ndof,)")
      .def(
          "plane_wave_weights",
          [](const ModesSystem& s, const Eigen::MatrixXd& vectors, const std::string& pol) {
            const auto p = parse_polarisation(pol);
            if (!p) throw std::invalid_argument("polarisation: '" + pol + "'; allowed: P, S");
            return plane_wave_weights(s.packing, s.dofs, s.m, vectors, *p);
          },
          py::arg("vectors"), py::arg("polarisation") = "P",
          "w(n-1, j) = (psi_n . M^1/2 phi_j)^2 of modes (columns of `vectors`, (ndof, nmodes)), shape (nz, nmodes)");
}

}  // namespace

void bind_modes(py::module_& m) {
  bind_dofs(m);
  bind_solver(m);
  bind_system(m);
}

}  // namespace grainwave::python

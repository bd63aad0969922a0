// modes/bloch.hpp: the infinite crystal's Bloch matrix, branches along a
// path of wavevectors, and the closed forms of the layer chain.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <stdexcept>

#include "bindings.hpp"
#include "grainwave/modes/bloch.hpp"

namespace grainwave::python {

namespace {

/// Rows of an (n, 3) array as wavevectors.
std::vector<Vec3> rows(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>& q) {
  std::vector<Vec3> v(std::size_t(q.rows()));
  for (Eigen::Index i = 0; i < q.rows(); ++i) v[std::size_t(i)] = q.row(i).transpose();
  return v;
}

Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> matrix(const std::vector<Vec3>& v) {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> q(Eigen::Index(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) q.row(Eigen::Index(i)) = v[i].transpose();
  return q;
}

}  // namespace

void bind_bloch(py::module_& m) {
  py::class_<BlochCrystal>(m, "BlochCrystal",
                           "Bloch dynamical matrix of the infinite monodisperse FCC crystal of square layers "
                           "(docs/theory.md sections 1, 9); contact stiffness from the finite packings' assembly.")
      .def(py::init<const FccSpec&, const ContactLaw&, bool, int>(), py::arg("spec"), py::arg("law"),
           py::arg("prestress") = true, py::arg("rotations") = -1,
           "spec: radius, density, overlap (nx, ny, nz unused); rotations 1 on, 0 off, -1 iff law.tangential")
      .def_property_readonly("dofs", &BlochCrystal::dofs, "3 or 6 per particle")
      .def_property_readonly("spacing", &BlochCrystal::spacing, "neighbour distance d = 2 a0 - delta_bar [m]")
      .def_property_readonly("layer_spacing", &BlochCrystal::layer_spacing, "h = d / sqrt(2) [m]")
      .def_property_readonly("neighbours", [](const BlochCrystal& c) { return matrix(c.neighbours()); },
                             "the 12 neighbour vectors R [m], shape (12, 3)")
      .def(
          "dynamical_matrix", [](const BlochCrystal& c, const Vec3& q) { return c.dynamical_matrix(q); },
          py::arg("q"), "mass-scaled D(q) [rad^2/s^2], complex Hermitian, shape (dofs, dofs); q [rad/m], shape (3,)")
      .def(
          "omega2", [](const BlochCrystal& c, const Vec3& q) { return c.omega2(q); }, py::arg("q"),
          "eigenvalues w^2 of D(q), ascending [rad^2/s^2], shape (dofs,)")
      .def(
          "frequencies", [](const BlochCrystal& c, const Vec3& q) { return c.frequencies(q); }, py::arg("q"),
          "f = sqrt(max(w^2, 0)) / (2 pi), ascending [Hz], shape (dofs,)");
  m.def(
      "bloch_branches",
      [](const BlochCrystal& c, const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>& q) {
        std::vector<Vec3> v = rows(q);
        py::gil_scoped_release release;
        return bloch_branches(c, v);
      },
      py::arg("crystal"), py::arg("q"),
      "Branches along the wavevectors q [rad/m], shape (n, 3): frequencies [Hz], shape (n, dofs). Releases the GIL.");
  m.def(
      "q_path",
      [](const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>& corners, int points) {
        return matrix(q_path(rows(corners), points));
      },
      py::arg("corners"), py::arg("points_per_segment"),
      "Straight segments between corners [rad/m], shape (c, 3): shape ((c-1) points + 1, 3).");

  py::class_<ChainClosedForm>(m, "ChainClosedForm", "Layer chain w(q) = w0 |sin(q h / 2)| (docs/theory.md section 9).")
      .def_readonly("k_eff", &ChainClosedForm::k_eff, "stiffness per particle between two layers [N/m]")
      .def_readonly("mass", &ChainClosedForm::mass, "[kg]")
      .def_readonly("h", &ChainClosedForm::h, "layer spacing [m]")
      .def_readonly("omega0", &ChainClosedForm::omega0, "w0 = 2 sqrt(k_eff / m) [rad/s]")
      .def_readonly("f0", &ChainClosedForm::f0, "[Hz]")
      .def_readonly("speed", &ChainClosedForm::speed, "V = w0 h / 2 [m/s]")
      .def("omega", py::vectorize(&ChainClosedForm::omega), py::arg("q"), "w(q) [rad/s] for q [rad/m] (array or scalar)")
      .def("omega_fixed_chain", py::vectorize(&ChainClosedForm::omega_fixed_chain), py::arg("n"), py::arg("nz"),
           "w_n = w0 sin(n pi / (2 (nz + 1))) [rad/s], n = 1..nz");
  m.def("p_wave_closed_form", &p_wave_closed_form, py::arg("spec"), py::arg("law"), py::arg("prestress") = true,
        "P wave chain: k_eff = 2 (k_n + k_t - f_n/r)");
  m.def("s_wave_closed_form", &s_wave_closed_form, py::arg("spec"), py::arg("law"), py::arg("prestress") = true,
        "S wave chain, rotations absent or held: k_eff = k_n + 3 (k_t - f_n/r)");
}

}  // namespace grainwave::python

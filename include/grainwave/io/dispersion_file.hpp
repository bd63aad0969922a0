#pragma once
// DIR/dispersion.h5 and DIR/dispersion.csv (docs/output-files.md): the Bloch
// branches of the crystal along the case's q path and along Gamma-Z, the
// dataset names in one place with the writer (run/dispersion_stage.cpp) and
// the reader (run/figures.cpp, tests).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace grainwave {

/// A chain closed form of docs/theory.md section 9 (closed_form/P, closed_form/S).
struct DispersionClosedForm {
  double f0_hz = 0.0, omega0_rad_s = 0.0, speed_m_s = 0.0;
};

/// Everything dispersion.h5 holds.  Arrays are row-major; Q q points of the
/// path, B branches (3, or 6 with rotations), N points on Gamma-Z.
/// Polarisation codes: 0 = P (u_z dominant), 1 = S (u_x, u_y), 2 = R (rotations).
struct DispersionFile {
  std::string case_name, law;                 ///< root attributes
  std::size_t q_count = 0, branches = 0;
  std::vector<double> q;                      ///< [Q, 3] rad/m
  std::vector<double> distance;               ///< [Q] rad/m, arc length along the path
  std::vector<double> frequency;              ///< [Q, B] Hz, ascending per q
  std::vector<double> group_velocity;         ///< [Q, B] m/s, dw/ds along the path
  std::vector<std::int64_t> polarisation;     ///< [Q, B] codes
  std::vector<std::int64_t> corners;          ///< [C] indices into q
  std::vector<std::string> corner_labels;     ///< [C] (attribute "labels" of /corners)
  std::vector<double> gz_q;                   ///< gamma_z/q [N] rad/m, q along z from 0 to pi/h
  std::vector<double> gz_frequency;           ///< gamma_z/frequency [N, B] Hz
  std::vector<std::int64_t> gz_polarisation;  ///< gamma_z/polarisation [N, B] codes
  std::optional<DispersionClosedForm> P, S;   ///< closed_form/P, closed_form/S where one exists
  std::string s_absent;                       ///< why closed_form/S is absent (attribute of /closed_form)
};

/// "P", "S" or "R" for a polarisation code.
const char* polarisation_code_name(std::int64_t code);

/// Write DIR/dispersion.h5 atomically, with the tool's version and the case text.
void write_dispersion_h5(const std::string& path, const DispersionFile& d, const std::string& version,
                         const std::string& case_text);
/// Write the path's table as CSV atomically: distance, qx, qy, qz, one frequency column per branch.
void write_dispersion_csv(const std::string& path, const DispersionFile& d);

/// Read back what write_dispersion_h5 wrote, checked: shapes against Q, B
/// and N, finite numbers, frequencies >= 0, polarisation codes 0..2, corner
/// indices increasing within [0, Q), one label per corner.  Throws InputError
/// naming the file.
DispersionFile read_dispersion_h5(const std::string& path);

}  // namespace grainwave

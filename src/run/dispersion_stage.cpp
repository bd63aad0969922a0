// The dispersion stage (run/dispersion_stage.hpp): the crystal's Bloch
// branches along the case's path and along Gamma-Z.
#include "grainwave/run/dispersion_stage.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "grainwave/modes/bloch.hpp"
#include "grainwave/version.hpp"

namespace fs = std::filesystem;

namespace grainwave {

namespace {

std::string law_text(const ContactLaw& law, bool rotations, bool prestress) {
  std::ostringstream s;
  s << to_string(law.normal);
  if (law.normal == NormalModel::linear) s << ", k = " << law.k << " N/m";
  else s << ", k_H = " << law.k_hertz << " N/m^1.5";
  if (law.tangential) s << "; tangential springs k_t = " << law.k_t << " N/m";
  else s << "; no tangential springs";
  s << "; rotations " << (rotations ? "on" : "off") << "; prestress term " << (prestress ? "on" : "off");
  return s.str();
}

/// Weight of the x-y subspace {u_x, u_y, th_x, th_y} (the S bands along Gamma-Z, with their rotations).
double transverse_weight(const Eigen::VectorXcd& e) {
  double w = std::norm(e[0]) + std::norm(e[1]);
  if (e.size() == 6) w += std::norm(e[3]) + std::norm(e[4]);
  return w / e.squaredNorm();
}

/// The band of the largest u_z weight (P), and the lowest band of the
/// x-y subspace (S: the branch of the acoustic S band, the lower of the two
/// that u_x and th_y form with tangential springs; rotational at Z).
std::pair<long, long> p_and_s_bands(const BlochSolution& s) {
  long p = 0, sb = -1;
  for (long b = 0; b < s.omega.size(); ++b) {
    if (branch_weights(s.vectors.col(b))[0] > branch_weights(s.vectors.col(p))[0]) p = b;
    if (sb < 0 && transverse_weight(s.vectors.col(b)) > 0.5) sb = b;
  }
  return {p, sb < 0 ? 0 : sb};
}

/// Gamma-Z: N points from 0 to pi/h along z; fills the P and S values.
void gamma_z(const BlochCrystal& crystal, int n, DispersionFile& d, DispersionSummary& s) {
  const double qz = crystal.corner("Z")->q.z();
  const Vec3 t(0, 0, 1);
  const std::size_t B = std::size_t(crystal.dofs());
  BlochSolution first, last;
  for (int i = 0; i <= n; ++i) {
    const double q = qz * double(i) / n;
    const BlochSolution sol = crystal.solve(Vec3(0, 0, q), t);
    d.gz_q.push_back(q);
    for (std::size_t b = 0; b < B; ++b) {
      d.gz_frequency.push_back(sol.omega[long(b)] / (2 * std::numbers::pi));
      d.gz_polarisation.push_back(std::int64_t(branch_kind(sol.vectors.col(long(b)))));
    }
    if (i == 0) first = sol;
    if (i == n) last = sol;
  }
  const auto [p_gamma, s_gamma] = p_and_s_bands(first);
  const auto [p_z, s_z] = p_and_s_bands(last);
  s.P.f0_hz = last.omega[p_z] / (2 * std::numbers::pi);
  s.P.speed_m_s = first.group_velocity[p_gamma];
  s.S.f0_hz = last.omega[s_z] / (2 * std::numbers::pi);
  s.S.speed_m_s = first.group_velocity[s_gamma];
  s.P.zone_boundary_polarisation = name(branch_kind(last.vectors.col(p_z)));
  s.S.zone_boundary_polarisation = name(branch_kind(last.vectors.col(s_z)));
}

}  // namespace

DispersionFile compute_dispersion(const Case& c, DispersionSummary& s) {
  const FccSpec& spec = c.packing.fcc;
  const ContactLaw& law = c.contact;
  const bool prestress = c.modes.prestress;
  const BlochCrystal crystal(spec, law, prestress);
  const DispersionConfig& cfg = c.dispersion;
  DispersionFile d;
  d.case_name = c.name;
  d.law = law_text(law, crystal.dofs() == 6, prestress);
  std::vector<Vec3> corners;
  for (const std::string& l : cfg.path) corners.push_back(crystal.corner(l)->q);
  const std::vector<Vec3> q = q_path(corners, cfg.points_per_segment);
  const std::vector<Vec3> t = path_directions(corners, cfg.points_per_segment);
  d.q_count = q.size();
  d.branches = std::size_t(crystal.dofs());
  d.distance = path_distance(q);
  for (std::size_t i = 0; i < q.size(); ++i) {
    const BlochSolution sol = crystal.solve(q[i], t[i]);
    d.q.insert(d.q.end(), {q[i].x(), q[i].y(), q[i].z()});
    for (long b = 0; b < sol.omega.size(); ++b) {
      d.frequency.push_back(sol.omega[b] / (2 * std::numbers::pi));
      d.group_velocity.push_back(sol.group_velocity[b]);
      d.polarisation.push_back(std::int64_t(branch_kind(sol.vectors.col(b))));
    }
  }
  for (std::size_t k = 0; k < corners.size(); ++k) d.corners.push_back(std::int64_t(k) * cfg.points_per_segment);
  d.corner_labels = cfg.path;

  s = DispersionSummary{};
  s.path = cfg.path;
  s.points_per_segment = cfg.points_per_segment;
  s.q_points = q.size();
  s.branches = crystal.dofs();
  s.rotations = crystal.dofs() == 6;
  s.prestress = prestress;
  s.law = d.law;
  gamma_z(crystal, cfg.points_per_segment, d, s);
  const ChainClosedForm P = p_wave_closed_form(spec, law, prestress);
  d.P = DispersionClosedForm{P.f0, P.omega0, P.speed};
  s.P.closed_form_f0_hz = P.f0;
  s.P.closed_form_speed_m_s = P.speed;
  if (!s.rotations) {
    const ChainClosedForm S = s_wave_closed_form(spec, law, prestress);
    d.S = DispersionClosedForm{S.f0, S.omega0, S.speed};
    s.S.closed_form_f0_hz = S.f0;
    s.S.closed_form_speed_m_s = S.speed;
  } else {
    d.s_absent = "no closed form for S with tangential springs and free rotations: u_x couples with th_y (an "
                 "acoustic and a rotational branch); the Bloch branches give both";
    s.S.closed_form_note = d.s_absent;
  }
  return d;
}

DispersionSummary run_dispersion_stage(const Case& c, const fs::path& dir) {
  DispersionSummary s;
  const DispersionFile d = compute_dispersion(c, s);
  write_dispersion_h5((dir / "dispersion.h5").string(), d, version, c.text);
  write_dispersion_csv((dir / "dispersion.csv").string(), d);
  return s;
}

}  // namespace grainwave

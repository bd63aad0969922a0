#include "grainwave/contact/list.hpp"

#include "grainwave/contact/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace grainwave {

namespace {

std::uint64_t key(std::uint32_t i, std::uint32_t j) { return (std::uint64_t(i) << 32) | j; }

}  // namespace

void ContactList::build(const Packing& p) {
  const std::size_t n = p.size();
  ContactList history(skin_);  // the pairs and springs before the build
  history.pairs.swap(pairs);
  history.xi.swap(xi);

  // Cell list: cells at least as wide as the largest possible interaction
  // distance 2 a_max + skin; periodic in x, y; open in z.
  const double reach = 2.0 * p.max_radius() + skin_;
  double zmin = 1e300, zmax = -1e300;
  std::vector<Vec3> r(n);
  for (std::size_t i = 0; i < n; ++i) {
    r[i] = p.position(i);
    r[i].x() -= p.box.lx * std::floor(r[i].x() / p.box.lx);
    r[i].y() -= p.box.ly * std::floor(r[i].y() / p.box.ly);
    zmin = std::min(zmin, r[i].z());
    zmax = std::max(zmax, r[i].z());
  }
  int cx = std::max(1, int(p.box.lx / reach));
  int cy = std::max(1, int(p.box.ly / reach));
  int cz = std::max(1, int((zmax - zmin) / reach));
  // A sparse packing in a large box would get far more cells than
  // particles: coarsen (cells may be wider than the reach, never narrower).
  const double max_cells = 8.0 * double(n) + 64.0;
  while (double(cx) * cy * cz > max_cells) {
    if (cx >= cy && cx >= cz) cx = std::max(1, cx / 2);
    else if (cy >= cz) cy = std::max(1, cy / 2);
    else cz = std::max(1, cz / 2);
  }
  const double wx = p.box.lx / cx, wy = p.box.ly / cy, wz = std::max((zmax - zmin) / cz, reach);
  auto cell_of = [&](const Vec3& x) {
    int ix = std::min(cx - 1, int(x.x() / wx));
    int iy = std::min(cy - 1, int(x.y() / wy));
    int iz = std::min(cz - 1, int((x.z() - zmin) / wz));
    return (iz * cy + iy) * cx + ix;
  };
  std::vector<int> head(std::size_t(cx) * cy * cz, -1), next(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = cell_of(r[i]);
    next[i] = head[c];
    head[c] = int(i);
  }

  pairs.clear();
  for (int iz = 0; iz < cz; ++iz)
    for (int iy = 0; iy < cy; ++iy)
      for (int ix = 0; ix < cx; ++ix) {
        const int c = (iz * cy + iy) * cx + ix;
        // Neighbour cells, each visited once even when the periodic grid is
        // narrower than three cells.
        int seen[27], nseen = 0;
        for (int dz = -1; dz <= 1; ++dz) {
          const int jz = iz + dz;
          if (jz < 0 || jz >= cz) continue;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const int jx = (ix + dx + cx) % cx, jy = (iy + dy + cy) % cy;
              const int c2 = (jz * cy + jy) * cx + jx;
              if (std::find(seen, seen + nseen, c2) == seen + nseen) seen[nseen++] = c2;
            }
        }
        for (int a = head[c]; a >= 0; a = next[a])
          for (int s = 0; s < nseen; ++s)
            for (int b = head[seen[s]]; b >= 0; b = next[b]) {
              if (b <= a) continue;
              if (p.fixed[a] && p.fixed[b]) continue;
              const double gap = p.separation(a, b).norm() - p.radius[a] - p.radius[b];
              if (gap < skin_) pairs.push_back({std::uint32_t(a), std::uint32_t(b)});
            }
      }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return key(x.i, x.j) < key(y.i, y.j); });
  xi.assign(pairs.size(), Vec3::Zero());
  touching.assign(pairs.size(), 0);
  copy_springs_from(history);
  u_at_build_ = p.u;
  ++builds_;
}

void ContactList::copy_springs_from(const ContactList& other) {
  xi.resize(pairs.size(), Vec3::Zero());
  std::unordered_map<std::uint64_t, Vec3> history;
  const std::size_t m = std::min(other.pairs.size(), other.xi.size());
  for (std::size_t c = 0; c < m; ++c)
    if (other.xi[c].squaredNorm() > 0.0) history.emplace(key(other.pairs[c].i, other.pairs[c].j), other.xi[c]);
  if (history.empty()) return;
  for (std::size_t c = 0; c < pairs.size(); ++c) {
    auto it = history.find(key(pairs[c].i, pairs[c].j));
    if (it != history.end()) xi[c] = it->second;
  }
}

bool ContactList::update(const Packing& p) {
  if (u_at_build_.size() != p.size()) {
    build(p);
    return true;
  }
  const double limit2 = 0.25 * skin_ * skin_;
  for (std::size_t i = 0; i < p.size(); ++i)
    if ((p.u[i] - u_at_build_[i]).squaredNorm() > limit2) {
      build(p);
      return true;
    }
  return false;
}

void compute_forces(const Packing& p, const ContactLaw& law, ContactList& cl, ForceField& out,
                    const SpringRates* rates) {
  const std::size_t n = p.size();
  out.force.assign(n, Vec3::Zero());
  out.torque.assign(n, Vec3::Zero());
  out.energy = 0.0;
  out.contacts = 0;
  out.sliding = 0;
  out.normal_force_sum = 0.0;
  cl.touching.resize(cl.pairs.size());
  cl.xi.resize(cl.pairs.size(), Vec3::Zero());
  for (std::size_t c = 0; c < cl.pairs.size(); ++c) {
    const auto [i, j] = cl.pairs[c];
    ContactGeometry g;
    if (!touching_geometry(p, i, j, g)) {
      cl.touching[c] = 0;
      cl.xi[c].setZero();
      continue;
    }
    cl.touching[c] = 1;
    const Vec3& nrm = g.n;
    const NormalResponse nr = law.normal_response(g.delta);
    Vec3 fj = nr.force * nrm;
    out.energy += nr.energy;
    out.normal_force_sum += nr.force;
    ++out.contacts;
    if (law.tangential) {
      Vec3& xi = cl.xi[c];
      rotate_spring(xi, nrm);
      if (rates) {
        const Vec3 v = rates->velocity[j] - rates->velocity[i] -
                       (p.radius[i] * rates->angular_velocity[i] + p.radius[j] * rates->angular_velocity[j]).cross(nrm);
        xi += (v - nrm * nrm.dot(v)) * rates->dt;
      }
      const TangentialResponse tr = law.tangential_response(xi, nr.force);
      out.energy += tr.energy;
      out.sliding += tr.sliding;
      fj += tr.force_on_j;
      // torques: lever arm a_i n for i (force -f_t^(j)), -a_j n for j.
      out.torque[i] += (p.radius[i] * nrm).cross(-tr.force_on_j);
      out.torque[j] += (-p.radius[j] * nrm).cross(tr.force_on_j);
    }
    out.force[j] += fj;
    out.force[i] -= fj;
  }
}

double max_mobile_force(const Packing& p, const ForceField& f) {
  double m = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) m = std::max(m, f.force[i].norm());
  return m;
}

}  // namespace grainwave

#pragma once
// Saving and loading a (relaxed) packing in HDF5, with units and the
// parameters that made it.  Layout (all SI):
//   /packing/ref [N,3] m, /packing/u [N,3] m, /packing/radius [N] m,
//   /packing/fixed [N], /packing/layer [N], /packing/box_lx, box_ly m,
//   /packing/layer_spacing m, /packing/density kg/m^3, /packing/nz,
//   /contacts/pairs [M,2] (0-based particle indices), /contacts/xi [M,3] m
//   (tangential spring history; zeros when frictionless);
//   /contacts/network/ (when given): pairs [C,2], overlap [C] m,
//   normal_force [C] N, tangential_force [C,3] N (on j), branch [C,3] m, the
//   touching contacts of contact/network.hpp;
//   root attributes: grainwave_version, parameters (a canonical text of the
//   case keys that determine the packing), seed, and free-form provenance.
#include <string>

#include "grainwave/contact/list.hpp"
#include "grainwave/contact/network.hpp"

namespace grainwave {

struct SavedPacking {
  Packing packing;
  ContactList contacts;
  std::string parameters;  ///< canonical parameter text stored with the file
  std::uint64_t seed = 0;
};

void save_packing(const std::string& path, const Packing& p, const ContactList& contacts,
                  const std::string& parameters, std::uint64_t seed, const ContactNetwork* network = nullptr);
/// Read and check a packing file: shapes against N and M, finite numbers,
/// positive radii, box and spacing, layers in [0, nz + 1], positions near
/// the box, contact pairs i < j < N.  Throws InputError naming the file.
SavedPacking load_packing(const std::string& path, double skin);
/// The root attribute "parameters" alone (the reuse key), without reading the particles.
std::string read_packing_parameters(const std::string& path);

}  // namespace grainwave

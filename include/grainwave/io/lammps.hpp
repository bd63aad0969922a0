#pragma once
// LAMMPS data files, atom_style sphere (columns: atom-ID atom-type diameter
// density x y z), so a packing can go to LAMMPS (GRANULAR package) and come
// back.  Atom type 1 = mobile, 2 = fixed wall particle.  The title line
// carries grainwave's layer metadata ("grainwave packing nz=.. h=.."); without
// it, layers are inferred from z with the layer spacing of `hint`.
// Numbers are written with 17 significant digits, so export then import gives
// back the same positions, radii and densities bit for bit.
#include <cstdint>
#include <string>

#include "grainwave/core/packing.hpp"

namespace grainwave {

/// Write atomically (io/atomic_file.hpp: a temporary beside PATH, then
/// rename).  Throws std::runtime_error naming the file.
void write_lammps_data(const std::string& path, const Packing& p);

/// Read a data file written by grainwave or LAMMPS (write_data, atom_style
/// sphere; the x and y box lengths become the periodic lengths).  Refuses
/// (InputError, util/errors.hpp) with the file, line and what is wrong: not a
/// regular file, counts that do not match the header, numbers that are not
/// finite, a box that does not hold the particles, duplicate ids or positions,
/// particles off the square layers or incomplete layers, several densities
/// (equal within 1e-12 relative counts as one).
Packing read_lammps_data(const std::string& path, const FccSpec& hint = {});

/// FNV-1a (64 bit) of the bytes of the file at `path`: the content part of a
/// packing's reuse key, so a changed data file is never taken for the old
/// one.  Throws InputError when the file cannot be read.
std::uint64_t file_content_hash(const std::string& path);

}  // namespace grainwave

#pragma once
namespace grainwave {
/// Polarisation of a plane wave along z: P moves along z (compressional),
/// S along x (shear).  Shared by the pulse source and the spectral function.
enum class Polarisation { P, S };
}  // namespace grainwave

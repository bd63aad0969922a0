#pragma once
// pulse.h5: the recorded signals of one pulse run (or of an ensemble
// average), one dataset per field of PulseResult named as the member, with
// its unit (the lists of pulse/record.hpp); schema in docs/output-files.md.
#include <map>
#include <string>

#include "grainwave/pulse/record.hpp"

namespace grainwave {

/// Write every array and scalar of `result` plus the string `metadata` as
/// root attributes to an HDF5 file (atomic: io/h5.hpp).
void write_pulse_h5(const std::string& path, const PulseResult& result,
                    const std::map<std::string, std::string>& metadata = {});

/// Read a file written by write_pulse_h5 (n_samples and n_layers from the
/// shape of sigma_zz).  Checked: every array has the shape of its extent
/// ([S], [S][L] or [L], at least 3 layers), the counts [S], time and the
/// static stresses finite, whole numbers where the field is an integer,
/// layer_spacing and record_interval positive.  Throws InputError naming the
/// file and the dataset.
PulseResult read_pulse_h5(const std::string& path);

}  // namespace grainwave

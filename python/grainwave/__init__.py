"""grainwave: lattice dynamics of granular packings from Python.

The compiled module ``grainwave._grainwave`` binds the C++ library; this
layer re-exports it and adds the stages that write result files (returning
their summary.json parts as dicts).  Every quantity is SI (m, kg, s, N, Pa,
Hz; angular quantities rad/s and rad/m).  Large arrays are read-only numpy
views of the C++ buffers; K and M are scipy.sparse CSR matrices.  See
docs/python.md.

    import grainwave as gw
    case = gw.load_case("cases/default.toml")
    prep = gw.prepare_packing(case)           # relaxed, in memory
    sys = gw.ModesSystem(case, prep)          # K, M as the modes stage builds them
    spec = sys.spectra()                      # DOS [1/Hz], S(k, f) [1/Hz]
    win = sys.window()                        # window of modes [Hz]
    rec = gw.run_pulse(case, prep)            # recorded layer signals
    ana = gw.analyse_pulse(case, rec)         # frequency-space map, dispersion, fits
"""

import json as _json

from ._grainwave import *  # noqa: F401,F403
from ._grainwave import __version__, _run_modes_stage, _run_pulse_stage  # noqa: F401

__all__ = [name for name in dir() if not name.startswith("_")]


def run_modes_stage(case, prepared, directory):
    """The command line's modes stage: writes DIRECTORY/modes.h5 and dos.csv
    (and mode-N.vtk the case asks for) exactly as ``grainwave modes`` does,
    returns the stage's part of summary.json as a dict.  Releases the GIL."""
    return _json.loads(_run_modes_stage(case, prepared, str(directory)))


def run_pulse_stage(case, prepared, directory):
    """The command line's pulse stage: writes DIRECTORY/pulse.h5 and
    analysis.h5 exactly as ``grainwave pulse`` does, returns the stage's part
    of summary.json as a dict.  RuntimeError when the run blows up (pulse.h5
    then holds what was recorded).  Releases the GIL."""
    return _json.loads(_run_pulse_stage(case, prepared, str(directory)))


__all__ += ["run_modes_stage", "run_pulse_stage"]

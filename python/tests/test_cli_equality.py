"""The module's results are the command line's to the bit: `grainwave modes`
and `grainwave pulse` on python/tests/small.toml into a temporary directory,
their HDF5 files read with h5py, compared with exact equality to what the
module computes in memory (DOS, S(k, f), window frequencies, every recorded
signal, the analyses) and to what its readers return."""

import os
import tempfile

from common import SMALL_CASE, Checks, require, run_cli

gw, np, h5py = require("grainwave", "numpy", "h5py")


def equal(a, b):
    """Exact equality of two arrays (shape and every bit of the values; NaN
    equals NaN where both have it)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)


def check_modes(t, out, case, prep):
    system = gw.ModesSystem(case, prep)
    spectra = system.spectra()
    window = system.window()
    with h5py.File(os.path.join(out, "modes.h5"), "r") as f:
        t.check(equal(f["dos"][()], spectra.dos), "DOS equals modes.h5 dos")
        t.check(equal(f["spectral/frequency"][()], spectra.frequency), "bin centres equal spectral/frequency")
        t.check(equal(f["spectral/k"][()], spectra.k), "wavenumbers equal spectral/k")
        t.check(equal(f["spectral/S_P"][()], spectra.S_P), "S_P equals spectral/S_P")
        t.check(equal(f["spectral/S_S"][()], spectra.S_S), "S_S equals spectral/S_S")
        t.check(equal(f["spectral/mean_k_P"][()], spectra.mean_k_P), "mean k of P equals spectral/mean_k_P")
        t.check(equal(f["window/frequency"][()], window.frequency), "window frequencies equal window/frequency")
        t.check(len(window.frequency) == 20, "20 window modes")
        t.check(equal(f["window/participation_ratio"][()], window.participation_ratio), "window PR equal")
        t.check(equal(f["window/vectors"][()], window.modes.vectors), "window vectors equal window/vectors")
        t.check(equal(f["dofs/particle"][()].astype(np.uint32), system.dofs.particle), "DOF map equals dofs/particle")
    read = gw.read_modes(os.path.join(out, "modes.h5"))
    t.check(equal(read.spectra.dos, spectra.dos), "read_modes: dos")
    t.check(equal(read.spectra.S_S, spectra.S_S), "read_modes: S_S, shape (nk, nb)")
    t.check(not read.full and equal(read.modes.frequency, window.frequency), "read_modes: window frequencies")
    t.check(equal(read.window.vectors, window.modes.vectors), "read_modes: window vectors, shape (ndof, W)")
    t.check(equal(read.window.layer_amplitude, window.layer_amplitude), "read_modes: layer amplitudes (nz, W)")
    t.check(equal(read.window.residual, window.modes.residual), "read_modes: window residuals")
    t.check(read.dominance_P is not None and read.dominance_P.dominance.shape == spectra.dos.shape, "read_modes: dominance")
    # Zero copy: the arrays view C++ buffers, and are read-only.
    t.check(not spectra.dos.flags.owndata and not spectra.dos.flags.writeable, "DOS is a read-only view")
    t.check(not window.modes.vectors.flags.owndata, "window vectors are a view")


def check_pulse(t, out, case, prep):
    rec = gw.run_pulse(case, prep)
    t.check(rec.completed, "pulse completed: " + rec.message)
    signals = rec.signals()
    t.check(len(signals) == 14, "14 recorded arrays")
    path = os.path.join(out, "pulse.h5")
    read = gw.read_pulse(path)
    with h5py.File(path, "r") as f:
        for name, a in signals.items():
            t.check(equal(f[name][()], a), "signal %s equals pulse.h5" % name)
            t.check(equal(getattr(read, name), a), "read_pulse: %s" % name)
        for name in ("dt", "steps", "clapping_contacts", "max_energy_error"):
            t.check(float(f[name][()]) == float(getattr(rec, name)), "scalar %s equals pulse.h5" % name)
    t.check(rec.sigma_zz.shape == (rec.n_samples, rec.n_layers), "sigma_zz shape (n_samples, n_layers)")
    t.check(not rec.sigma_zz.flags.owndata and not rec.sigma_zz.flags.writeable, "sigma_zz is a read-only view")
    layer = rec.layer_signal(5, "sigma_zz")
    t.check(equal(layer, rec.sigma_zz[:, 5]), "layer_signal(5) is column 5 of sigma_zz")

    ana = gw.analyse_pulse(case, rec)
    apath = os.path.join(out, "analysis.h5")
    aread = gw.read_analysis(apath)
    with h5py.File(apath, "r") as f:
        pairs = {
            "spectrum/amplitude": ana.file.spectrum.amplitude,
            "frequency_map/frequency": ana.file.frequency_map.frequency,
            "frequency_map/amplitude": ana.file.frequency_map.amplitude,
            "dispersion/wavenumber": ana.file.dispersion.wavenumber,
            "dispersion/amplitude": ana.file.dispersion.amplitude,
            "mean_wavenumber/k_mean": ana.file.mean_wavenumber.k_mean,
            "ridge/omega": ana.file.ridge.omega,
            "transmission/decay_per_layer": ana.file.transmission.decay_per_layer,
        }
        for name, a in pairs.items():
            t.check(equal(f[name][()], a), "analysis %s equals analysis.h5" % name)
    t.check(equal(aread.frequency_map.amplitude, ana.file.frequency_map.amplitude), "read_analysis: frequency map")
    t.check(equal(aread.dispersion.amplitude, ana.file.dispersion.amplitude), "read_analysis: dispersion map")


def check_packing(t, out, prep):
    saved = gw.read_packing(os.path.join(out, "packing.h5"))
    t.check(equal(saved.packing.u, prep.packing.u), "read_packing: u equals the in-memory relaxation")
    t.check(equal(saved.packing.radius, prep.packing.radius), "read_packing: radii")
    t.check(prep.packing.u.shape == (len(prep.packing), 3), "u shape (N, 3)")


def check_stages(t, out, case, prep):
    """The stage functions write the same files as the command line."""
    mine = os.path.join(out, "module")
    summary = gw.run_modes_stage(case, prep, mine)
    t.check(summary["dofs"] > 0 and "window" in summary, "run_modes_stage returns the summary")
    with h5py.File(os.path.join(out, "modes.h5"), "r") as a, h5py.File(os.path.join(mine, "modes.h5"), "r") as b:
        t.check(equal(a["dos"][()], b["dos"][()]), "run_modes_stage: dos equals the command line's")
        t.check(equal(a["window/frequency"][()], b["window/frequency"][()]), "run_modes_stage: window equals")


def main():
    t = Checks()
    case = gw.load_case(SMALL_CASE)
    with tempfile.TemporaryDirectory(prefix="grainwave-py-") as tmp:
        run_cli("modes", SMALL_CASE, os.path.join(tmp, "modes"))
        run_cli("pulse", SMALL_CASE, os.path.join(tmp, "pulse"))
        prep = gw.prepare_packing(case)  # in memory: nothing read from tmp
        check_packing(t, os.path.join(tmp, "modes"), prep)
        check_modes(t, os.path.join(tmp, "modes"), case, prep)
        check_pulse(t, os.path.join(tmp, "pulse"), case, prep)
        check_stages(t, os.path.join(tmp, "modes"), case, prep)
    t.finish()


if __name__ == "__main__":
    main()

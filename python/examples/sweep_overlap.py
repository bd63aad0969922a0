"""A parameter sweep in Python: the P wave speed against the overlap
delta_bar with Hertz contacts (k_n = 3/2 k_H delta^(1/2), so V grows as
delta^(1/4)), from the crystal's closed form V = w0 h / 2 (docs/theory.md
section 9) and from the spectral function of a small relaxed packing with
Da = 2 delta_bar (slope of the mean wavenumbers, as `grainwave modes`).

    PYTHONPATH=build/python python3 python/examples/sweep_overlap.py out/py [--small]
"""

import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import grainwave as gw  # noqa: E402
from _example import arguments, saved  # noqa: E402

args = arguments(__doc__)
overlaps = np.array([0.5e-6, 1e-6, 2e-6]) if args.small else np.geomspace(0.25e-6, 4e-6, 7)
nz, moments = (20, 256) if args.small else (60, 1024)
law = gw.ContactLaw()
law.normal = "hertz"
closed, packing = [], []
for overlap in overlaps:
    spec = gw.FccSpec(overlap=overlap)
    closed.append(gw.p_wave_closed_form(spec, law).speed)
    text = ("[contact]\nmodel = \"hertz\"\n[packing]\nnz = %d\noverlap_m = %.17g\nradius_spread_overlaps = 2.0\nseed = 1\n"
            "[modes]\nkpm_moments = %d\nbins = 120\nnev = 0\n" % (nz, overlap, moments))
    case = gw.parse_case(text, "sweep")
    spectra = gw.ModesSystem(case, gw.prepare_packing(case)).spectra()
    packing.append(spectra.speed_P.speed)
    print("overlap %.3g m: V_P closed form %.1f m/s, packing %.1f m/s" % (overlap, closed[-1], packing[-1]))

fig, ax = plt.subplots(figsize=(6, 3.8))
ax.plot(overlaps * 1e6, closed, "o-", label="crystal, closed form w0 h / 2")
ax.plot(overlaps * 1e6, packing, "s--", label="packing Da = 2 delta_bar, S(k, f) slope")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_title("Hertz contacts: V_P ~ delta_bar^(1/4)")
ax.set_xlabel("overlap delta_bar [um]")
ax.set_ylabel("V_P [m/s]")
ax.legend()
fig.tight_layout()
saved(fig, os.path.join(args.output, "vp_vs_overlap.png"))

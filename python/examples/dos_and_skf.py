"""DOS and the spectral function S(k, f) of a relaxed packing (kernel
polynomial method, as `grainwave modes` computes them), with matplotlib.

    PYTHONPATH=build/python python3 python/examples/dos_and_skf.py out/py [--small]
"""

import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import grainwave as gw  # noqa: E402
from _example import arguments, case_text, saved  # noqa: E402

args = arguments(__doc__)
extra = "[modes]\nkpm_moments = %d\nbins = %d\nnev = 0\n" % ((256, 80) if args.small else (1024, 300))
case = gw.parse_case(case_text(args.small, extra), "dos_and_skf")
prep = gw.prepare_packing(case)
system = gw.ModesSystem(case, prep)
spectra = system.spectra()
f_khz = spectra.frequency / 1e3
print("%d DOFs, f_max %.1f kHz, V_P = %.1f m/s (mean wavenumber slope)"
      % (len(system.dofs), system.f_max_hz / 1e3, spectra.speed_P.speed))

fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(f_khz, spectra.dos * 1e3)
ax.set_xlabel("f [kHz]")
ax.set_ylabel("DOS [1/kHz]")
ax.set_title("density of states, %d DOFs (integral %.0f)" % (len(system.dofs), spectra.dos.sum() * (f_khz[1] - f_khz[0]) * 1e3))
fig.tight_layout()
saved(fig, os.path.join(args.output, "dos.png"))

fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True)
for ax, S, name in zip(axes, (spectra.S_P, spectra.S_S), ("P", "S")):
    extent = [spectra.k[0], spectra.k[-1], f_khz[0], f_khz[-1]]
    ax.imshow(np.log10(S.T + 1e-12), origin="lower", aspect="auto", extent=extent, cmap="magma")
    ax.set_xlabel("k [rad/m]")
    ax.set_title("log10 S(k, f), " + name)
axes[0].set_ylabel("f [kHz]")
fig.tight_layout()
saved(fig, os.path.join(args.output, "skf.png"))

"""A P pulse through a relaxed packing and the paper's Fig. 3 analogues: the
stress of one layer against time, and the frequency-space map |X(l, f)|.

    PYTHONPATH=build/python python3 python/examples/pulse_fig3.py out/py [--small]
"""

import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import grainwave as gw  # noqa: E402
from _example import arguments, case_text, saved  # noqa: E402

args = arguments(__doc__)
extra = "[pulse]\nduration_s = %g\n[analysis]\nlayer = %d\n" % ((3e-4, 10) if args.small else (1.5e-3, 10))
case = gw.parse_case(case_text(args.small, extra), "pulse_fig3")
prep = gw.prepare_packing(case)
rec = gw.run_pulse(case, prep)
if not rec.completed:
    raise SystemExit("pulse stopped: " + rec.message)
ana = gw.analyse_pulse(case, rec)
layer = ana.file.spectrum_layer
print("%d steps of %.3g s; %d clapping contacts; highest frequency %.2f kHz; V = %.1f m/s"
      % (rec.steps, rec.dt, rec.clapping_contacts, ana.highest_frequency_hz / 1e3, ana.speed.speed))

fig, ax = plt.subplots(figsize=(6, 3.5))
stress = rec.sigma_zz[:, layer] - rec.sigma_zz_static[layer]
ax.plot(rec.time * 1e3, stress)
ax.set_xlabel("t [ms]")
ax.set_ylabel("sigma_zz - sigma_zz0 [Pa]")
ax.set_title("stress of layer %d" % layer)
fig.tight_layout()
saved(fig, os.path.join(args.output, "stress_layer.png"))

fm = ana.file.frequency_map
fig, ax = plt.subplots(figsize=(6, 4))
f_khz = fm.frequency / 1e3
keep = f_khz <= 60
ax.imshow(np.log10(fm.amplitude[keep] + 1e-30), origin="lower", aspect="auto", cmap="viridis",
          extent=[0, rec.n_layers - 1, f_khz[0], f_khz[keep][-1]])
ax.set_xlabel("layer")
ax.set_ylabel("f [kHz]")
ax.set_title("log10 |X(layer, f)| [%s]" % ana.file.unit)
fig.tight_layout()
saved(fig, os.path.join(args.output, "frequency_space.png"))

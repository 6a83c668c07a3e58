"""armlock from Python, end to end: analyse a design, simulate it, plot the spectra.

Run from the repository after `pip install ./python`:

    MPLBACKEND=Agg python3 docs/python_example.py [OUT_DIR]

Writes OUT_DIR/python_example.png (default: the current directory) and prints the
figures it plots. CI runs it.
"""

import os
import sys

import matplotlib.pyplot as plt
import numpy as np

import armlock

out_dir = sys.argv[1] if len(sys.argv) > 1 else "."
os.makedirs(out_dir, exist_ok=True)

# 1. The design and its frequency-domain analysis (exact delay).
design = armlock.Design.preset("grace-fo")
a = armlock.analyze(design)
u = a.lower_ugf
print(f"{design.name}: stable={a.stable}, lower UGF {u['f'] * 1e3:.2f} mHz, "
      f"phase margin {u['phase_margin_deg']:.1f} deg")

# 2. An economized run: 2000 s at 4 kHz, saved at 10 Hz, with the shipped Doppler day.
run = armlock.simulate(design, model="econ", duration=2000.0, seed=3)
print(run)

# 3. Spectra of the locked and free-running master laser, after the lock's transient.
keep = run.t > 100.0
f, locked = armlock.asd(run["master"][keep], run.save_rate, "lpsd")
_, free = armlock.asd(run["master_free"][keep], run.save_rate, "lpsd")

# The loop's prediction: the free-running laser through 1/(1+L) of the economized loop.
econ = armlock.analyze(design, f, doppler=False).econ
predicted = free * np.abs(econ.sensitivity)
band = (f > 0.05) & (f < 2.0)
print(f"median locked/free ASD in 0.05..2 Hz: {np.median(locked[band] / free[band]):.3g} "
      f"(closed loop: {np.median(np.abs(econ.sensitivity[band])):.3g})")

fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 8))
ax1.loglog(a.f, np.abs(a.L), label="|L| (open loop)")
ax1.loglog(a.f, np.abs(a.sensitivity), label="|1/(1+L)| (suppression)")
ax1.axvline(u["f"], color="grey", ls=":", label=f"lower UGF {u['f'] * 1e3:.1f} mHz")
ax1.set(xlabel="frequency [Hz]", ylabel="magnitude", title=f"{design.name}: delayed loop")
ax1.set_xlim(1e-4, 1e4)
ax1.legend(fontsize=8)
ax2.loglog(f, free, label="free-running master")
ax2.loglog(f, locked, label="locked master (econ simulation)")
ax2.loglog(f, predicted, "k--", lw=1, label="free x |1/(1+L_econ)| (analysis)")
ax2.set(xlabel="frequency [Hz]", ylabel="ASD [Hz/sqrt(Hz)]",
        title=f"master laser frequency noise, seed {run.seed}")
ax2.legend(fontsize=8)
fig.tight_layout()
png = os.path.join(out_dir, "python_example.png")
fig.savefig(png, dpi=120)
print(f"wrote {png}")

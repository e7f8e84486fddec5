# %% [markdown]
# # A run and a tiny parameter study, read back with xarray
#
# Notebook-style: each `# %%` cell runs on its own in Jupyter / VS Code, and the
# whole file runs as a script (`.venv/bin/python examples/study_and_run.py [OUT]`,
# about 20 s once the vehicle is compiled). It
#
# 1. runs the paper's vehicle for 2 s at 300 km/h on a synthetic German
#    low-interference track and saves the run (states and output channels) to NetCDF;
# 2. loads the file with xarray and draws the leading wheelset's lateral
#    displacement and the lateral force and Y/Q of its left wheel;
# 3. runs a 2 x 2 full-factorial study whose response is an expression over the
#    run's outputs, max(abs(Y_L1))/mean(Q_L1) (the same numbers as `railsim study run`);
# 4. loads the study's `results.nc` with xarray and draws the level means.
#
# Every figure goes to the folder printed at the end (default `example_output/`).

# %%
from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files, no window
import matplotlib.pyplot as plt  # noqa: E402
import xarray as xr  # noqa: E402

import railsim  # noqa: E402
from railsim.stability.equilibrium import initial_state  # noqa: E402
from railsim.studies import load_study, run_study  # noqa: E402
from railsim.studies.report import render_report  # noqa: E402
from railsim.studies.store import StudyStore  # noqa: E402
from railsim.track import synthetic_track  # noqa: E402

OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "example_output")
OUT.mkdir(parents=True, exist_ok=True)
SPEED_KMH = 300.0
T_END = 2.0  # simulated time [s]

# %% [markdown]
# ## 1. One run on irregular track, saved with its output channels

# %%
speed = SPEED_KMH / 3.6  # SI inside: m/s
vehicle = railsim.load_vehicle(aero="steady").with_params(V=speed)
track = synthetic_track("german-low", speed * T_END + 100.0, seed=1)  # the distance covered and a margin [m]
vehicle = vehicle.with_track(track)
x0 = initial_state(vehicle, disturbance=0.0)  # the static equilibrium: the track alone excites the vehicle
result = railsim.simulate(vehicle, t_end=T_END, dt=1e-4, x0=x0, output_dt=1e-3)
run_file = result.save(OUT / "run.nc", outputs=True)
print(f"run: {result.status} ({result.message}); saved to {run_file}")

# %% [markdown]
# ## 2. The run read back with xarray

# %%
with xr.open_dataset(run_file) as ds:
    ds = ds.load()
fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
(1e3 * ds["y_w1"]).plot(ax=axes[0])
axes[0].set_ylabel("y_w1 [mm]")
(1e-3 * ds["Y_L1"]).plot(ax=axes[1])
axes[1].set_ylabel("Y_L1 [kN]")
ds["YQ_L1"].plot(ax=axes[2])
axes[2].set_ylabel("Y/Q left wheel 1 [-]")
for ax in axes:
    ax.set_title("")
    ax.grid(alpha=0.3)
axes[-1].set_xlabel("time [s]")
fig.suptitle(f"{SPEED_KMH:g} km/h on german-low (seed 1)")
run_figure = OUT / "run_time_histories.png"
fig.savefig(run_figure, dpi=110)
plt.close(fig)

# %% [markdown]
# ## 3. A tiny study: the peak lateral force of wheel L1 over its mean load
#
# Two factors at two levels (full factorial: 4 cases and the nominal vehicle).
# Rerunning the cell recomputes nothing: the cases are stored in `OUT/study/cases`.

# %%
study_file = OUT / "tiny_study.toml"
study_file.write_text(
    f"""
[study]
name = "peak Y/Q of wheel L1"
design = "full"
aero = "steady"

[study.response]  # the same as response = {{ kind = "expression", ... }} on one line
kind = "expression"
name = "Y_over_Q_L1"
expr = "max(abs(Y_L1))/mean(Q_L1)"
unit = "1"
best = "min"
speed_kmh = {SPEED_KMH:g}
t_end = 1.0
track = "german-low"
track_seed = 1

[[factor]]
param = "K_py"
levels = [6.0e6, 9.0e6]

[[factor]]
param = "C_sy"
levels = [4.7e4, 7.0e4]
"""
)
model = railsim.load_vehicle(aero="none")
units = {k: model.parameter_info.get(k, {}).get("unit", "") for k in model.param_names}
spec = load_study(study_file, known_params=units)
study_dir = OUT / "study"
run = run_study(spec, study_dir, workers=0, progress=False)  # 0: in this process (a pool needs a main guard)
store = StudyStore(study_dir)
report = render_report(study_dir, store.meta, sorted(store.records().values(), key=lambda r: r["case"]))
print(report["text"])

# %% [markdown]
# ## 4. The study's results read back with xarray

# %%
with xr.open_dataset(study_dir / "results.nc") as results:
    results = results.load()
factors = [str(f) for f in results["factor"].values]
fig, axes = plt.subplots(1, len(factors), figsize=(4.5 * len(factors), 3.6), sharey=True)
for ax, name in zip(axes, factors):
    values = results[f"{name}_value"]
    unit = values.attrs.get("units", "")
    ax.plot(values.values, results[f"{name}_mean"].values, "o-")
    ax.set_xlabel(f"{name} [{unit}]" if unit else name)
    ax.grid(alpha=0.3)
axes[0].set_ylabel(f"level mean of {results.attrs['response_name']}")
fig.suptitle(report["best_means"])
study_figure = OUT / "study_level_means.png"
fig.savefig(study_figure, dpi=110)
plt.close(fig)

# %%
figures = [run_figure, study_figure, *(study_dir / n for n in ("box_plots.png", "level_means.png"))]
print(f"{run.computed} case(s) computed, {run.reused} reused")
print(f"figures in {OUT.resolve()}: " + ", ".join(p.name for p in figures))

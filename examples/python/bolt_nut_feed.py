#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The bolt-nut feed of the paper on its PowerCube cell: the master holds the bolt still, the slave screws the nut on,
its spin matched to the thread pitch at every instant (eqs 16-18), solved at 1 kHz with slave_rates.
Plots the slave's joint rates and limit margins. Usage: bolt_nut_feed.py [out_dir]"""
import pathlib
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import coopkin  # noqa: E402

out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out")
out.mkdir(parents=True, exist_ok=True)

cell = coopkin.powercube_cell()  # the paper's two PowerCube arms
master = coopkin.ArmState([-0.61, 1.82, -1.13, 0.83, -0.89, -0.61])  # holds the bolt (master tool z: its axis)
start = coopkin.Grasp(r=[0.0, 0.0, 0.048])  # the nut 48 mm along the bolt axis, facing it (eq 7)
seed = coopkin.ArmState([0.33, 1.29, -0.59, -0.49, -0.76, 0.37])
placed = coopkin.slave_position(cell, master, seed, start)  # the slave joints that hold the nut there (IK)
if not placed.ok:
    sys.exit(f"slave_position: {placed.status.name}")
slave = coopkin.ArmState(placed.q)
pitch, feed, speed, ramp = 0.002, 0.001, 0.0005, 0.5  # m per turn, m, m/s, s
profile = coopkin.ScrewFeedProfile(coopkin.ScrewCoupling(pitch), start, feed, speed, ramp)
if not profile.valid():
    sys.exit(f"feed profile: {profile.status.name}")
options = coopkin.CooperationOptions(pose_gain=20.0)

dt = 1e-3
times = np.arange(0.0, profile.duration + dt, dt)
rates, margins, misalignment = [], [], []
lower, upper = cell.slave.lower, cell.slave.upper
for t in times:
    g = profile.grasp(t)  # r, theta and their rates at t (eq 18 holds at every t)
    r = coopkin.slave_rates(cell, master, slave, g, options=options)
    if not r.status.usable:
        sys.exit(f"t = {t:.3f} s: slave_rates {r.status.name}")
    q = np.asarray(slave.q) + r.qdot * dt + 0.5 * r.qddot * dt * dt
    slave = coopkin.ArmState(q, r.qdot)
    rates.append(r.qdot)
    margins.append(np.minimum(q - lower, upper - q) / (upper - lower))
    bolt = coopkin.forward_kinematics(cell.master, master.q)
    nut = cell.slave_base @ coopkin.forward_kinematics(cell.slave, slave.q)
    misalignment.append(coopkin.axis_misalignment(bolt, nut).offset)

rates, margins = np.array(rates), np.array(margins)
end = profile.grasp(profile.duration)
turns = (start.theta - end.theta) / (2 * np.pi)
print(f"fed {profile.fed(profile.duration) * 1e3:.3f} mm in {profile.duration:.2f} s, {turns:.3f} turns "
      f"(feed / pitch = {feed / pitch:.3f}); worst axis offset {max(misalignment) * 1e3:.4f} mm; least limit "
      f"margin {margins.min() * 100:.1f} % of a range")

fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
for j in range(6):
    a.plot(times, rates[:, j], label=f"joint {j + 1}")
    b.plot(times, margins[:, j] * 100)
a.set_ylabel("slave joint rate [rad/s]")
a.legend(fontsize=7, ncol=3)
b.set_ylabel("limit margin [% of range]")
b.set_xlabel("t [s]")
fig.suptitle("bolt-nut feed: the nut's spin matched to the pitch (coopkin.ScrewFeedProfile)")
path = out / "bolt_nut_feed.png"
fig.savefig(path, dpi=90)
print(f"plot: {path}")
sys.exit(0 if abs(turns - feed / pitch) < 1e-9 and max(misalignment) < 1e-4 and margins.min() > 0 else 1)

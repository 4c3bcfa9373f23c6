#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Two arms carry a box: the cell comes from one URDF (a 6R master and a 7R slave under `world`), the master follows
its plan, the slave is solved from it at 1 kHz so that the grasp never breaks (slave_rates, eqs 8-13).
Plots the slave's joint rates and limit margins. Usage: dual_arm_carry.py [out_dir]"""
import pathlib
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import coopkin  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out")
out.mkdir(parents=True, exist_ok=True)

cell = coopkin.load_urdf_model(str(ROOT / "tests" / "data" / "robots" / "two_arm_cell.urdf"))
pair = cell.pair(("left_base_link", "left_flange"), ("right_link_0", "right_flange"))  # slave base from the file
master = coopkin.ArmState([0.3, -1.2, 1.4, -1.7, -1.6, 0.2])
slave = coopkin.ArmState([0.4, 0.7, -0.3, -1.3, 0.2, 0.9, 0.1])
grasp = coopkin.closing_grasp(pair, master, slave)  # the box: the slave tool in the master tool, held from now on
options = coopkin.CooperationOptions(pose_gain=20.0)  # eq 8's closed loop: drift of the integration corrected

dt, T = 1e-3, 4.0
q0 = np.asarray(master.q)
amp = np.array([0.15, 0.1, -0.1, 0.1, 0.1, 0.0])  # the master's plan: a smooth sweep of its joints
times = np.arange(0.0, T, dt)
rates, margins, closure, flagged = [], [], [], 0
lower, upper = pair.slave.lower, pair.slave.upper
for t in times:
    w = np.pi / T  # out and back along one side of the sweep
    master = coopkin.ArmState(q0 + amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w * w * np.sin(w * t))
    r = coopkin.slave_rates(pair, master, slave, grasp, options=options)
    if not r.status.usable:
        sys.exit(f"t = {t:.3f} s: slave_rates {r.status.name}")
    flagged += r.limits.any()
    q = np.asarray(slave.q) + r.qdot * dt + 0.5 * r.qddot * dt * dt  # one tick of the slave's servo
    slave = coopkin.ArmState(q, r.qdot)
    rates.append(r.qdot)
    margins.append(np.minimum(q - lower, upper - q) / (upper - lower))
    closure.append(r.diagnostics.closure_position)

rates, margins = np.array(rates), np.array(margins)
worst = max(closure)
print(f"{len(times)} ticks: worst closure error {worst * 1e3:.4f} mm, least limit margin "
      f"{margins.min() * 100:.1f} % of a range, {flagged} ticks with a limit flag")

fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
for j in range(pair.slave.size):
    a.plot(times, rates[:, j], label=pair.slave.joint_names[j])
    b.plot(times, margins[:, j] * 100)
a.set_ylabel("slave joint rate [rad/s]")
a.legend(fontsize=7, ncol=4)
b.set_ylabel("limit margin [% of range]")
b.set_xlabel("t [s]")
fig.suptitle("dual-arm carry: the slave solved from the master (coopkin.slave_rates)")
path = out / "dual_arm_carry.png"
fig.savefig(path, dpi=90)
print(f"plot: {path}")
sys.exit(0 if worst < 1e-4 and margins.min() > 0 else 1)

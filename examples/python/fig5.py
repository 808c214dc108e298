"""Fig. 5 of the paper from Python: the end effector's path and its bell-shaped speed,
arriving exactly at t_f (paper case 1).  python3 examples/python/fig5.py [OUT.png]"""
import sys
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import kairos

run = kairos.load("scenarios/paper/case1.toml").run()
tr = run.trajectory(run.arms[0])
fig, (path, speed) = plt.subplots(1, 2, figsize=(10, 4))
path.plot(tr["x"], tr["y"]); path.set(xlabel="x [m]", ylabel="y [m]", aspect="equal")
speed.plot(tr["t"], np.hypot(tr["vx"], tr["vy"])); speed.set(xlabel="t [s]", ylabel="|v| [m/s]")
fig.savefig(sys.argv[1] if len(sys.argv) > 1 else "fig5.png")
print("arrival error [m]:", run.summary["arms"][0]["tasks"][0]["arrival_error"])

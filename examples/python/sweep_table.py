"""A sweep's table with pandas: the paper's case 1 over t_f and beta, the arrival error
plotted against t_f, one line per beta.  python3 examples/python/sweep_table.py [OUT_DIR]"""
import os
import sys
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
import kairos

out = sys.argv[1] if len(sys.argv) > 1 else "sweeps/paper-tf-beta"
table = kairos.sweep("scenarios/sweeps/paper-tf-beta.toml", out=out, threads=2)
tf, beta = "arms[0].tasks[0].t_f", "arms[*].controller.beta"
fast = table[table["arms[0].controller.p"] == 8.0]
peak = fast.pivot(index=tf, columns=beta, values="arrival_error")
print(peak.to_string(float_format="%.1e"))
ax = peak.plot(marker="o", xlabel="t_f [s]", ylabel="arrival error [m]", logy=True, title="p = 8")
ax.figure.savefig(os.path.join(out, "arrival-error.png"))

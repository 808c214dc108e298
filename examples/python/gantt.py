"""The four-arm cell's schedule as a Gantt chart, from its DataFrame (kairos.Schedule).
python3 examples/python/gantt.py [OUT.png]"""
import sys
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
import kairos

sch = kairos.load("scenarios/cell/four-arms.toml").schedule()
df = sch.to_pandas()
print(df[["arm", "task", "start", "t_f", "arrival", "min_t_f"]].to_string(index=False))
fig, ax = plt.subplots(figsize=(8, 3))
for i, (arm, rows) in enumerate(df.groupby("arm", sort=False)):
    ax.barh(i, rows["t_f"], left=rows["start"], label=arm)
ax.set(yticks=range(df["arm"].nunique()), yticklabels=df["arm"].unique(), xlabel="t [s]",
       title=f"makespan {sch.makespan:.3f} s (lower bound {sch.lower_bound:.3f} s)")
fig.savefig(sys.argv[1] if len(sys.argv) > 1 else "gantt.png")

#!/usr/bin/env python3
"""kairos against its peers, measured in one invocation: MuJoCo (the same arm stepped with
RK4 at dt = 1 ms, contacts off) and pinocchio (the same arm's crba + nonLinearEffects).

Dev-only, not part of .ci/run:

    pip install mujoco pin
    python3 benches/peers/peers.py            # then paste its table into docs/performance.md

Before anything is timed, both peers are built from kairos's own numbers (the links,
gravity and joint states that `cargo run --example model_terms` prints: the two 3-link
arms the core benches time) and checked against kairos's M(q), h(q, qd) + g(q) and J(q)
to 1e-12 (relative to each term's size); a peer that disagrees stops the script. Then it
times the peers here and runs kairos's criterion benches (`cargo bench --bench core`) in
the same invocation, and prints the ratios as a markdown table:

- tick: kairos's controller + exact RK4 tick (3 links) / one MuJoCo `mj_step` (RK4);
- model: kairos's M, h, g, J, J'q', M_x (3 links) / pinocchio's crba + nonLinearEffects;
- paper case: kairos's paper case 3, 5 000 ticks sampled (controller, plant, monitors,
  summary) / 5 000 MuJoCo RK4 steps of the same arm (plant only).

MuJoCo's steps are timed in its C rollout (`mujoco.rollout`, no Python per step) when the
module has it, else as a Python loop of `mj_step` (its per-call overhead included, said
in the table). Pinocchio is timed through its Python bindings: each call's binding
overhead is in its figure, so the table also gives the figure less two bare binding calls
(a call of `pin.neutral`, measured and printed) — close to the native cost.
"""

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-12


def kairos_terms():
    out = subprocess.run(
        ["cargo", "run", "--quiet", "--release", "--example", "model_terms"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    return json.loads(out)


def mjcf(arm, dt):
    """The arm as MJCF: hinges about z in the x-y plane, gravity in the plane, RK4."""
    gx, gy = arm["gravity"]
    bx, by = arm["base"]
    body = ""
    close = ""
    offset = 0.0
    for i, l in enumerate(arm["links"]):
        inertia = l["inertia"]
        body += (
            f'<body name="l{i}" pos="{offset!r} 0 0">'
            f'<joint name="j{i}" type="hinge" axis="0 0 1" damping="0" armature="0"/>'
            f'<inertial pos="{l["com"]!r} 0 0" mass="{l["mass"]!r}" '
            f'diaginertia="{inertia!r} {inertia!r} {inertia!r}"/>'
        )
        close = "</body>" + close
        offset = l["length"]
    site = f'<site name="ee" pos="{offset!r} 0 0"/>'
    return (
        f'<mujoco><option timestep="{dt!r}" integrator="RK4" gravity="{gx!r} {gy!r} 0">'
        f'<flag contact="disable"/></option>'
        f'<worldbody><body name="base" pos="{bx!r} {by!r} 0">{body}{site}{close}</body>'
        f"</worldbody></mujoco>"
    )


def close_to(name, peer, mine, what):
    peer = np.asarray(peer, dtype=float)
    mine = np.asarray(mine, dtype=float)
    scale = max(1.0, float(np.abs(mine).max()))
    err = float(np.abs(peer - mine).max()) / scale
    if not err <= TOL:
        sys.exit(f"{what} disagrees with kairos on {name}: {err:.3e} > {TOL} (relative)\n"
                 f"peer:\n{peer}\nkairos:\n{mine}")
    return err


def mujoco_check(arm, dt):
    import mujoco
    m = mujoco.MjModel.from_xml_string(mjcf(arm, dt))
    d = mujoco.MjData(m)
    d.qpos[:] = arm["q"]
    d.qvel[:] = arm["qd"]
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    jacp = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jacp, None, m.site("ee").id)
    hg = np.add(arm["h"], arm["g"])
    return max(
        close_to(arm["name"], full, arm["M"], "MuJoCo M"),
        close_to(arm["name"], d.qfrc_bias, hg, "MuJoCo h + g"),
        close_to(arm["name"], jacp[:2], arm["J"], "MuJoCo J"),
    ), (m, d)


def pinocchio_model(arm):
    import pinocchio as pin
    model = pin.Model()
    gx, gy = arm["gravity"]
    model.gravity.linear = np.array([gx, gy, 0.0])
    parent = 0
    place = pin.SE3(np.eye(3), np.array([arm["base"][0], arm["base"][1], 0.0]))
    for i, l in enumerate(arm["links"]):
        jid = model.addJoint(parent, pin.JointModelRZ(), place, f"j{i}")
        inertia = pin.Inertia(l["mass"], np.array([l["com"], 0.0, 0.0]),
                              np.eye(3) * l["inertia"])
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent = jid
        place = pin.SE3(np.eye(3), np.array([l["length"], 0.0, 0.0]))
    ee = model.addFrame(pin.Frame("ee", parent, 0, place, pin.FrameType.OP_FRAME))
    return model, ee


def pinocchio_check(arm):
    import pinocchio as pin
    model, ee = pinocchio_model(arm)
    data = model.createData()
    q = np.array(arm["q"])
    v = np.array(arm["qd"])
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    nle = pin.nonLinearEffects(model, data, q, v)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    jac = pin.getFrameJacobian(model, data, ee, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    hg = np.add(arm["h"], arm["g"])
    return max(
        close_to(arm["name"], mass, arm["M"], "pinocchio M"),
        close_to(arm["name"], nle, hg, "pinocchio h + g"),
        close_to(arm["name"], jac[:2], arm["J"], "pinocchio J"),
    ), (model, data, q, v)


def best_of(fn, repeats, *args):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best


def time_mujoco(m, d, steps, repeats):
    """Seconds per RK4 step, and how it was timed."""
    import mujoco
    try:
        from mujoco import rollout
    except ImportError:
        rollout = None
    state_size = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state = np.zeros(state_size)
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    if rollout is not None:
        def run():
            rollout.rollout(m, d, state, nstep=steps)
        run()
        return best_of(run, repeats) / steps, "C rollout"

    def loop():
        mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        for _ in range(steps):
            mujoco.mj_step(m, d)
    loop()
    return best_of(loop, repeats) / steps, "Python loop of mj_step"


def time_pinocchio(model, data, q, v, calls, repeats):
    import pinocchio as pin

    def run():
        for _ in range(calls):
            pin.crba(model, data, q)
            pin.nonLinearEffects(model, data, q, v)

    def floor():
        for _ in range(calls):
            pin.neutral(model)
    run()
    return best_of(run, repeats) / calls, best_of(floor, repeats) / calls


UNITS = {"ps": 1e-12, "ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}


def kairos_benches():
    """kairos's criterion benches: name -> seconds (the estimate's middle value)."""
    wanted = "model/3-link|plant/sampled tick|paper/case 3, 5000 ticks, sampled$"
    out = subprocess.run(
        ["cargo", "bench", "--bench", "core", "--", "--noplot", wanted],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    found = {}
    name = None
    for line in out.splitlines():
        m = re.match(r"\s*time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]", line)
        if m and name:
            found[name] = float(m.group(1)) * UNITS[m.group(2)]
            name = None
        elif line.strip() and not line.startswith(" "):
            name = line.split("  ")[0].strip()
            inline = re.search(r"time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]", line)
            if inline:
                found[name] = float(inline.group(1)) * UNITS[inline.group(2)]
                name = None
    return found


def pick(found, prefix):
    for k, v in found.items():
        if k.startswith(prefix):
            return v
    sys.exit(f"kairos bench {prefix!r} not found in: {sorted(found)}")


def fmt(seconds):
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("ns", 1e-9)):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds / 1e-9:.3g} ns"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=5000, help="MuJoCo steps per timing")
    ap.add_argument("--calls", type=int, default=20000, help="pinocchio calls per timing")
    ap.add_argument("--repeats", type=int, default=15, help="timings; the best is kept")
    a = ap.parse_args()

    import mujoco
    import pinocchio as pin

    terms = kairos_terms()
    dt = terms["dt"]
    arms = {arm["name"]: arm for arm in terms["arms"]}
    checks = []
    for arm in terms["arms"]:
        e_mj, mj = mujoco_check(arm, dt)
        e_pin, pn = pinocchio_check(arm)
        checks.append((arm["name"], e_mj, e_pin))
        arm["mujoco"], arm["pinocchio"] = mj, pn
    paper, bench = arms["paper case 3"], arms["model bench"]

    step, how = time_mujoco(*paper["mujoco"], a.steps, a.repeats)
    pin_call, pin_floor = time_pinocchio(*bench["pinocchio"], a.calls, a.repeats)
    found = kairos_benches()
    model = pick(found, "model/3-link")
    tick = pick(found, "plant/sampled tick")
    case = pick(found, "paper/case 3, 5000 ticks, sampled")

    print(f"Peers: MuJoCo {mujoco.__version__} ({how}), pinocchio {pin.__version__} "
          f"(Python bindings; a bare binding call costs {fmt(pin_floor)}); kairos "
          f"`cargo bench --bench core`; one invocation of benches/peers/peers.py.\n")
    print("| arm | M, h + g, J: MuJoCo vs kairos | pinocchio vs kairos |")
    print("| --- | --- | --- |")
    for name, e_mj, e_pin in checks:
        print(f"| {name} | {e_mj:.1e} | {e_pin:.1e} |")
    print("\n| figure | kairos | peer | ratio |")
    print("| --- | --- | --- | --- |")
    print(f"| controller + exact RK4 tick, 3 links / MuJoCo `mj_step` RK4 | {fmt(tick)} "
          f"| {fmt(step)} | **{tick / step:.3f}×** |")
    print(f"| model M, h, g, J, J̇q̇, M_x, 3 links / pinocchio crba + nonLinearEffects "
          f"| {fmt(model)} | {fmt(pin_call)} | **{model / pin_call:.3f}×** |")
    native = pin_call - 2 * pin_floor
    print(f"| same, pinocchio less its two binding calls (≈ native) "
          f"| {fmt(model)} | {fmt(native)} | **{model / native:.3f}×** |")
    print(f"| paper case 3, 5 000 ticks sampled / 5 000 MuJoCo RK4 steps | {fmt(case)} "
          f"| {fmt(step * 5000)} | **{case / (step * 5000):.3f}×** |")


if __name__ == "__main__":
    main()

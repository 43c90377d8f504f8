# The paper-style PyBullet arm under the same commands as PuckHit's arm: step responses, white-noise
# commands (the paper's exploration) and puck physics. Prints the figures; writes CSVs to $OUT
# (default: <tmp>/fidelity_out).
# usage (from the project root): python crates/env/benches/anchors/bullet_iiwa_fidelity.py MODE ROBOT CTRL
#   MODE  a (0.5 m/s steps along ±x, ±y, ±z, a diagonal) | b (white noise, 5 seeds) | c (puck shots)
#   ROBOT kuka   : pybullet_data's kuka_iiwa/model.urdf + a striker link (0.12 m rod, mallet r 0.03 m)
#         iiwa14 : the project's crates/env/robots/iiwa14.urdf (KUKA's torques) + a mallet link
#   CTRL  vel100 : each step q_ik = calculateInverseKinematics(striker, p + v*dt, tool axis down;
#                  maxNumIterations=100, residualThreshold=1e-7), VELOCITY_CONTROL at (q_ik - q)/dt,
#                  forces = URDF effort. PyBullet does not enforce URDF joint speed limits.
#         vel20  : the same with PyBullet's default IK settings
#         pos100 : POSITION_CONTROL to q_ik with PyBullet's default gains (realises ~0.1 of a command)
# 240 Hz, one physics step per control step (PB_SUBSTEPS=4 for the puck: at 1 the thin puck sinks
# and tunnels through a rim at 5 m/s). Start (-0.6, 0, 0.10), base (-1.15, 0, -0.1), PuckHit's
# table and puck defaults. White noise: numpy default_rng(seed).standard_normal((1400, 3)), seeds
# 0-4, written to $OUT/noise_seed<k>.txt so the Rust side can replay the same commands.
# Measured 2026-12-17 (kuka, vel100): 0.5 m/s steps realised 1.0 at step 5 on every axis, tilt
# <= 0.006 rad; white noise slope (realised on commanded, x) 1.00 / 1.03 / 0.48 at sigma 0.1 / 0.3 / 1;
# the elbow reaches 1.55x KUKA's speed limit to keep the tool vertical in a 0.5 m/s radial move.
import os, sys, tempfile, numpy as np, pybullet as p, pybullet_data

DT = 1 / 240
START = np.array([-0.6, 0.0, 0.10])
BASE = [-1.15, 0.0, -0.1]
NOMINAL = [0, 0.6, 0, -1.6, 0, 0.94, 0]
OUT = os.environ.get("OUT", os.path.join(tempfile.gettempdir(), "fidelity_out"))
EE = 7  # striker/mallet link index (after the 7 revolute joints)
# tool axis down, roll as at the Rust nominal posture (a half turn about y)
DOWN = p.getQuaternionFromEuler([0, np.pi, 0])
# Rust EnvConfig defaults
HL, HW, RIM_W, RIM_H, THICK = 0.98, 0.51, 0.04, 0.02, 0.05
PUCK_R, PUCK_H, PUCK_M = 0.03165, 0.0049, 0.013
MU_TABLE, MU_RIM, E_RIM, E_EE = 0.1, 0.1, 0.8, 0.5
EE_R = 0.03

STRIKER_KUKA = """
  <joint name="striker_joint" type="fixed">
    <parent link="lbr_iiwa_link_7"/><child link="striker"/>
    <origin xyz="0 0 0.165" rpy="0 0 0"/>
  </joint>
  <link name="striker">
    <inertial><origin xyz="0 0 -0.06"/><mass value="0.2"/>
      <inertia ixx="0.00025" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.00003"/></inertial>
    <collision><origin xyz="0 0 -0.06"/><geometry><cylinder radius="0.015" length="0.12"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><cylinder radius="0.03" length="0.06"/></geometry></collision>
  </link>
</robot>"""
MALLET_IIWA14 = """
  <joint name="mallet_joint" type="fixed">
    <parent link="link_7"/><child link="mallet"/>
    <origin xyz="0 0 0.165" rpy="0 0 0"/>
  </joint>
  <link name="mallet">
    <inertial><origin xyz="0 0 0"/><mass value="0.001"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><cylinder radius="0.03" length="0.06"/></geometry></collision>
  </link>
</robot>"""


def urdf(robot):
    if robot == "kuka":
        d = os.path.join(pybullet_data.getDataPath(), "kuka_iiwa")
        text = open(os.path.join(d, "model.urdf")).read()
        text = text.replace('filename="meshes/', f'filename="{d}/meshes/')
        text = text.replace("</robot>", STRIKER_KUKA)
    else:
        text = open(next(iter(sorted(__import__("glob").glob("**/iiwa14.urdf", recursive=True))), "crates/env/robots/iiwa14.urdf")).read()
        text = text.replace("</robot>", MALLET_IIWA14)
    path = os.path.join(tempfile.mkdtemp(), f"{robot}_striker.urdf")
    open(path, "w").write(text)
    return path


def table_scene():
    table = p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=[HL + RIM_W, HW + RIM_W, THICK / 2]),
                              basePosition=[0, 0, -THICK / 2])
    p.changeDynamics(table, -1, lateralFriction=MU_TABLE, restitution=0.0)
    rims = []
    for he, c in [((HL + RIM_W, RIM_W / 2, RIM_H / 2), (0, HW + RIM_W / 2, RIM_H / 2)),
                  ((HL + RIM_W, RIM_W / 2, RIM_H / 2), (0, -HW - RIM_W / 2, RIM_H / 2)),
                  ((RIM_W / 2, HW, RIM_H / 2), (HL + RIM_W / 2, 0, RIM_H / 2)),
                  ((RIM_W / 2, HW, RIM_H / 2), (-HL - RIM_W / 2, 0, RIM_H / 2))]:
        r = p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=he), basePosition=c)
        p.changeDynamics(r, -1, lateralFriction=MU_RIM, restitution=E_RIM)
        rims.append(r)
    # Bullet multiplies friction and restitution coefficients: puck 1.0 leaves table/rim values.
    puck = p.createMultiBody(PUCK_M, p.createCollisionShape(p.GEOM_CYLINDER, radius=PUCK_R, height=PUCK_H),
                             basePosition=[0.6, 0.4, PUCK_H / 2])
    p.changeDynamics(puck, -1, lateralFriction=1.0, restitution=1.0, linearDamping=0.0,
                     angularDamping=1 - np.exp(-0.5))
    return table, rims, puck


def world():
    p.resetSimulation()
    p.setGravity(0, 0, -9.81)
    p.setTimeStep(DT)
    # PB_SUBSTEPS: Bullet substeps per 1/240 s step (default 1; the puck tunnels at 3-5 m/s there)
    p.setPhysicsEngineParameter(numSubSteps=int(os.environ.get("PB_SUBSTEPS", "1")))
    return table_scene()


class Arm:
    def __init__(self, robot, ctrl, table):
        self.id = p.loadURDF(urdf(robot), basePosition=BASE, useFixedBase=True)
        self.table, self.ctrl = table, ctrl
        self.joints = list(range(7))
        self.effort = [p.getJointInfo(self.id, j)[10] for j in self.joints]
        p.changeDynamics(self.id, EE, restitution=E_EE, lateralFriction=0.2)
        for j, q in zip(self.joints, NOMINAL):
            p.resetJointState(self.id, j, q, 0)
        for _ in range(300):
            q = p.calculateInverseKinematics(self.id, EE, START.tolist(), DOWN, maxNumIterations=1000,
                                             residualThreshold=1e-10)
            for j in self.joints:
                p.resetJointState(self.id, j, q[j], 0)
            if np.linalg.norm(self.pos() - START) < 1e-5 and self.tilt() < 1e-4:
                break
        print(f"start striker {self.pos()}, tilt {self.tilt():.5f}, q {np.round(self.q(), 4).tolist()}",
              file=sys.stderr)

    def q(self):
        return np.array([s[0] for s in p.getJointStates(self.id, self.joints)])

    def state(self):
        s = p.getLinkState(self.id, EE, computeForwardKinematics=1)
        return np.array(s[4]), s[5]

    def pos(self):
        return self.state()[0]

    def tilt(self):
        axis = np.array(p.getMatrixFromQuaternion(self.state()[1])).reshape(3, 3)[:, 2]
        return float(np.arccos(np.clip(-axis[2], -1, 1)))

    def command(self, v):
        target = self.pos() + np.asarray(v) * DT
        kw = {} if self.ctrl.endswith("20") else dict(maxNumIterations=100, residualThreshold=1e-7)
        q_ik = np.array(p.calculateInverseKinematics(self.id, EE, target.tolist(), DOWN, **kw))[:7]
        if self.ctrl.startswith("vel"):
            qd = (q_ik - self.q()) / DT
            p.setJointMotorControlArray(self.id, self.joints, p.VELOCITY_CONTROL,
                                        targetVelocities=qd.tolist(), forces=self.effort)
        else:
            p.setJointMotorControlArray(self.id, self.joints, p.POSITION_CONTROL,
                                        targetPositions=q_ik.tolist(), forces=self.effort)

    def contacts(self):
        pts = [c for c in p.getContactPoints(self.id, self.table) if c[8] <= 1e-4]
        striker = any(c[3] == EE for c in pts)
        links = 0
        for c in pts:
            if 0 <= c[3] < EE:
                links |= 1 << c[3]
        return int(striker), links


def drive(arm, n, cmd):
    prev = arm.pos()
    rows = []
    for k in range(n):
        a = np.clip(cmd(k, prev), -2.0, 2.0)
        arm.command(a)
        p.stepSimulation()
        pos = arm.pos()
        v = (pos - prev) / DT
        s, l = arm.contacts()
        rows.append([*a, *v, *pos, arm.tilt(), s, l])
        prev = pos
    return rows


def save(name, header, rows):
    with open(f"{OUT}/{name}.csv", "w") as f:
        f.write(header + "\n")
        for r in rows:
            f.write(",".join(repr(float(x)) if not isinstance(x, int) else str(x) for x in r) + "\n")


HEAD = "cx,cy,cz,vx,vy,vz,px,py,pz,tilt,contact,links"


def slow_mean(pos):
    t = np.array([START[0] + 0.15, START[1], 0.05])  # 0.70 m from the base (0.3 ahead is out of reach)
    e = t - pos
    n = np.linalg.norm(e)
    return e * (0.2 / n if n > 0.2 else 1.0)


def summary_a(tag, name, rows, d):
    v = np.array([r[3:6] for r in rows]); u = np.array(d, float)
    along = v @ u / 0.5
    tilt = max(r[9] for r in rows)
    print(f"{tag} step {name}: realised {along[4]:.2f} / {along[9]:.2f} / {along[19]:.2f} / {along[49]:.2f} "
          f"at steps 5/10/20/50, max tilt {tilt:.3f} rad")


def summary_b(tag, mean, sigma, seed, rows):
    c = np.array([r[0:3] for r in rows]); v = np.array([r[3:6] for r in rows])
    cc = c[:, 0] - c[:, 0].mean()
    slope = float(cc @ (v[:, 0] - v[:, 0].mean()) / (cc @ cc))
    print(f"{tag} noise mean={mean} sigma={sigma} seed={seed}: slope {slope:.2f}, "
          f"max tilt {max(r[9] for r in rows):.3f} rad, contacts {sum(r[10] for r in rows)}")


def main():
    mode, robot, ctrl = sys.argv[1:4]
    tag = f"pb-{robot}-{ctrl}"
    os.makedirs(OUT, exist_ok=True)
    p.connect(p.DIRECT)
    if mode == "a":
        s = np.sqrt(0.5)
        for name, d in [("px", [1, 0, 0]), ("mx", [-1, 0, 0]), ("py", [0, 1, 0]), ("my", [0, -1, 0]),
                        ("pz", [0, 0, 1]), ("mz", [0, 0, -1]), ("diag", [s, s, 0])]:
            table, _, _ = world()
            arm = Arm(robot, ctrl, table)
            rows = drive(arm, 100, lambda k, pos: 0.5 * np.array(d, float))
            save(f"{tag}_A_{name}", HEAD, rows)
            summary_a(tag, name, rows, d)
    elif mode == "b":
        for seed in range(5):
            noise = np.random.default_rng(seed).standard_normal((1400, 3))
            np.savetxt(f"{OUT}/noise_seed{seed}.txt", noise)
            for mean in ["zero", "slow"]:
                for sigma in [0.1, 0.3, 1.0]:
                    table, _, _ = world()
                    arm = Arm(robot, ctrl, table)
                    f = (lambda k, pos: slow_mean(pos) + sigma * noise[k]) if mean == "slow" \
                        else (lambda k, pos: sigma * noise[k])
                    rows = drive(arm, 1400, f)
                    save(f"{tag}_B_{mean}_{sigma}_{seed}", HEAD, rows)
                    summary_b(tag, mean, sigma, seed, rows)
    elif mode == "c":
        tag = "pb" if os.environ.get("PB_SUBSTEPS", "1") == "1" else f"pb-sub{os.environ['PB_SUBSTEPS']}"
        for name, at, v, n in [("shot1", [-0.5, 0.2], [1.0, 0.0], 2400), ("shot3", [-0.5, 0.2], [3.0, 0.0], 2400),
                               ("rim5", [0.5, 0.2], [5.0, 0.0], 240), ("rest", [0.3, 0.2], [0.0, 0.0], 2400)]:
            _, _, puck = world()
            p.resetBasePositionAndOrientation(puck, [at[0], at[1], PUCK_H / 2], [0, 0, 0, 1])
            p.resetBaseVelocity(puck, [v[0], v[1], 0], [0, 0, 0])
            rows = [[0, at[0], at[1], PUCK_H / 2, v[0], v[1], 0, 0, 0, 1]]
            for k in range(1, n + 1):
                p.stepSimulation()
                pos, orn = p.getBasePositionAndOrientation(puck)
                lin, _ = p.getBaseVelocity(puck)
                ax = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]
                rows.append([k * DT, *pos, *lin, *ax])
            save(f"{tag}_C_{name}", "t,px,py,pz,vx,vy,vz,ax,ay,az", rows)
            xy = np.array([[r[1], r[2]] for r in rows]); sp = np.hypot([r[4] for r in rows], [r[5] for r in rows])
            path = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
            print(f"{tag} puck {name}: path {path:.3f} m, final speed {sp[-1]:.3f} m/s, lowest z {min(r[3] for r in rows):.4f} m")


if __name__ == "__main__":
    main()

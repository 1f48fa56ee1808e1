"""The paper's simulation stack beside getup's: PyBullet stepping an A1 under a 500 Hz PD loop.

The paper trained in PyBullet with its own PD controller at 500 Hz (III.C). This measures what
that stack gives on this machine, the way `getup bench` measures MuJoCo ("raw physics"): one
core, the robot dropped in a random fallen pose every 10 s of simulated time, random PD targets
held for 20 physics steps (one 25 Hz policy period), joint states read and PD torques applied at
every physics step, as a PD loop in Python must. The A1 is pybullet_data's (Unitree's URDF, the
collision shapes it gives), with getup's A1 gains (kp 100, kd 2) and torque limit (33.5 N m).

    pip install pybullet
    python python/examples/pybullet_speed.py --seconds 10
    getup bench --robots a1 --seconds 10     # the same measure on MuJoCo, and the task's rate

Prints physics steps per second, and the policy steps per second that gives (20 physics steps
each) before any learning or observation work. `--pybullet-motors` leaves the PD to PyBullet's own
position motors (set once per policy step, in C++), which measures the physics engine alone.
"""

import argparse
import math
import random
import time

import pybullet as p
import pybullet_data

PD_HZ = 500.0
SUBSTEPS = 20  # 500 Hz PD under a 25 Hz policy
KP, KD, TORQUE_LIMIT = 100.0, 2.0, 33.5
DROP_EVERY = 5000  # physics steps: 10 s simulated


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--pybullet-motors", action="store_true")
    args = parser.parse_args()

    rng = random.Random(args.seed)
    p.connect(p.DIRECT)
    p.setAdditionalSearchPath(pybullet_data.getDataPath())
    p.setGravity(0, 0, -9.81)
    p.setTimeStep(1.0 / PD_HZ)
    p.loadURDF("plane.urdf")
    robot = p.loadURDF("a1/a1.urdf", [0, 0, 0.4])
    joints = [
        j
        for j in range(p.getNumJoints(robot))
        if p.getJointInfo(robot, j)[2] == p.JOINT_REVOLUTE
    ]
    limits = [p.getJointInfo(robot, j)[8:10] for j in joints]
    # Torque control: PyBullet's own velocity motors off, as a PD loop of one's own needs.
    p.setJointMotorControlArray(robot, joints, p.VELOCITY_CONTROL, forces=[0.0] * len(joints))

    def drop() -> None:
        roll, pitch, yaw = (rng.uniform(-math.pi, math.pi) for _ in range(3))
        quat = p.getQuaternionFromEuler([roll, pitch * 0.5, yaw])
        p.resetBasePositionAndOrientation(robot, [0, 0, 0.45], quat)
        p.resetBaseVelocity(robot, [0, 0, 0], [0, 0, 0])
        for j, (lo, hi) in zip(joints, limits):
            p.resetJointState(robot, j, rng.uniform(lo, hi), 0.0)

    drop()
    steps = 0
    start = time.perf_counter()
    while time.perf_counter() - start < args.seconds:
        targets = [rng.uniform(lo, hi) for lo, hi in limits]
        if args.pybullet_motors:
            p.setJointMotorControlArray(
                robot,
                joints,
                p.POSITION_CONTROL,
                targetPositions=targets,
                forces=[TORQUE_LIMIT] * len(joints),
            )
            for _ in range(SUBSTEPS):
                p.stepSimulation()
            steps += SUBSTEPS
            if steps % DROP_EVERY == 0:
                drop()
            continue
        for _ in range(SUBSTEPS):
            states = p.getJointStates(robot, joints)
            torques = [
                max(-TORQUE_LIMIT, min(TORQUE_LIMIT, KP * (t - s[0]) - KD * s[1]))
                for t, s in zip(targets, states)
            ]
            p.setJointMotorControlArray(robot, joints, p.TORQUE_CONTROL, forces=torques)
            p.stepSimulation()
        steps += SUBSTEPS
        if steps % DROP_EVERY == 0:
            drop()
    elapsed = time.perf_counter() - start
    rate = steps / elapsed
    pd = "PyBullet's motors" if args.pybullet_motors else "PD in Python"
    print(
        f"pybullet {p.getAPIVersion()} A1, 500 Hz, {pd}, 1 core: {rate:,.0f} physics "
        f"steps/s = {rate / SUBSTEPS:,.0f} policy steps/s ({steps} steps in {elapsed:.1f} s)"
    )


if __name__ == "__main__":
    main()

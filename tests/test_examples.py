"""The example model files load, behave as their comments say, and simulate from the command
line."""

import subprocess
import sys
from pathlib import Path

import numpy as np

import hydroarm as ha

ROOT = Path(__file__).resolve().parents[1]
GRIPPER = str(ROOT / "examples" / "gripper-arm.toml")


def test_the_gripper_arm_is_a_tree_with_a_merged_housing():
    grip = ha.load(GRIPPER)
    assert grip.parents == [-1, 0, 1, 1]
    assert grip.joint_types == ["revolute", "continuous", "prismatic", "prismatic"]
    assert {"housing", "tool", "camera", "grasp"} <= set(grip.frame_names)
    q = np.array([0.3, -0.4, 0.01, 0.005])
    # the two jaws are on different branches: no inertial coupling between them
    assert grip.mass_matrix(q)[2, 3] == 0.0
    jac = grip.jacobian(q, frame="camera")
    assert np.all(jac[:, 2:] == 0.0) and np.any(jac[:, :2] != 0.0)
    assert grip.warnings == []


def test_the_gripper_arm_simulates_from_the_command_line(tmp_path):
    out = tmp_path / "grip"
    r = subprocess.run([sys.executable, "-m", "hydroarm.cli", "simulate", GRIPPER, "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "jaw_left" in r.stdout and (out / "breakdown.png").exists()
    run = ha.simulate(ha.load(GRIPPER), duration=1.0)
    assert np.abs(run.error).max() < 1e-5

"""The fast engine on a diagram with a Python block (the MPC) against input_output_response."""
import numpy as np

from hexmca.engine import CompiledDiagram
from hexmca.mca.mpc import MPCParams, mpc
from hexmca.mca.simulate import scenario_inputs, simulate
from hexmca.scenario.io import Scenario


def _scenario(seconds=2.0, dt=0.01):
    t = np.arange(round(seconds / dt) + 1) * dt
    accel = np.zeros((t.size, 3))
    omega = np.zeros((t.size, 3))
    accel[:, 0] = np.where(t >= 0.2, 3.0, 0.0) + 1.5 * np.sin(2.0 * t)
    accel[:, 1] = 1.0 * np.sin(1.5 * t)
    accel[:, 2] = 0.5 * np.sin(4.0 * t)
    omega[:, 1] = 0.05 * np.sin(3.0 * t)
    omega[:, 2] = 0.2 * np.sin(1.0 * t)
    return Scenario(t, accel, omega, "test")


def test_python_block_agrees_with_input_output_response():
    # no time limit: the solves, and so the runs, depend on the inputs alone
    diagram = mpc(mpc_params=MPCParams(time_limit=None))
    scenario = _scenario()
    ref = simulate(diagram, scenario, engine="iosys")
    fast = simulate(diagram, scenario, engine="fast")
    for label in diagram.output_labels:
        assert np.max(np.abs(fast[label] - ref[label])) <= 1e-9, label
    for axis in ("x", "y", "z", "yaw"):
        assert np.max(np.abs(ref[axis])) > 1e-4, axis     # the MPC moved the platform
    compiled = CompiledDiagram(diagram)
    assert compiled.order[0] == "mpc"                # output from its state: evaluated first
    # the step interface gives the same first samples
    x = compiled.initial_state()
    u = scenario_inputs(scenario, diagram)
    for k in range(30):
        y, x = compiled.step(k * diagram.dt, x, u[:, k])
        assert np.allclose(y, [ref[lab][k] for lab in diagram.output_labels], atol=1e-9, rtol=0)

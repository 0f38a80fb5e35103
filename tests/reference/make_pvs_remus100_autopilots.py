"""Run PythonVehicleSimulator's own REMUS 100 depth and heading autopilots and store the trajectory.

The reference of tests/test_pvs_autopilots.py, made from PVS's code, never from auvsim's:

    python tests/reference/make_pvs_remus100_autopilots.py PVS_CHECKOUT

``PVS_CHECKOUT`` is a checkout of https://github.com/cybergalactic/PythonVehicleSimulator (commit
c717e07 made the stored file; PVS is not on PyPI). The run is PVS main.py's option 9,
``remus100('depthHeadingAutopilot', 30, 50, 1525, V_c, 170)``, for 10000 samples of 0.02 s, with
V_c = 0 (auvsim's ``remus100_pvs_depth_heading``) and with PVS's own 0.5 m/s. Every 25th sample
(0.5 s) is kept: t, eta (6), nu (6), the commands (delta_r, delta_s, n) and the actuators.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np

OUT = Path(__file__).with_name("pvs_remus100_autopilots.npz")
FILES = ("vehicles/remus100.py", "lib/control.py", "lib/guidance.py", "lib/gnc.py", "lib/mainLoop.py")
EVERY = 25


def run(checkout, current):
    src = Path(checkout) / "src"
    sys.path.insert(0, str(src))
    from python_vehicle_simulator.lib.mainLoop import simulate  # noqa: PLC0415
    from python_vehicle_simulator.vehicles.remus100 import remus100  # noqa: PLC0415

    vehicle = remus100("depthHeadingAutopilot", 30, 50, 1525, current, 170)
    t, data = simulate(10000, 0.02, vehicle)
    return t[::EVERY, 0], data[::EVERY]


def main(argv):
    checkout = Path(argv[1])
    package = checkout / "src" / "python_vehicle_simulator"
    hashes = {f: hashlib.sha256((package / f).read_bytes()).hexdigest() for f in FILES}
    t, still = run(checkout, 0.0)
    _, current = run(checkout, 0.5)
    np.savez_compressed(OUT, t=t, still=still, current=current, files=np.array(FILES),
                        sha256=np.array([hashes[f] for f in FILES]),
                        columns=np.array(["x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
                                          "delta_r_cmd", "delta_s_cmd", "n_cmd", "delta_r", "delta_s", "n"]))
    print(OUT, t.size, "rows")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

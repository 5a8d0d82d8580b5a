"""The simulated board as its own process (`rovpilot sitl`), linked to the
daemon over a pseudo-terminal (the daemon's serial path, as with hardware) or
over UDP; a pymavlink script arms and turns the vehicle."""
import math
import time

import pytest
from pymavlink import mavutil

from conftest import sitl_and_daemon
from test_pymavlink import wait_vehicle_heartbeat, yaw_now


@pytest.mark.parametrize("transport", ["pty", "udp"])
def test_separate_sitl_process(tmp_path, transport):
    with sitl_and_daemon(tmp_path, transport) as gcs:
        m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs}", source_system=255)
        wait_vehicle_heartbeat(m)
        end = time.time() + 10
        while True:
            m.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
            ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=1)
            if ack and ack.result == 0:
                break
            assert time.time() < end, "never armed (no attitude from the board?)"
        before = yaw_now(m)
        stop = time.time() + 2.0
        while time.time() < stop:
            m.mav.manual_control_send(1, 0, 0, 500, -800, 0)
            time.sleep(0.05)
        turned = math.remainder(yaw_now(m) - before, 2 * math.pi)
        assert turned < -0.2, f"heading moved {turned:.3f} rad"

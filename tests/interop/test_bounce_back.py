"""Bounce-back after a fast yaw in STABILIZE, through the whole daemon as a
pilot flies it: `rovpilot run --sitl` (the simulated board, eq 18, sensor
noise on, real time), a pymavlink client on UDP that arms, enters STABILIZE,
holds full yaw stick (MANUAL_CONTROL r = 1000, YAW_RATE_MAX 45 deg/s) for 3 s
and releases it. From ATTITUDE it measures the heading reversal after the
release (how far the heading comes back from the furthest point it reached)
and the time to settle on the heading finally held; the reversal must stay
under 2 deg (issue 25; the release rule before it bounced back ~12 deg).

`python -m pytest tests/interop/test_bounce_back.py -s` prints the figures."""
import math
import time

from pymavlink import mavutil

from conftest import Daemon
from test_heading_hold import command, wait_mode
from test_pymavlink import wait_vehicle_heartbeat

M = mavutil.mavlink

HOLD_S = 3.0
AFTER_S = 8.0


def bounce_back(t, y, t_release):
    """(reversal deg, coast deg, settling s on the final heading within 1 deg)
    of an unwrapped positive turn released at `t_release`."""
    post = [(ti, yi) for ti, yi in zip(t, y) if ti >= t_release]
    furthest, reversal = -math.inf, 0.0
    for _, yi in post:
        furthest = max(furthest, yi)
        reversal = max(reversal, furthest - yi)
    final = sum(yi for _, yi in post[-25:]) / len(post[-25:])
    settle = 0.0
    for ti, yi in post:
        if abs(yi - final) > 1.0:
            settle = ti - t_release
    return reversal, furthest - post[0][1], settle


def fly_burst(m):
    """Arms, STABILIZE, 3 s of full right yaw, released; ATTITUDE (t, unwrapped
    yaw deg) and the release time on the vehicle's clock."""
    wait_vehicle_heartbeat(m)
    assert command(m, M.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 20000) == 0
    end = time.time() + 10
    while command(m, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) != 0:
        assert time.time() < end, "never armed"
        time.sleep(0.2)
    assert command(m, M.MAV_CMD_DO_SET_MODE, 1, 0) == 0
    assert wait_mode(m, 0), "no STABILIZE in the heartbeat"
    t, y, last, t_release = [], [], None, None
    start = time.time()
    next_stick = 0.0
    while time.time() - start < 1.0 + HOLD_S + AFTER_S:
        now = time.time() - start
        r = 1000 if 1.0 <= now < 1.0 + HOLD_S else 0
        if now >= next_stick:
            m.mav.manual_control_send(1, 0, 0, 500, r, 0)
            next_stick = now + 0.05
        msg = m.recv_match(type="ATTITUDE", blocking=True, timeout=0.05)
        if msg is None:
            continue
        yaw = math.degrees(msg.yaw)
        unwrapped = yaw if last is None else y[-1] + math.remainder(yaw - last, 360.0)
        last = yaw
        t.append(msg.time_boot_ms / 1000.0)
        y.append(unwrapped)
        if r == 0 and now >= 1.0 + HOLD_S and t_release is None:
            t_release = t[-1]
    return t, y, t_release


def test_full_rate_yaw_released_in_stabilize_does_not_bounce_back(tmp_path):
    d = Daemon(tmp_path, extra=["--seed", "3"])
    try:
        m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{d.gcs_port}", source_system=255)
        t, y, t_release = fly_burst(m)
    finally:
        d.stop()
    assert t_release is not None
    turned = y[[i for i, ti in enumerate(t) if ti >= t_release][0]] - y[0]
    reversal, coast, settle = bounce_back(t, y, t_release)
    print(f"turned {turned:.1f} deg in {HOLD_S} s; after release: coast {coast:.2f} deg, "
          f"reversal {reversal:.2f} deg, settled within 1 deg in {settle:.2f} s")
    assert turned > 90.0, f"the stick did not turn the vehicle at full rate: {turned:.1f} deg"
    assert reversal < 2.0, f"bounced back {reversal:.2f} deg"

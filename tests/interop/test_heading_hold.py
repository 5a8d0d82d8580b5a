"""Heading hold through the whole daemon, as the paper's experiment: the
simulated board in its own process on a pseudo-terminal, the daemon on the
serial side, a pymavlink script on UDP that arms, enters STABILIZE, then
GUIDED, and steps the heading by 0.5 rad twice: first as the vehicle flies
it by default (the step shaped by YAW_INPUT_TC, read from the vehicle), then
with YAW_INPUT_TC set to 0 over MAVLink, the paper's loop. The yaw the script
records from ATTITUDE must give the figures of the offline simulation of the
same plant, gains and shaping (`rovpilot analyze --input-tc`) within 5 %."""
import json
import math
import subprocess
import time

from pymavlink import mavutil

from conftest import BIN, sitl_and_daemon
from test_pymavlink import read_param, wait_vehicle_heartbeat

M = mavutil.mavlink


def metrics(t, y, t0, y0, step):
    pts = [(ti - t0, (yi - y0) / step) for ti, yi in zip(t, y) if ti >= t0]
    tp, peak = max(pts, key=lambda p: p[1])
    def first(level):
        return next(ti for ti, x in pts if x >= level)
    def settle(band):
        ts = 0.0
        for (a, xa), (b, _) in zip(pts, pts[1:]):
            if abs(xa - 1.0) > band:
                ts = b
        return ts
    return {"tp_s": tp, "overshoot_pct": max(0.0, (peak - 1.0) * 100), "ts2_s": settle(0.02),
            "ts5_s": settle(0.05), "rise_s": first(0.9) - first(0.1),
            "ss_error": abs(1.0 - pts[-1][1]) * abs(step)}


def command(m, cmd, *params, comp=1):
    p = list(params) + [0] * (7 - len(params))
    m.mav.command_long_send(1, comp, cmd, 0, *p)
    end = time.time() + 3
    while time.time() < end:
        ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        if ack and ack.command == cmd:
            return ack.result
    raise AssertionError(f"no COMMAND_ACK for {cmd}")


def wait_mode(m, number, timeout=3):
    end = time.time() + timeout
    while time.time() < end:
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if hb and hb.get_srcComponent() == 1 and hb.custom_mode == number:
            return True
    return False


def test_default_and_paper_steps_through_the_daemon_match_the_offline_simulation(tmp_path):
    with sitl_and_daemon(tmp_path, "pty", ["--seed", "3"]) as gcs:
        m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs}", source_system=255)
        wait_vehicle_heartbeat(m)
        assert command(m, M.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 20000) == 0
        assert command(m, M.MAV_CMD_SET_MESSAGE_INTERVAL, 251, 20000) == 0
        end = time.time() + 10
        while command(m, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) != 0:
            assert time.time() < end, "never armed"
            time.sleep(0.2)
        # Mode changes as QGroundControl makes them (DO_SET_MODE to component
        # 1), as scripts often do (to component 0), and the old SET_MODE.
        assert command(m, M.MAV_CMD_DO_SET_MODE, 1, 0) == 0
        assert wait_mode(m, 0), "no STABILIZE in the heartbeat"
        m.mav.manual_control_send(1, 0, 0, 500, 0, 0)
        assert command(m, M.MAV_CMD_DO_SET_MODE, 1, 4, comp=0) == 0
        assert wait_mode(m, 4), "no GUIDED in the heartbeat"
        m.mav.set_mode_send(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)
        # An unknown mode is refused and changes nothing.
        assert command(m, M.MAV_CMD_DO_SET_MODE, 1, 3) == M.MAV_RESULT_DENIED

        # The vehicle's default shaping of a commanded heading.
        tc = read_param(m, "YAW_INPUT_TC")
        assert tc > 0, f"YAW_INPUT_TC is {tc}: the default shapes a step"
        got, sim = fly_step(m, ["--input-tc", str(tc)])
        # Shaped: the loop's figures as analyze predicts them, and within the
        # paper's table 6 (peak within 3 s, overshoot at most 20 %, 2 %
        # settling under 5 s).
        for k in ("tp_s", "overshoot_pct", "rise_s", "ts2_s", "ts5_s"):
            assert abs(got[k] - sim[k]) <= 0.05 * abs(sim[k]), f"shaped {k}: {got[k]:.3f} vs {sim[k]:.3f}"
        assert got["tp_s"] <= 3.0 and got["overshoot_pct"] <= 20.0 and got["ts2_s"] < 5.0, got
        print(f"default YAW_INPUT_TC {tc}: peak {got['tp_s']:.2f} s, overshoot "
              f"{got['overshoot_pct']:.1f} %, 2 % settling {got['ts2_s']:.2f} s")
        assert got["ss_error"] < 0.01

        # The paper's loop: YAW_INPUT_TC 0 set as a ground station sets it.
        m.mav.param_set_send(1, 1, b"YAW_INPUT_TC", 0.0, M.MAV_PARAM_TYPE_REAL32)
        assert read_param(m, "YAW_INPUT_TC") == 0.0
        got, sim = fly_step(m, [])
        for k in ("tp_s", "overshoot_pct", "ts2_s", "ts5_s"):
            assert abs(got[k] - sim[k]) <= 0.05 * abs(sim[k]), f"{k}: {got[k]:.3f} vs {sim[k]:.3f}"
        assert got["ss_error"] < 0.01


def fly_step(m, analyze_args):
    """Settles 2 s, steps the heading by 0.5 rad at once (CONDITION_YAW),
    records 14 s; the figures flown and those `rovpilot analyze` predicts."""
    settle_until = time.time() + 2.0
    yaws = []
    while time.time() < settle_until:
        a = m.recv_match(type="ATTITUDE", blocking=True, timeout=0.5)
        if a:
            yaws.append(a.yaw)
    y0 = sum(yaws[-10:]) / 10
    goal = math.degrees(y0 + 0.5) % 360.0
    assert command(m, M.MAV_CMD_CONDITION_YAW, goal, 0, 0, 0) == 0
    t, y, t_cmd = [], [], None
    end = time.time() + 14
    while time.time() < end:
        msg = m.recv_match(type=["ATTITUDE", "NAMED_VALUE_FLOAT"], blocking=True, timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() == "ATTITUDE":
            t.append(msg.time_boot_ms / 1000.0)
            y.append(y0 + math.remainder(msg.yaw - y0, 2 * math.pi))
        elif msg.name == "HDG_TGT" and t_cmd is None and abs(math.remainder(math.radians(msg.value) - y0 - 0.5, 2 * math.pi)) < 1e-3:
            t_cmd = msg.time_boot_ms / 1000.0
    assert t_cmd is not None, "heading target never reported"
    # The target is reported 0..20 ms after it was set; take the middle.
    got = metrics(t, y, t_cmd - 0.01, y0, 0.5)
    sim = json.loads(subprocess.check_output([BIN, "analyze", "--plant", "tf", "--kp", "260",
                                              "--ki", "70", "--json", *analyze_args]))
    print("daemon:", got, "\noffline:", sim)
    return got, sim

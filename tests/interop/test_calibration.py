"""Calibrations as ground stations run them against `rovpilot run --sitl`:
MAVProxy's `magcal` on the bench tumble and its `gyrocal`, and the
simulated truth (SIM_STATE) a pymavlink client compares the heading with."""
import math
import subprocess
import time

from pymavlink import mavutil

from conftest import BIN, Daemon, isolated_env
from test_mavproxy import MavProxy, param_value


def test_mavproxy_magcal_finds_the_simulated_offsets_and_gyrocal_saves(tmp_path):
    # Four times real time: the bench tumble's minute takes a quarter.
    d = Daemon(tmp_path, extra=["--speed", "4"])
    mp = MavProxy(d.gcs_port, tmp_path, modules="param,cmdlong,calibration")
    try:
        mp.expect(r"Received (\d+) parameters", timeout=30)
        # The simulated board calibrated itself to its clean world at start.
        assert param_value(mp, "COMPASS_DEV_ID") == 265217
        for name, value in [("SIM_MAG1_OFS_X", 130), ("SIM_MAG1_OFS_Y", -90),
                            ("SIM_MAG1_OFS_Z", 50), ("SIM_MAG1_DIA_X", 1.05),
                            ("SIM_TUMBLE_RATE", 60)]:
            mp.cmd(f"param set {name} {value}")
        time.sleep(1.0)
        mp.cmd("magcal start")
        mp.expect(r"DO_START_MAG_CAL: ACCEPTED")
        m = mp.expect(r"Calibration of compass 0 (\w+): fitness ([0-9.]+)", timeout=120)
        assert m.group(1) == "SUCCESS", m.group(0)
        assert float(m.group(2)) < 16.0
        # MAVProxy accepts every report; the result was autosaved already.
        mp.expect(r"DO_ACCEPT_MAG_CAL: ACCEPTED")
        # The saved values' echoes follow once they are on disk.
        for name, want in [("COMPASS_OFS_X", 130), ("COMPASS_OFS_Y", -90), ("COMPASS_OFS_Z", 50)]:
            end = time.time() + 5
            got = param_value(mp, name)
            while abs(got - want) >= 10.0 and time.time() < end:
                time.sleep(0.5)
                got = param_value(mp, name)
            assert abs(got - want) < 10.0, f"{name} {got}"
        mp.cmd("param set SIM_TUMBLE_RATE 0")
        time.sleep(2.0)
        mp.cmd("gyrocal")
        mp.expect(r"PREFLIGHT_CALIBRATION: ACCEPTED", timeout=10)
        # On the bench again, turning: refused with the reason.
        mp.cmd("param set SIM_TUMBLE_RATE 30")
        time.sleep(1.0)
        mp.cmd("gyrocal")
        mp.expect_all(r"PREFLIGHT_CALIBRATION: FAILED", r"vehicle moving", timeout=10)
        mp.cmd("param set SIM_TUMBLE_RATE 0")
        time.sleep(3.0)
        mp.cmd("gyrocal")
        m = mp.expect(r"PREFLIGHT_CALIBRATION: (ACCEPTED|FAILED)", timeout=10)
        assert m.group(1) == "ACCEPTED", "\n".join(mp.seen[-15:])
        # compassmot: the vehicle runs its thrusters one at a time and says
        # what each adds (42 s of simulated time).
        for name, value in [("SIM_MAG_MOT_X", 10), ("SIM_MAG_MOT_Y", -8), ("SIM_MAG_MOT_Z", 5)]:
            mp.cmd(f"param set {name} {value}")
        time.sleep(1.0)
        mp.cmd("compassmot")
        mp.expect_all(r"COMPASSMOT_STATUS", r"Calibration successful", timeout=60)
        # The results' echoes follow once they are on disk, which can be
        # after the text. At 4x real time a sample can meet the pulse
        # before last: within 20 %.
        end = time.time() + 5
        got = param_value(mp, "COMPASS_PMOT1_X")
        while abs(got + 10) >= 2.0 and time.time() < end:
            time.sleep(0.5)
            got = param_value(mp, "COMPASS_PMOT1_X")
        assert abs(got + 10) < 2.0, f"COMPASS_PMOT1_X {got}"
        assert param_value(mp, "COMPASS_PMOT_EN") == 1
    finally:
        mp.close()
        d.stop()


def test_sim_state_is_the_truth_the_heading_is_compared_with(daemon):
    c = mavutil.mavlink_connection(f"udpin:127.0.0.1:{daemon.gcs_port}", source_system=255)
    c.wait_heartbeat(timeout=10)
    deadline = time.time() + 15
    pairs = []
    while time.time() < deadline and len(pairs) < 20:
        m = c.recv_match(type=["SIM_STATE", "ATTITUDE"], blocking=True, timeout=1)
        if m is None:
            continue
        if m.get_type() == "SIM_STATE":
            truth = m.yaw
            a = c.recv_match(type="ATTITUDE", blocking=True, timeout=1)
            if a is not None:
                pairs.append(math.degrees(math.remainder(a.yaw - truth, math.tau)))
    assert len(pairs) >= 20, f"SIM_STATE at 10 Hz or more: {len(pairs)} in 15 s"
    worst = max(abs(e) for e in pairs[5:])
    assert worst < 3.0, f"heading against SIM_STATE: {pairs}"


def test_the_water_calibration_turns_the_vehicle_and_saves_what_it_found(tmp_path):
    # The paper's vehicle's distortion; the compass calibrated for a clean
    # board (so the simulation does not calibrate itself at start).
    params = tmp_path / "params" / "rovpilot.parm"
    params.parent.mkdir(parents=True)
    params.write_text("SIM_MAG1_OFS_X 130\nSIM_MAG1_OFS_Y -90\nSIM_MAG1_OFS_Z 50\n"
                      "SIM_MAG1_DIA_X 1.05\nSIM_MAG1_ODI_X 0.02\nCOMPASS_DEV_ID 265217\n"
                      "FS_PILOT_INPUT 0\n")
    d = Daemon(tmp_path, extra=["--plant", "first-principles", "--speed", "4"])
    try:
        time.sleep(2)
        r = subprocess.run([BIN, "calibrate", "compass", "--connect", f"tcp:127.0.0.1:{d.tcp_port}",
                            "--arm", "--yes", "--stick", "700"],
                           capture_output=True, text=True, timeout=180, env=isolated_env(tmp_path))
        assert r.returncode == 0, r.stderr + r.stdout
        assert "saved on the vehicle" in r.stdout, r.stdout
        got = {l.split()[0]: float(l.split()[1]) for l in r.stdout.splitlines()
               if l.startswith("COMPASS_")}
        assert abs(got["COMPASS_OFS_X"] - 130) < 15 and abs(got["COMPASS_OFS_Y"] + 90) < 15, got
        print(f"water calibration from the command line: {got}")
        # The same fit from the dive the daemon recorded.
        logs = sorted((tmp_path / "xdg-data" / "rovpilot" / "logs").glob("*.tlog"),
                      key=lambda p: p.stat().st_size)
        r = subprocess.run([BIN, "calibrate", "compass", "--log", str(logs[-1])],
                           capture_output=True, text=True, timeout=60, env=isolated_env(tmp_path))
        assert r.returncode == 0, r.stderr + r.stdout
        assert "not saved" in r.stdout
        # A small turn is refused with the reason, and nothing is saved.
        r = subprocess.run([BIN, "calibrate", "compass", "--connect", f"tcp:127.0.0.1:{d.tcp_port}",
                            "--arm", "--yes", "--max-time", "3"],
                           capture_output=True, text=True, timeout=60, env=isolated_env(tmp_path))
        assert r.returncode != 0 and "too small" in r.stderr, r.stderr
    finally:
        d.stop()


def test_calibrate_motors_from_the_command_line(tmp_path):
    params = tmp_path / "params" / "rovpilot.parm"
    params.parent.mkdir(parents=True)
    params.write_text("SIM_MAG_MOT_X 10\nSIM_MAG_MOT_Y -8\nSIM_MAG_MOT_Z 5\n")
    d = Daemon(tmp_path, extra=["--speed", "4"])
    try:
        time.sleep(2)
        r = subprocess.run([BIN, "calibrate", "motors", "--connect", f"tcp:127.0.0.1:{d.tcp_port}", "--yes"],
                           capture_output=True, text=True, timeout=120, env=isolated_env(tmp_path))
        assert r.returncode == 0, r.stderr + r.stdout
        assert "interference" in r.stderr
        got = {l.split()[0]: float(l.split()[1]) for l in r.stdout.splitlines() if l.startswith("COMPASS_")}
        # The vertical thruster sits nearest the board (weight 1.3).
        assert abs(got["COMPASS_PMOT3_X"] + 13) < 2.6 and abs(got["COMPASS_PMOT1_Y"] - 8) < 1.6, got
    finally:
        d.stop()

"""The board stays behind the vehicle, as the clients' tutorials see it.

pymavlink's tutorial pattern (`mavlink_connection`, `wait_heartbeat`, then
`target_system`/`target_component`) picks the vehicle on every fresh connect:
the heartbeat it waits for is 1/1, target_system is 1 (pymavlink 2.4.50
leaves target_component at 0, the broadcast the vehicle takes as its own), and `set_mode`/arming through those targets work; MAVSDK 4 reports a
submarine running ArduPilot at once after discovery and reads every integer
parameter right; MAVProxy detects only vehicle 1:1. With `,board=forward` on
the endpoint the board's frames (component 158) do arrive."""
import queue
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from conftest import Daemon

TUTORIAL = r"""
import sys, time
from pymavlink import mavutil
m = mavutil.mavlink_connection(sys.argv[1])
hb = m.wait_heartbeat(timeout=10)
print("HEARTBEAT", hb.get_srcSystem(), hb.get_srcComponent(), flush=True)
print("TARGET", m.target_system, m.target_component, flush=True)
mode = sys.argv[2]
if mode != "-":
    m.set_mode(mode)
    want = m.mode_mapping()[mode]
    end = time.time() + 5
    while time.time() < end:
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
        if hb and hb.get_srcComponent() == 1 and hb.custom_mode == want:
            print("MODE", mode, flush=True)
            break
if sys.argv[3] == "arm":
    m.arducopter_arm()
    end = time.time() + 5
    while time.time() < end and not m.motors_armed():
        m.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
    print("ARMED", bool(m.motors_armed()), flush=True)
    m.arducopter_disarm()
    end = time.time() + 5
    while time.time() < end and m.motors_armed():
        m.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
    print("DISARMED", not m.motors_armed(), flush=True)
"""


def picked_vehicle(out):
    """The tutorial's heartbeat came from 1/1 and its targets address it."""
    return "HEARTBEAT 1 1" in out and ("TARGET 1 1" in out or "TARGET 1 0" in out)


def tutorial(port, mode="-", arm=False):
    """One fresh pymavlink process doing what the tutorial does."""
    out = subprocess.run([sys.executable, "-c", TUTORIAL, f"udpin:127.0.0.1:{port}", mode,
                          "arm" if arm else "-"], capture_output=True, text=True, timeout=40)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_pymavlink_tutorial_picks_the_vehicle_every_time(tmp_path):
    d = Daemon(tmp_path)
    picked = []
    try:
        modes = ["STABILIZE", "MANUAL", "ACRO", "MANUAL"]
        for k in range(20):
            out = tutorial(d.gcs_port, mode=modes[k % 4], arm=(k % 5 == 0))
            picked.append(out)
            assert picked_vehicle(out), out
            assert f"MODE {modes[k % 4]}" in out, out
            if k % 5 == 0:
                assert "ARMED True" in out and "DISARMED True" in out, out
        for _ in range(3):
            d.restart()
            out = tutorial(d.gcs_port, mode="STABILIZE", arm=True)
            picked.append(out)
            assert picked_vehicle(out) and "MODE STABILIZE" in out, out
            assert "ARMED True" in out and "DISARMED True" in out, out
    finally:
        d.stop()
    ok = sum(picked_vehicle(o) for o in picked)
    print(f"pymavlink tutorial: the vehicle 1/1 in {ok} of {len(picked)} fresh connects")


def pymavlink_params(tcp_port):
    """The daemon's parameter list as pymavlink reads it (over TCP, so the
    UDP port stays free for MAVSDK)."""
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{tcp_port}", source_system=254)
    m.wait_heartbeat(timeout=10)
    m.mav.param_request_list_send(1, 1)
    got, count = {}, None
    end = time.time() + 15
    while time.time() < end and (count is None or len(got) < count):
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if p:
            count = p.param_count
            got[p.param_id] = (p.param_type, p.param_value)
    m.close()
    assert count and len(got) == count, (len(got), count)
    return got


def test_mavsdk_sees_a_submarine_at_once_and_reads_integers_right(tmp_path):
    mavsdk = pytest.importorskip("mavsdk")
    from mavsdk import Autopilot, Configuration, ComponentType, Mavsdk, Vehicle
    from mavsdk.plugins.param import Param

    d = Daemon(tmp_path)
    try:
        truth = pymavlink_params(d.tcp_port)
        ints = {n: int(v) for n, (t, v) in truth.items()
                if t not in (mavutil.mavlink.MAV_PARAM_TYPE_REAL32,
                             mavutil.mavlink.MAV_PARAM_TYPE_REAL64)}
        assert ints
        good = 0
        for k in range(20):
            sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
            assert sdk.add_any_connection(f"udpin://127.0.0.1:{d.gcs_port}").name == "SUCCESS"
            system = sdk.first_autopilot(10.0)
            assert system is not None, f"connect {k}: no autopilot"
            kind = (system.vehicle_type(), system.autopilot_type())
            assert kind == (Vehicle.SUBMARINE, Autopilot.ARDUPILOT), f"connect {k}: {kind}"
            got = {p.name: p.value for p in Param(system).get_all_params().int_params}
            wrong = {n: (got.get(n), v) for n, v in ints.items() if got.get(n) != v}
            assert not wrong, f"connect {k}: {len(wrong)} integers wrong: {list(wrong.items())[:5]}"
            good += 1
            sdk.destroy()
            del system, sdk
    finally:
        d.stop()
    print(f"MAVSDK: SUBMARINE/ARDUPILOT and {len(ints)} integers right in {good} of 20 connects")


class MavProxy:
    """MAVProxy on the daemon's UDP port, its output collected."""

    def __init__(self, port, workdir):
        exe = Path(sys.executable).parent / "mavproxy.py"
        self.proc = subprocess.Popen(
            [sys.executable, str(exe), f"--master=udpin:127.0.0.1:{port}",
             f"--state-basedir={workdir}", "--default-modules=", "--non-interactive"],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, bufsize=1, cwd=workdir)
        self.lines = queue.Queue()
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self):
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))

    def output_for(self, secs):
        seen, end = [], time.time() + secs
        while time.time() < end:
            try:
                seen.append(self.lines.get(timeout=0.2))
            except queue.Empty:
                pass
        return seen

    def stop(self):
        self.proc.terminate()
        self.proc.wait(10)


def components(port, secs=2.0):
    """Frames per second by source component on the daemon's UDP link."""
    m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}")
    # The daemon sends to this port before anyone listens there; count from
    # the first frame on.
    m.recv_match(blocking=True, timeout=3)
    counts, end = {}, time.time() + secs
    while time.time() < end:
        msg = m.recv_match(blocking=True, timeout=0.5)
        if msg is not None and msg.get_type() != "BAD_DATA":
            c = msg.get_srcComponent()
            counts[c] = counts.get(c, 0) + 1
    m.close()
    return {c: n / secs for c, n in counts.items()}


@pytest.mark.parametrize("forward", [False, True])
def test_mavproxy_and_the_board_forward_option(tmp_path, forward):
    d = Daemon(tmp_path, udp_opts=",board=forward" if forward else "")
    try:
        rates = components(d.gcs_port)
        print(f"board={'forward' if forward else 'default'}: frames/s by component {rates}")
        assert rates.get(1, 0) > 15
        if forward:
            assert rates.get(158, 0) > 80, rates
        else:
            assert 158 not in rates, rates
        mp = MavProxy(d.gcs_port, tmp_path)
        try:
            seen = mp.output_for(6)
        finally:
            mp.stop()
        detected = [l for l in seen if re.search(r"Detected vehicle", l)]
        assert any("1:1 " in l or l.endswith("1:1") or "1:1 on link" in l for l in detected), seen
        if not forward:
            assert not any("1:158" in l for l in detected), detected
    finally:
        d.stop()

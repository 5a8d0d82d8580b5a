"""pymavlink against `rovpilot run --sitl`, the way a user's script talks to it."""
import math
import time

from pymavlink import mavutil


def connect(daemon):
    m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{daemon.gcs_port}",
                                   source_system=255, source_component=190)
    wait_vehicle_heartbeat(m)
    return m


def wait_vehicle_heartbeat(m, timeout=10):
    end = time.time() + timeout
    while time.time() < end:
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
        if hb and hb.get_srcComponent() == 1 and hb.type == mavutil.mavlink.MAV_TYPE_SUBMARINE:
            return hb
    raise AssertionError("no HEARTBEAT from the autopilot")


def fetch_params(m, timeout=10):
    m.mav.param_request_list_send(1, 1)
    got, count = {}, None
    end = time.time() + timeout
    while time.time() < end and (count is None or len(got) < count):
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if p:
            count = p.param_count
            got[p.param_index] = (p.param_id, p.param_value)
    return got, count


def read_param(m, name, timeout=5):
    m.mav.param_request_read_send(1, 1, name.encode(), -1)
    end = time.time() + timeout
    while time.time() < end:
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if p and p.param_id == name:
            return p.param_value
    raise AssertionError(f"no PARAM_VALUE for {name}")


def yaw_now(m):
    """The newest ATTITUDE's yaw: drains what is queued, then waits for a fresh one."""
    while m.recv_match(blocking=False) is not None:
        pass
    att = m.recv_match(type="ATTITUDE", blocking=True, timeout=3)
    assert att is not None
    return att.yaw


def test_mode_params_arm_and_heading(daemon):
    m = connect(daemon)
    assert m.flightmode == "MANUAL"
    assert m.mav_type == mavutil.mavlink.MAV_TYPE_SUBMARINE

    got, count = fetch_params(m)
    assert count and len(got) == count
    assert sorted(got) == list(range(count))
    names = {n for n, _ in got.values()}
    assert {"SYSID_THISMAV", "JS_GAIN_DEFAULT", "MOT_PWM_MIN"} <= names

    assert abs(read_param(m, "JS_GAIN_DEFAULT") - 0.5) < 1e-6

    # A refused value is echoed unchanged with a reason.
    m.mav.param_set_send(1, 1, b"JS_GAIN_DEFAULT", 7.0, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
    p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=3)
    assert p.param_id == "JS_GAIN_DEFAULT" and abs(p.param_value - 0.5) < 1e-6

    m.mav.param_set_send(1, 1, b"JS_GAIN_DEFAULT", 0.8, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
    p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=3)
    assert p.param_id == "JS_GAIN_DEFAULT" and abs(p.param_value - 0.8) < 1e-6

    # The set survives a restart.
    m.close()
    daemon.restart()
    m = connect(daemon)
    assert abs(read_param(m, "JS_GAIN_DEFAULT") - 0.8) < 1e-6

    # Arm (the SITL board is sending attitude), then yaw with MANUAL_CONTROL.
    m.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)
    assert ack.command == 400 and ack.result == 0
    wait_vehicle_heartbeat(m)
    assert m.motors_armed()

    before = yaw_now(m)
    end = time.time() + 2.0
    while time.time() < end:
        m.mav.manual_control_send(1, 0, 0, 500, 700, 0)
        time.sleep(0.05)
    after = yaw_now(m)
    turned = math.remainder(after - before, 2 * math.pi)
    assert turned > 0.2, f"heading moved only {turned:.3f} rad"
    m.mav.manual_control_send(1, 0, 0, 500, 700, 0)
    servo = m.recv_match(type="SERVO_OUTPUT_RAW", blocking=True, timeout=3)
    assert servo.servo1_raw > 1500 > servo.servo2_raw


def test_modes_by_name_and_refusal(daemon):
    m = connect(daemon)
    # A mode rovpilot does not fly is refused, and the vehicle stays in MANUAL.
    m.mav.command_long_send(1, 0, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 3, 0, 0, 0, 0, 0)
    ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)
    assert ack.command == 176 and ack.result == mavutil.mavlink.MAV_RESULT_DENIED
    wait_vehicle_heartbeat(m)
    assert m.flightmode == "MANUAL"
    # An unknown command still gets its ack.
    m.mav.command_long_send(1, 1, 31999, 0, 0, 0, 0, 0, 0, 0, 0)
    ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)
    assert ack.command == 31999 and ack.result == mavutil.mavlink.MAV_RESULT_UNSUPPORTED


def test_tlog_reads_back_with_pymavlink(tmp_path):
    from conftest import Daemon
    d = Daemon(tmp_path, extra=["--log", str(tmp_path / "logs")])
    try:
        m = connect(d)
        m.mav.param_request_list_send(1, 1)
        time.sleep(1.0)
        m.close()
    finally:
        d.stop()
    logs = list((tmp_path / "logs").glob("*.tlog"))
    assert len(logs) == 1
    raw = logs[0].read_bytes()
    # Walk the records by hand: 8-byte timestamp, then one frame.
    frames, pos = [], 0
    while pos + 8 < len(raw):
        stx = raw[pos + 8]
        assert stx in (0xFD, 0xFE), f"record at {pos} does not start a frame"
        n = raw[pos + 9]
        size = (12 + n + (13 if raw[pos + 10] & 1 else 0)) if stx == 0xFD else 8 + n
        frames.append(raw[pos + 8:pos + 8 + size])
        pos += 8 + size
    assert pos == len(raw)
    log = mavutil.mavlink_connection(str(logs[0]))
    read = []
    while True:
        msg = log.recv_msg()
        if msg is None:
            break
        read.append(bytes(msg.get_msgbuf()))
    assert read == frames
    assert any(f[7] == 22 for f in frames if f[0] == 0xFD), "no PARAM_VALUE in the log"
    assert len(frames) > 50


def test_no_apparent_loss_idle_or_armed(daemon):
    """pymavlink counts lost frames by sequence per (system, component), as
    MAVProxy's `link` reports them: 0 on loopback, idle and armed."""
    m = connect(daemon)
    m.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    def count(seconds, sticks):
        end = time.time() + seconds
        while time.time() < end:
            if sticks:
                m.mav.manual_control_send(1, 0, 0, 500, 200, 0)
            m.recv_match(blocking=True, timeout=0.05)
    m.mav_loss = 0
    count(2, False)
    idle_loss, idle_count = m.mav_loss, m.mav_count
    assert idle_loss == 0, f"idle: {idle_loss} lost of {idle_count}"
    m.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    m.mav_loss = 0
    count(2, True)
    assert m.motors_armed(), "the vehicle armed"
    assert m.mav_loss == 0, f"armed: {m.mav_loss} lost"


def test_turbidity_arrives_from_the_vehicle_once_a_second(daemon):
    """The payload, as a user's script reads it: NAMED_VALUE_FLOAT TURB_V and
    TURB_NTU from component 1, the NTU through the default calibration."""
    m = connect(daemon)
    got = {}
    end = time.time() + 6
    while time.time() < end and len(got.get("TURB_NTU", [])) < 3:
        v = m.recv_match(type="NAMED_VALUE_FLOAT", blocking=True, timeout=1)
        if v is not None and v.name.startswith("TURB"):
            assert v.get_srcSystem() == 1 and v.get_srcComponent() == 1
            got.setdefault(v.name, []).append((time.time(), v.value))
    assert len(got.get("TURB_V", [])) >= 3 and len(got.get("TURB_NTU", [])) >= 3, got
    times = [t for t, _ in got["TURB_V"]]
    gaps = [b - a for a, b in zip(times, times[1:])]
    assert all(0.7 < g < 1.3 for g in gaps), gaps
    volts = got["TURB_V"][-1][1]
    assert 3.5 < volts < 4.2, volts
    want = max(0.0, -1120.4 * volts ** 2 + 5742.3 * volts - 4352.9)
    assert abs(got["TURB_NTU"][-1][1] - want) < 0.5, (got, want)

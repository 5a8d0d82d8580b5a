"""QGroundControl's connect sequence, emulated with pymavlink as CLIENTS.md
describes it from QGC's source (system 255, component 190, the `all`
dialect, MAVLink 2), against `rovpilot run --sitl`:

identity and 1 Hz heartbeat; ArduSub's stream rates by REQUEST_DATA_STREAM;
REQUEST_MESSAGE(AUTOPILOT_VERSION) with QGC's timeouts; AVAILABLE_MODES one
index at a time; COMPONENT_METADATA/INFORMATION; MAVLink FTP's parameter
file (a NAK), then PARAM_REQUEST_LIST with a lossy first pass and QGC's
re-reads in batches of 11; the plans QGC loads (fence and rally only when
advertised); the Sub setup pages' parameters; every mode of QGC's Sub table
entered or refused with a reason; the gamepad's buttons arming and
switching mode. Armed state and mode come from component 1's HEARTBEAT only,
as in QGC's `Vehicle::_handleHeartbeat`."""
import os
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from conftest import BIN, Daemon  # noqa: E402

ML = None  # the dialect module, once connected

# QGC master's ArduSub table (ArduSubFirmwarePlugin).
QGC_SUB_MODES = {"Manual": 19, "Stabilize": 0, "Acro": 1, "Depth Hold": 2, "Auto": 3,
                 "Guided": 4, "Circle": 7, "Surface": 9, "Position Hold": 16,
                 "Motor Detection": 20, "Surftrak": 21}

# ArduSubFirmwarePlugin::initializeStreamRates.
QGC_STREAMS_HZ = {"RAW_SENSORS": 2, "EXTENDED_STATUS": 2, "RC_CHANNELS": 2, "POSITION": 3,
                  "EXTRA1": 20, "EXTRA2": 10, "EXTRA3": 3}

ACK_TIMEOUT_S = 1.2  # MavCommandQueue
DROP_EVERY = 7  # the lossy first pass of the parameter download


class Qgc:
    """One QGC-like station: every wait services the 1 Hz heartbeat and, while
    `sticks` is set, MANUAL_CONTROL at 25 Hz."""

    def __init__(self, port):
        global ML
        self.m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="all",
                                            source_system=255, source_component=190)
        ML = mavutil.mavlink
        self.next_hb = self.next_js = 0.0
        self.sticks = None  # buttons bitmask while the gamepad is on
        self.armed, self.mode = None, None
        self.statustexts = []
        self.by_comp = {}
        self.recent = []  # (arrival time, message), the last 200

    def service(self):
        now = time.time()
        if now >= self.next_hb:
            self.m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID,
                                      ML.MAV_MODE_MANUAL_ARMED, 0, ML.MAV_STATE_ACTIVE)
            self.next_hb = now + 1.0
        if self.sticks is not None and now >= self.next_js:
            self.m.mav.manual_control_send(1, 0, 0, 500, 0, self.sticks)
            self.next_js = now + 0.04

    def recv(self, timeout, pred=lambda msg: True):
        """The first message matching `pred` within `timeout` seconds, or None."""
        end = time.time() + timeout
        while time.time() < end:
            self.service()
            msg = self.m.recv_match(blocking=True, timeout=0.02)
            if msg is None or msg.get_type() == "BAD_DATA":
                continue
            comp = msg.get_srcComponent()
            self.by_comp[comp] = self.by_comp.get(comp, 0) + 1
            if msg.get_type() == "HEARTBEAT" and comp == 1:
                self.armed = bool(msg.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED)
                self.mode = msg.custom_mode
            if msg.get_type() == "STATUSTEXT":
                self.statustexts.append(msg.text)
            self.recent.append((time.time(), msg))
            del self.recent[:-200]
            if pred(msg):
                return msg
        return None

    def wait(self, timeout, cond):
        end = time.time() + timeout
        while time.time() < end:
            if cond():
                return True
            self.recv(0.05, lambda msg: False)
        return cond()

    def since(self, t, pred, timeout):
        """A message matching `pred` that arrived after time `t` (perhaps
        already, while waiting for something else), within `timeout`."""
        for at, msg in self.recent:
            if at >= t and pred(msg):
                return msg
        return self.recv(timeout, pred)

    def command(self, cmd, *params, tries=1, ack_s=ACK_TIMEOUT_S):
        """COMMAND_LONG with QGC's ack timeout and retries; the ack's result."""
        p = list(params) + [0.0] * (7 - len(params))
        for attempt in range(tries):
            t = time.time()
            self.m.mav.command_long_send(1, 1, cmd, attempt, *p)
            ack = self.since(t, lambda msg: msg.get_type() == "COMMAND_ACK"
                             and msg.command == cmd, ack_s)
            if ack is not None:
                return ack.result
        return None

    def request_message(self, msg_id, name, p2=0.0, tries=3, ack_s=ACK_TIMEOUT_S, wait_s=1.0):
        """REQUEST_MESSAGE as QGC does (3 tries, then 1 s for the message)."""
        t = time.time()
        result = self.command(ML.MAV_CMD_REQUEST_MESSAGE, msg_id, p2, tries=tries, ack_s=ack_s)
        if result != ML.MAV_RESULT_ACCEPTED:
            return result, None
        return result, self.since(t, lambda msg: msg.get_type() == name
                                  or msg.get_msgId() == msg_id, wait_s)


def connect_sequence(q):
    """InitialConnectStateMachine up to the parameters."""
    assert q.wait(5, lambda: q.mode is not None), "no HEARTBEAT from component 1"
    for name, hz in QGC_STREAMS_HZ.items():
        q.m.mav.request_data_stream_send(1, 1, getattr(ML, f"MAV_DATA_STREAM_{name}"), hz, 1)
    # AUTOPILOT_VERSION: 5 s per try, one retry.
    result, version = q.request_message(ML.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION",
                                        tries=2, ack_s=5.0)
    assert version is not None, f"no AUTOPILOT_VERSION in two 5 s tries ({result})"
    # AVAILABLE_MODES, one index at a time from 1.
    modes, index, total = {}, 1, None
    while total is None or index <= total:
        result, msg = q.request_message(ML.MAVLINK_MSG_ID_AVAILABLE_MODES, "AVAILABLE_MODES",
                                        p2=index)
        assert result == ML.MAV_RESULT_ACCEPTED and msg is not None, (index, result)
        assert msg.mode_index == index, (msg.mode_index, index)
        total = msg.number_modes
        modes[msg.custom_mode] = msg.mode_name
        index += 1
    # Component metadata: UNSUPPORTED is fine, anything but silence.
    # (pymavlink 2.4.50's dialects lack them: ids 397 and 395.)
    for msg_id, name in [(397, "COMPONENT_METADATA"), (395, "COMPONENT_INFORMATION")]:
        result, msg = q.request_message(msg_id, name)
        assert result is not None, f"REQUEST_MESSAGE({name}) never acknowledged"
        assert result != ML.MAV_RESULT_ACCEPTED or msg is not None, name
    return version, modes


def ftp_param_file(q):
    """OpenFileRO of QGC's parameter file; the NAK's error code."""
    path = b"@PARAM/param.pck?withdefaults=1"
    for seq in range(3):  # 1 s each, 3 tries
        payload = bytearray(251)
        payload[0:2] = seq.to_bytes(2, "little")
        payload[3] = 4  # OpenFileRO
        payload[4] = len(path)
        payload[12:12 + len(path)] = path
        q.m.mav.file_transfer_protocol_send(0, 1, 1, payload)
        r = q.recv(1.0, lambda msg: msg.get_type() == "FILE_TRANSFER_PROTOCOL")
        if r is not None:
            data = bytes(r.payload)
            assert data[3] == 129 and data[5] == 4, f"expected a NAK of OpenFileRO: {data[:14]}"
            return data[12]
    raise AssertionError("no FTP answer in 3 tries of 1 s")


def download_params(q):
    """PARAM_REQUEST_LIST with every 7th PARAM_VALUE dropped, then QGC's
    re-reads of the missing indices, 11 at a time, 5 tries each."""
    got, count, seen = {}, None, 0
    q.m.mav.param_request_list_send(1, 1)
    first = q.recv(5, lambda msg: msg.get_type() == "PARAM_VALUE")
    assert first is not None, "did not respond to request for parameters"
    msg, dropped = first, 0
    while msg is not None:  # until 3 s without a PARAM_VALUE
        seen += 1
        count = msg.param_count
        if seen % DROP_EVERY == 0:
            dropped += 1
        else:
            got[msg.param_index] = (msg.param_id, msg.param_value, msg.param_type)
        msg = q.recv(3, lambda m: m.get_type() == "PARAM_VALUE")
    missing = sorted(set(range(count)) - set(got))
    assert len(missing) >= dropped > 0, (len(missing), dropped)
    batches = 0
    for start in range(0, len(missing), 11):
        batch = set(missing[start:start + 11])
        for _ in range(5):
            batches += 1
            for i in sorted(batch):
                q.m.mav.param_request_read_send(1, 1, b"", i)
            end = time.time() + 3
            while batch and time.time() < end:
                p = q.recv(end - time.time(), lambda m: m.get_type() == "PARAM_VALUE")
                if p is not None:
                    got[p.param_index] = (p.param_id, p.param_value, p.param_type)
                    batch.discard(p.param_index)
            if not batch:
                break
        assert not batch, f"unable to retrieve the full set of parameters: {sorted(batch)}"
    assert len(got) == count
    return {name: value for name, value, _ in got.values()}, dropped, batches


def load_plans(q, capabilities):
    """Mission, then fence and rally only if advertised: count, every item by
    index, and the station's MISSION_ACK."""
    kinds = [ML.MAV_MISSION_TYPE_MISSION]
    if capabilities & ML.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE:
        kinds.append(ML.MAV_MISSION_TYPE_FENCE)
    if capabilities & ML.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY:
        kinds.append(ML.MAV_MISSION_TYPE_RALLY)
    counts = {}
    for kind in kinds:
        count = None
        for _ in range(6):  # 1.5 s timeout, 5 retries
            q.m.mav.mission_request_list_send(1, 1, kind)
            count = q.recv(1.5, lambda m: m.get_type() == "MISSION_COUNT"
                           and m.mission_type == kind)
            if count is not None:
                break
        assert count is not None, f"no MISSION_COUNT for mission type {kind}"
        for seq in range(count.count):
            q.m.mav.mission_request_int_send(1, 1, seq, kind)
            item = q.recv(1.5, lambda m: m.get_type() == "MISSION_ITEM_INT"
                          and m.mission_type == kind)
            assert item is not None and item.seq == seq, (kind, seq, item)
        q.m.mav.mission_ack_send(1, 1, ML.MAV_MISSION_ACCEPTED, kind)
        bad = q.recv(0.3, lambda m: m.get_type() == "MISSION_ACK"
                     and m.type != ML.MAV_MISSION_ACCEPTED)
        assert bad is None, bad
        counts[kind] = count.count
    return counts


def sub_page_params(params):
    """Parameters QGC's Sub pages read: a warning for each one missing; a
    failure for those the vehicle's own table has, and the INS_/COMPASS_/
    FRAME_/FS_/JS_/BTN ones."""
    import subprocess
    table = subprocess.run([BIN, "params", "list"], capture_output=True, text=True).stdout
    ours = {line.split("`")[1] for line in table.splitlines() if line.startswith("| `")}
    wanted = ["INS_ACCOFFS_X", "INS_ACCOFFS_Y", "INS_ACCOFFS_Z", "COMPASS_DEV_ID",
              "COMPASS_DEV_ID2", "COMPASS_DEV_ID3", "FRAME_CONFIG", "FS_LEAK_ENABLE",
              "FS_EKF_ACTION", "FS_TEMP_ENABLE", "FS_PRESS_ENABLE", "JS_GAIN_DEFAULT",
              "JS_GAIN_MIN", "JS_GAIN_MAX", "JS_GAIN_STEPS", "JS_LIGHTS_STEPS", "JS_THR_GAIN"]
    wanted += [f"SERVO{n}_FUNCTION" for n in range(1, 17)]
    wanted += [f"BTN{n}_{f}FUNCTION" for n in range(16) for f in ("", "S")]
    # The power page (APMBatteryParams.qml) and the Sub safety page
    # (APMFlightSafetyComponentSub.qml).
    wanted += ["BATT_MONITOR", "BATT_CAPACITY", "BATT_LOW_MAH", "BATT_LOW_VOLT",
               "BATT_FS_LOW_ACT", "FS_GCS_ENABLE", "FS_PILOT_INPUT", "FS_PILOT_TIMEOUT",
               "FS_PRESS_MAX", "FS_TEMP_MAX", "FS_EKF_THRESH", "LEAK1_PIN", "LEAK1_LOGIC",
               "ARMING_CHECK"]
    missing = [n for n in wanted if n not in params]
    if missing:
        print(f"WARNING: parameters QGC's Sub pages read that are missing: {missing}")
    must = [n for n in missing if n in ours or n.split("_")[0] in
            ("INS", "COMPASS", "FRAME", "FS", "JS") or n.startswith("BTN")]
    assert not must, f"Parameters are missing from firmware: {must}"
    for axis in "XYZ":
        assert params[f"INS_ACCOFFS_{axis}"] != 0, "the Sensors page would ask for calibration"
    return missing


def set_mode(q, number):
    """DO_SET_MODE as QGC sends it (one try); the ack's result and, when
    refused, the STATUSTEXT reason."""
    before = len(q.statustexts)
    result = q.command(ML.MAV_CMD_DO_SET_MODE, ML.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number)
    assert result is not None, f"mode {number}: Vehicle did not respond to command"
    if result == ML.MAV_RESULT_ACCEPTED:
        return result, None
    q.wait(1.0, lambda: len(q.statustexts) > before)
    assert len(q.statustexts) > before, f"mode {number} refused ({result}) without a reason"
    return result, q.statustexts[-1]


def arm(q):
    if not q.armed:
        assert q.command(ML.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ML.MAV_RESULT_ACCEPTED, \
            q.statustexts[-3:]
    assert q.wait(3, lambda: q.armed), "not armed by component 1's heartbeat"


def fly_every_mode(q):
    """Each mode of QGC's Sub table entered (seen in component 1's heartbeat)
    or refused with a reason; armed first where the mode needs it."""
    outcome = {}
    q.sticks = 0  # neutral gamepad input keeps the pilot-input failsafe quiet
    for name, number in QGC_SUB_MODES.items():
        if number != 19:
            set_mode(q, 19)
        arm(q)
        result, reason = set_mode(q, number)
        if result == ML.MAV_RESULT_ACCEPTED:
            if number == 20:  # MOTOR_DETECT runs, then goes back disarmed
                done = q.wait(15, lambda: not q.armed)
                outcome[name] = f"ran ({'finished' if done else 'switched away'})"
                if not done:
                    set_mode(q, 19)
            else:
                # SURFACE at the surface hands over to ALT_HOLD at once,
                # as ArduSub's does.
                assert q.wait(3, lambda: q.mode == number or (number, q.mode) == (9, 2)), \
                    (name, q.mode)
                outcome[name] = "entered"
        else:
            assert q.mode != number or number == 19, name
            outcome[name] = f"refused: {reason}"
    set_mode(q, 19)
    return outcome


def gamepad(q, params):
    """The default BTN layout through MANUAL_CONTROL at 25 Hz: arm, switch
    to STABILIZE and back to MANUAL, disarm."""
    def button_for(*functions):
        for f in functions:
            for n in range(16):
                if params.get(f"BTN{n}_FUNCTION") == f:
                    return n
        raise AssertionError(f"no button for function {functions}")

    def press(n):
        q.sticks = 1 << n
        q.wait(0.2, lambda: False)
        q.sticks = 0
        q.wait(0.2, lambda: False)

    q.sticks = 0
    if q.armed:
        q.command(ML.MAV_CMD_COMPONENT_ARM_DISARM, 0)
        assert q.wait(3, lambda: not q.armed)
    press(button_for(3, 2))  # arm (or arm toggle)
    assert q.wait(3, lambda: q.armed), "the arm button did not arm"
    press(button_for(6))  # stabilize
    assert q.wait(3, lambda: q.mode == 0), q.mode
    press(button_for(5))  # manual
    assert q.wait(3, lambda: q.mode == 19), q.mode
    press(button_for(4, 2))  # disarm
    assert q.wait(3, lambda: not q.armed), "the disarm button did not disarm"
    q.sticks = None


def test_qgroundcontrol_connect_sequence(tmp_path):
    d = Daemon(tmp_path)
    try:
        q = Qgc(d.gcs_port)
        t0 = time.time()
        version, modes = connect_sequence(q)
        v = version.flight_sw_version
        assert v >= (3 << 24 | 5 << 16 | 3 << 8), hex(v)
        unknown = {m: n for m, n in modes.items() if m not in QGC_SUB_MODES.values()}
        assert not unknown, f"AVAILABLE_MODES lists modes QGC has no name for: {unknown}"
        nak = ftp_param_file(q)
        params, dropped, batches = download_params(q)
        ready_s = time.time() - t0
        plans = load_plans(q, version.capabilities)
        missing = sub_page_params(params)

        # Streams at QGC's rates, all from component 1.
        q.by_comp.clear()
        counts = {}
        end = time.time() + 3
        while time.time() < end:
            msg = q.recv(end - time.time())
            if msg is not None and msg.get_srcComponent() == 1:
                counts[msg.get_type()] = counts.get(msg.get_type(), 0) + 1
        rates = {k: n / 3 for k, n in counts.items()}
        assert set(q.by_comp) == {1}, f"frames from components {q.by_comp}"
        for name, hz in [("ATTITUDE", 20), ("VFR_HUD", 10), ("SYS_STATUS", 2),
                         ("GLOBAL_POSITION_INT", 3), ("SCALED_IMU", 2), ("SERVO_OUTPUT_RAW", 2),
                         ("AHRS2", 3), ("SCALED_PRESSURE2", 2)]:
            assert 0.6 * hz <= rates.get(name, 0) <= 1.5 * hz, (name, rates)

        outcome = fly_every_mode(q)
        # The vehicle has its depth sensor: Depth Hold and Surface fly.
        assert outcome["Depth Hold"] == "entered", outcome
        assert outcome["Surface"] == "entered", outcome
        gamepad(q, params)
        print(f"AUTOPILOT_VERSION {v:#x}, capabilities {version.capabilities:#x}; "
              f"AVAILABLE_MODES {modes}")
        print(f"FTP NAK error {nak}; {len(params)} parameters, {dropped} dropped on the first "
              f"pass, {batches} re-read batches; ready after {ready_s:.1f} s")
        print(f"plans (type: count) {plans}; missing Sub page parameters {missing}")
        print(f"stream rates {rates}")
        print(f"modes {outcome}")
    finally:
        d.stop()

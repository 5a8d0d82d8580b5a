"""Depth hold as an ArduSub pilot flies it, through pymavlink's own API
against `rovpilot run --sitl`: `set_mode('ALT_HOLD')` as Blue Robotics'
pymavlink examples do, the throttle on MANUAL_CONTROL z, the depth as
VFR_HUD, GLOBAL_POSITION_INT, AHRS2 and SCALED_PRESSURE2 report it, and the
simulator's truth (SIM_STATE) to judge them by; the baro calibration and
SIM_BUOYANCY set by name, as ArduSub's autotest sets it."""
import time

from pymavlink import mavutil


def connect(daemon):
    m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{daemon.gcs_port}", source_system=255)
    m.wait_heartbeat(timeout=10)
    m.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    return m


class Reports:
    """The latest of each depth report and the truth, kept while sticks go out."""

    def __init__(self, m):
        self.m, self.last = m, {}

    def fly(self, secs, z=500):
        end = time.time() + secs
        next_hb = 0.0
        while time.time() < end:
            self.m.mav.manual_control_send(1, 0, 0, z, 0, 0)
            if time.time() > next_hb:
                self.m.mav.heartbeat_send(6, 8, 0, 0, 0)
                next_hb = time.time() + 1.0
            stop = time.time() + 0.05
            while True:
                msg = self.m.recv_match(blocking=True, timeout=max(0.0, stop - time.time()))
                if msg is None:
                    break
                if msg.get_srcComponent() == 1 or msg.get_type() == "SIM_STATE":
                    self.last[msg.get_type()] = msg

    def depth(self):
        """(truth, VFR_HUD, GLOBAL_POSITION_INT, AHRS2) depths, m (positive down)."""
        lt = self.last
        return (-lt["SIM_STATE"].alt, -lt["VFR_HUD"].alt,
                -lt["GLOBAL_POSITION_INT"].relative_alt / 1000.0, -lt["AHRS2"].altitude)


def test_alt_hold_dives_on_the_stick_and_holds(daemon):
    m = connect(daemon)
    assert "ALT_HOLD" in m.mode_mapping()
    r = Reports(m)
    r.fly(1.0)
    m.arducopter_arm()
    m.set_mode("ALT_HOLD")
    r.fly(1.0)
    assert m.flightmode == "ALT_HOLD", m.flightmode
    assert m.motors_armed()
    # Down at full stick until about 1 m, then centred.
    end = time.time() + 20
    while time.time() < end and r.depth()[3] < 0.9:
        r.fly(0.2, z=0)
    r.fly(3.0)
    truth0 = r.depth()[0]
    assert truth0 > 0.85, r.depth()
    held = []
    for _ in range(10):
        r.fly(0.5)
        held.append(r.depth())
    worst_hold = max(abs(d[0] - truth0) for d in held)
    # Every report within 5 cm of the truth (they are up to 0.25 s apart).
    worst_report = max(abs(x - d[0]) for d in held for x in d[1:])
    assert worst_hold < 0.05, held
    assert worst_report < 0.05, held
    # Cockpit's water temperature: the sensor's, colder below the surface.
    p = r.last["SCALED_PRESSURE2"]
    truth = r.depth()[0]
    assert abs(p.press_abs - (1013.25 + 98.0665 * truth)) < 2.0, (p.press_abs, truth)
    assert abs(p.temperature - (1500 - 20 * truth)) <= 2, (p.temperature, truth)
    # SYS_STATUS: the depth sensor present and healthy.
    baro = mavutil.mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    st = r.last["SYS_STATUS"]
    assert st.onboard_control_sensors_present & baro and st.onboard_control_sensors_health & baro

    # 1 N more buoyancy, set by name while holding: the hold survives it.
    m.mav.param_set_send(1, 1, b"SIM_BUOYANCY", 1.2, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
    r.fly(8.0)
    assert abs(r.depth()[0] - truth0) < 0.05, (r.depth(), truth0)

    # SURFACE climbs, then ALT_HOLD holds it at the surface.
    m.set_mode("SURFACE")
    end = time.time() + 25
    while time.time() < end and r.depth()[0] > 0.12:
        r.fly(0.5)
    assert r.depth()[0] <= 0.12, r.depth()
    r.fly(1.0)
    assert m.flightmode == "ALT_HOLD", m.flightmode
    m.arducopter_disarm()


def test_baro_calibration_zeroes_depth_and_is_refused_armed(daemon):
    m = connect(daemon)
    r = Reports(m)
    r.fly(1.0)
    m.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, 0,
                            0, 0, 1, 0, 0, 0, 0)
    ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)
    assert ack.command == 241 and ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED
    text = m.recv_match(type="STATUSTEXT", blocking=True, timeout=3)
    assert text is not None and "barometer" in text.text.lower(), text
    r.fly(1.5)
    assert abs(r.depth()[1]) < 0.02, r.depth()
    m.arducopter_arm()
    r.fly(0.5)
    m.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, 0,
                            0, 0, 1, 0, 0, 0, 0)
    ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)
    assert ack.result == mavutil.mavlink.MAV_RESULT_FAILED

"""A gamepad through the real daemon, as QGroundControl sends it: raw button
bits in MANUAL_CONTROL (`buttons`, and `buttons2` in MAVLink 2), given their
meaning by the vehicle's BTNn_FUNCTION parameters (ArduSub's layout). Also
ACRO and MOTOR_DETECT, the refused modes, AVAILABLE_MODES, AUTOPILOT_VERSION
and the parameters QGroundControl's Sub setup pages read."""
import time

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mav2

from conftest import Daemon
from test_heading_hold import command
from test_pymavlink import connect, fetch_params, read_param, wait_vehicle_heartbeat

M = mavutil.mavlink

# ArduSub's default layout (BTNn_FUNCTION): 3 stabilize, 4 disarm, 6 arm,
# 11 gain up, 12 gain down, 14 lights brighter.
B_STABILIZE, B_DISARM, B_ARM, B_GAIN_UP, B_LIGHTS_UP = 3, 4, 6, 11, 14


def gamepad(m, buttons=0, x=0, frames=3, buttons2=None):
    """MANUAL_CONTROL at QGroundControl's 25 Hz; with `buttons2`, as MAVLink 2."""
    for _ in range(frames):
        if buttons2 is None:
            m.mav.manual_control_send(1, x, 0, 500, 0, buttons)
        else:
            link = mav2.MAVLink(None, srcSystem=255, srcComponent=190)
            msg = mav2.MAVLink_manual_control_message(1, x, 0, 500, 0, buttons, buttons2)
            m.write(msg.pack(link))
        time.sleep(0.04)


def press(m, button, x=0):
    gamepad(m, 1 << button, x)
    gamepad(m, 0, x)


def wait_heartbeat(m, pred, timeout=5):
    end = time.time() + timeout
    while time.time() < end:
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
        if hb and hb.get_srcComponent() == 1 and pred(hb):
            return hb
    return None


def armed(hb):
    return bool(hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)


def set_param(m, name, value):
    m.mav.param_set_send(1, 1, name.encode(), value, M.MAV_PARAM_TYPE_INT8)
    end = time.time() + 5
    while time.time() < end:
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if p and p.param_id == name and p.param_value == value:
            return
    raise AssertionError(f"{name} not set")


def servo(m, keep=lambda s: True, timeout=5):
    end = time.time() + timeout
    while time.time() < end:
        s = m.recv_match(type="SERVO_OUTPUT_RAW", blocking=True, timeout=1)
        if s and keep(s):
            return s
    return None


def texts(m, until, timeout):
    seen, end = [], time.time() + timeout
    while time.time() < end:
        t = m.recv_match(type="STATUSTEXT", blocking=True, timeout=1)
        if t:
            seen.append(t.text)
            if until in t.text:
                break
    return seen


def wait_armable(m):
    end = time.time() + 10
    while command(m, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) != 0:
        assert time.time() < end, "never armed"
        time.sleep(0.2)


def test_gamepad_buttons_arm_switch_modes_and_change_the_gain(daemon):
    m = connect(daemon)
    time.sleep(1.0)
    press(m, B_ARM)
    assert wait_heartbeat(m, armed), "the arm button did not arm"
    press(m, B_STABILIZE)
    assert wait_heartbeat(m, lambda hb: hb.custom_mode == 0), "no STABILIZE"
    # A PARAM_SET of a button's function acts at once: button 15 becomes ACRO.
    set_param(m, "BTN15_FUNCTION", 12)
    press(m, 15)
    assert wait_heartbeat(m, lambda hb: hb.custom_mode == 1), "no ACRO"
    # Half surge stick at gain 0.5 of 400 PWM: the rear thrusters average 1600.
    gamepad(m, 0, 500, frames=10)
    mean = lambda s: (s.servo1_raw + s.servo2_raw) / 2
    assert servo(m, lambda s: abs(mean(s) - 1600) <= 2), "surge at gain 50 %"
    press(m, B_GAIN_UP, 500)
    assert any("#Gain is 75%" in t for t in texts(m, "#Gain", 3))
    gamepad(m, 0, 500, frames=10)
    assert servo(m, lambda s: abs(mean(s) - 1650) <= 2), "surge at gain 75 %"
    # Lights: one step of 8 from off, on the board's channel 4.
    press(m, B_LIGHTS_UP)
    assert servo(m, lambda s: s.servo4_raw == 1200), "lights did not brighten"
    # buttons2 carries buttons 16-31: button 20 set to MANUAL.
    set_param(m, "BTN20_FUNCTION", 5)
    gamepad(m, 0, 0, buttons2=1 << 4)
    gamepad(m, 0, 0, buttons2=0)
    assert wait_heartbeat(m, lambda hb: hb.custom_mode == 19), "buttons2 ignored"
    press(m, B_DISARM)
    assert wait_heartbeat(m, lambda hb: not armed(hb)), "the disarm button did not disarm"


def test_motor_detect_finds_the_reversed_thruster_of_the_sitl_board(tmp_path):
    d = Daemon(tmp_path, extra=["--sitl-reverse", "2"])
    try:
        m = connect(d)
        time.sleep(1.0)
        wait_armable(m)
        assert command(m, M.MAV_CMD_DO_SET_MODE, 1, 20) == 0
        seen = texts(m, "detection is complete", 30)
        assert "Thruster 1 is ok!" in seen, seen
        assert "Thruster 2 is reversed! Saving it!" in seen, seen
        assert read_param(m, "MOT_1_DIRECTION") == 1
        assert read_param(m, "MOT_2_DIRECTION") == -1
        hb = wait_heartbeat(m, lambda hb: not armed(hb))
        assert hb and hb.custom_mode == 19, "did not return to MANUAL disarmed"
    finally:
        d.stop()
    # Saved as a PARAM_SET is: still there after a restart.
    d = Daemon(tmp_path)
    try:
        m = connect(d)
        assert read_param(m, "MOT_2_DIRECTION") == -1
    finally:
        d.stop()


def test_refused_modes_say_why_and_available_modes_lists_the_enterable_ones(daemon):
    m = connect(daemon)
    time.sleep(1.0)
    m.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 16, 0, 0, 0, 0, 0)
    seen = texts(m, "requires position", 3)
    assert "Mode change failed: POSHOLD requires position" in seen, seen
    assert command(m, M.MAV_CMD_DO_SET_MODE, 1, 3) == M.MAV_RESULT_DENIED
    m.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 435, 0, 0, 0, 0, 0, 0)
    modes, end = {}, time.time() + 3
    while time.time() < end:
        a = m.recv_match(type="AVAILABLE_MODES", blocking=True, timeout=0.5)
        if a:
            modes[a.custom_mode] = a.mode_name
            if len(modes) == a.number_modes:
                break
    assert modes == {19: "MANUAL", 0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 4: "GUIDED",
                     9: "SURFACE", 20: "MOTOR_DETECT"}
    for n in modes:
        assert command(m, M.MAV_CMD_DO_SET_MODE, 1, n) == 0, f"mode {n} listed but refused"
    assert command(m, M.MAV_CMD_DO_SET_MODE, 1, 19) == 0


# What QGroundControl's ArduSub pages read (src/AutoPilotPlugins/APM/):
# APMSensorsComponent.cc and APMSensorParams.qml, APMSubFrameComponent.qml,
# APMSubMotorComponent.qml (MOT_1..8_DIRECTION with an unknown motor count),
# APMSafetyComponentSub.qml, APMTuningComponentSub.qml, APMLightsComponent.qml,
# the joystick page (JS_*, BTNn_*). BATT_* and FS_BATT_* (the Power page and
# the battery failsafe) come with the battery work, not here.
QGC_SUB_PARAMS = (
    ["INS_ACCOFFS_X", "INS_ACCOFFS_Y", "INS_ACCOFFS_Z", "AHRS_ORIENTATION", "COMPASS_DEC"]
    + [f"COMPASS_{k}{s}" for k in ("DEV_ID", "USE") for s in ("", "2", "3")]
    + [f"COMPASS_{o}_{a}" for o in ("OFS", "OFS2", "OFS3") for a in "XYZ"]
    + ["FRAME_CONFIG"] + [f"MOT_{i}_DIRECTION" for i in range(1, 9)]
    + ["FS_GCS_ENABLE", "FS_LEAK_ENABLE", "FS_PILOT_INPUT", "FS_PRESS_ENABLE",
       "FS_TEMP_ENABLE", "FS_EKF_ACTION", "FS_PRESS_MAX", "FS_TEMP_MAX", "FS_PILOT_TIMEOUT",
       "LEAK1_PIN", "LEAK1_LOGIC", "FS_EKF_THRESH", "ARMING_CHECK"]
    + ["ATC_ANG_PIT_P", "ATC_ANG_RLL_P", "ATC_ANG_YAW_P"]
    + [f"ATC_RAT_{ax}_{t}" for ax in ("PIT", "RLL", "YAW") for t in ("P", "I", "IMAX", "D")]
    + ["POS_XY_P", "POS_Z_P", "VEL_XY_P", "VEL_XY_I", "VEL_XY_IMAX", "VEL_Z_P",
       "ACCEL_Z_D", "ACCEL_Z_FILT", "ACCEL_Z_I", "ACCEL_Z_IMAX", "ACCEL_Z_P"]
    + ["WPNAV_ACCEL", "WPNAV_ACCEL_Z", "WPNAV_LOIT_JERK", "WPNAV_LOIT_MAXA", "WPNAV_LOIT_MINA",
       "WPNAV_LOIT_SPEED", "WPNAV_RADIUS", "WPNAV_SPEED", "WPNAV_SPEED_DN", "WPNAV_SPEED_UP"]
    + [f"SERVO{i}_FUNCTION" for i in range(1, 17)]
    + ["JS_GAIN_DEFAULT", "JS_GAIN_MAX", "JS_GAIN_MIN", "JS_GAIN_STEPS", "JS_LIGHTS_STEPS",
       "JS_THR_GAIN"]
    + [f"BTN{i}_{f}" for i in range(32) for f in ("FUNCTION", "SFUNCTION")]
)


def test_qgc_sub_pages_find_their_parameters_and_a_current_ardusub(daemon):
    m = connect(daemon)
    got, count = fetch_params(m)
    assert count and len(got) == count
    values = {name: v for name, v in got.values()}
    missing = [p for p in QGC_SUB_PARAMS if p not in values]
    assert not missing, missing
    # The Sensors page counts the accelerometer as calibrated.
    assert all(values[f"INS_ACCOFFS_{a}"] != 0 for a in "XYZ")
    assert values["FRAME_CONFIG"] == 4
    m.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
    v = m.recv_match(type="AUTOPILOT_VERSION", blocking=True, timeout=3)
    assert v is not None
    fw = v.flight_sw_version
    assert (fw >> 24, (fw >> 16) & 0xFF, fw & 0xFF) == (4, 5, 255), hex(fw)
    assert v.middleware_sw_version >> 8 == (0 << 16) | (1 << 8) | 0

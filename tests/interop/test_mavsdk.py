"""MAVSDK (the native Python binding, mavsdk 4.x) against `rovpilot run --sitl`."""
import math
import time

import pytest

mavsdk = pytest.importorskip("mavsdk")
import json  # noqa: E402

from mavsdk import Autopilot, Configuration, ComponentType, Mavsdk, Vehicle  # noqa: E402
from mavsdk.plugins.mavlink_direct import MavlinkDirect  # noqa: E402
from mavsdk.plugins.action import Action  # noqa: E402
from mavsdk.plugins.manual_control import ManualControl  # noqa: E402
from mavsdk.plugins.param import Param  # noqa: E402
from mavsdk.plugins.telemetry import Telemetry  # noqa: E402


def connect(daemon):
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    result = sdk.add_any_connection(f"udpin://127.0.0.1:{daemon.gcs_port}")
    assert result.name == "SUCCESS", result
    system = sdk.first_autopilot(10.0)
    assert system is not None, "MAVSDK found no autopilot"
    return sdk, system


def wait(pred, timeout=10.0, step=0.1):
    end = time.time() + timeout
    while time.time() < end:
        v = pred()
        if v:
            return v
        time.sleep(step)
    return pred()


def test_mavsdk_session(daemon):
    sdk, system = connect(daemon)
    telemetry = Telemetry(system)
    param = Param(system)
    action = Action(system)

    # MAVSDK sees an ArduPilot submarine. Its FlightMode enum has no ArduSub
    # table (it reads submarines' custom modes with copter's numbers, so
    # MANUAL = 19 shows as UNKNOWN); the mode is read from the heartbeat with
    # MAVSDK's own MAVLink decoder instead.
    assert wait(lambda: system.vehicle_type() == Vehicle.SUBMARINE)
    assert system.autopilot_type() == Autopilot.ARDUPILOT
    direct = MavlinkDirect(system)
    modes = []
    direct.subscribe_message(
        "HEARTBEAT",
        lambda m, _: modes.append(json.loads(m.fields_json)["custom_mode"])
        if m.component_id == 1 else None,
    )
    assert wait(lambda: modes), "no HEARTBEAT through MavlinkDirect"
    assert modes[-1] == 19  # ArduSub's MANUAL

    all_params = param.get_all_params()
    names = {p.name for p in all_params.int_params} | {p.name for p in all_params.float_params}
    assert {"SYSID_THISMAV", "JS_GAIN_DEFAULT", "MOT_PWM_MIN", "BRD_TIMEOUT_MS"} <= names

    assert abs(param.get_param_float("JS_GAIN_DEFAULT") - 0.5) < 1e-6
    assert param.get_param_int("MOT_PWM_MIN") == 1100
    param.set_param_int("MOT_PWM_MIN", 1150)
    param.set_param_float("JS_GAIN_DEFAULT", 0.9)

    del telemetry, param, action, direct, system
    sdk.destroy()
    daemon.restart()
    sdk, system = connect(daemon)
    telemetry = Telemetry(system)
    param = Param(system)
    action = Action(system)
    manual = ManualControl(system)
    # MAVSDK picks the integer encoding (C cast, as ArduPilot's) from
    # AUTOPILOT_VERSION, which it asks for right after discovery; wait for the
    # telemetry that follows it before reading integers.
    assert wait(lambda: not math.isnan(telemetry.heading().heading_deg))
    assert param.get_param_int("MOT_PWM_MIN") == 1150
    assert abs(param.get_param_float("JS_GAIN_DEFAULT") - 0.9) < 1e-6

    action.arm()
    assert wait(lambda: telemetry.armed())
    start = telemetry.heading().heading_deg
    end = time.time() + 2.5
    while time.time() < end:
        manual.set_manual_control_input(0.0, 0.0, 0.5, 0.7)
        time.sleep(0.05)
    turned = (telemetry.heading().heading_deg - start) % 360.0
    assert 10.0 < turned < 180.0, f"heading moved {turned:.1f} deg"
    action.disarm()
    assert wait(lambda: not telemetry.armed())
    sdk.destroy()


def test_mavsdk_mission_download_and_health(daemon):
    from mavsdk.plugins.mission_raw import MissionRaw

    sdk, system = connect(daemon)
    telemetry = Telemetry(system)
    mission = MissionRaw(system)
    # Health from SYS_STATUS: the pre-arm bit is healthy once the board's
    # attitude is fresh, and gyro/accel/mag come from the board's IMU.
    health = wait(lambda: (h := telemetry.health()).is_armable and h)
    assert health and health.is_armable, telemetry.health()
    assert health.is_gyrometer_calibration_ok and health.is_accelerometer_calibration_ok
    # ArduPilot's mission: home as item 0 (MISSION_INT, advertised in
    # AUTOPILOT_VERSION).
    t0 = time.time()
    items = mission.download_mission()
    print(f"mission_raw.download_mission() took {time.time() - t0:.2f} s: {items}")
    assert len(items) == 1
    assert items[0].seq == 0 and items[0].command == 16  # MAV_CMD_NAV_WAYPOINT
    assert mission.download_geofence() == []
    assert mission.download_rallypoints() == []
    battery = wait(lambda: (b := telemetry.battery()).voltage_v > 1 and b)
    assert battery and abs(battery.voltage_v - 11.97) < 0.2
    sdk.destroy()

"""pymavlink against `rovpilot run --sitl`: the messages clients wait for
(GPS_RAW_INT, the supply in SYS_STATUS and BATTERY_STATUS) and the GCS
failsafe with a station that arms before its first HEARTBEAT."""
import time

from pymavlink import mavutil

from test_pymavlink import connect, wait_vehicle_heartbeat


def from_autopilot(m, kind, timeout=5, pred=lambda msg: True):
    end = time.time() + timeout
    while time.time() < end:
        msg = m.recv_match(type=kind, blocking=True, timeout=1)
        if msg and msg.get_srcComponent() == 1 and pred(msg):
            return msg
    raise AssertionError(f"no {kind} from the autopilot")


def drain(m):
    while m.recv_match(blocking=False) is not None:
        pass


def arm(m):
    m.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                            1, 0, 0, 0, 0, 0, 0)
    ack = from_autopilot(m, "COMMAND_ACK",
                         pred=lambda a: a.command == mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
    assert ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED


def armed(m):
    hb = from_autopilot(m, "HEARTBEAT")
    return bool(hb.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


def fly(m, seconds, r=0):
    """MANUAL_CONTROL at 25 Hz, as QGroundControl sends a gamepad; returns the
    STATUSTEXTs meanwhile and whether the last autopilot HEARTBEAT said armed."""
    texts, is_armed = [], None
    end = time.time() + seconds
    while time.time() < end:
        m.mav.manual_control_send(1, 0, 0, 500, r, 0)
        time.sleep(0.04)
        while (msg := m.recv_match(blocking=False)) is not None:
            if msg.get_type() == "STATUSTEXT":
                texts.append(msg.text)
            elif msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1:
                is_armed = bool(msg.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    return texts, is_armed


def test_gps_raw_int_and_the_supply_sagging_under_thrust(daemon):
    m = connect(daemon)
    gps = from_autopilot(m, "GPS_RAW_INT")
    assert gps.fix_type == mavutil.mavlink.GPS_FIX_TYPE_NO_GPS
    assert (gps.satellites_visible, gps.eph, gps.epv) == (0, 65535, 65535)
    rest = from_autopilot(m, "SYS_STATUS", pred=lambda s: s.voltage_battery != 65535)
    assert 11_500 < rest.voltage_battery <= 12_000, rest.voltage_battery
    assert (rest.current_battery, rest.battery_remaining) == (-1, -1)
    batt = from_autopilot(m, "BATTERY_STATUS")
    assert batt.id == 0 and abs(batt.voltages[0] - rest.voltage_battery) < 100

    arm(m)
    fly(m, 1.5, r=1000)
    drain(m)
    m.mav.manual_control_send(1, 0, 0, 500, 1000, 0)
    loaded = from_autopilot(m, "SYS_STATUS")
    batt = from_autopilot(m, "BATTERY_STATUS")
    fly(m, 0.2, r=1000)
    print(f"supply at rest {rest.voltage_battery} mV, under thrust {loaded.voltage_battery} mV")
    assert loaded.voltage_battery < rest.voltage_battery - 500
    assert batt.voltages[0] < rest.voltage_battery - 500


def test_a_station_that_arms_before_its_heartbeat_stays_armed(daemon):
    m = connect(daemon)
    m.mav.param_set_send(1, 1, b"FS_GCS_TIMEOUT", 1.0, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
    from_autopilot(m, "PARAM_VALUE", pred=lambda p: p.param_id == "FS_GCS_TIMEOUT")
    # The first station's heartbeats, then it leaves for twice the timeout.
    for _ in range(3):
        m.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID,
                             0, 0, 0)
        time.sleep(0.3)
    m.close()
    time.sleep(2.5)
    # A second station (same system id, as MAVSDK's manual_control example)
    # arms and flies at once; it never sends a HEARTBEAT.
    m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{daemon.gcs_port}",
                                   source_system=255, source_component=190)
    wait_vehicle_heartbeat(m)
    arm(m)
    texts, is_armed = fly(m, 4.0)
    assert is_armed, texts
    assert not any("GCS failsafe" in t for t in texts), texts
    # When it goes quiet, the failsafe (pilot input, then GCS) still disarms.
    time.sleep(4.0)
    drain(m)
    assert not armed(m)


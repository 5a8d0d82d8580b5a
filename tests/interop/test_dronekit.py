"""dronekit2 (the maintained fork of DroneKit-Python) against `rovpilot run --sitl`:
`connect(wait_ready=True)` needs GPS_RAW_INT, parameters, ATTITUDE and a vehicle
HEARTBEAT; `commands.download()` needs ArduPilot's home as mission item 0."""
import time

import pytest

dronekit = pytest.importorskip("dronekit")


def test_connect_wait_ready_and_mission_download(daemon):
    t0 = time.time()
    vehicle = dronekit.connect(f"udpin:127.0.0.1:{daemon.gcs_port}", wait_ready=True,
                               timeout=20, heartbeat_timeout=10)
    try:
        took = time.time() - t0
        print(f"dronekit connect(wait_ready=True) took {took:.2f} s")
        assert took < 10, f"connect took {took:.1f} s"
        assert vehicle.mode.name == "MANUAL"
        assert vehicle.armed is False
        assert vehicle.gps_0.fix_type == 0  # GPS_FIX_TYPE_NO_GPS
        assert vehicle.attitude is not None
        assert vehicle.parameters["JS_GAIN_DEFAULT"] == pytest.approx(0.5)

        t1 = time.time()
        vehicle.commands.download()
        assert vehicle.commands.wait_ready(timeout=10)
        print(f"commands.download() took {time.time() - t1:.2f} s")
        assert vehicle.commands.count == 0  # home only
        assert vehicle.battery.voltage == pytest.approx(11.97, abs=0.2)
    finally:
        vehicle.close()

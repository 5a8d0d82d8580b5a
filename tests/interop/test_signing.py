"""MAVLink 2 signing with pymavlink's own signer: the right key commands the
vehicle; no key, a wrong key and replayed frames change nothing; a key set by
SETUP_SIGNING from a trusted link sticks across a restart, and the daemon's
timestamps keep growing across it."""
import json
import os
import socket
import time

from pymavlink import mavutil

from conftest import Daemon
from test_pymavlink import read_param as param
from test_pymavlink import wait_vehicle_heartbeat as heartbeat

KEY = bytes(range(1, 33))
WRONG = bytes(32 - i for i in range(32))
MAV = mavutil.mavlink


def write_key(d: Daemon, key: bytes):
    d.params.parent.mkdir(parents=True, exist_ok=True)
    (d.params.parent / "signing.key").write_text(key.hex() + "\n")


def keyed_daemon(tmp_path, **kw):
    d = Daemon(tmp_path, extra=["--status", str(tmp_path / "status.json")], **kw)
    d.stop()
    write_key(d, KEY)
    d.start()
    return d


def with_key(m, key):
    """Signing on a pymavlink connection. The first frame is awaited before:
    pymavlink starts as MAVLink 1 and makes a new (unkeyed) parser when it
    sees the first MAVLink 2 frame."""
    if key is not None:
        heartbeat(m)
        m.setup_signing(key, sign_outgoing=True)
    return m


def udp_client(d, key=None):
    m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{d.gcs_port}",
                                   source_system=255, source_component=190)
    return with_key(m, key)


def tcp_client(d, key=None, source_system=250):
    end = time.time() + 10
    while True:
        try:
            m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{d.tcp_port}",
                                           source_system=source_system, source_component=190)
            break
        except OSError:
            if time.time() > end:
                raise
            time.sleep(0.1)
    if key is not None:
        # The daemon speaks first on TCP only once it has heard us.
        m.mav.heartbeat_send(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    return with_key(m, key)


def set_param(m, name, value, timeout=5):
    """PARAM_SET, then its echo (sent once the value is on disk)."""
    m.mav.param_set_send(1, 1, name.encode(), value, MAV.MAV_PARAM_TYPE_REAL32)
    end = time.time() + timeout
    while time.time() < end:
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if p and p.param_id == name:
            return p.param_value
    raise AssertionError(f"no echo for {name}")


def fresh_heartbeat(m):
    """A heartbeat sent after everything queued so far (mode and armed state now)."""
    while m.recv_match(blocking=False) is not None:
        pass
    heartbeat(m)
    return heartbeat(m)


def status(tmp_path, timeout=3):
    time.sleep(timeout)
    return json.loads((tmp_path / "status.json").read_text())


def attack(m):
    """Everything a ground station would do to take the vehicle."""
    for _ in range(3):
        m.mav.param_set_send(1, 1, b"YAW_KP", 999.0, MAV.MAV_PARAM_TYPE_REAL32)
        m.mav.command_long_send(1, 1, MAV.MAV_CMD_DO_SET_MODE, 0, 1, 0, 0, 0, 0, 0, 0)
        m.mav.set_mode_send(1, 1, 0)
        m.mav.command_long_send(1, 1, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        time.sleep(0.1)


def test_the_right_key_commands_the_vehicle(tmp_path):
    d = keyed_daemon(tmp_path, udp_opts=",sign=required", tcp_opts=",sign=required")
    try:
        m = udp_client(d, KEY)
        hb = heartbeat(m)
        # Everything the daemon sends is signed and verifies with our key.
        assert m.mav.signing.goodsig_count > 0
        assert m.mav.signing.badsig_count == 0 and m.mav.signing.unsigned_count == 0
        assert hb.custom_mode == 19

        assert abs(set_param(m, "YAW_KP", 321.0) - 321.0) < 1e-3
        m.mav.command_long_send(1, 1, MAV.MAV_CMD_DO_SET_MODE, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)
        assert ack.command == MAV.MAV_CMD_DO_SET_MODE and ack.result == 0
        m.mav.command_long_send(1, 1, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)
        assert ack.command == 400 and ack.result == 0
        hb = fresh_heartbeat(m)
        assert hb.custom_mode == 0 and hb.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED
    finally:
        d.stop()


def test_no_key_a_wrong_key_and_replays_change_nothing(tmp_path):
    d = keyed_daemon(tmp_path, udp_opts=",sign=required", tcp_opts=",sign=required")
    try:
        good = udp_client(d, KEY)
        heartbeat(good)
        before = param(good, "YAW_KP")

        # No key: pymavlink still reads the signed telemetry, but nothing it
        # sends is taken.
        plain = tcp_client(d)
        heartbeat(plain)
        attack(plain)
        # A wrong key: signed, but not with ours.
        wrong = tcp_client(d, WRONG, source_system=251)
        attack(wrong)
        hb = fresh_heartbeat(good)
        assert hb.custom_mode == 19, "mode changed"
        assert not hb.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED, "armed"
        assert param(good, "YAW_KP") == before

        # Replays: capture signed frames from the keyed client; each works once.
        arm = good.mav.command_long_encode(1, 1, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                           1, 0, 0, 0, 0, 0, 0).pack(good.mav)
        set_kp = good.mav.param_set_encode(1, 1, b"YAW_KP", 123.0,
                                           MAV.MAV_PARAM_TYPE_REAL32).pack(good.mav)
        good.write(arm)
        good.write(set_kp)
        assert abs(param(good, "YAW_KP") - 123.0) < 1e-3
        assert fresh_heartbeat(good).base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED
        good.mav.command_long_send(1, 1, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0, 0, 0, 0)
        good.mav.param_set_send(1, 1, b"YAW_KP", 200.0, MAV.MAV_PARAM_TYPE_REAL32)
        assert abs(param(good, "YAW_KP") - 200.0) < 1e-3
        assert not fresh_heartbeat(good).base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED
        # The same bytes again, on the same link and on another one.
        good.write(arm + set_kp)
        raw = socket.create_connection(("127.0.0.1", d.tcp_port))
        raw.sendall(arm + set_kp)
        time.sleep(0.5)
        assert param(good, "YAW_KP") == 200.0
        assert not fresh_heartbeat(good).base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED
        raw.close()

        s = status(tmp_path)
        total = lambda k: sum(link[k] for link in s["links"])
        assert s["signing"] is True
        assert total("unsigned") >= 12, s
        assert total("bad_signature") >= 12, s
        assert total("replays") >= 2, s
    finally:
        d.stop()


def test_setup_signing_from_a_trusted_link_only_and_it_survives_a_restart(tmp_path):
    d = Daemon(tmp_path, tcp_opts=",trusted")
    try:
        udp = udp_client(d)
        hb = heartbeat(udp)
        assert not hb.get_signed()
        # From the untrusted UDP link: refused, with a reason.
        udp.mav.setup_signing_send(1, 1, KEY, 0)
        st = udp.recv_match(type="STATUSTEXT", blocking=True, timeout=3)
        assert st and "not trusted" in st.text
        assert not (d.params.parent / "signing.key").exists()

        # From the trusted TCP link: taken.
        tcp = tcp_client(d)
        heartbeat(tcp)
        tcp.mav.setup_signing_send(1, 1, KEY, 0)
        end = time.time() + 5
        texts = []
        while time.time() < end and "Signing key set" not in texts:
            st = udp.recv_match(type="STATUSTEXT", blocking=True, timeout=1)
            if st:
                texts.append(st.text)
        assert "Signing key set" in texts
        key_file = d.params.parent / "signing.key"
        end = time.time() + 5
        while time.time() < end and not key_file.exists():
            time.sleep(0.05)
        assert key_file.read_text().strip() == KEY.hex()
        assert os.stat(key_file).st_mode & 0o077 == 0

        # Now the UDP link requires signatures: the unsigned client is ignored,
        # the keyed one is obeyed.
        udp.mav.param_set_send(1, 1, b"YAW_KP", 444.0, MAV.MAV_PARAM_TYPE_REAL32)
        time.sleep(0.5)
        udp.close()
        keyed = udp_client(d, KEY)
        heartbeat(keyed)
        assert param(keyed, "YAW_KP") != 444.0
        assert abs(set_param(keyed, "YAW_KP", 555.0) - 555.0) < 1e-3
        good_before = keyed.mav.signing.goodsig_count
        stamps_before = max(keyed.mav.signing.stream_timestamps.values())

        # Restart: the key is read back, and the daemon's timestamps carry on
        # above every one it used before.
        keyed.close()
        d.restart()
        keyed = udp_client(d, KEY)
        heartbeat(keyed)
        assert keyed.mav.signing.goodsig_count > 0
        assert min(keyed.mav.signing.stream_timestamps.values()) > stamps_before
        assert abs(param(keyed, "YAW_KP") - 555.0) < 1e-3
        assert good_before > 0
        reserved = int((d.params.parent / "signing.timestamp").read_text())
        assert reserved > stamps_before

        # An all-zero key from the trusted link turns signing off again.
        tcp.close()
        tcp = tcp_client(d, KEY)
        heartbeat(tcp)
        tcp.mav.setup_signing_send(1, 1, bytes(32), 0)
        end = time.time() + 5
        while time.time() < end and key_file.exists():
            time.sleep(0.1)
        assert not key_file.exists()
    finally:
        d.stop()

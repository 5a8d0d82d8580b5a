"""Cockpit (Blue Robotics' browser ground station) played from the facts in
../shared/CLIENTS.md over a real WebSocket client, against `rovpilot run
--sitl`'s mavlink2rest-compatible API; and every message the vehicle sends,
read as JSON through the API and decoded by pymavlink from the same
vehicle, agreeing field by field."""
import asyncio
import json
import math
import time
import urllib.error
import urllib.request

import pytest
import websockets
from pymavlink import mavutil

from conftest import Daemon, free_port

MODE_STABILIZE, MODE_MANUAL = 0, 19


def padded(name, n=16):
    """A char array as Cockpit sends it: one-character strings, NUL-padded."""
    return list(name) + ["\u0000"] * (n - len(name))


class Cockpit:
    """What Cockpit does on its socket: a GCS heartbeat at 1 Hz, SYSTEM_TIME
    every 10 s, TIMESYNC every 5 s, MANUAL_CONTROL at 25 Hz; everything it
    receives is kept in order."""

    def __init__(self, url):
        self.url = url
        self.seq = 0
        self.got = []  # (monotonic time, frame JSON)
        self.replies = []
        self.sticks = dict(x=0, y=0, z=500, r=0, s=0, t=0, buttons=0, buttons2=0)
        self.timesync_rtt_ms = None

    async def __aenter__(self):
        self.ws = await websockets.connect(self.url, max_size=None)
        self.tasks = [asyncio.create_task(f()) for f in
                      (self._read, self._heartbeat, self._joystick, self._clock)]
        return self

    async def __aexit__(self, *exc):
        for t in self.tasks:
            t.cancel()
        await self.ws.close()

    async def send(self, msg, sys=255, comp=240):
        self.seq = (self.seq + 1) % 256
        await self.ws.send(json.dumps({
            "header": {"system_id": sys, "component_id": comp, "sequence": self.seq},
            "message": msg}))

    async def _read(self):
        async for text in self.ws:
            if not text.startswith("{"):
                self.replies.append(text)
                continue
            frame = json.loads(text)
            m = frame["message"]
            if m["type"] == "TIMESYNC" and m["tc1"] != 0 and m["ts1"] > 0:
                self.timesync_rtt_ms = (time.monotonic_ns() - m["ts1"]) / 1e6
            self.got.append((time.monotonic(), frame))

    async def _heartbeat(self):
        while True:
            await self.send({"type": "HEARTBEAT", "custom_mode": 0,
                             "mavtype": {"type": "MAV_TYPE_GCS"},
                             "autopilot": {"type": "MAV_AUTOPILOT_INVALID"},
                             "base_mode": {"bits": 192},
                             "system_status": {"type": "MAV_STATE_ACTIVE"},
                             "mavlink_version": 3})
            await asyncio.sleep(1.0)

    async def _joystick(self):
        while True:
            await self.send({"type": "MANUAL_CONTROL", "target": 1, **self.sticks})
            await asyncio.sleep(0.04)

    async def _clock(self):
        n = 0
        while True:
            await self.send({"type": "TIMESYNC", "tc1": 0, "ts1": time.monotonic_ns(),
                             "target_system": 0, "target_component": 0})
            if n % 2 == 0:
                await self.send({"type": "SYSTEM_TIME", "time_unix_usec": int(time.time() * 1e6),
                                 "time_boot_ms": 0})
            n += 1
            await asyncio.sleep(5.0)

    async def wait(self, pred, timeout=10.0, since=0):
        """The first frame after index `since` for which `pred(message, header)` holds."""
        end = time.monotonic() + timeout
        i = since
        while time.monotonic() < end:
            while i < len(self.got):
                f = self.got[i][1]
                i += 1
                if pred(f["message"], f["header"]):
                    return f["message"]
            await asyncio.sleep(0.02)
        types = sorted({f["message"]["type"] for _, f in self.got[since:]})
        raise AssertionError(f"not seen within {timeout} s; got {types}")

    async def command(self, command, *params):
        since = len(self.got)
        p = list(params) + [0.0] * (7 - len(params))
        await self.send({"type": "COMMAND_LONG", "target_system": 1, "target_component": 1,
                         "command": {"type": command}, "confirmation": 0,
                         **{f"param{i + 1}": float(v) for i, v in enumerate(p)}})
        return await self.wait(lambda m, h: m["type"] == "COMMAND_ACK"
                               and m["command"]["type"] == command, since=since)

    def latest(self, kind):
        for _, f in reversed(self.got):
            if f["message"]["type"] == kind and f["header"]["component_id"] == 1:
                return f["message"]
        return None


@pytest.fixture
def web_daemon(tmp_path):
    port = free_port(kind=__import__("socket").SOCK_STREAM)
    d = Daemon(tmp_path, extra=["--web", f"127.0.0.1:{port}"])
    d.web = f"127.0.0.1:{port}"
    yield d
    d.stop()


def http(addr, path, data=None):
    req = urllib.request.Request(f"http://{addr}{path}", data=data)
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            return r.status, r.read().decode(), dict(r.headers)
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode(), dict(e.headers)


def test_cockpit_flies_the_submarine(web_daemon):
    asyncio.run(_cockpit_session(web_daemon))


async def _cockpit_session(d):
    # Cockpit's default path behind BlueOS.
    async with Cockpit(f"ws://{d.web}/mavlink2rest/ws/mavlink") as c:
        hb = await c.wait(lambda m, h: m["type"] == "HEARTBEAT" and h["component_id"] == 1)
        assert hb["mavtype"] == {"type": "MAV_TYPE_SUBMARINE"}
        assert hb["autopilot"] == {"type": "MAV_AUTOPILOT_ARDUPILOTMEGA"}
        assert hb["base_mode"]["bits"] & 128 == 0, "disarmed at start"

        # The whole parameter list, names as characters.
        since = len(c.got)
        await c.send({"type": "PARAM_REQUEST_LIST", "target_system": 1, "target_component": 0})
        first = await c.wait(lambda m, h: m["type"] == "PARAM_VALUE", since=since)
        count = first["param_count"]
        names = {}
        end = time.monotonic() + 20
        while len(names) < count and time.monotonic() < end:
            for _, f in c.got[since:]:
                m = f["message"]
                if m["type"] == "PARAM_VALUE":
                    assert isinstance(m["param_id"], list) and len(m["param_id"]) == 16
                    assert all(isinstance(ch, str) and len(ch) == 1 for ch in m["param_id"])
                    names[m["param_index"]] = "".join(m["param_id"]).rstrip("\u0000")
            await asyncio.sleep(0.1)
        assert len(names) == count > 150, f"{len(names)} of {count}"
        assert "YAW_KP" in names.values() and "BTN16_FUNCTION" in names.values()

        # A padded PARAM_SET is applied and echoed.
        since = len(c.got)
        await c.send({"type": "PARAM_SET", "target_system": 1, "target_component": 1,
                      "param_id": padded("BTN16_FUNCTION"), "param_value": 3.0,
                      "param_type": {"type": "MAV_PARAM_TYPE_INT8"}})
        echo = await c.wait(lambda m, h: m["type"] == "PARAM_VALUE"
                            and "".join(m["param_id"]).rstrip("\u0000") == "BTN16_FUNCTION",
                            since=since)
        assert echo["param_value"] == 3.0

        # Modes and arming, acknowledged.
        ack = await c.command("MAV_CMD_DO_SET_MODE", 1, MODE_MANUAL)
        assert ack["result"] == {"type": "MAV_RESULT_ACCEPTED"}
        await c.wait(lambda m, h: m["type"] == "HEARTBEAT" and h["component_id"] == 1
                     and m["custom_mode"] == MODE_MANUAL)
        ack = await c.command("MAV_CMD_COMPONENT_ARM_DISARM", 1)
        assert ack["result"] == {"type": "MAV_RESULT_ACCEPTED"}, ack
        await c.wait(lambda m, h: m["type"] == "HEARTBEAT" and h["component_id"] == 1
                     and m["base_mode"]["bits"] & 128)

        # The sticks move the vehicle: a yaw rate for two seconds.
        yaw0 = c.latest("ATTITUDE")["yaw"]
        c.sticks.update(r=800, s=0, t=0)
        await asyncio.sleep(2.0)
        c.sticks.update(r=0)
        turned = math.remainder(c.latest("ATTITUDE")["yaw"] - yaw0, 2 * math.pi)
        assert abs(turned) > 0.3, f"turned {turned:.3f} rad"

        # The buttons act: button 4 disarms (ArduSub's default), button 16
        # (in buttons2) arms, as set above; button 3 selects STABILIZE.
        c.sticks.update(buttons=1 << 4)
        await c.wait(lambda m, h: m["type"] == "HEARTBEAT" and h["component_id"] == 1
                     and not m["base_mode"]["bits"] & 128)
        c.sticks.update(buttons=0)
        await asyncio.sleep(0.2)
        c.sticks.update(buttons2=1)
        await c.wait(lambda m, h: m["type"] == "HEARTBEAT" and h["component_id"] == 1
                     and m["base_mode"]["bits"] & 128)
        c.sticks.update(buttons2=0, buttons=1 << 3)
        await c.wait(lambda m, h: m["type"] == "HEARTBEAT" and h["component_id"] == 1
                     and m["custom_mode"] == MODE_STABILIZE)
        c.sticks.update(buttons=0)

        # TIMESYNC is echoed: Cockpit's latency readout.
        end = time.monotonic() + 8
        while c.timesync_rtt_ms is None and time.monotonic() < end:
            await asyncio.sleep(0.1)
        assert c.timesync_rtt_ms is not None and 0 <= c.timesync_rtt_ms < 200

        # What Cockpit asks for on connect gets its acknowledgements.
        ack = await c.command("MAV_CMD_SET_MESSAGE_INTERVAL", 30, 100_000)
        assert ack["result"] == {"type": "MAV_RESULT_ACCEPTED"}
        ack = await c.command("MAV_CMD_REQUEST_MESSAGE", 242)
        assert "result" in ack
        for kind in ("SYS_STATUS", "ATTITUDE", "BATTERY_STATUS", "NAMED_VALUE_FLOAT"):
            assert c.latest(kind) is not None, kind
        # Every text frame Cockpit sent was answered Ok(N).
        assert c.replies and all(r.startswith("Ok(") for r in c.replies), c.replies[-5:]
        await c.command("MAV_CMD_COMPONENT_ARM_DISARM", 0)


def test_other_paths_filters_and_rest(web_daemon):
    asyncio.run(_paths_and_rest(web_daemon))


async def _paths_and_rest(d):
    for path in ("/v1/ws/mavlink", "/ws/mavlink"):
        async with websockets.connect(f"ws://{d.web}{path}?filter=^ATTITUDE$") as ws:
            kinds = {json.loads(await ws.recv())["message"]["type"] for _ in range(10)}
            assert kinds == {"ATTITUDE"}, path
    # A BlueOS extension that only sends: nothing pushed, its frames taken.
    async with websockets.connect(f"ws://{d.web}/v1/ws/mavlink?filter=SEND_ONLY") as ws:
        await ws.send(json.dumps({"header": {"system_id": 255, "component_id": 191},
                                  "message": {"type": "PARAM_REQUEST_READ", "target_system": 1,
                                              "target_component": 1, "param_index": -1,
                                              "param_id": padded("YAW_KI")}}))
        assert (await asyncio.wait_for(ws.recv(), 2)).startswith("Ok(")
        await ws.send("{not json")
        err = await asyncio.wait_for(ws.recv(), 2)
        assert err.startswith("not JSON"), err
        await ws.send(json.dumps({"message": {"type": "NO_SUCH_MESSAGE"}}))
        assert "unknown message type" in await asyncio.wait_for(ws.recv(), 2)
        with pytest.raises(asyncio.TimeoutError):
            await asyncio.wait_for(ws.recv(), 1.0)
    # A bad filter is refused at the door.
    with pytest.raises(websockets.exceptions.InvalidStatus):
        async with websockets.connect(f"ws://{d.web}/v1/ws/mavlink?filter=(") as ws:
            pass

    status, body, headers = http(d.web, "/info")
    assert status == 200 and json.loads(body)["service"]["name"] == "rovpilot"
    assert http(d.web, "/status")[0] == 204
    status, body, _ = http(d.web, "/v1/mavlink/vehicles/1/components/1/messages/HEARTBEAT")
    entry = json.loads(body)
    assert entry["message"]["mavtype"] == {"type": "MAV_TYPE_SUBMARINE"}
    t = entry["status"]["time"]
    assert t["counter"] >= 1 and t["first_update"] <= t["last_update"]
    status, body, _ = http(d.web, "/mavlink2rest/v1/mavlink/vehicles/1/components/1/messages/ATTITUDE/message/yaw")
    assert status == 200 and isinstance(json.loads(body), float)
    assert http(d.web, "/v1/mavlink/vehicles/9")[0] == 404
    status, body, _ = http(d.web, "/v1/helper/mavlink?name=COMMAND_LONG")
    tpl = json.loads(body)
    assert tpl["message"]["type"] == "COMMAND_LONG" and "header" in tpl
    assert http(d.web, "/v1/helper/mavlink?name=NOPE")[0] == 404
    # POST sends a frame: DO_SET_MODE MANUAL, seen in the heartbeat.
    tpl["message"].update(target_system=1, target_component=1, param1=1.0, param2=19.0,
                          command={"type": "MAV_CMD_DO_SET_MODE"})
    status, body, _ = http(d.web, "/v1/mavlink", json.dumps(tpl).encode())
    assert status == 200 and body.startswith("Ok("), body
    end = time.time() + 5
    while time.time() < end:
        hb = json.loads(http(d.web, "/v1/mavlink/vehicles/1/components/1/messages/HEARTBEAT/message")[1])
        if hb["custom_mode"] == 19:
            break
        time.sleep(0.1)
    assert hb["custom_mode"] == 19
    status, body, _ = http(d.web, "/v1/mavlink", b'{"message":{"type":"HEARTBEAT","custom_mode":"x"}}')
    assert status == 400 and "custom_mode" in body or "invalid" in body, body
    # CORS headers go only to the origins listed in --web-origins (none
    # here): another site's page gets its answer but may not read it, and
    # may not send (tests/web_guard.rs has the listed origin's side).
    req = urllib.request.Request(f"http://{d.web}/info", headers={"Origin": "http://elsewhere"})
    with urllib.request.urlopen(req) as r:
        assert r.headers["access-control-allow-origin"] is None
    req = urllib.request.Request(f"http://{d.web}/v1/mavlink", data=b"{}", method="POST",
                                 headers={"Origin": "http://elsewhere", "Content-Type": "text/plain"})
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(req)
    assert refused.value.code == 403


# --- the same frames through the API and through pymavlink ---------------

def to_plain(value, field, msg):
    """A legacy-JSON field value as pymavlink gives it (enums as numbers,
    bit masks as their bits, char arrays as strings)."""
    if isinstance(value, dict) and "bits" in value:
        return value["bits"]
    if isinstance(value, dict) and "type" in value:
        enum = msg.fieldenums_by_name.get(field)
        for num, entry in mavutil.mavlink.enums[enum].items():
            if entry.name == value["type"]:
                return num
        raise AssertionError(f"{msg.get_type()}.{field}: no {value['type']} in {enum}")
    if isinstance(value, list) and value and all(isinstance(c, str) for c in value):
        return "".join(value).split("\u0000")[0]
    return value


def same(a, b):
    if isinstance(a, float) or isinstance(b, float):
        if isinstance(a, float) and math.isnan(a):
            return b is None or (isinstance(b, float) and math.isnan(b))
        if b is None:
            return False
        return abs(a - b) <= 1e-6 * max(1.0, abs(a))
    if isinstance(a, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, bytes):
        a = a.decode("latin-1")
    return a == b


def differences(json_msg, py_msg):
    out = []
    for field in py_msg.get_fieldnames():
        if py_msg.get_type() == "COMMAND_ACK" and field.startswith("target_"):
            continue  # each side's answer is addressed to itself
        key = "mavtype" if field == "type" else field
        if key not in json_msg:
            out.append(f"{field} missing")
            continue
        mine = to_plain(json_msg[key], field, py_msg)
        theirs = getattr(py_msg, field)
        if not same(theirs, mine):
            out.append(f"{field}: json {mine!r} pymavlink {theirs!r}")
    return out


def test_api_and_pymavlink_agree_on_every_message(tmp_path):
    port = free_port(kind=__import__("socket").SOCK_STREAM)
    d = Daemon(tmp_path, extra=["--web", f"127.0.0.1:{port}"])
    try:
        asyncio.run(_compare(d, f"127.0.0.1:{port}"))
    finally:
        d.stop()


async def _compare(d, web):
    py = mavutil.mavlink_connection(f"udpin:127.0.0.1:{d.gcs_port}", source_system=250)
    py.wait_heartbeat(timeout=10)
    got_py = []
    async with websockets.connect(f"ws://{web}/v1/ws/mavlink") as ws:
        # Ask for what a ground station gets on connect, on both sides: the
        # parameters, the version, home; a refused command brings a
        # STATUSTEXT and a COMMAND_ACK.
        py.mav.param_request_list_send(1, 1)
        py.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                 mavutil.mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        py.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 0,
                                 1, 3, 0, 0, 0, 0, 0)
        # The same requests from the socket: answers go to the asker.
        hdr = {"system_id": 251, "component_id": 190}
        for msg in ({"type": "PARAM_REQUEST_LIST", "target_system": 1, "target_component": 1},
                    {"type": "COMMAND_LONG", "target_system": 1, "target_component": 1,
                     "command": {"type": "MAV_CMD_REQUEST_MESSAGE"}, "param1": 148.0},
                    {"type": "COMMAND_LONG", "target_system": 1, "target_component": 1,
                     "command": {"type": "MAV_CMD_DO_SET_MODE"}, "param1": 1.0, "param2": 3.0}):
            await ws.send(json.dumps({"header": hdr, "message": msg}))
        got_json = []
        end = time.monotonic() + 6
        while time.monotonic() < end:
            try:
                text = await asyncio.wait_for(ws.recv(), 0.05)
                if not text.startswith("{"):
                    continue
                f = json.loads(text)
                if f["header"]["system_id"] == 1:
                    got_json.append(f["message"])
            except asyncio.TimeoutError:
                pass
            while (m := py.recv_match(blocking=False)) is not None:
                if m.get_srcSystem() == 1 and m.get_type() != "BAD_DATA":
                    got_py.append(m)
    py.close()
    json_kinds = {m["type"] for m in got_json}
    py_kinds = {m.get_type() for m in got_py}
    # Both sides saw the same kinds: the telemetry, and the answers each asked for.
    assert json_kinds == py_kinds, (json_kinds ^ py_kinds)
    assert {"PARAM_VALUE", "COMMAND_ACK", "AUTOPILOT_VERSION", "HEARTBEAT",
            "ATTITUDE"} <= json_kinds, json_kinds
    mismatched = []
    for kind in sorted(json_kinds):
        mine = [m for m in got_json if m["type"] == kind]
        theirs = [m for m in got_py if m.get_type() == kind]
        if not theirs:
            continue
        # Each JSON message equals one pymavlink decoded, field by field
        # (the streams are the same frames, sent to two links).
        for jm in mine[:20]:
            diffs = [differences(jm, pm) for pm in theirs]
            if not any(not d for d in diffs):
                best = min(diffs, key=len)
                mismatched.append(f"{kind}: {best}")
                break
    assert not mismatched, "\n".join(mismatched)

#!/usr/bin/env python3
"""Writes the seed corpus of the fuzz targets (fuzz/corpus/TARGET/seed-*)
from real MAVLink frames made by pymavlink, and from the repository's own
parameter, scenario and model files. The fuzzer grows the corpus from there.

    .venv/bin/python scripts/fuzz-seeds.py
"""
import os
import struct
from pathlib import Path

os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import ardupilotmega as v2  # noqa: E402
from pymavlink.dialects.v10 import ardupilotmega as v1  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "fuzz" / "corpus"
# The key `rovpilot::fuzzing::signing` checks against, so the fuzzer starts
# with frames that pass and can mutate them.
FUZZ_KEY = bytes([0x11] * 32)


class Sink:
    def write(self, b):
        pass


def gcs(version=v2, key=None, sysid=255):
    m = version.MAVLink(Sink(), srcSystem=sysid, srcComponent=190)
    if key is not None:
        m.signing.secret_key = key
        m.signing.sign_outgoing = True
        m.signing.link_id = 1
        m.signing.timestamp = 100_000_000_000
    return m


def board():
    return v2.MAVLink(Sink(), srcSystem=1, srcComponent=158)


def gcs_session(m):
    """What QGroundControl and MAVProxy send on connect, then pilot input."""
    M = v2
    out = [
        m.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0),
        m.param_request_list_encode(1, 1),
        m.param_request_read_encode(1, 1, b"YAW_KP", -1),
        m.param_set_encode(1, 1, b"YAW_KP", 250.0, M.MAV_PARAM_TYPE_REAL32),
        m.param_set_encode(1, 1, b"SYSID_THISMAV", 300.0, M.MAV_PARAM_TYPE_INT16),
        m.command_long_encode(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0),
        m.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0),
        m.command_long_encode(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 0, 0, 0, 0, 0, 0),
        m.set_mode_encode(1, 1, 2),
        m.manual_control_encode(1, 500, -300, 600, 900, 0),
        m.set_attitude_target_encode(0, 1, 1, 0b00000111, [1, 0, 0, 0], 0, 0, 0, 0.5),
        m.command_long_encode(1, 1, M.MAV_CMD_CONDITION_YAW, 0, 90, 10, 1, 0, 0, 0, 0),
        m.request_data_stream_encode(1, 1, 0, 10, 1),
    ]
    if hasattr(m, "setup_signing_encode"):  # MAVLink 2 only
        out.append(m.setup_signing_encode(1, 1, FUZZ_KEY, 0))
    return b"".join(msg.pack(m) for msg in out)


def board_stream(n=20):
    m = board()
    out = []
    for k in range(n):
        out.append(m.scaled_imu_encode(k * 20, 10, -5, 1000, 0, 0, 30 * k, 200, 0, -400))
        out.append(m.attitude_encode(k * 20, 0.0, 0.0, 0.01 * k, 0.0, 0.0, 0.5))
        out.append(m.servo_output_raw_encode(k * 20_000, 0, 1600, 1400, 1500, 0, 0, 0, 0, 0))
    out.append(m.heartbeat_encode(v2.MAV_TYPE_SUBMARINE, v2.MAV_AUTOPILOT_GENERIC, 0, 0, 0))
    return b"".join(msg.pack(m) for msg in out)


def log_sessions(m):
    """What MAVProxy and MAVSDK send to list, download and erase logs, and
    requests ArduPilot leaves unanswered (unknown ids, offsets past the end,
    empty ranges, other targets)."""
    def pack(msgs):
        return b"".join(msg.pack(m) for msg in msgs)
    return {
        "list-download": pack([m.log_request_list_encode(1, 1, 0, 0xFFFF),
                               m.log_request_data_encode(1, 1, 1, 0, 0xFFFFFFFF)]),
        "chunks-and-gaps": pack([m.log_request_data_encode(1, 1, 2, 0, 46080),
                                 m.log_request_data_encode(1, 1, 2, 1990, 100),
                                 m.log_request_data_encode(0, 0, 2, 5000, 0xFFFFFFFF),
                                 m.log_request_data_encode(1, 1, 9, 0, 90)]),
        "end": pack([m.log_request_data_encode(1, 1, 1, 0, 0xFFFFFFFF),
                     m.log_request_list_encode(1, 1, 0, 0xFFFF),
                     m.log_request_end_encode(1, 1)]),
        "erase": pack([m.log_request_list_encode(1, 1, 0, 0xFFFF),
                       m.log_erase_encode(1, 1),
                       m.log_request_list_encode(0, 0, 0, 0xFFFF),
                       m.log_request_data_encode(1, 1, 1, 0, 0xFFFFFFFF)]),
        "odd-targets": pack([m.log_request_list_encode(1, 1, 3, 2),
                             m.log_request_data_encode(1, 158, 1, 0, 90),
                             m.log_request_data_encode(2, 1, 1, 0, 90)]),
    }


def tlog(frames: bytes):
    """A .tlog of the frames in `frames`: 8-byte big-endian µs stamps before each."""
    out, pos, t = b"", 0, 1_700_000_000_000_000
    while pos < len(frames):
        stx, n = frames[pos], frames[pos + 1]
        size = 8 + n if stx == 0xFE else 12 + n + (13 if frames[pos + 2] & 1 else 0)
        out += struct.pack(">Q", t) + frames[pos:pos + size]
        pos += size
        t += 20_000
    return out


def write(target, name, data):
    d = CORPUS / target
    d.mkdir(parents=True, exist_ok=True)
    (d / f"seed-{name}").write_bytes(data)


def main():
    plain, v1s = gcs_session(gcs()), gcs_session(gcs(v1))
    signed, wrong = gcs_session(gcs(key=FUZZ_KEY)), gcs_session(gcs(key=bytes(32)))
    brd = board_stream()
    noisy = b"\x00\xfd\x13" + plain[:7] + b"garbage" + brd + plain[: len(plain) // 2]
    frames = {"gcs-v2": plain, "gcs-v1": v1s, "signed": signed, "wrong-key": wrong,
              "board": brd, "noisy": noisy}
    for target in ("splitter_router", "vehicle", "signing"):
        for name, data in frames.items():
            write(target, name, data)
    for name, data in frames.items():
        write("endpoint_rx", name, bytes([7]) + data)
    write("vehicle", "board-then-pilot", brd + plain)
    for name, data in log_sessions(gcs()).items():
        write("logs", name, data)
    write("logs", "v1", log_sessions(gcs(v1))["list-download"])
    write("tlog", "session", tlog(brd + plain + signed))
    write("parm", "defaults", (ROOT / "params" / "defaults.parm").read_bytes())
    write("parm", "some", b"# comment\nYAW_KP 250\nYAW_KI,64.5\nJS_GAIN_DEFAULT\t0.7\n")
    for scn in sorted((ROOT / "scripts" / "scenarios").glob("*.scn")):
        write("scenario", scn.stem, scn.read_bytes())
    write("model", "tf", b"tf:0.01394/1,2.08,0.4681\n")
    write("model", "commented", b"# identified by rovpilot identify\n\narmax\n")
    write("model", "fp", b"first-principles\n")
    rows = "".join(f"{k * 0.02:.2f},{1500 + (100 if k % 50 < 25 else -100)},{0.001 * k:.4f}\n"
                   for k in range(200))
    write("csv", "prbs", ("t_s,u_pwm,yaw_rad\n" + rows).encode())
    print(f"seeds written under {CORPUS}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The heading-hold loop of rovpilot written as a pymavlink script, for the
latency benchmark (`cargo bench --bench control_loop`): on every SCALED_IMU
from the board it integrates the yaw rate, runs the same PI controller
(kp 260, ki 70, anti-windup, 400 PWM limit) towards a fixed heading, and sends
RC_CHANNELS_OVERRIDE back to the board at once.

    pymavlink_pi_loop.py SERIAL_DEVICE     # serve a board on a serial device
    pymavlink_pi_loop.py --in-process N    # time N cycles, bytes in to bytes out, no I/O
"""
import math
import sys

from pymavlink import mavutil

KP, KI, LIMIT, IMAX = 260.0, 70.0, 400.0, 200.0


class Loop:
    def __init__(self):
        self.yaw, self.rate_prev, self.t_prev, self.integ, self.target = 0.0, 0.0, None, 0.0, 0.5

    def cycle(self, msg):
        """One control step on a SCALED_IMU; returns (port, starboard) pulses."""
        t = msg.time_boot_ms / 1000.0
        rate = msg.zgyro / 1000.0
        dt = 0.0 if self.t_prev is None or t <= self.t_prev else t - self.t_prev
        self.yaw += 0.5 * (rate + self.rate_prev) * dt
        self.t_prev, self.rate_prev = t, rate
        e = math.remainder(self.target - self.yaw, 2 * math.pi)
        p = KP * e
        cand = max(-IMAX, min(IMAX, self.integ + KI * e * dt))
        unsat = p + self.integ
        if not ((unsat >= LIMIT and e > 0) or (unsat <= -LIMIT and e < 0)):
            self.integ = cand
        u = max(-LIMIT, min(LIMIT, p + self.integ))
        return int(round(1500 + u)), int(round(1500 - u))


def in_process(n):
    import time
    from pymavlink.dialects.v20 import ardupilotmega as apm
    board = apm.MAVLink(None, srcSystem=1, srcComponent=158)
    topside = apm.MAVLink(None, srcSystem=1, srcComponent=1)
    loop, lat = Loop(), []
    for k in range(n):
        raw = board.scaled_imu_encode(1000 + 20 * k, 0, 0, -1000, 0, 0, (k % 50) - 25, 0, 0, 0).pack(board)
        t0 = time.perf_counter()
        msg = topside.parse_buffer(raw)[0]
        port, stbd = loop.cycle(msg)
        out = topside.rc_channels_override_encode(1, 158, port, stbd, 1500, 0, 0, 0, 0, 0).pack(topside)
        lat.append((time.perf_counter() - t0) * 1e6)
        assert out
    lat.sort()
    print(f"{lat[len(lat) // 2]:.1f} {lat[int((len(lat) - 1) * 0.99)]:.1f} {len(lat)}")


def main():
    if sys.argv[1] == "--in-process":
        in_process(int(sys.argv[2]))
        return
    m = mavutil.mavlink_connection(sys.argv[1], baud=115200, source_system=1, source_component=1)
    loop = Loop()
    while True:
        msg = m.recv_match(type="SCALED_IMU", blocking=True)
        if msg is None:
            continue
        port, stbd = loop.cycle(msg)
        m.mav.rc_channels_override_send(1, 158, port, stbd, 1500, 0, 0, 0, 0, 0)


if __name__ == "__main__":
    main()

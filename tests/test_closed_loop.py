"""The autopilot tick flying the simulator core in process (no sockets), on its estimator."""

import math

from autopilot.loop import Autopilot, load_values
from autopilot.messages import GpsFix, ImuFrame
from hauv.frames import euler_321
from sim.model import load_config
from sim.simulator import Simulator


def run(sim: Simulator, ap: Autopilot, seconds: float, each=None):
    out = None
    for _ in range(round(seconds * 400)):
        fix = sim.gps()
        if fix is not None:
            ap.gps(GpsFix(sim.time_s, fix.fix_type >= 3,
                          tuple(c / 100 for c in fix.vel_ned_cm_s)))
        imu = sim.imu()
        out = ap.tick(ImuFrame(sim.time_s, imu.accel_frd_m_s2, imu.gyro_frd_rad_s,
                               imu.mag_frd_gauss, imu.abs_pressure_hpa))
        sim.step(out.commands, out.armed)
        if each:
            each(out)
    return out


def test_takes_off_from_the_pad_and_holds_height_level():
    sim = Simulator(load_config(), seed=11)
    ap = Autopilot(load_values())
    run(sim, ap, 1.2)  # boot: level the attitude filter, calibrate the pressure reference
    assert ap.hgt_est.ready and ap.att_est.initialised
    ap.height_sp_m = 1.5
    run(sim, ap, 6.0)
    heights, tilts = [], []

    def record(_out):
        heights.append(-sim.state[2])
        roll, pitch, _ = euler_321(*sim.state[6:10])
        tilts.append(max(abs(math.degrees(roll)), abs(math.degrees(pitch))))
    run(sim, ap, 3.0, record)
    assert max(abs(h - 1.5) for h in heights) < 0.15
    assert max(tilts) < 2.0

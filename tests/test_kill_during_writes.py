"""Nothing lost: hauv-autopilot is killed with SIGKILL while a ground station sets a parameter
as fast as it is answered (each accepted set is written atomically before its echo). Each
time the state dir holds a whole file with the last echoed value, or one set after it whose
echo had not left yet, and a restart serves exactly that."""

import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml
from pymavlink import mavutil

from gcs.launcher import free_udp_port


def start(state, log):
    p = subprocess.Popen([sys.executable, "-m", "autopilot.cli", "--sim",
                          f"udpin:127.0.0.1:{free_udp_port()}",
                          "--state-dir", str(state)], stderr=log, stdout=subprocess.DEVNULL)
    end = time.monotonic() + 15
    while time.monotonic() < end:
        m = re.search(r"ground stations: udp 127\.0\.0\.1:(\d+)", Path(log.name).read_text())
        if m:
            return p, int(m.group(1))
        time.sleep(0.05)
    os.kill(p.pid, signal.SIGKILL)
    p.wait(timeout=10)
    raise AssertionError("hauv-autopilot did not start")


def read_param(port: int) -> float:
    conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255,
                                      dialect="development")
    try:
        end = time.monotonic() + 10
        while time.monotonic() < end:
            conn.mav.param_request_read_send(1, 1, b"HGT_KP", -1)
            m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.3)
            if m is not None and m.param_id == "HGT_KP":
                return round(m.param_value, 3)
        raise AssertionError("no answer")
    finally:
        conn.close()


def test_sigkill_during_writes_loses_nothing(tmp_path):
    rng = random.Random(3)
    state = tmp_path / "state"
    for round_ in range(4):
        with open(tmp_path / f"ap{round_}.log", "w") as log:
            ap, port = start(state, log)
            conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255,
                                              dialect="development")
            sent, echoed = [], []
            try:
                kill_at = time.monotonic() + rng.uniform(0.5, 1.5)
                k = 0
                while time.monotonic() < kill_at:
                    value = round(1.0 + 0.5 * round_ + 0.001 * k, 3)
                    k += 1
                    conn.mav.param_set_send(1, 1, b"HGT_KP", value, 9)
                    sent.append(value)
                    m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.05)
                    if m is not None and m.param_id == "HGT_KP":
                        echoed.append(round(m.param_value, 3))
                os.kill(ap.pid, signal.SIGKILL)
                ap.wait(timeout=10)
            finally:
                if ap.poll() is None:
                    os.kill(ap.pid, signal.SIGKILL)
                    ap.wait(timeout=10)
                conn.close()
        saved = round(yaml.safe_load((state / "params.yaml").read_text())["HGT_KP"], 3)
        assert echoed, "no set was echoed before the kill"
        allowed = sent[sent.index(echoed[-1]):]  # the last echoed, or one set after it
        assert saved in allowed, (saved, echoed[-3:], sent[-3:])
        with open(tmp_path / f"re{round_}.log", "w") as log:
            ap, port = start(state, log)
            try:
                assert read_param(port) == saved
            finally:
                os.kill(ap.pid, signal.SIGTERM)
                ap.wait(timeout=20)
        print(f"kill {round_}: {len(sent)} sets sent, {len(echoed)} echoed, kept {saved}")

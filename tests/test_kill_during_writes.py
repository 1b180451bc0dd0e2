"""Nothing lost: hauv-autopilot is killed with SIGKILL while a ground station sets a parameter
as fast as it is answered (each accepted set is written atomically before its echo). Each
time the state dir holds a whole file with the last echoed value, or one set after it whose
echo had not left yet, and a restart serves exactly that. The same for missions uploaded back
to back: a restart holds the last acknowledged one whole (or the one whose last item had just
gone out), never a mix, never none."""

import json
import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from pymavlink import mavutil

from sitl.launcher import free_udp_port
from tests.helpers.missiongcs import PHASES, Item, MissionGcs, mission_of

pytestmark = pytest.mark.sitl


def start(state, log):
    p = subprocess.Popen([sys.executable, "-m", "autopilot.cli",
                          "--no-default-outs", "--sim",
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


# missions: SIGKILL while a ground station uploads missions back to back

def upload_number(items: list[Item], home: tuple[float, float]) -> int | None:
    """Which upload a mission is (None: empty); AssertionError if it is no whole upload."""
    if not items:
        return None
    u = round((items[0][2] * 1e-7 - home[0]) / 1e-5)
    assert items == mission_of(u, home), f"not a whole upload: {items}"
    return u


def kept_file(state: Path) -> list[Item]:
    """DIR/mission.json (it must parse) as wire items."""
    doc = json.loads((state / "mission.json").read_text())
    return [(r["command"], r["frame"], round(r["lat_deg"] * 1e7), round(r["lon_deg"] * 1e7),
             r["alt_m"]) for r in doc["items"]]


def test_sigkill_during_mission_uploads_keeps_a_whole_accepted_mission(tmp_path):
    """Four SIGKILLs while missions are uploaded back to back, each at a seeded upload and
    phase (after the count, the first item, the last item, the ACK). After each restart the
    mission downloaded is exactly the last acknowledged upload, or the one after it if its
    last item had gone out (its ACK may not have reached us), never a mix, never empty; and
    DIR/mission.json parses to the same."""
    from autopilot.loop import load_values
    v = load_values()
    home = (v["home_lat_deg"], v["home_lon_deg"])
    rng = random.Random(5)
    state = tmp_path / "state"
    kept: int | None = None  # the upload the autopilot holds
    u = 0  # upload number, over all rounds
    logs = [open(tmp_path / f"ap{k}.log", "w") for k in range(len(PHASES) + 1)]  # noqa: SIM115
    ap, port = start(state, logs[0])
    try:
        for round_, phase in enumerate(rng.sample(PHASES, len(PHASES))):
            kill_at = rng.randint(1, 25)  # uploads into the round
            acked, completed = kept, kept
            gcs = MissionGcs(port)
            try:
                for j in range(kill_at + 1):
                    stop = phase if j == kill_at and phase != PHASES[3] else None
                    if gcs.upload(mission_of(u, home), stop):
                        acked = u
                    if gcs.sent_last:
                        completed = u
                    u += 1
                os.kill(ap.pid, signal.SIGKILL)
                ap.wait(timeout=10)
            finally:
                gcs.close()
                if ap.poll() is None:
                    os.kill(ap.pid, signal.SIGKILL)
                    ap.wait(timeout=10)
            saved = upload_number(kept_file(state), home)
            ap, port = start(state, logs[round_ + 1])
            gcs = MissionGcs(port)
            try:
                got = upload_number(gcs.download(), home)
            finally:
                gcs.close()
            assert got is not None, "an accepted mission was lost"
            assert got in {acked, completed}, (phase, got, acked, completed)
            assert saved == got
            kept = got
            print(f"kill {round_} {phase} of upload {u - 1} ({kill_at + 1} in the round): last "
                  f"acked {acked}, kept {got} ({len(mission_of(got, home))} items)")
    finally:
        if ap.poll() is None:
            os.kill(ap.pid, signal.SIGTERM)
            ap.wait(timeout=20)
        for f in logs:
            f.close()

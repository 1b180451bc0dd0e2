"""MAVLink 2 signing on the GCS link (--signing-key FILE): in process, unsigned and badly
signed writes (parameter set, commands, mode, mission upload and clear, pilot input) are
refused and answered as refusals while reads stay open; signed ones are taken; replays and
forged timestamps are refused without blocking the real sender; the autopilot's messages
verify with the key and only with it. Then the processes: bad key files exit 2, and hauv-sitl
with a key uploads its mission signed, hauv-gcs with the key sets and arms, without it is
refused with the reason."""

import hashlib
import random
import socket
import subprocess
import sys

import pytest
from pymavlink.dialects.v20 import development as mav

from autopilot.link import signing as guard
from autopilot.link import telemetry
from autopilot.link.gcs_link import GcsLink
from autopilot.loop import Autopilot, load_values
from hauv import mission as msn
from hauv import signing
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import run
from tests.helpers.gcsmain import fails, gcs_main
from tests.helpers.sitlproc import Sitl

PASSPHRASE = "hauv-test-passphrase"
KEY = signing.passphrase_key(PASSPHRASE)
OTHER = signing.passphrase_key("another-passphrase")
DENIED = mav.MAV_RESULT_DENIED


@pytest.fixture
def booted_ap():
    """An autopilot past its boot calibration (it would arm), and its mission of two items."""
    ap = Autopilot(load_values())
    run(Simulator(load_config(), seed=2), ap, 1.2)
    site = ap.commander.site
    lat, lon = msn.from_local(3.0, 0.0, site)
    ap.commander.set_mission(msn.validate([msn.MissionItem(msn.NAV_TAKEOFF, alt_m=1.0),
                                           msn.MissionItem(msn.NAV_WAYPOINT, lat_deg=lat,
                                                           lon_deg=lon, alt_m=1.0)], site))
    return ap


@pytest.fixture
def link(booted_ap):
    ap = booted_ap
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    lk = GcsLink(ap, [], key=KEY)
    yield ap, lk, gcs
    lk.close()
    gcs.close()


def station(key: bytes | None) -> mav.MAVLink:
    """A ground station's packer (and parser): signing with key, or none."""
    g = mav.MAVLink(None, 255, 190)
    g.robust_parsing = True
    if key is not None:
        signing.setup(g, key, None)
    return g


def send(lk: GcsLink, gcs: socket.socket, data: bytes, wait_s: float = 0.005) -> list[bytes]:
    """One datagram to the link, handled; the datagrams it answered (loopback delivers at
    once: wait_s only bounds the wait for the end)."""
    gcs.sendto(data, lk.address)
    got, addr = lk.sock.recvfrom(65535)
    lk.handle(got, addr)
    out = []
    gcs.settimeout(wait_s)
    while True:
        try:
            out.append(gcs.recv(65535))
        except (TimeoutError, BlockingIOError):
            return out


def parse(datagrams: list[bytes], key: bytes | None = None) -> list:
    """The messages in datagrams, read by a station with key (or none: it checks nothing)."""
    g = station(key)
    return [m for d in datagrams for m in g.parse_buffer(d) or []]


def talk(lk, gcs, g: mav.MAVLink, msg) -> list:
    return parse(send(lk, gcs, msg.pack(g)))


def of(msgs: list, kind: str) -> list:
    return [m for m in msgs if m.get_type() == kind]


def texts(msgs: list) -> list[str]:
    return [m.text for m in of(msgs, "STATUSTEXT")]


def writes(g: mav.MAVLink) -> list:
    """Each kind of write, as a ground station sends it."""
    return [
        g.param_set_encode(1, 1, b"CUT_BAND_M", 0.12, mav.MAV_PARAM_TYPE_REAL32),
        g.command_long_encode(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0),
        g.command_int_encode(1, 1, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                             mav.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 0, 0, 2 ** 31 - 1,
                             2 ** 31 - 1, 1.0),
        g.set_mode_encode(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 9),
        g.mission_count_encode(1, 1, 1, 0),
        g.mission_item_int_encode(1, 1, 0, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                  mav.MAV_CMD_NAV_TAKEOFF, 0, 1, 0, 0, 0, 0, 0, 0, 2.0, 0),
        g.mission_clear_all_encode(1, 1, 0),
        g.manual_control_encode(1, 0, 0, 900, 0, 0),
        g.request_data_stream_encode(1, 1, mav.MAV_DATA_STREAM_ALL, 1, 0),
        g.command_long_encode(1, 1, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                              mav.MAVLINK_MSG_ID_ATTITUDE, -1, 0, 0, 0, 0, 0),
    ]


@pytest.mark.parametrize("key, kind", [(None, "unsigned"), (OTHER, "badly signed")],
                         ids=["unsigned", "another-key"])
def test_unsigned_and_badly_signed_writes_are_refused_and_answered(link, key, kind):
    ap, lk, gcs = link
    c, g = ap.commander, station(key)
    mode, mission = c.mode.name, c.mission
    replies = [talk(lk, gcs, g, msg) for msg in writes(g)]
    assert ap.cut.p.band_m == 0.08 and lk.table.value("CUT_BAND_M") == pytest.approx(0.08)
    assert not c.armed and c.mode.name == mode and c.mission is mission
    assert lk.missions.upload is None
    assert lk.streams.interval_s == telemetry.Streams().interval_s  # the rates untouched
    param, arm, repo, set_mode, count, item, clear, manual, streams, interval = replies
    assert of(param, "PARAM_VALUE")[0].param_value == pytest.approx(0.08)  # the value in force
    assert [(a.command, a.result) for a in of(arm + repo + set_mode + interval,
                                               "COMMAND_ACK")] == [
        (mav.MAV_CMD_COMPONENT_ARM_DISARM, DENIED), (mav.MAV_CMD_DO_REPOSITION, DENIED),
        (mav.MAVLINK_MSG_ID_SET_MODE, DENIED), (mav.MAV_CMD_SET_MESSAGE_INTERVAL, DENIED)]
    for got in (count, item, clear):
        assert [a.type for a in of(got, "MISSION_ACK")] == [mav.MAV_MISSION_DENIED]
        assert not of(got, "MISSION_REQUEST_INT")
    for got, name in zip(replies, ("PARAM_SET", "COMMAND_LONG", "COMMAND_INT", "SET_MODE",
                                   "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_CLEAR_ALL",
                                   "MANUAL_CONTROL", "REQUEST_DATA_STREAM")):
        assert texts(got) == [f"Signing: {kind} {name} refused"]
        assert of(got, "STATUSTEXT")[0].severity == mav.MAV_SEVERITY_WARNING
    assert not texts(interval)  # a second COMMAND_LONG refused within WARN_EVERY_S: acked only
    again = talk(lk, gcs, g, writes(g)[0])  # the same for a second PARAM_SET
    assert of(again, "PARAM_VALUE") and not texts(again)
    assert lk.signing.refused == 11 and lk.bad_datagrams == 0
    assert not lk.peers  # refused messages alone do not make a ground station


def test_the_guard_decides_and_names_the_answer_owed():
    g = station(None)
    gd = guard.Guard(mav.MAVLink(None, 1, 1), KEY)
    param_set, arm, mode = writes(g)[0], writes(g)[1], writes(g)[3]
    read = g.param_request_list_encode(1, 1)
    msgs = parse([m.pack(g) for m in (read, param_set, arm, mode)])
    taken, refused = gd.admit(msgs)
    assert [m.get_type() for m in taken] == ["PARAM_REQUEST_LIST"] and gd.refused == 3
    sender = ("127.0.0.1", 5)
    answers = [gd.refuse(m, sender) for m in refused]
    assert answers[0] == guard.Refusal(param_id="CUT_BAND_M",
                                       warning="Signing: unsigned PARAM_SET refused")
    assert [(a.ack.command, a.ack.result) for a in answers[1:]] == [
        (mav.MAV_CMD_COMPONENT_ARM_DISARM, DENIED), (mav.MAVLINK_MSG_ID_SET_MODE, DENIED)]
    assert answers[1].ack.target_system == 255 and answers[1].ack.target_component == 190
    assert gd.refuse(refused[0], sender).warning is None  # within WARN_EVERY_S: no text
    assert gd.refuse(refused[0], ("127.0.0.1", 6)).warning  # another sender: its own
    assert gd.refuse(g.radio_status_encode(0, 0, 0, 0, 0, 0, 0), sender) is None
    assert gd.warned == 4


def test_a_station_with_another_key_cannot_read_the_answers(link):
    ap, lk, gcs = link
    g = station(OTHER)
    got = send(lk, gcs, writes(g)[0].pack(g))
    assert got and not [m for m in parse(got, OTHER) if m.get_type() != "BAD_DATA"]
    assert all(m.get_signed() for m in parse(got, KEY))


def test_signed_writes_are_taken_and_every_answer_is_signed(link):
    ap, lk, gcs = link
    c, g = ap.commander, station(KEY)
    before = signing.now_10us()
    got = send(lk, gcs, writes(g)[0].pack(g))
    assert ap.cut.p.band_m == 0.12 and of(parse(got), "PARAM_VALUE")[0].param_value == \
        pytest.approx(0.12)
    arm = writes(g)[1]
    acks = of(parse(send(lk, gcs, arm.pack(g))), "COMMAND_ACK")
    assert acks[0].result == mav.MAV_RESULT_ACCEPTED and c.armed
    c.disarm(ap.state, force=True)
    count, item = writes(g)[4:6]
    got = parse(send(lk, gcs, count.pack(g)), KEY)
    assert of(got, "MISSION_REQUEST_INT")[0].seq == 0
    got = send(lk, gcs, item.pack(g))
    assert of(parse(got), "MISSION_ACK")[0].type == mav.MAV_MISSION_ACCEPTED
    assert len(c.mission) == 1 and lk.signing.refused == 0
    lk.heartbeat()
    got += [gcs.recv(65535)]  # the peer's heartbeat: the streams are signed too
    signed = parse(got, KEY)
    assert signed and all(m.get_signed() and m.get_type() != "BAD_DATA" for m in signed)
    stamps = [int.from_bytes(d[-12:-6], "little") for d in got]
    assert stamps == sorted(set(stamps)) and before <= stamps[0] < before + 100_000  # 1 s
    assert all(d[-13] == 0 for d in got)  # link id 0
    assert not [m for m in parse(got, OTHER) if m.get_type() != "BAD_DATA"]


def test_reads_are_answered_unsigned(link):
    ap, lk, gcs = link
    g = station(None)
    hb = talk(lk, gcs, g, g.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID,
                                             0, 0, 0))
    assert not texts(hb) and lk.peers  # a watching ground station: sent the streams
    got = talk(lk, gcs, g, g.param_request_list_encode(1, 1))
    assert len(of(got, "PARAM_VALUE")) == len(lk.table)
    got = talk(lk, gcs, g, g.param_request_read_encode(1, 1, b"CUT_BAND_M", -1))
    assert of(got, "PARAM_VALUE")[0].param_value == pytest.approx(0.08)
    assert of(talk(lk, gcs, g, g.mission_request_list_encode(1, 1, 0)),
              "MISSION_COUNT")[0].count == 2
    got = talk(lk, gcs, g, g.mission_request_int_encode(1, 1, 1, 0))
    assert of(got, "MISSION_ITEM_INT")[0].command == mav.MAV_CMD_NAV_WAYPOINT
    assert not talk(lk, gcs, g, g.mission_ack_encode(1, 1, mav.MAV_MISSION_ACCEPTED, 0))
    got = talk(lk, gcs, g, g.command_long_encode(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                                 mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                                                 0, 0, 0, 0, 0, 0))
    assert of(got, "COMMAND_ACK")[0].result == mav.MAV_RESULT_ACCEPTED
    assert of(got, "AUTOPILOT_VERSION")
    got = talk(lk, gcs, g, g.file_transfer_protocol_encode(0, 1, 1, [0, 0, 0, 4] + [0] * 247))
    assert of(got, "FILE_TRANSFER_PROTOCOL")  # the NAK
    assert lk.signing.refused == 0 and lk.bad_datagrams == 0


def test_a_replay_or_a_forged_timestamp_is_refused_and_blocks_nobody(link):
    ap, lk, gcs = link
    g = station(KEY)
    first = writes(g)[0].pack(g)  # CUT_BAND_M 0.12
    send(lk, gcs, first)
    back = g.param_set_encode(1, 1, b"CUT_BAND_M", 0.08, mav.MAV_PARAM_TYPE_REAL32)
    send(lk, gcs, back.pack(g))
    assert texts(parse(send(lk, gcs, first))) == ["Signing: badly signed PARAM_SET refused"]
    assert ap.cut.p.band_m == 0.08
    forged = bytearray(g.param_set_encode(1, 1, b"CUT_BAND_M", 0.2, 9).pack(g))
    forged[-12:-6] = (2 ** 48 - 1).to_bytes(6, "little")  # far ahead; the signature is stale
    send(lk, gcs, bytes(forged))
    assert ap.cut.p.band_m == 0.08 and lk.signing.refused == 2
    send(lk, gcs, g.param_set_encode(1, 1, b"CUT_BAND_M", 0.1, 9).pack(g))
    assert ap.cut.p.band_m == 0.1  # the real sender's next message is still taken


def test_hostile_signed_frames_never_raise_and_change_nothing(link):
    ap, lk, gcs = link
    rnd, g = random.Random(6), station(OTHER)
    frames = [msg.pack(g) for msg in writes(g)]
    for _ in range(400):
        f = bytearray(rnd.choice(frames))
        for _ in range(rnd.randint(1, 4)):
            k = rnd.randrange(len(f))
            f[k] = rnd.randrange(256) if k > 9 else f[k] ^ 1 << rnd.randrange(8)
        cut = rnd.choice([len(f), len(f) - 13, rnd.randrange(1, len(f) + 1)])
        send(lk, gcs, bytes(f[:cut]), wait_s=0.0)
    assert ap.cut.p.band_m == 0.08 and not ap.commander.armed and len(ap.commander.mission) == 2


def test_the_key_file(tmp_path):
    from MAVProxy.modules.mavproxy_signing import SigningModule
    good = tmp_path / "key"
    good.write_text(f"{PASSPHRASE}\nanything after the first line\n")
    assert signing.load_key(good) == KEY == hashlib.sha256(PASSPHRASE.encode()).digest()
    assert SigningModule.passphrase_to_key(None, PASSPHRASE) == KEY  # MAVProxy's own
    (tmp_path / "crlf").write_bytes(PASSPHRASE.encode() + b"\r\n")
    assert signing.load_key(tmp_path / "crlf") == KEY
    for name, content, why in (("missing", None, "No such file"), ("empty", "", "empty"),
                               ("blank", "\nsecond\n", "empty"),
                               ("spaces", "two words\n", "one word"),
                               ("latin", "pässword\n", "printable ASCII")):
        path = tmp_path / name
        if content is not None:
            path.write_text(content, encoding="utf-8")
        with pytest.raises(ValueError, match=why) as exc:
            signing.load_key(path)
        assert str(path) in str(exc.value)


@pytest.mark.sitl
def test_a_bad_key_file_exits_2_with_one_line(tmp_path):
    (tmp_path / "empty").write_text("")
    missing = tmp_path / "missing"
    cmds = {"hauv-autopilot": ["autopilot.cli", "--signing-key", str(tmp_path / "empty")],
            "hauv-sitl": ["sitl.cli", "--signing-key", str(missing), "--log-dir",
                          str(tmp_path / "logs")],
            "hauv-gcs": ["gcs.cli", "--signing-key", str(missing), "param", "get", "X"]}
    procs = {name: subprocess.Popen([sys.executable, "-m", *cmd], stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True)
             for name, cmd in cmds.items()}
    try:
        for name, p in procs.items():
            _, err = p.communicate(timeout=30)
            assert p.returncode == 2, (name, err)
            assert err.startswith(f"{name}: --signing-key ") and len(err.splitlines()) == 1
            assert ("empty" if name == "hauv-autopilot" else "No such file") in err, err
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait(timeout=10)
    assert not (tmp_path / "logs").exists()  # nothing was started


MISSION = "mission:\n  - takeoff: {alt: 1.2}\n  - waypoint: {north: 3, east: 0, alt: 1.0}\n" \
          "  - rtl: {}\n"


@pytest.mark.sitl
def test_sitl_and_hauv_gcs_with_and_without_the_key(tmp_path):
    keyfile, wrong = tmp_path / "key", tmp_path / "wrong"
    keyfile.write_text(PASSPHRASE + "\n")
    wrong.write_text("another-passphrase\n")
    (tmp_path / "m.yaml").write_text(MISSION)
    (tmp_path / "other.yaml").write_text("mission:\n  - takeoff: {alt: 2}\n  - land: {}\n")
    sitl = Sitl(tmp_path / "logs", "--signing-key", str(keyfile), "--mission",
                str(tmp_path / "m.yaml"), speedup=0)
    try:
        sitl.lines.expect(r"uploaded 3 items", 30)  # the launcher's own client signs

        def gcs(*args: str, key=None, process: bool = False) -> subprocess.CompletedProcess:
            """hauv-gcs against the SITL: its main() in this process, or (process) the
            console script's own process."""
            flags = ["--signing-key", str(key)] if key else []
            argv = ["--connect", f"udpin:127.0.0.1:{sitl.ports.gcs}", "--timeout", "3",
                    *flags, *args]
            if process:
                return subprocess.run([sys.executable, "-m", "gcs.cli", *argv],
                                      capture_output=True, text=True, timeout=60)
            return gcs_main(*argv)

        r = gcs("param", "set", "CUT_BAND_M", "0.1", key=keyfile, process=True)
        assert r.returncode == 0 and "CUT_BAND_M 0.1" in r.stdout, r.stderr
        fails(gcs("param", "set", "CUT_BAND_M", "0.12"), 1,
              "CUT_BAND_M refused (still 0.1): MAV_PARAM_ERROR_PERMISSION_DENIED: Signing: "
              "unsigned PARAM_SET refused")
        assert "CUT_BAND_M 0.1\n" in gcs("param", "get", "CUT_BAND_M").stdout  # reads: open
        fails(gcs("arm"), 1,
              "COMPONENT_ARM_DISARM: MAV_RESULT_DENIED: Signing: unsigned COMMAND_LONG refused")
        fails(gcs("mission", "upload", str(tmp_path / "other.yaml")), 1,
              "mission refused: MAV_MISSION_DENIED: Signing: unsigned MISSION_COUNT refused")
        assert "3 items" in gcs("mission", "show").stdout  # the signed upload's, intact
        fails(gcs("param", "get", "CUT_BAND_M", key=wrong), 3, "check --signing-key")
        r = gcs("arm", key=keyfile)
        assert r.returncode == 0 and "armed" in r.stdout, r.stderr
        assert gcs("disarm", key=keyfile).returncode == 0
    finally:
        sitl.close()
    summary = sitl.log("autopilot").splitlines()[-1]
    assert "signing_refused=" in summary
    assert int(summary.split("signing_refused=")[1].split()[0]) >= 3, summary

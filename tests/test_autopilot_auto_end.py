"""hauv-autopilot --auto ends once its mission has flown and the vehicle disarmed: END_S of
sim time later, or at once when the simulator stops after the disarm (a hauv-sim run with
--stop-on-disarm ends first), exiting 0 only if the mission completed. docs/autopilot.md's
two-process recipe ends with both processes."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace

from autopilot.cli import StartUp


@dataclass
class _Commander:
    armed: bool = False
    ready: bool = True
    mission: list = field(default_factory=lambda: [1, 2, 3])
    mission_seq: int = 0
    listeners: list = field(default_factory=list)
    mode: SimpleNamespace = field(default_factory=lambda: SimpleNamespace(name="GUIDED"))
    refuse: str = ""

    def prearm_failures(self) -> list:
        return []

    def start_mission(self, _st):
        if self.refuse:
            return SimpleNamespace(ok=False, reason=self.refuse)
        self.armed, self.mode = True, SimpleNamespace(name="AUTO")
        return SimpleNamespace(ok=True, reason="")


@dataclass
class _State:
    time_s: float


@dataclass
class _Ap:
    commander: _Commander = field(default_factory=_Commander)
    state: _State = field(default_factory=lambda: _State(0.0))


def test_the_run_ends_two_seconds_of_sim_time_after_the_mission_disarms(capsys):
    ap, ended = _Ap(), []
    s = StartUp(ap, None, True, clock=lambda: 0.0, on_end=lambda: ended.append("end"))
    t = 0.0
    for _ in range(20):
        t += 0.0025
        ap.state = _State(t)
        s(None)
    assert ap.commander.armed
    ap.commander.mission_seq, ap.commander.armed = 3, False
    t_disarm = t + 0.0025
    while not s.ended and t < 30.0:
        t += 0.0025
        ap.state = _State(t)
        s(None)
    assert s.ended and ended == ["end"] and s.completed
    assert abs(t - t_disarm - StartUp.END_S) < 0.01
    assert "mission complete, disarmed: --auto ends here" in capsys.readouterr().err


def test_the_simulator_stopping_after_the_disarm_ends_it_at_once_and_not_before(capsys):
    ap, ended = _Ap(), []
    s = StartUp(ap, None, True, clock=lambda: 0.0, on_end=lambda: ended.append("end"))
    s.sim_gone()  # before anything flew: a lost link is the failsafe's, not the end
    assert not s.ended
    for k in range(20):
        ap.state = _State(0.0025 * (k + 1))
        s(None)
    s.sim_gone()  # armed and flying: not the end either
    assert not s.ended
    ap.commander.armed = False  # disarmed short of the last item (a failsafe landing)
    ap.state = _State(1.0)
    s(None)
    s.sim_gone()
    assert s.ended and ended == ["end"] and not s.completed
    assert "mission not completed, disarmed" in capsys.readouterr().err


def test_without_auto_nothing_ends():
    ap, ended = _Ap(), []
    s = StartUp(ap, None, False, clock=lambda: 0.0, on_end=lambda: ended.append("end"))
    for k in range(2000):
        ap.state = _State(0.0025 * k)
        s(None)
    s.sim_gone()
    assert not s.ended and not ended


def test_a_refused_start_or_a_failsafe_out_of_auto_ends_it_not_completed(capsys):
    ap, ended = _Ap(), []
    ap.commander.refuse = "Mission: item 3 is beyond the depth fence"
    s = StartUp(ap, None, True, clock=lambda: 0.0, on_end=lambda: ended.append("end"))
    for k in range(20):
        ap.state = _State(0.0025 * (k + 1))
        s(None)
    assert s.ended and ended == ["end"] and not s.completed
    err = capsys.readouterr().err
    assert "beyond the depth fence" in err and "the start refused: --auto ends here" in err
    ap, ended = _Ap(), []
    s = StartUp(ap, None, True, clock=lambda: 0.0, on_end=lambda: ended.append("end"))
    for k in range(40):
        ap.state = _State(0.0025 * (k + 1))
        s(None)
    assert ap.commander.armed and not s.ended
    ap.commander.mode = SimpleNamespace(name="DIVE")  # the crossing timeout took over
    ap.state = _State(1.0)
    s(None)
    assert s.ended and ended == ["end"] and not s.completed
    assert "out of AUTO in flight (DIVE): --auto ends here" in capsys.readouterr().err

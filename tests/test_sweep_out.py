"""hauv-sitl sweep's folder and files: a bad --out or a folder of another campaign refused
before anything flies, and summary.png's title and axes. Nothing here flies: a stand-in
engine gives each run a row at once."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from sitl.sweep import cli as sweep
from sitl.sweep.campaign import RunRow, RunSpec, Vary, draw
from sitl.sweep.truthtrack import Figures

ROOT = Path(__file__).resolve().parents[1]
MISSION = str(ROOT / "missions" / "naviator.yaml")


class Stand:
    """The sweep's engine, flying nothing: each run's row at once (its own draws, made-up
    figures). `made` counts the engines started, `asked` the runs each was given."""

    made: list[Stand] = []

    def __init__(self, workers: int, address: str | None = None) -> None:
        self.label, self.asked, self.vehicles = "stand-in", [], set()
        Stand.made.append(self)

    def run(self, specs: list[RunSpec], on_row) -> list[RunRow]:
        rows = []
        for s in specs:
            d = draw(s)
            rows.append(RunRow(s.run, d.seed, True, "", Figures(0.4, 0.5, 1.0, 2.0, 1.4, 4.5),
                               60.0 + s.run, 0.0, d.values))
            self.asked.append(s.run)
            self.vehicles.add(s.vehicle)
            on_row(rows[-1])
        return rows

    def close(self) -> None:
        pass


@pytest.fixture
def stand(monkeypatch):
    """The stand-in engine in the sweep's place; the SIGTERM handler main() sets, put back."""
    import sitl.sweep.engine
    monkeypatch.setattr(sitl.sweep.engine, "Engine", Stand)
    Stand.made = []
    term = signal.getsignal(signal.SIGTERM)
    yield Stand
    signal.signal(signal.SIGTERM, term)


def swept(capsys, *args: str) -> tuple[int, str, float]:
    """sweep.main(MISSION ARGS): its exit code, stderr and wall seconds."""
    t0 = time.monotonic()
    rc = sweep.main([MISSION, "--no-progress", "--no-plot", *args])
    return rc, capsys.readouterr().err, time.monotonic() - t0


def test_a_bad_out_is_refused_in_under_a_second_with_nothing_flown(tmp_path, stand, capsys):
    afile = tmp_path / "afile"
    afile.write_text("not a folder\n")
    bad = {str(afile): "not a folder (a file is there)",
           str(afile / "under"): "cannot write there: Not a directory"}
    if Path("/sys").is_dir() and not os.access("/sys", os.W_OK):
        bad["/sys/hauv-sweep"] = "cannot write there:"  # unwritable, even as root
    if os.geteuid() != 0:
        shut = tmp_path / "shut"
        shut.mkdir(mode=0o500)
        bad[str(shut)] = "cannot write there: Permission denied"
    problems = []
    for out, why in bad.items():
        try:
            rc, err, wall_s = swept(capsys, "--runs", "4", "--out", out)
        except Exception as exc:  # noqa: BLE001 - what the sweep did, in the report below
            problems.append(f"{out}: raised {type(exc).__name__}: {exc}, after "
                            f"{sum(len(e.asked) for e in stand.made)} runs flown")
            Stand.made = []
            continue
        lines = err.splitlines()
        if rc != 2 or len(lines) != 1 or why not in err or f"--out {out}:" not in err:
            problems.append(f"{out}: exit {rc}, {err!r}")
        if stand.made or wall_s >= 1.0:
            problems.append(f"{out}: {len(stand.made)} engines started, {wall_s:.2f} s")
        Stand.made = []
    assert not problems, "\n".join(problems)
    assert afile.read_text() == "not a folder\n"
    new = tmp_path / "a" / "b"  # made before the first run, the record in it
    rc, _err, _ = swept(capsys, "--runs", "2", "--out", str(new))
    assert rc == 0 and sorted(p.name for p in new.iterdir()) == [
        "campaign.json", "runs.csv", "summary.json"]


def test_a_rerun_into_a_bad_out_is_refused_before_it_flies(tmp_path, monkeypatch, capsys):
    import sitl.sweep.tools
    flown = []
    monkeypatch.setattr(sitl.sweep.tools, "fly", lambda *a, **k: flown.append(a))
    afile = tmp_path / "afile"
    afile.write_text("")
    try:
        rc, err, _ = swept(capsys, "--rerun", "1", "--out", str(afile / "under"))
    except OSError as exc:
        pytest.fail(f"raised {type(exc).__name__}: {exc}")
    assert (rc, flown) == (2, []) and err == (f"hauv-sitl sweep: --out {afile / 'under'}: "
                                              "cannot write there: Not a directory\n")


def test_a_folder_of_another_campaign_is_refused_with_the_way_out(tmp_path, stand, capsys):
    out = str(tmp_path / "c1")
    first = ["--runs", "2", "--seed", "0", "--out", out]
    assert swept(capsys, *first)[0] == 0
    csv_before = (tmp_path / "c1" / "runs.csv").read_bytes()
    resume = f"resume it with `hauv-sitl sweep {MISSION} --no-progress --no-plot --runs 2 " \
             f"--seed 0 --out {out} --resume`, or give another --out"
    other = tmp_path / "other" / "naviator.yaml"  # the same name, another mission
    other.parent.mkdir()
    other.write_text(Path(MISSION).read_text() + "# another\n")
    cases = {("--runs", "2", "--seed", "1", "--out", out): "seed 0 there, 1 here",
             ("--runs", "3", "--seed", "0", "--out", out): "runs 2 there, 3 here",
             ("--runs", "2", "--vary", "mass_kg=1.9:2.1", "--out", out):
                 "--vary none there, mass_kg=1.9:2.1 here",
             ("--runs", "2", "--sim-limit", "100", "--out", out): "sim-limit 300 there, 100 here"}
    problems = []
    for args, what in cases.items():
        Stand.made = []
        rc, err, wall_s = swept(capsys, *args)
        if (rc != 2 or len(err.splitlines()) != 1 or f"--out {out} holds another campaign"
                not in err or what not in err or resume not in err):
            problems.append(f"{' '.join(args)}: exit {rc}, {err!r}")
        if stand.made or wall_s >= 1.0:
            problems.append(f"{' '.join(args)}: flown ({wall_s:.2f} s)")
    Stand.made = []
    t0 = time.monotonic()
    rc = sweep.main([str(other), "--no-progress", "--no-plot", *first])
    err = capsys.readouterr().err
    if rc != 2 or "naviator.yaml's text differs" not in err or stand.made:
        problems.append(f"another naviator.yaml: exit {rc}, {err!r}")
    assert time.monotonic() - t0 < 1.0
    Stand.made = []
    rc, err, _ = swept(capsys, *first)  # the same campaign again, without --resume
    if rc != 2 or ("holds this campaign already (2 of 2 runs flown): add --resume to keep "
                   "them and fly none") not in err:
        problems.append(f"the same again: exit {rc}, {err!r}")
    assert not problems, "\n".join(problems)
    assert (tmp_path / "c1" / "runs.csv").read_bytes() == csv_before
    assert swept(capsys, *first, "--resume")[0] == 0  # the same one, resumed: nothing to fly
    assert [e.asked for e in stand.made] == [[]]
    assert (tmp_path / "c1" / "runs.csv").read_bytes() == csv_before


def test_changed_declarations_and_foreign_or_older_folders(tmp_path, stand, capsys):
    """A campaign flown from other declared values is another one; files of no campaign are
    not replaced; an older sweep's folder (summary.json, no campaign.json) still resumes."""
    import json

    from sitl.sweep import out as so
    out = tmp_path / "c"
    args = ["--runs", "2", "--seed", "3", "--out", str(out)]
    assert swept(capsys, *args)[0] == 0
    doc = json.loads((out / so.RECORD).read_text())
    doc["declared"]["world"]["wave_hs_m"] = 0.2  # flown when the sea's default was a sea
    so.write_json(out / so.RECORD, doc)
    rc, err, _ = swept(capsys, *args, "--resume")
    assert rc == 2 and "holds another campaign (params/world.yaml wave_hs_m 0.2 there, 0 " \
        "here)" in err
    (out / so.RECORD).unlink()  # as an older sweep left it: its summary.json says what it was
    rc, err, _ = swept(capsys, *args[:-2], "--seed", "4", "--out", str(out))
    assert rc == 2 and "seed 3 there, 4 here" in err
    assert swept(capsys, *args, "--resume")[0] == 0 and (out / so.RECORD).exists()
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "runs.csv").write_text("a,b\n1,2\n")
    rc, err, _ = swept(capsys, "--runs", "2", "--out", str(foreign))
    assert rc == 2 and err == (f"hauv-sitl sweep: --out {foreign}: it holds runs.csv but no "
                               "campaign.json nor summary.json to say which campaign they are; "
                               "give another --out\n")
    assert (foreign / "runs.csv").read_text() == "a,b\n1,2\n"


class Killed(BaseException):
    """The sweep's process killed (SIGKILL, a cluster's job ended): nothing more is written."""


def test_a_campaign_killed_before_its_first_row_resumes_from_its_record(tmp_path, stand,
                                                                        monkeypatch, capsys):
    """campaign.json is written before the first run: a campaign killed before it wrote any
    row is still this folder's, and resumed from nothing."""
    import sitl.sweep.engine
    out = tmp_path / "killed"
    args = [MISSION, "--no-progress", "--no-plot", "--runs", "3", "--seed", "2", "--out",
            str(out)]
    assert sweep.main([*args, "--resume"]) == 2
    assert "no campaign to resume" in capsys.readouterr().err and not out.exists()

    class KilledAtOnce(Stand):
        def run(self, specs, on_row):
            raise Killed
    monkeypatch.setattr(sitl.sweep.engine, "Engine", KilledAtOnce)
    with pytest.raises(Killed):
        sweep.main(args)
    assert sorted(p.name for p in out.iterdir()) == ["campaign.json"]
    monkeypatch.setattr(sitl.sweep.engine, "Engine", Stand)
    assert sweep.main(args) == 2
    assert "holds this campaign already (0 of 3 runs flown)" in capsys.readouterr().err
    Stand.made = []
    assert sweep.main([*args, "--resume"]) == 0
    assert [e.asked for e in stand.made] == [[0, 1, 2]]
    assert len(sweep_rows(out)) == 3


def sweep_rows(out: Path) -> list[dict[str, str]]:
    from sitl.sweep.out import read_csv
    return read_csv(out / "runs.csv")


def rows_like_a_campaign() -> list[RunRow]:
    """Eight rows with a campaign's spread of figures (a pool sweep's: the cut's lag in
    0.175-0.193 s, the rotor speeds 0.886-0.902 of their limits), one failed."""
    rows = []
    for k in range(8):
        f = Figures(0.35 + 0.005 * k, 0.468 + 0.0003 * k, 0.8 + 0.12 * k, 1.2 + 0.05 * k,
                    1.353 + 0.0043 * k, 4.7 + 0.09 * k, (), 0.0, 0.0001 * k,
                    0.886 + 0.002 * k, 0.7 + 0.09 * k, 0.175 + 0.0025 * k)
        rows.append(RunRow(k, 100 + k, k != 5, "" if k != 5 else "sim-time limit", f,
                           60.0, 1.0, (("wave_hs_m", 0.1 + 0.025 * k),
                                       ("FENCE_DEPTH_M", 2.9))))
    return rows


def test_summary_png_names_the_varied_values_and_counts_in_whole_runs(tmp_path, monkeypatch,
                                                                      capsys):
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    from sitl.sweep import out as so
    drawn = []

    def drawn_only(fig, *_a, **_k):  # laid out as saved, not written
        fig.canvas.draw()
        drawn.append((fig, fig.canvas.get_renderer()))
    monkeypatch.setattr(Figure, "savefig", drawn_only)
    vary = (Vary("wave_hs_m", 0.1, 0.3, "world"), Vary("FENCE_DEPTH_M", 2.9, 2.9, "autopilot"))
    c = so.Campaign("naviator.yaml", 8, 0, vary, 300.0, "hauv-sitl sweep naviator.yaml")
    assert sweep.write_outputs(rows_like_a_campaign(), c, 10.0, "2 local workers", False,
                               tmp_path) == 0
    capsys.readouterr()
    ((fig, renderer),) = drawn
    problems = []
    title = fig.get_suptitle()
    for want in ("naviator.yaml", "seed 0", "wave_hs_m in [0.1, 0.3]", "FENCE_DEPTH_M = 2.9",
                 "7/8 runs completed"):
        if want not in title:
            problems.append(f"the title {title!r} has no {want!r}")
    for ax in fig.axes:
        name = ax.get_title() or ax.get_ylabel()
        if ax.get_ylabel() == "runs":
            lo, hi = ax.get_ylim()
            ticks = [t for t in ax.get_yticks() if lo <= t <= hi]
            if any(t != round(t) for t in ticks):
                problems.append(f"{name}: counts {list(ticks)}")
        for axis, lim, k0, k1 in ((ax.xaxis, ax.get_xlim(), "x0", "x1"),
                                  (ax.yaxis, ax.get_ylim(), "y0", "y1")):
            boxes = sorted((lab.get_window_extent(renderer) for t, lab in
                            zip(axis.get_majorticklocs(), axis.get_majorticklabels())
                            if min(lim) <= t <= max(lim) and lab.get_text()),
                           key=lambda b: getattr(b, k0))
            for a, b in zip(boxes, boxes[1:]):  # apart by a space at least (a third of
                if getattr(b, k0) - getattr(a, k1) < a.height / 3:  # the text's height)
                    labels = [lab.get_text() for lab in axis.get_majorticklabels()]
                    problems.append(f"{name}: tick labels run together: {labels}")
                    break
    assert not problems, "\n".join(problems)


def test_a_campaign_of_another_vehicle_is_refused_naming_it(tmp_path, stand, capsys,
                                                            monkeypatch):
    """campaign.json names the vehicle and a digest of its files: another vehicle (or the same
    file changed) is another campaign, refused before anything flies; the same files by
    another name are the same one; the summary names the vehicle."""
    import json

    from sitl.sweep import out as so
    out = tmp_path / "c"
    first = ["--runs", "2", "--seed", "0", "--out", str(out)]
    rc, err, _ = swept(capsys, *first, "--vehicle", "flatquad")
    assert rc == 0 and [e.vehicles for e in stand.made] == [{"flatquad"}]
    doc = json.loads((out / so.RECORD).read_text())
    assert doc["vehicle"] == "flatquad" and len(doc["vehicle_sha256"]) == 64
    summary = json.loads((out / "summary.json").read_text())
    assert summary["vehicle"] == "flatquad"
    problems = []
    for vehicle, what in (("hydrone", "vehicle flatquad there, hydrone here"),
                          (None, "vehicle flatquad there, naviator here")):
        Stand.made = []
        more = [] if vehicle is None else ["--vehicle", vehicle]
        rc, err, wall_s = swept(capsys, *first, *more, "--resume")
        if (rc != 2 or len(err.splitlines()) != 1 or what not in err
                or "--vehicle flatquad --resume`" not in err or "mass_kg" in err):
            problems.append(f"{vehicle}: exit {rc}, {err!r}")
        if stand.made or wall_s >= 1.0:
            problems.append(f"{vehicle}: flown ({wall_s:.2f} s)")
    assert not problems, "\n".join(problems)
    same = str(Path(so.__file__).resolve().parents[2] / "vehicles" / "flatquad.yaml")
    rc, err, _ = swept(capsys, *first, "--vehicle", same)  # the same files, by path
    assert rc == 2 and "holds this campaign already (2 of 2 runs flown)" in err
    assert swept(capsys, *first, "--vehicle", same, "--resume")[0] == 0

    monkeypatch.chdir(tmp_path)  # a user's file, given relative: the runs get it absolute
    Path("my.yaml").write_text("base: flatquad\n")
    mine = ["--runs", "2", "--out", str(tmp_path / "m")]
    Stand.made = []
    assert swept(capsys, *mine, "--vehicle", "my.yaml")[0] == 0
    assert [e.vehicles for e in stand.made] == [{str(tmp_path / "my.yaml")}]
    assert json.loads((tmp_path / "m" / so.RECORD).read_text())["vehicle"] == \
        str(tmp_path / "my.yaml")
    Path("my.yaml").write_text("base: flatquad\nmass_kg: 2.1\n")
    rc, err, _ = swept(capsys, *mine, "--vehicle", "my.yaml", "--resume")
    assert rc == 2 and "vehicle my.yaml's files differ" in err, err


def test_a_record_of_before_vehicles_was_the_naviators(tmp_path, stand, capsys):
    """A campaign.json and summary.json without a vehicle (an older sweep's) resume as the
    naviator's, and refuse another vehicle."""
    import json

    from sitl.sweep import out as so
    out = tmp_path / "c"
    args = ["--runs", "2", "--seed", "0", "--out", str(out)]
    assert swept(capsys, *args)[0] == 0
    for name in (so.RECORD, "summary.json"):
        doc = json.loads((out / name).read_text())
        for k in ("vehicle", "vehicle_sha256"):
            doc.pop(k)
        so.write_json(out / name, doc)
    rc, err, _ = swept(capsys, *args, "--vehicle", "flatquad", "--resume")
    assert rc == 2 and "vehicle naviator there, flatquad here" in err, err
    assert swept(capsys, *args, "--resume")[0] == 0


def test_the_summary_and_its_title_name_the_vehicle(tmp_path, monkeypatch, capsys):
    from sitl.sweep import out as so
    c = so.Campaign("naviator.yaml", 8, 0, (), 300.0, "hauv-sitl sweep naviator.yaml",
                    vehicle="/home/me/quads/my.yaml")
    assert c.title() == "naviator.yaml on my.yaml, seed 0"
    assert so.Campaign("naviator.yaml", 8, 0, (), 300.0, "x").title() == \
        "naviator.yaml on naviator, seed 0"
    doc = so.summary(rows_like_a_campaign(), c, 10.0, "2 local workers", False)
    assert so.text(doc).startswith("naviator.yaml on my.yaml: 7/8 runs completed")

"""A full-speed replay's front (reading, decoding, fusion) in a second process: the same run, every way it ends."""

import os
import threading
import time

import pytest

from bodypad.errors import RecordingError
from bodypad.files.session import SessionWriter
from bodypad.outputs import create_backend
from bodypad.pipeline import Pipeline
from bodypad.pipeline.split import FrontProcessError
from bodypad.stages import build_stages
from bodypad.stages.fusion import FusionStage
from bodypad.transports import open_source
from tests.support.sim import record

pytestmark = pytest.mark.skipif(not hasattr(os, "fork") or len(os.sched_getaffinity(0)) < 2,
                                reason="the front process needs fork and a second CPU")


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """30 s of the fps demo (calibration routine, walking, firing, crouching), recorded."""
    return record("sim://fps-demo?speed=max&duration_s=30&seed=4", tmp_path_factory.mktemp("front") / "fps.bpr")


def _run(url, split, stages_with=None, duration_s=None, **options):
    source, backend = open_source(url), create_backend("record")
    stages = build_stages(source, "fps", None, backend=backend)
    if stages_with is not None:
        stages = stages_with(stages)
    pipeline = Pipeline(source, stages, split_front=split, **options)
    return pipeline, pipeline.run(duration_s), backend


def _comparable(summary):
    status = summary.as_dict()
    for key in ("wall_s", "latency"):
        status.pop(key)
    return status


def test_the_split_run_sends_and_reports_what_one_process_does(session):
    statuses = []
    inline, inline_summary, inline_out = _run(f"replay://{session}?speed=max", False)
    split, split_summary, split_out = _run(f"replay://{session}?speed=max", True,
                                           on_status=statuses.append, status_interval_s=0.0)
    front = split.front_process
    assert inline.front_process is None and front is not None and front.exit_status == 0 and front.cpu_s > 0
    assert split_summary.reason == inline_summary.reason == "end of stream"
    assert split_out.calls == inline_out.calls and len(split_out.calls) > 10
    assert _comparable(split_summary) == _comparable(inline_summary)
    assert (split.ticks, split.chunks) == (inline.ticks, inline.chunks) == (1501, 6001)
    # every stage's latency is accounted, the front's as measured there
    assert split.latency["fusion"].count == inline.latency["fusion"].count
    assert split.latency["output"].count == inline.latency["output"].count
    # while it ran, the status came from the front process: sensors, framer, fusion phases
    live = [s for s in statuses if s["sensors"]]
    assert live and len({s["t_s"] for s in live}) > 5
    assert not any(row["stale"] for row in live[-1]["sensors"]) and live[-1]["sensors"][0]["rate_hz"] > 150
    assert live[-1]["stages"]["fusion"]["sensors"]["0"]["phase"] == "running"
    assert split.sensors.sensors.keys() == inline.sensors.sensors.keys()  # the front's table, handed back


def test_a_paced_replay_a_recorder_or_a_tick_per_chunk_stays_in_one_process(session, tmp_path):
    for url, options in ((f"replay://{session}?speed=20&end_s=1", {}),
                         (f"replay://{session}?speed=max&tick_ms=0&end_s=1", {}),
                         (f"replay://{session}?speed=max&end_s=1",
                          {"recorder": SessionWriter(tmp_path / "again.bpr", {})})):
        pipeline, summary, _ = _run(url, True, **options)
        assert pipeline.front_process is None and summary.reason == "end of stream"


def test_stop_and_duration_end_an_endless_split_replay_and_release_everything(session):
    pipeline_box = {}

    def stop_soon():
        while "p" not in pipeline_box:
            time.sleep(0.01)
        time.sleep(0.5)
        pipeline_box["p"].stop("stopped")

    def keep(stages):
        pipeline_box["stages"] = stages
        return stages

    source, backend = open_source(f"replay://{session}?speed=max&loop=true"), create_backend("record")
    pipeline = Pipeline(source, keep(build_stages(source, "fps", None, backend=backend)), split_front=True)
    pipeline_box["p"] = pipeline
    thread = threading.Thread(target=stop_soon)
    thread.start()
    summary = pipeline.run()
    thread.join()
    assert summary.reason == "stopped" and pipeline.ticks > 100
    assert pipeline.front_process.exit_status == -9  # killed: it would have looped forever
    assert summary.status["stages"]["output"]["held"] == []
    assert summary.status["transport"]["connected"] is False
    pipeline, summary, _ = _run(f"replay://{session}?speed=max&loop=true", True, duration_s=0.4)
    assert summary.reason == "duration" and pipeline.front_process.exit_status == -9 and pipeline.ticks > 50


class FailingFusion(FusionStage):
    """The real fusion stage, failing on the third read (from 2.56 s) the way a damaged session fails one."""

    def process_block(self, block):
        if block.t_s[0] > 2.0:
            raise RecordingError("fps.bpr: record 812 is damaged: record the session again")
        return super().process_block(block)


def _with_failing_fusion(stages):
    failing = FailingFusion()
    failing.earlier_for = stages[0].earlier_for
    return [failing, *stages[1:]]


def test_an_error_in_the_front_process_is_raised_here_and_everything_closes(session):
    source, backend = open_source(f"replay://{session}?speed=max"), create_backend("record")
    stages = _with_failing_fusion(build_stages(source, "fps", None, backend=backend))
    pipeline = Pipeline(source, stages, split_front=True)
    with pytest.raises(RecordingError, match="record 812 is damaged"):
        pipeline.run()
    # the ticks the two reads before it completed were posed
    assert pipeline.front_process.exit_status == 1 and pipeline.ticks == 127
    assert stages[-1].status()["held"] == []


def test_an_error_in_a_later_stage_stops_the_front_process(session):
    class Failing:
        name = "failing"

        def __init__(self):
            self.seen = 0

        def process(self, value):
            self.seen += 1
            if self.seen == 200:
                raise RuntimeError("a later stage failed")
            return value

        def close(self):
            pass

    source, backend = open_source(f"replay://{session}?speed=max&loop=true"), create_backend("record")
    stages = build_stages(source, "fps", None, backend=backend)
    pipeline = Pipeline(source, [*stages[:-1], Failing(), stages[-1]], split_front=True)
    with pytest.raises(RuntimeError, match="a later stage failed"):
        pipeline.run()
    assert pipeline.front_process.exit_status == -9 and stages[-1].status()["held"] == []


def test_a_front_process_that_dies_is_a_one_line_error(session):
    source = open_source(f"replay://{session}?speed=max&loop=true")
    stages = build_stages(source, "fps", None, backend=create_backend("record"))

    class KillFront:
        name = "kill-front"

        def process(self, value):
            if pipeline.ticks == 100:
                os.kill(pipeline.front_process.pid, 9)
            return value

        def close(self):
            pass

    pipeline = Pipeline(source, [*stages, KillFront()], split_front=True)
    with pytest.raises(FrontProcessError) as raised:
        pipeline.run()
    assert "\n" not in str(raised.value) and "exit status -9" in str(raised.value)
    assert "tick_ms=0" in str(raised.value)

"""The run: a front (source -> framer -> sensor table -> first stage) and a back (later stages,
requests, observers), with timing and one shutdown path.

`values` holds every value that crosses a stage boundary and the stage protocols, `sensors` the
sensor table, `front` and `loop` the two halves and the `Pipeline`, `split` the front in a second process.
"""

from bodypad.pipeline.front import MAX_BACKLOG_S, Front
from bodypad.pipeline.loop import READ_TIMEOUT_S, Back, LatencyStats, Pipeline, RunSummary
from bodypad.pipeline.sensors import SensorTable
from bodypad.pipeline.values import (
    FeatureTick,
    FrontTick,
    Observer,
    Orientations,
    Recorder,
    Request,
    Stage,
    Tick,
    TickBlock,
    TickValues,
)

__all__ = ["MAX_BACKLOG_S", "READ_TIMEOUT_S", "Back", "FeatureTick", "Front", "FrontTick", "LatencyStats",
           "Observer", "Orientations", "Pipeline", "Recorder", "Request", "RunSummary", "SensorTable", "Stage", "Tick",
           "TickBlock", "TickValues"]

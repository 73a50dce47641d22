"""The run: source -> framer -> sensor table -> stages, with timing and one shutdown path.

`values` holds every value that crosses a stage boundary and the stage protocols, `sensors` the
sensor table, `loop` the `Pipeline`, `split` the front in a second process.
"""

from bodypad.pipeline.loop import MAX_BACKLOG_S, READ_TIMEOUT_S, LatencyStats, Pipeline, Recorder, RunSummary
from bodypad.pipeline.sensors import SensorTable
from bodypad.pipeline.values import FeatureTick, Orientations, Stage, Tick, TickBlock

__all__ = ["MAX_BACKLOG_S", "READ_TIMEOUT_S", "FeatureTick", "LatencyStats", "Orientations", "Pipeline", "Recorder",
           "RunSummary", "SensorTable", "Stage", "Tick", "TickBlock"]

"""The values between stages have types: every stage says what it takes and gives, and none says Any."""

import typing
from collections.abc import Sequence

import pytest

from bodypad.core.pose import Pose
from bodypad.events import InputEvent
from bodypad.outputs import OutputStage
from bodypad.pipeline.values import FeatureTick, Orientations, Tick, TickBlock
from bodypad.rules import RulesStage
from bodypad.stages import build_run
from bodypad.stages.correction import CorrectionStage
from bodypad.stages.features import FeaturesStage
from bodypad.stages.fusion import FusionStage
from bodypad.stages.skeleton import SkeletonStage
from bodypad.stages.truth import TruthPoseStage

CHAIN = [  # stage class, what it takes, what it gives (None: it may give nothing this tick)
    (FusionStage, Tick, Orientations | None),
    (TruthPoseStage, Tick, Pose),
    (SkeletonStage, Orientations, Pose | None),
    (CorrectionStage, Pose, Pose),
    (FeaturesStage, Pose, FeatureTick),
    (RulesStage, FeatureTick, list[InputEvent]),
    (OutputStage, Sequence[InputEvent], Sequence[InputEvent]),
]


def mentions_any(hint: object) -> bool:
    return hint is typing.Any or any(mentions_any(arg) for arg in typing.get_args(hint))


@pytest.mark.parametrize(("cls", "takes", "gives"), CHAIN, ids=[c[0].__name__ for c in CHAIN])
def test_each_stage_declares_what_it_takes_and_gives(cls, takes, gives):
    hints = typing.get_type_hints(cls.process)
    value = next(name for name in hints if name != "return")
    assert hints[value] == takes and hints["return"] == gives
    assert not any(mentions_any(hint) for hint in hints.values())
    assert callable(cls.close)  # the rest of `Stage`: a name (per instance) and close


def test_a_run_holds_each_stage_in_its_role_and_the_chain_in_order():
    run = build_run(profile="fps", output="record")
    assert [type(s) for s in run.stages()] == [FusionStage, SkeletonStage, FeaturesStage, RulesStage, OutputStage]
    assert [s.name for s in run.stages()] == ["fusion", "skeleton", "features", "rules", "output"]
    for stage in reversed(run.stages()):
        stage.close()


def test_the_block_path_gives_one_value_per_tick_with_a_type():
    hints = typing.get_type_hints(FusionStage.process_block)
    assert hints["block"] is TickBlock and hints["return"] == list[Orientations | None]

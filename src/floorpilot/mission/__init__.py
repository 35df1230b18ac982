"""Missions: the one loop from camera to robot, its records, and the simulated mission."""

from floorpilot.mission.judge import Verdict, VerdictReason, judge_mission
from floorpilot.mission.loop import MissionResult, TruthProbe, run_mission
from floorpilot.mission.record import MissionRecorder, StepRecord
from floorpilot.mission.simulated import SimMission, home_start_pose, run_sim_mission, sim_mission
from floorpilot.mission.sinks import CommandSink, LinkSink, SimSink, SinkResult, dead_reckon

__all__ = [
    "CommandSink",
    "LinkSink",
    "MissionRecorder",
    "MissionResult",
    "SimMission",
    "SimSink",
    "SinkResult",
    "StepRecord",
    "TruthProbe",
    "Verdict",
    "VerdictReason",
    "dead_reckon",
    "home_start_pose",
    "judge_mission",
    "run_mission",
    "run_sim_mission",
    "sim_mission",
]

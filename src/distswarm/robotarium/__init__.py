"""The thesis' laws on the Robotarium (issue 19): its simulator in process, and
submissions for its testbed generated from the same code.

``run_robotarium(params)`` runs an experiment (aggregation, leader-follower, avoidance
or self-localization from bumps) in the simulator (``robotarium-python-simulator``,
module ``rps``: the extra ``distswarm[robotarium]``);
:mod:`~distswarm.robotarium.export` writes a testbed submission and
:mod:`~distswarm.robotarium.claims` measures the claims;
:mod:`~distswarm.robotarium.arena` holds the arena's limits and the saturation,
:mod:`~distswarm.robotarium.experiment` the loop both run.
"""

from .arena import ARENA, Arena, saturate, wheel_speeds
from .run import experiment_config, run_robotarium

__all__ = ["ARENA", "Arena", "experiment_config", "run_robotarium", "saturate", "wheel_speeds"]

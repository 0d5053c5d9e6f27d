"""hopnav: planning for hopping rovers on small bodies, from Python.

SI units throughout (m, s, kg, rad; angles named *_deg are degrees), points as float64 rows (n, 3)
in the body-fixed frame. The compiled part (``hopnav._hopnav``) wraps the same C++ libraries as the
``hopnav`` command line; ``HopEnv`` is a Gymnasium-style environment over its episode step.

Build tree: ``PYTHONPATH=build/python python3 -c "import hopnav"``; installed by ``cmake --install``.
"""
from ._hopnav import (  # noqa: F401
    __version__,
    Error,
    InputError,
    InternalError,
    load_mesh,
    save_mesh,
    validate_mesh,
    repair_mesh,
    preprocess,
    PolyhedralGravity,
    Body,
    FeatureMap,
    Simulator,
    Scenario,
    PolicyFile,
    Policy,
    HopCommand,
    Episode,
    open_policy,
    default_action_grid,
    place_scenarios,
    scenarios_toml,
    grid_command,
    evaluate,
    calibrate_time_map,
    sample_info,
    read_localization_map,
    sample,
    train,
)
from .spaces import Box, Dict, Discrete  # noqa: F401
from .env import HopEnv  # noqa: F401

EVENTS = ("none", "goal", "hazard", "escape", "timeout")
"""Names of the event codes evaluate() returns (index = code)."""

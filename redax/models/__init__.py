"""The paper's systems and SCOTS's examples: the Dubins vehicle, the lunar lander (and its
cascade), Gymnasium's classic control, SCOTS's vehicle and boost converter."""

from redax.models.dubins import DubinsModel, dubins_problem
from redax.models.lander import LanderPreset, lander_problem
from redax.models.scots_dcdc import DcdcRun, run_dcdc
from redax.models.scots_vehicle import VehicleRun, solve_vehicle, vehicle_problem

__all__ = [
    "DcdcRun", "dubins_problem", "DubinsModel", "lander_problem", "LanderPreset", "run_dcdc",
    "solve_vehicle", "vehicle_problem", "VehicleRun",
]

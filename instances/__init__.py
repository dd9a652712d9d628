"""The problem itself: geometry, configurations, instances, schedules, cost
models, the independent verifier and file I/O. Imports nothing else of
tilemover."""

from instances.config import (
    articulation_points,
    components,
    is_connected,
    is_two_scaled,
    removable_tiles,
)
from instances.cost import CostModel
from instances.geometry import Cell, manhattan, neighbours
from instances.instance import Instance, InstanceError, default_robot
from instances.io import (
    read_instance,
    read_instances,
    read_schedule,
    write_instance,
    write_instances,
    write_schedule,
)
from instances.result import Result, Status
from instances.schedule import Op, Schedule, TripProfile, trip_profile
from instances.verify import Verdict, VerificationError, check, verify

__all__ = [
    "Cell", "CostModel", "Instance", "InstanceError", "Op", "Result",
    "Schedule", "Status", "TripProfile", "Verdict", "VerificationError",
    "articulation_points", "check", "components", "default_robot",
    "is_connected", "is_two_scaled", "manhattan", "neighbours",
    "read_instance", "read_instances", "read_schedule", "removable_tiles",
    "trip_profile", "verify", "write_instance", "write_instances",
    "write_schedule",
]

"""taichi_dem: 2D discrete element simulation of disks and clumps of disks on Taichi."""
from .scene import Scene, Material, Grains, Numerics, Protocol, SceneError
from .assembly import Assembly
from .engine import Engine, InstabilityError, LEFT, RIGHT, BOTTOM, TOP

__all__ = ["Scene", "Material", "Grains", "Numerics", "Protocol", "SceneError", "Assembly",
           "Engine", "InstabilityError", "LEFT", "RIGHT", "BOTTOM", "TOP"]

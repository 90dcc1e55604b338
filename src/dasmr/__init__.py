"""dasmr: learning safe, precise maneuvers for double-Ackermann-steering mobile robots."""

__version__ = "0.1.0"

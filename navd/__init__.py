"""navd: IMU/DVL/USBL integrated navigation for small AUVs."""

__version__ = "0.1.0"

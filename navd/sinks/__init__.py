"""Outputs of the daemon: each is a ``Sink`` fed every fusion epoch (``navd.sinks.base``)."""

from navd.sinks.base import FanOut, RateGate, Sink, build_sinks

__all__ = ["FanOut", "RateGate", "Sink", "build_sinks"]

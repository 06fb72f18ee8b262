"""Thin asyncio transports for the devices: serial ports and TCP, with reconnect.

Nothing here understands a protocol: a link delivers byte chunks, each stamped
on arrival with the injected clock, and writes bytes. Codecs and sessions live
in ``drivers``; ``navd.devices`` joins the two.
"""

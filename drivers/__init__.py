"""Sans-IO wire codecs for navd's devices.

Each subpackage knows one protocol and nothing else: bytes in, typed messages out,
and the reverse. Nothing here touches sockets, serial ports, clocks or logging.
Only the standard library and :mod:`drivers._core` may be imported here.
"""

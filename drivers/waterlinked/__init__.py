"""Water Linked DVL A50/A125: sans-IO codecs for the TCP JSON and serial protocols.

``Decoder``/``encode`` speak the TCP JSON API (port 16171); ``SerialDecoder``/
``encode_serial`` speak the serial ``w...`` protocol. Facts and their sources:
``/work/shared/protocols/dvl.md``.
"""

from drivers.waterlinked.dedupe import Deduplicator
from drivers.waterlinked.json_codec import MAX_LINE, Decoder, encode
from drivers.waterlinked.messages import (
    BeamDistances,
    Command,
    Message,
    PositionLocal,
    Response,
    SerialReply,
    Transducer,
    UnknownLine,
    UnknownReport,
    VelocityReport,
)
from drivers.waterlinked.serial_codec import (
    MAX_SERIAL_LINE,
    SERIAL_COMMANDS,
    SerialDecoder,
    config_from_reply,
    encode_serial,
)
from drivers.waterlinked.session import Session, State
from drivers.waterlinked.sim import SimDvl

__all__ = [
    "MAX_LINE",
    "MAX_SERIAL_LINE",
    "SERIAL_COMMANDS",
    "BeamDistances",
    "Command",
    "Decoder",
    "Deduplicator",
    "Message",
    "PositionLocal",
    "Response",
    "SerialDecoder",
    "SerialReply",
    "Session",
    "SimDvl",
    "State",
    "Transducer",
    "UnknownLine",
    "UnknownReport",
    "VelocityReport",
    "config_from_reply",
    "encode",
    "encode_serial",
]

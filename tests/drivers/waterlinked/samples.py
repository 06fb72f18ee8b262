"""Example messages of every type, shared by the round-trip and capture tests."""

from __future__ import annotations

from drivers.waterlinked import (
    BeamDistances,
    Command,
    PositionLocal,
    Response,
    SerialReply,
    Transducer,
    UnknownLine,
    UnknownReport,
    VelocityReport,
)

COV = ((1e-06, 2e-07, -3e-07), (2e-07, 4e-06, 5e-08), (-3e-07, 5e-08, 9e-07))
BEAMS = tuple(Transducer(i, 0.01 * i, 1.9 + 0.01 * i, -40.5 - i, -95.25, i != 3)
              for i in range(4))
VEL = VelocityReport(vx=0.25, vy=-0.125, vz=0.0625, velocity_valid=True, time=110.5, fom=0.002,
                     covariance=COV, altitude=1.797, transducers=BEAMS, status=0,
                     time_of_validity=1700000000123456, time_of_transmission=1700000000270000,
                     format="json_v3.1")
VEL_WATER = VelocityReport(vx=0.5, vy=0.0, vz=-0.01, velocity_valid=False, time=500.0, fom=0.4,
                           covariance=COV, transducers=BEAMS, status=1,
                           time_of_validity=1700000001000000, time_of_transmission=1700000001100000,
                           format="json_v3.2", water=True)
VEL_V1 = VelocityReport(vx=0.1, vy=0.2, vz=0.3, velocity_valid=False, time=300.0,
                        fom=2.661566972732544, altitude=-1.0,
                        transducers=tuple(Transducer(i, 0.0, -1.0, 20.0, 25.0, False)
                                          for i in range(4)), format="json_v1")
POS = PositionLocal(x=1.5, y=-2.25, z=0.75, ts=1700000000.2, std=0.05, roll=1.0, pitch=-2.0,
                    yaw=359.5, status=0, format="json_v3.1")
POS_V1 = PositionLocal(x=1.0, y=2.0, z=3.0, format="json_v1")
RESPONSES = (
    Response("get_config", True, "", {"speed_of_sound": 1481.0, "acoustic_enabled": True,
                                      "dark_mode_enabled": False,
                                      "mounting_rotation_offset": 0.0, "range_mode": "auto",
                                      "periodic_cycling_enabled": True}, "json_v3.1"),
    Response("set_config", False, "speed_of_sound out of range", None, "json_v3.1"),
    Response("trigger_ping", True, "", None, "json_v3.1", {"note": "extra kept"}),
)
#: Every command of notes §5 (JSON).
JSON_COMMANDS = (
    Command("get_config"),
    Command("set_config", {"speed_of_sound": 1480, "mounting_rotation_offset": 90.0,
                           "acoustic_enabled": False, "dark_mode_enabled": True,
                           "range_mode": "1<=3", "periodic_cycling_enabled": False}),
    Command("reset_dead_reckoning"),
    Command("calibrate_gyro"),
    Command("trigger_ping"),
    Command("get_version_info"),
    Command("set_time_ntp", {"ntp_address": "auto"}),
    Command("get_time_ntp"),
    Command("set_time_manual", {"now": "2026-04-20T09:04:13Z"}),
    Command("get_time_status"),
    Command("force_sync_ntp", {"timeout_seconds": 10}),
)
UNKNOWN = UnknownReport("imu", {"type": "imu", "gx": 0.1, "format": "json_v9"})
UNTYPED = UnknownReport(None, {"hello": [1, 2, 3]})
JSON_MESSAGES = (VEL, VEL_WATER, VEL_V1, POS, POS_V1, *RESPONSES, *JSON_COMMANDS, UNKNOWN,
                 UNTYPED)

# ---------------------------------------------------------------- serial-shaped
S_VEL = VelocityReport(vx=0.12, vy=-0.4, vz=2.0, velocity_valid=True, altitude=1.3, fom=1.855,
                       covariance=COV, time_of_validity=7, time_of_transmission=14, time=123.0,
                       status=1)
S_WATER = VelocityReport(vx=0.12, vy=-0.4, vz=2.0, velocity_valid=False, fom=1.855,
                         covariance=COV, time_of_validity=7, time_of_transmission=14,
                         time=123.0, status=0, water=True)
S_WRX = VelocityReport(vx=0.007, vy=0.017, vz=0.006, velocity_valid=True, time=112.83, fom=0.0,
                       altitude=0.93, status=0)
S_WRX7 = VelocityReport(vx=0.05, vy=0.01, vz=0.001, velocity_valid=True, time=125.0, fom=0.5,
                        altitude=0.1)
S_BEAM = Transducer(2, 2.2, 1.4, -56.0, -98.0)
S_POS = PositionLocal(ts=49056.809, x=0.41, y=0.15, z=1.23, std=0.4, roll=53.9, pitch=13.0,
                      yaw=19.3, status=1)
S_WRT = BeamDistances((15.0, 15.2, 14.9, -1.0))
S_REPLIES = (SerialReply("a"), SerialReply("n"), SerialReply("?"), SerialReply("!"),
             SerialReply("v", ("2.8.0",)),
             SerialReply("w", ("dvl-a125", "2.7.2", "0xfedcba98765432", "192.168.194.95")),
             SerialReply("c", ("1480.0", "20.0", "y", "n", "auto", "y")),
             SerialReply("N", ("auto",)), SerialReply("T", ("n",)),
             SerialReply("s", ("1776409079", "0", "", "")))
S_COMMANDS = (
    Command("get_protocol_version"), Command("get_product_detail"), Command("get_config"),
    Command("set_config", {"speed_of_sound": 1450, "acoustic_enabled": False}),
    Command("set_config", {"speed_of_sound": 1480.5, "mounting_rotation_offset": 180,
                           "acoustic_enabled": True, "dark_mode_enabled": False,
                           "range_mode": "=2", "periodic_cycling_enabled": True}),
    Command("set_config", {"range_mode": "wt"}),
    Command("reset_dead_reckoning"), Command("calibrate_gyro"), Command("trigger_ping"),
    Command("set_serial_protocol", {"protocol": 3}),
    Command("set_time_ntp", {"ntp_address": "10.0.0.1"}), Command("get_time_ntp"),
    Command("set_time_manual", {"now": 1776409079000000}), Command("get_time_status"),
    Command("force_sync_ntp", {"timeout_seconds": 10}),
)
S_UNKNOWN = UnknownLine("wrq,1,2")
SERIAL_MESSAGES = (S_VEL, S_WATER, S_WRX, S_WRX7, S_BEAM, S_POS, S_WRT, *S_REPLIES,
                   *S_COMMANDS, S_UNKNOWN)

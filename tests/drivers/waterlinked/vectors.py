"""Test vectors quoted verbatim from /work/shared/protocols/dvl.md §12 (sources there)."""

from __future__ import annotations

#: §12.2 DOCS-JSON velocity example (json_v3.3).
VELOCITY = (
    b'{"time": 106.3935775756836, "vx": -3.713480691658333e-05, "vy": 5.703703573090024e-05, '
    b'"vz": 2.4990416932269e-05, "fom": 0.00016016385052353144, "covariance": '
    b'[[2.4471841442164077e-08, -3.3937477272871774e-09, -1.6659699175747278e-09], '
    b'[-3.3937477272871774e-09, 1.4654466085062268e-08, 4.0409570134514183e-10], '
    b'[-1.6659699175747278e-09, 4.0409570134514183e-10, 1.5971971523143225e-09]], '
    b'"altitude": 0.4949815273284912, "transducers": [{"id": 0, "velocity": '
    b'0.00010825289791682735, "distance": 0.5568000078201294, "rssi": -30.494251251220703, '
    b'"nsd": -88.73271179199219, "beam_valid": true}, {"id": 1, "velocity": '
    b'-1.4719001228513662e-05, "distance": 0.5663999915122986, "rssi": -31.095735549926758, '
    b'"nsd": -89.5116958618164, "beam_valid": true}, {"id": 2, "velocity": '
    b'2.7863150535267778e-05, "distance": 0.537600040435791, "rssi": -27.180519104003906, '
    b'"nsd": -96.98075103759766, "beam_valid": true}, {"id": 3, "velocity": '
    b'1.9419496311456896e-05, "distance": 0.5472000241279602, "rssi": -28.006759643554688, '
    b'"nsd": -88.32147216796875, "beam_valid": true}], "velocity_valid": true, "status": 0, '
    b'"format": "json_v3.3", "type": "velocity", "time_of_validity": 1638191471563017, '
    b'"time_of_transmission": 1638191471752336}'
)
#: §12.2 dead reckoning (synthetic ts).
POSITION = (
    b'{"ts": 49056.809, "x": 12.43563613697886467, "y": 64.617631152402609587, '
    b'"z": 1.767641898933798075, "std": 0.001959984190762043, "roll": 0.6173566579818726, '
    b'"pitch": 0.6173566579818726, "yaw": 0.6173566579818726, "type": "position_local", '
    b'"status": 0, "format": "json_v3.3"}'
)
GET_CONFIG = (
    b'{"response_to":"get_config","success":true,"error_message":"","result":'
    b'{"speed_of_sound":1475.00,"acoustic_enabled":true,"dark_mode_enabled":false,'
    b'"mounting_rotation_offset":20.00,"range_mode":"auto","periodic_cycling_enabled":true},'
    b'"format":"json_v3.3","type":"response"}'
)
SET_CONFIG = (
    b'{"response_to": "set_config", "success": true, "error_message": "", "result" :null, '
    b'"format": "json_v3.3", "type": "response"}'
)
SET_TIME_MANUAL = (
    b'{"response_to": "set_time_manual", "success": false, "error_message": "Manual time not '
    b'allowed when NTP is synchronized", "result": null, "format": "json_v3.3", '
    b'"type": "response"}'
)
VERSION_INFO = (
    b'{"response_to": "get_version_info", "success": true, "error_message": "", "result": '
    b'{"chipid": "0xf1440c09140b04", "hardware_revision": 4, "product_id": 21035, '
    b'"product_name": "DVL A50", "variant": "standard", "version_short": "2.7.2", '
    b'"version": "2.7.2 (v2.7.1b-10-g44e26c7.2026-05-29T12:51:02.882778)", "is_ready": true}, '
    b'"format": "json_v3.3", "type": "response"}'
)
FORCE_SYNC = (
    b'{"response_to": "force_sync_ntp", "success": true, "error_message": "", "result": '
    b'{"success": false, "message": "NTP force-sync not successful within timeout", "status": '
    b'{"system_time": "2026-04-20T09:04:13Z", "ntp_synced": false, "ntp_synced_to": "", '
    b'"ntp_seconds_since_last_sync": null}}, "format": "json_v3.3", "type": "response"}'
)
DOC_JSON = (VELOCITY, POSITION, GET_CONFIG, SET_CONFIG, SET_TIME_MANUAL, VERSION_INFO, FORCE_SYNC)
#: §12.2 command examples.
COMMANDS = (
    b'{"command": "get_config"}',
    b'{"command":"set_config","parameters":{"speed_of_sound":1480}}',
    b'{"command":"set_config","parameters":{"range_mode":"wt"}}',
    b'{"command":"set_time_manual","parameters":{"now":"2026-04-20T09:04:13Z"}}',
    b'{"command":"force_sync_ntp","parameters":{"timeout_seconds":10}}',
)

#: §12.3 serial lines with good CRCs.
WRZ = b"wrz,0.120,-0.400,2.000,y,1.30,1.855,1e-07;0;1.4;0;1.2;0;0.2;0;1e+09,7,14,123.00,1*50"
WRU = (b"wru,0,0.070,1.10,-40,-95*9c", b"wru,1,-0.500,1.25,-62,-104*f0",
       b"wru,2,2.200,1.40,-56,-98*18", b"wru,3,1.800,1.35,-58,-96*a3")
WRP = (b"wrp,49056.809,0.41,0.15,1.23,0.4,53.9,13.0,19.3,0*de",
       b"wrp,49057.269,0.39,0.18,1.23,0.4,53.9,13.0,19.3,0*e2",
       b"wrp,49056.809,0.41,0.15,1.23,0.4,53.9,13.0,19.3,1*d9",
       b"wrp,49057.269,0.39,0.18,1.23,0.4,53.9,13.0,19.3,1*e5")
WRX = (b"wrx,112.83,0.007,0.017,0.006,0.000,0.93,y,0*d2",
       b"wrx,140.43,0.008,0.021,0.012,0.000,0.92,y,0*b7",
       b"wrx,118.47,0.009,0.020,0.013,0.000,0.92,y,0*54",
       b"wrx,1075.51,0.000,0.000,0.000,2.707,-1.00,n,1*04",
       b"wrx,1249.29,0.000,0.000,0.000,2.707,-1.00,n,1*6a",
       b"wrx,1164.94,0.000,0.000,0.000,2.707,-1.00,n,1*39")
WRT = (b"wrt,15.00,15.20,14.90,14.20*b1", b"wrt,14.90,15.10,14.80,14.10*ac",
       b"wrt,14.90,15.10,14.80,-1.00*53", b"wrt,15.00,15.20,14.90,-1.00*71")
WRC = b"wrc,1480,20,n,y*59"
#: Marked BAD in §12.3: the docs reuse the wrz CRC; the correct one is *7b.
WRS_BAD = b"wrs,0.120,-0.400,2.000,y,1.855,1e-07;0;1.4;0;1.2;0;0.2;0;1e+09,7,14,123.00,1*50"
WRS_FIXED = WRS_BAD[:-2] + b"7b"
WRU_REAL = b"wru,0,-0.005,0.06,-37,-83*c3"  # PAAGUTIE, real device
WRX7 = b"wrx,125,0.05,0.01,0.001,0.5,0.1,y*6e"  # PYDVL valid
WRX7_BAD = b"wrx,125,0.05,0.01,0.001,0.5,0.1,y*12"  # PYDVL: must fail the checksum
BOGUS = b"wrbogous"  # PYDVL: unknown
COMMAND_LINES = (b"wcv*fe", b"wcc*95", b"wcr*e2", b"wcg*89", b"wcx*d4", b"wcp,3*74",
                 b"wcs,,,,y,,*35")
REPLY_LINES = (b"wra*d9", b"wrn*f4", b"wr?*44", b"wr!*1e")
TIME_STATUS = b"wrs,1776409079,0,,"  # §6: docs example, no checksum

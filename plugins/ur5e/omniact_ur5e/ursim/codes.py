"""ur_rtde's command codes and the control script's handshake values."""

# ur_rtde's command codes (include/ur_rtde/rtde.h, 1.6)
NO_CMD, MOVEJ, MOVEJ_IK, MOVEL, MOVEL_FK = 0, 1, 2, 3, 4
SPEEDJ, SPEEDL, SERVOJ = 9, 10, 11
SPEED_STOP, SERVO_STOP, SET_PAYLOAD = 15, 16, 17
SET_TCP, PROTECTIVE_STOP, STOPL, STOPJ, SET_WATCHDOG = 29, 31, 33, 34, 35
STOP_SCRIPT = 255
# commands the script answers with "ready" at once (no "done")
REALTIME = {24, 11, 9, 10, 6, 25, 26, 27, 38, 58, 66, 67, 68, 69, 70, 71}
READY, DONE = 1, 2

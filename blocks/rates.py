"""The sample times of the paper's set-up (paper §6), named once.

Every block whose default rate is one of these imports it from here, so a
change of rate is one edit.
"""

#: Tactile sensor and slip controller: 500 Hz (SUNTouch, paper §6).
TACTILE_DT = 1.0 / 500.0
#: WSG50 gripper command: 50 Hz (paper §6).
GRIPPER_DT = 1.0 / 50.0
#: Robot (iiwa FRI): 1 kHz (paper §6).
ROBOT_DT = 1.0 / 1000.0

__all__ = ["TACTILE_DT", "GRIPPER_DT", "ROBOT_DT"]

"""The live node (``jacolab node``): the servo controllers on the MuJoCo Panda behind Zenoh on
loopback, ROS 2 message types as CDR, a ROS 2 bag of what it saw; and its small client.

May import every stage below ``cli`` and ``api``; the only importer of ``zenoh``.
"""

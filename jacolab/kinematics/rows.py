"""Which rows of the 6 x n Jacobian ``[J_v; J_omega]`` each monitored kind takes.

``full``: all six rows ``[v_x, v_y, v_z, omega_x, omega_y, omega_z]`` (m/s and rad/s per rad/s);
``position``: the three linear rows (m/s per rad/s).
"""

from __future__ import annotations

from typing import Literal

Kind = Literal["full", "position"]

ROWS: dict[str, slice] = {"full": slice(0, 6), "position": slice(0, 3)}
ROW_NAMES: dict[str, list[str]] = {
    "full": ["v_x", "v_y", "v_z", "omega_x", "omega_y", "omega_z"],
    "position": ["v_x", "v_y", "v_z"],
}

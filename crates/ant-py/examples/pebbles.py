"""The Pebbles controller (paper section V) written in Python.

A line-for-line port of ``ant_core::controller::Pebbles``: obstacle avoidance from six
IR ranges, trail avoidance from the two proximeter arrays, their weighted average, and
bump recovery. It does the same floating-point operations in the same order as the Rust
controller, and calls the C library's ``hypot`` (as Rust does) rather than Python's own
``math.hypot``, so that for the same readings it returns bit-identical commands, and a
simulation driven by it follows the same trajectory as one driven by the built-in
controller.

Run as a script, it drives one robot in the arena both ways and compares::

    python examples/pebbles.py
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
from typing import Any, Callable, Mapping

SENSORS = ("front", "front_left", "front_right", "left", "right", "rear")

hypot: Callable[[float, float], float]
_libm_name = ctypes.util.find_library("m")
if _libm_name is not None:
    _libm = ctypes.CDLL(_libm_name)
    _libm.hypot.restype = ctypes.c_double
    _libm.hypot.argtypes = (ctypes.c_double, ctypes.c_double)
    hypot = _libm.hypot
else:  # pragma: no cover - every Linux and macOS has a libm
    hypot = math.hypot


def rem_euclid(x: float, m: float) -> float:
    r = math.fmod(x, m)
    return r + abs(m) if r < 0.0 else r


def wrap_angle(a: float) -> float:
    if not math.isfinite(a):
        return 0.0
    w = rem_euclid(a + math.pi, 2.0 * math.pi) - math.pi
    return math.pi if w <= -math.pi else w


def clamp(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def round_half_away(x: float) -> int:
    return int(math.copysign(math.floor(abs(x) + 0.5), x))


class Pebbles:
    """``Pebbles.tick(readings) -> command`` with the world file's ``[controller]``
    parameters (``World.spec()["controller"]``)."""

    def __init__(self, params: Mapping[str, Any]) -> None:
        self.p = params
        ob = params["obstacle"]
        self.min_distance = float(ob["min_distance"])
        self.towards_centre = []
        self.gain = []
        for name in SENSORS:
            s = params["layout"][name]
            x, y = float(s["x"]), float(s["y"])
            r = hypot(x, y)
            if r > 1e-9:
                self.towards_centre.append((-x / r, -y / r))
            else:
                a = math.radians(float(s["direction_degrees"]))
                self.towards_centre.append((-math.cos(a), -math.sin(a)))
            self.gain.append(float(ob["proportionality"]) * float(ob["weights"][name]))
        self.trail_angle = 0.0
        self.heading = 0.0
        self.recovery = 0
        self.recovery_command: dict[str, Any] = {"heading": 0.0, "speed": 0.0, "reverse": False}

    def obstacle_vector(self, ir: list[float | None]) -> tuple[float, float]:
        sx, sy = 0.0, 0.0
        for i, d in enumerate(ir):
            if d is None or math.isnan(d):
                if d is not None:
                    sx, sy = sx + 0.0, sy + 0.0
                continue
            k = self.gain[i] / max(d, self.min_distance)
            cx, cy = self.towards_centre[i]
            sx, sy = sx + cx * k, sy + cy * k
        return sx, sy

    def trail_vector(self, left: int, right: int) -> tuple[float, float]:
        t = self.p["trail"]
        left_f, right_f = float(min(left, 4)), float(min(right, 4))
        turn = float(t["degrees_per_proximeter"]) * (right_f - left_f)
        c = float(t["clamp_degrees"])
        self.trail_angle = clamp(turn + float(t["decay"]) * self.trail_angle, -c, c)
        a = math.radians(self.trail_angle)
        length = float(t["vector_length"])
        return length * math.cos(a), length * math.sin(a)

    def start_recovery(self, bump: float | str) -> None:
        b = self.p["bump"]
        direction = bump if isinstance(bump, float) and math.isfinite(bump) else 0.0
        self.recovery = round_half_away(float(b["duration"]) * float(self.p["tick_hz"]))
        self.recovery_command = {
            "heading": -math.radians(float(b["turn_degrees"])) * math.sin(direction),
            "speed": min(float(b["speed"]), float(self.p["max_speed"])),
            "reverse": math.cos(direction) >= -1e-12,
        }

    def tick(self, readings: Mapping[str, Any]) -> dict[str, Any]:
        bump = readings.get("bump")
        if bump is not None:
            self.start_recovery(bump)
            self.heading = 0.0
        if self.recovery > 0:
            self.recovery -= 1
            return dict(self.recovery_command)
        p = self.p
        ox, oy = self.obstacle_vector(readings["ir"])
        tx, ty = self.trail_vector(readings["left_trail"], readings["right_trail"])
        wo, wt = float(p["obstacle_weight"]), float(p["trail_weight"])
        total = wo + wt
        if total > 0.0:
            inv = 1.0 / total
            cx, cy = (ox * wo + tx * wt) * inv, (oy * wo + ty * wt) * inv
        else:
            cx, cy = 0.0, 0.0
        speed = float(p["speed_gain"]) * hypot(cx, cy)
        max_speed = float(p["max_speed"])
        speed = clamp(speed, 0.0, max_speed) if math.isfinite(speed) else max_speed
        heading = self.hold_turn(wrap_angle(math.atan2(cy, cx)), self.heading, float(p["turn_hold_band"]))
        self.heading = heading
        return {"heading": heading, "speed": speed, "reverse": False}

    @staticmethod
    def hold_turn(heading: float, previous: float, band: float) -> float:
        def behind(h: float) -> bool:
            return abs(h) > math.pi - band

        if behind(heading) and behind(previous) and heading * previous < 0.0:
            if previous > 0.0:
                return abs(heading)
            return max(-abs(heading), -math.nextafter(math.pi, 0.0))
        return heading


def main() -> None:
    import numpy as np

    import antcov

    world = antcov.World.load("arena-2x2.5")
    scenario = antcov.Scenario(world, seed=2)
    rust = antcov.Simulation(scenario)
    rust.run(until=60.0)
    python = antcov.Simulation(scenario)
    python.set_controller(0, Pebbles(world.spec()["controller"]).tick)
    python.run(until=60.0)
    same = np.array_equal(rust.poses, python.poses) and np.array_equal(rust.trail, python.trail)
    print(f"after 60 s: rust {rust.poses[0]}, python {python.poses[0]}: {'identical' if same else 'DIFFERENT'}")


if __name__ == "__main__":
    main()
